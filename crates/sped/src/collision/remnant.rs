//! The largest remnant of a collision, measured: its mass, shape, spin,
//! class and the collision's outcome regime.
//!
//! These read only positions, velocities, masses, densities and smoothing
//! lengths, so they take the particles of any rheology (`Particles<S>`):
//! a collision's own state, a snapshot read back with another model, or a
//! fluid.

use crate::analysis::{Axes, Outcome, ShapeClass, ShapeRules, caliper_axes, classify, inertia_axes};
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
    let c = census(p, linking, g);
    (c.body, c.largest[0] + c.largest[1])
}

/// What [`largest_remnant`] finds: the connected body, the masses of the
/// largest and second-largest remnants split by origin (`[target's
/// material 0, the rest]`), the largest satellite still to land and the
/// number of friends-of-friends clumps.
struct Census {
    body: Vec<usize>,
    largest: [f64; 2],
    second: [f64; 2],
    satellite: f64,
    clumps: usize,
}

fn census<S: RheologyState>(p: &Particles<S>, linking: f64, g: f64) -> Census {
    let hbar = p.smoothing_length.iter().sum::<f64>() / p.len() as f64;
    // (Sorted by mass, the largest first.)
    let clumps = find_clumps(&p.position, &p.velocity, &p.mass, linking * hbar);
    let count = clumps.len();
    let merged = merge_bound(clumps.clone(), g);
    // The largest remnant is the heaviest group of bound clumps (the first
    // of equals), the second the next; the body whose shape is measured is
    // the largest clump of the first group, the satellite its next.
    let mut order: Vec<usize> = (0..merged.len()).collect();
    order.sort_by(|&a, &b| merged[b].mass.total_cmp(&merged[a].mass).then(a.cmp(&b)));
    let split = |k: Option<&usize>| {
        k.map_or([0.0; 2], |&k| {
            merged[k]
                .members
                .iter()
                .fold([0.0; 2], |[t, r], &i| if p.material[i] == 0 { [t + p.mass[i], r] } else { [t, r + p.mass[i]] })
        })
    };
    let (largest, second) = (split(order.first()), split(order.get(1)));
    let mut in_largest = clumps
        .into_iter()
        .filter(|c| order.first().is_some_and(|&k| merged[k].members.binary_search(&c.members[0]).is_ok()));
    let body = in_largest.next().map(|c| c.members).unwrap_or_default();
    let satellite = in_largest.next().map_or(0.0, |c| c.mass);
    Census { body, largest, second, satellite, clumps: count }
}

/// Two energies of a remnant (J): its internal motion against what holds it
/// together (a diagnostic of its time series).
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
    /// energy (a diagnostic of the remnant's time series; the run's stop is
    /// [`SettleRule`](super::SettleRule)'s, on what a user reads).
    pub fn settled(&self, fraction: f64) -> bool {
        self.internal_kinetic < fraction * self.binding
    }
}

/// The two energies of the particles `members` (e.g. the body of
/// [`largest_remnant`]) under the gravitational constant `g`: their
/// non-rigid kinetic energy against their binding energy, in the remnant's
/// time series as a measure of its internal motion (the run's stop reads
/// the outcome itself: [`SettleRule`](super::SettleRule)).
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

/// The largest remnant measured at one time: what the time series of a run
/// records and what its result reports at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct RemnantSample {
    /// Simulated time (s).
    pub time: f64,
    /// Mass of the remnant with its bound clumps over the target mass.
    pub mass_fraction: f64,
    /// Mass of the connected body alone over the target mass.
    pub body_fraction: f64,
    /// Mass of the second-largest remnant (the most massive group of bound
    /// clumps apart from the largest's) over the target mass.
    pub second_fraction: f64,
    /// Mass of the largest clump bound to the remnant but not yet on it (a
    /// satellite, which changes the body's shape and spin when it lands)
    /// over the target mass.
    pub satellite_fraction: f64,
    /// The collision's outcome regime ([`Outcome::of`] of the two
    /// remnants, the target and the impactor, material 1 and above).
    pub outcome: Outcome,
    /// Friends-of-friends clumps of all the particles (1: one body).
    pub clumps: usize,
    /// Caliper axes of the connected body.
    pub calipers: Axes,
    /// Its inertia-ellipsoid axes.
    pub inertia: Axes,
    /// Spin period of its rigid rotation (s; infinite at rest).
    pub spin_period: f64,
    /// Its unit spin axis.
    pub spin_axis: DVec3,
    /// Shape class.
    pub class: ShapeClass,
    /// Its internal motion against its binding ([`remnant_energy`]).
    pub energy: RemnantEnergy,
}

