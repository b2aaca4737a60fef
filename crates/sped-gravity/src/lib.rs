//! Gravity: accelerations added after the SPH forces.
//!
//! [`NoGravity`] is a zero-sized type whose methods compile to nothing, so a
//! scene without gravity pays neither time nor memory. [`UniformGravity`] is
//! the constant field of laboratory-scale problems (cliff collapse).
//! Self-gravity is Newtonian and three-dimensional, softened with the SPH
//! kernel ([`KernelSoftening`], Price & Monaghan 2007): [`DirectSum`] is the
//! O(N²) reference, [`BarnesHut`] the O(N log N) octree with quadrupoles,
//! a grouped walk and an optional less frequent update.
#![warn(missing_docs)]

mod barnes_hut;
mod direct;
pub mod octree;
#[cfg(feature = "serde")]
mod serde_params;
mod softening;

pub use barnes_hut::{BarnesHut, GravityStats, Multipole, UpdatePolicy};
pub use direct::DirectSum;
pub use octree::Octree;
#[cfg(feature = "serde")]
pub use serde_params::AnyGravityParams;
pub use softening::KernelSoftening;

/// Newtonian constant of gravitation, SI (CODATA 2018).
pub const GRAVITATIONAL_CONSTANT: f64 = 6.674_30e-11;

use rayon::prelude::*;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::{DVec3, ParameterError};
use std::fmt::Debug;

/// Particle data a gravity model reads.
#[derive(Copy, Clone, Debug)]
pub struct Sources<'a> {
    /// Positions.
    pub positions: &'a [DVec3],
    /// Masses.
    pub masses: &'a [f64],
    /// Smoothing lengths (for kernel softening).
    pub smoothing_lengths: &'a [f64],
}

/// A gravitational field.
pub trait Gravity: Debug + Send + Sync + 'static {
    /// False for [`NoGravity`]: the core skips the gravity stage entirely.
    const ACTIVE: bool = true;
    /// True for self-gravity (the field of the particles themselves, softened
    /// with their smoothing lengths): the core then adds the softening term
    /// where smoothing lengths follow the density.
    const SELF_GRAVITY: bool = false;

    /// Add the gravitational acceleration of every particle to `acc`.
    fn accelerate(&mut self, sources: Sources<'_>, acc: &mut [DVec3]);

    /// As [`Gravity::accelerate`], and write to `dphi_dh[i]` how particle
    /// i's softened potential depends on its own smoothing length,
    /// `Σ_j ∂φ_ij/∂h_i` with `φ_ij = −G m_j ψ(r_ij/h_i)/h_i` (per unit mass
    /// of i). Where smoothing lengths follow the density, the potential
    /// energy changes by `½ Σ_i m_i (∂φ_i/∂h_i) dh_i` at fixed positions; the
    /// core returns that work to the particles (Price & Monaghan 2007).
    /// The default (models without softening) writes zeros.
    fn accelerate_softened(&mut self, sources: Sources<'_>, acc: &mut [DVec3], dphi_dh: &mut [f64]) {
        self.accelerate(sources, acc);
        dphi_dh.fill(0.0);
    }

    /// Gravitational potential energy of the configuration (computed
    /// afresh; may cost a full evaluation).
    fn potential_energy(&self, sources: Sources<'_>) -> f64;

    /// Potential energy found by the last [`Gravity::accelerate`], if the
    /// model computes it on the way (self-gravity does): cheap monitoring
    /// such as the energy guard uses it instead of a fresh evaluation.
    fn last_potential_energy(&self) -> Option<f64> {
        None
    }

    /// Short name for reports.
    fn name(&self) -> &'static str;

    /// [`Gravity::SELF_GRAVITY`] of this value (a model chosen at run time,
    /// [`AnyGravity`], answers per value).
    fn is_self_gravity(&self) -> bool {
        Self::SELF_GRAVITY
    }

    /// Append whatever the model carries from one evaluation to the next
    /// (a reused field, counters) to a checkpoint, so that a resumed run
    /// makes the same decisions as an uninterrupted one. Stateless models
    /// write nothing.
    fn save_state(&self, _out: &mut Encoder) {}

    /// Restore what [`Gravity::save_state`] wrote.
    fn restore_state(&mut self, _input: &mut Decoder<'_>) -> Result<(), DecodeError> {
        Ok(())
    }

    /// The particles were renumbered between evaluations: particle `k` is
    /// now what particle `order[k]` was. A model that carries anything per
    /// particle from one evaluation to the next (a reused field) renumbers
    /// it the same way; stateless models have nothing to do.
    fn permute(&mut self, _order: &[usize]) {}
}

/// No gravity.
#[derive(Copy, Clone, Debug, Default)]
pub struct NoGravity;

impl Gravity for NoGravity {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn accelerate(&mut self, _: Sources<'_>, _: &mut [DVec3]) {}
    fn potential_energy(&self, _: Sources<'_>) -> f64 {
        0.0
    }
    fn name(&self) -> &'static str {
        "none"
    }
}

/// A uniform external field `g` (e.g. `(0, −9.81, 0)` m/s²).
///
/// ```
/// use sped_gravity::{Gravity, Sources, UniformGravity};
/// use sped_math::DVec3;
/// let mut g = UniformGravity::new(DVec3::new(0.0, -9.81, 0.0))?;
/// let (x, m, h) = (vec![DVec3::new(0.0, 2.0, 0.0)], vec![3.0], vec![0.1]);
/// let mut acc = vec![DVec3::ZERO];
/// g.accelerate(Sources { positions: &x, masses: &m, smoothing_lengths: &h }, &mut acc);
/// assert_eq!(acc[0].y, -9.81);
/// # Ok::<(), sped_math::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug)]
pub struct UniformGravity {
    g: DVec3,
}

impl UniformGravity {
    /// A field with acceleration `g`; every component must be finite.
    pub fn new(g: DVec3) -> Result<Self, ParameterError> {
        for (name, v) in [("g.x", g.x), ("g.y", g.y), ("g.z", g.z)] {
            if !v.is_finite() {
                return Err(ParameterError::new("UniformGravity", name, v, "finite"));
            }
        }
        Ok(Self { g })
    }

    /// The field.
    pub fn acceleration(&self) -> DVec3 {
        self.g
    }
}

impl Gravity for UniformGravity {
    fn accelerate(&mut self, _: Sources<'_>, acc: &mut [DVec3]) {
        let g = self.g;
        acc.par_iter_mut().with_min_len(4096).for_each(|a| *a += g);
    }
    fn potential_energy(&self, s: Sources<'_>) -> f64 {
        // Φ = −g·x per unit mass; summed serially for reproducibility.
        s.positions.iter().zip(s.masses).map(|(x, m)| -m * self.g.dot(*x)).sum()
    }
    fn name(&self) -> &'static str {
        "uniform"
    }
}

