//! The largest remnant of a collision and when it has settled.
//!
//! These read only positions, velocities, masses, densities and smoothing
//! lengths, so they take the particles of any rheology (`Particles<S>`):
//! a collision's own state, a snapshot read back with another model, or a
//! fluid.

use crate::prelude::*;
use sped_analysis::{Rotation, find_clumps, merge_bound, rotation};
use sped_rheology::RheologyState;

/// The largest remnant: the largest friends-of-friends clump (the connected
/// body, whose shape is measured) and the mass of it together with every
/// clump gravitationally bound to it (which will fall back on it).
///
/// The linking length is `linking` times the mean smoothing length of all
/// particles; `g` is the gravitational constant of the boundness test.
/// Returns the connected body's particle indices (sorted) and the bound
/// mass (0 and no members for no particles).
pub fn largest_remnant<S: RheologyState>(p: &Particles<S>, linking: f64, g: f64) -> (Vec<usize>, f64) {
    let hbar = p.smoothing_length.iter().sum::<f64>() / p.len() as f64;
    let clumps = find_clumps(&p.position, &p.velocity, &p.mass, linking * hbar);
    let body = clumps.first().map(|c| c.members.clone()).unwrap_or_default();
    let merged = merge_bound(clumps, g);
    let mass = merged
        .iter()
        .find(|c| body.first().is_some_and(|b| c.members.binary_search(b).is_ok()))
        .map_or(0.0, |c| c.mass);
    (body, mass)
}

/// The settle criterion's two energies of a remnant (J).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RemnantEnergy {
    /// Kinetic energy beyond the rigid translation and rotation: the
    /// remnant's internal motion (oscillation, sliding debris), which
    /// decays as it settles.
    pub internal_kinetic: f64,
    /// Its binding-energy scale `(3/5) G M² / R_eq`, `R_eq` the radius of a
    /// sphere of its volume `Σ m/ρ`.
    pub binding: f64,
}

impl RemnantEnergy {
    /// True when the internal motion is below `fraction` of the binding
    /// energy: the remnant has settled (a collision run stops there, see
    /// [`CollisionParams::settle_fraction`](super::CollisionParams::settle_fraction)).
    pub fn settled(&self, fraction: f64) -> bool {
        self.internal_kinetic < fraction * self.binding
    }
}

/// The settle criterion's energies of the particles `members` (e.g. the
/// body of [`largest_remnant`]) under the gravitational constant `g`: their
/// non-rigid kinetic energy against their binding energy. A remnant whose
/// internal motion has decayed to a small fraction of what holds it
/// together no longer changes shape.
pub fn remnant_energy<S: RheologyState>(p: &Particles<S>, members: &[usize], g: f64) -> RemnantEnergy {
    let rot = remnant_rotation(p, members);
    let m: f64 = members.iter().map(|&i| p.mass[i]).sum();
    let volume: f64 = members.iter().map(|&i| p.mass[i] / p.density[i]).sum();
    let radius = (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt();
    RemnantEnergy { internal_kinetic: rot.internal_kinetic_energy, binding: 0.6 * g * m * m / radius }
}

/// The rigid rotation of the particles `members`: `ω = I⁻¹ L` about their
/// centre of mass, its spin period and axis, and the kinetic energy left
/// beyond it.
pub fn remnant_rotation<S: RheologyState>(p: &Particles<S>, members: &[usize]) -> Rotation {
    let x: Vec<DVec3> = members.iter().map(|&i| p.position[i]).collect();
    let v: Vec<DVec3> = members.iter().map(|&i| p.velocity[i]).collect();
    let m: Vec<f64> = members.iter().map(|&i| p.mass[i]).collect();
    rotation(&x, &v, &m)
}