/// The connected body of [`measure_remnant`]: its particles' positions
/// about its centre of mass, and their indices.
#[derive(Clone, Debug, Default)]
pub struct RemnantBody {
    /// Indices of its particles (sorted).
    pub members: Vec<usize>,
    /// Their positions relative to its centre of mass.
    pub positions: Vec<DVec3>,
}

/// Measure the largest remnant of `p` at time `time`: [`largest_remnant`]
/// (linking length `linking` mean smoothing lengths, gravitational constant
/// `g`), its mass over `target_mass`, the clump count, calipers (particles
/// `dx` across), inertia axes, spin and shape class.
pub fn measure_remnant<S: RheologyState>(
    p: &Particles<S>,
    time: f64,
    linking: f64,
    g: f64,
    target_mass: f64,
    dx: f64,
) -> (RemnantSample, RemnantBody) {
    let Census { body: members, largest, second, satellite, clumps: count } = census(p, linking, g);
    let (m_lr, second_mass) = (largest[0] + largest[1], second[0] + second[1]);
    // (The impactor: every particle not of the target's material 0.)
    let impactor_mass: f64 = (0..p.len()).filter(|&i| p.material[i] != 0).map(|i| p.mass[i]).sum();
    let outcome = Outcome::of(largest, second, target_mass, impactor_mass);
    let pos: Vec<DVec3> = members.iter().map(|&i| p.position[i]).collect();
    let mass: Vec<f64> = members.iter().map(|&i| p.mass[i]).collect();
    let m_body: f64 = mass.iter().sum();
    let com = pos.iter().zip(&mass).map(|(x, m)| *x * *m).sum::<DVec3>() / m_body;
    let rel: Vec<DVec3> = pos.iter().map(|x| *x - com).collect();
    let calipers = caliper_axes(&rel, dx);
    let inertia = inertia_axes(&rel, &mass);
    let fraction = m_lr / target_mass;
    let class = classify(&rel, &mass, &calipers, outcome, &ShapeRules::default());
    let spin = remnant_rotation(p, &members);
    let energy = remnant_energy(p, &members, g);
    let sample = RemnantSample {
        time,
        mass_fraction: fraction,
        body_fraction: m_body / target_mass,
        second_fraction: second_mass / target_mass,
        satellite_fraction: satellite / target_mass,
        outcome,
        clumps: count,
        calipers,
        inertia,
        spin_period: spin.period(),
        spin_axis: spin.axis(),
        class,
        energy,
    };
    (sample, RemnantBody { members, positions: rel })
}

/// The time series of [`RemnantSample`]s as CSV (a header line, then one
/// line per sample; lengths in m, the period in hours, empty for a remnant
/// at rest).
pub fn remnant_csv(samples: &[RemnantSample]) -> String {
    use std::fmt::Write;
    let mut csv = String::from(
        "time_s,mass_fraction,body_fraction,second_fraction,satellite_fraction,outcome,clumps,a_caliper_m,b_caliper_m,c_caliper_m,a_inertia_m,b_inertia_m,\
         c_inertia_m,spin_period_h,spin_axis_x,spin_axis_y,spin_axis_z,class,internal_kinetic_J,binding_J\n",
    );
    for s in samples {
        let period = if s.spin_period.is_finite() { format!("{:e}", s.spin_period / 3600.0) } else { String::new() };
        // (Writing into a `String` cannot fail.)
        let _ = writeln!(
            csv,
            "{:e},{:e},{:e},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{period},{:e},{:e},{:e},{},{:e},{:e}",
            s.time,
            s.mass_fraction,
            s.body_fraction,
            s.second_fraction,
            s.satellite_fraction,
            s.outcome.name(),
            s.clumps,
            s.calipers.a,
            s.calipers.b,
            s.calipers.c,
            s.inertia.a,
            s.inertia.b,
            s.inertia.c,
            s.spin_axis.x,
            s.spin_axis.y,
            s.spin_axis.z,
            s.class.name(),
            s.energy.internal_kinetic,
            s.energy.binding,
        );
    }
    csv
}