/// Any gravity model of this crate, chosen at run time (scene files).
/// Its gravity stage always runs (a branch and nothing else for
/// [`AnyGravity::None`]); a scene composed in Rust names its model's type
/// and a scene without gravity skips the stage at compile time.
///
/// ```
/// use sped_gravity::{AnyGravity, BarnesHut, Gravity};
/// use sped_kernels::CubicSpline;
/// let tree = AnyGravity::Tree(Box::new(BarnesHut::new::<CubicSpline>(0.5)?));
/// assert!(tree.is_self_gravity() && !AnyGravity::None.is_self_gravity());
/// # Ok::<(), sped_math::ParameterError>(())
/// ```
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum AnyGravity {
    /// [`NoGravity`].
    None,
    /// [`UniformGravity`].
    Uniform(UniformGravity),
    /// [`DirectSum`].
    Direct(DirectSum),
    /// [`BarnesHut`].
    Tree(Box<BarnesHut>),
}

impl Gravity for AnyGravity {
    fn accelerate(&mut self, s: Sources<'_>, acc: &mut [DVec3]) {
        match self {
            AnyGravity::None => {}
            AnyGravity::Uniform(g) => g.accelerate(s, acc),
            AnyGravity::Direct(g) => g.accelerate(s, acc),
            AnyGravity::Tree(g) => g.accelerate(s, acc),
        }
    }
    fn accelerate_softened(&mut self, s: Sources<'_>, acc: &mut [DVec3], dphi_dh: &mut [f64]) {
        match self {
            AnyGravity::None => dphi_dh.fill(0.0),
            AnyGravity::Uniform(g) => g.accelerate_softened(s, acc, dphi_dh),
            AnyGravity::Direct(g) => g.accelerate_softened(s, acc, dphi_dh),
            AnyGravity::Tree(g) => g.accelerate_softened(s, acc, dphi_dh),
        }
    }
    fn potential_energy(&self, s: Sources<'_>) -> f64 {
        match self {
            AnyGravity::None => 0.0,
            AnyGravity::Uniform(g) => g.potential_energy(s),
            AnyGravity::Direct(g) => g.potential_energy(s),
            AnyGravity::Tree(g) => g.potential_energy(s),
        }
    }
    fn last_potential_energy(&self) -> Option<f64> {
        match self {
            AnyGravity::None => Some(0.0),
            AnyGravity::Uniform(g) => g.last_potential_energy(),
            AnyGravity::Direct(g) => g.last_potential_energy(),
            AnyGravity::Tree(g) => g.last_potential_energy(),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            AnyGravity::None => NoGravity.name(),
            AnyGravity::Uniform(g) => g.name(),
            AnyGravity::Direct(g) => g.name(),
            AnyGravity::Tree(g) => g.name(),
        }
    }
    fn is_self_gravity(&self) -> bool {
        matches!(self, AnyGravity::Direct(_) | AnyGravity::Tree(_))
    }
    fn save_state(&self, out: &mut Encoder) {
        match self {
            AnyGravity::None => {}
            AnyGravity::Uniform(g) => g.save_state(out),
            AnyGravity::Direct(g) => g.save_state(out),
            AnyGravity::Tree(g) => g.save_state(out),
        }
    }
    fn restore_state(&mut self, input: &mut Decoder<'_>) -> Result<(), DecodeError> {
        match self {
            AnyGravity::None => Ok(()),
            AnyGravity::Uniform(g) => g.restore_state(input),
            AnyGravity::Direct(g) => g.restore_state(input),
            AnyGravity::Tree(g) => g.restore_state(input),
        }
    }
    fn permute(&mut self, order: &[usize]) {
        match self {
            AnyGravity::None => {}
            AnyGravity::Uniform(g) => g.permute(order),
            AnyGravity::Direct(g) => g.permute(order),
            AnyGravity::Tree(g) => g.permute(order),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_field_adds_and_has_potential() {
        let mut g = UniformGravity::new(DVec3::new(0.0, -9.81, 0.0)).unwrap();
        let pos = [DVec3::new(0.0, 2.0, 0.0), DVec3::ZERO];
        let m = [3.0, 1.0];
        let h = [1.0, 1.0];
        let s = Sources { positions: &pos, masses: &m, smoothing_lengths: &h };
        let mut acc = [DVec3::ZERO; 2];
        g.accelerate(s, &mut acc);
        assert_eq!(acc[0], DVec3::new(0.0, -9.81, 0.0));
        assert!((g.potential_energy(s) - 3.0 * 9.81 * 2.0).abs() < 1e-12);
        assert!(UniformGravity::new(DVec3::new(f64::NAN, 0.0, 0.0)).is_err());
    }
}
