//! Direct summation: the O(N²) reference.

use crate::softening::KernelSoftening;
use crate::{GRAVITATIONAL_CONSTANT, Gravity, Sources};
use rayon::prelude::*;
use sped_kernels::Kernel;
use sped_math::{DVec3, ParameterError};

/// Newtonian self-gravity by direct summation over all pairs, softened with
/// the SPH kernel ([`KernelSoftening`]). Each particle sums over all others
/// in index order, so the result does not depend on the thread count, and
/// the pair force is antisymmetric: momentum is conserved to round-off.
///
/// ```
/// use sped_gravity::{DirectSum, Sources};
/// use sped_kernels::CubicSpline;
/// use sped_math::DVec3;
/// // Two unit masses 1 m apart, G = 1: each pulls the other with 1 m/s².
/// let g = DirectSum::new::<CubicSpline>().with_constant(1.0)?;
/// let x = vec![DVec3::ZERO, DVec3::X];
/// let (m, h) = (vec![1.0, 1.0], vec![0.01, 0.01]);
/// let (mut acc, mut phi) = (vec![DVec3::ZERO; 2], vec![0.0; 2]);
/// g.field(Sources { positions: &x, masses: &m, smoothing_lengths: &h }, &mut acc, &mut phi);
/// assert!((acc[0].x - 1.0).abs() < 1e-12 && (acc[1].x + 1.0).abs() < 1e-12);
/// # Ok::<(), sped_math::ParameterError>(())
/// ```
#[derive(Clone, Debug)]
pub struct DirectSum {
    constant: f64,
    softening: KernelSoftening,
    potential: Vec<f64>,
    last_potential_energy: Option<f64>,
}

impl DirectSum {
    /// Direct summation with the gravitational constant of SI units and
    /// the softening of kernel `K`.
    pub fn new<K: Kernel>() -> Self {
        Self {
            constant: GRAVITATIONAL_CONSTANT,
            softening: KernelSoftening::new::<K>(),
            potential: Vec::new(),
            last_potential_energy: None,
        }
    }

    /// Use another gravitational constant (e.g. 1 in code units).
    pub fn with_constant(mut self, g: f64) -> Result<Self, ParameterError> {
        sped_math::error::require_positive("DirectSum", "gravitational_constant", g)?;
        self.constant = g;
        Ok(self)
    }

    /// Acceleration and potential (per unit mass) on particle `i`.
    #[inline]
    pub fn field_at(&self, s: &Sources<'_>, i: usize) -> (DVec3, f64) {
        let (a, p, _) = self.field_and_derivative_at::<false>(s, i);
        (a, p)
    }

    /// Acceleration, potential and, with `DH`, `Σ_j ∂φ_ij/∂h_i` (see
    /// [`Gravity::accelerate_softened`]) on particle `i`.
    #[inline]
    fn field_and_derivative_at<const DH: bool>(&self, s: &Sources<'_>, i: usize) -> (DVec3, f64, f64) {
        let soft = &self.softening;
        let kappa2 = soft.support() * soft.support();
        let xi = s.positions[i];
        let hi = s.smoothing_lengths[i];
        let mut sum = DVec3::ZERO;
        let mut pot = 0.0;
        let mut dh = 0.0;
        for j in 0..s.positions.len() {
            if j == i {
                continue;
            }
            let d = xi - s.positions[j];
            let r2 = d.length_squared();
            let hj = s.smoothing_lengths[j];
            let hmax = hi.max(hj);
            let (f, p) = if r2 < kappa2 * hmax * hmax {
                let r = r2.sqrt();
                if DH {
                    dh -= s.masses[j] * soft.potential_h_derivative(r, hi);
                }
                soft.pair(r, hi, hj)
            } else {
                let rinv = 1.0 / r2.sqrt();
                (rinv * rinv * rinv, rinv)
            };
            sum -= d * (s.masses[j] * f);
            pot -= s.masses[j] * p;
        }
        (sum * self.constant, pot * self.constant, dh * self.constant)
    }

    /// Acceleration and potential (per unit mass) of every particle,
    /// overwriting `acc` and `potential`.
    pub fn field(&self, s: Sources<'_>, acc: &mut [DVec3], potential: &mut [f64]) {
        acc.par_iter_mut().zip(potential.par_iter_mut()).enumerate().with_min_len(16).for_each(|(i, (a, phi))| {
            (*a, *phi) = self.field_at(&s, i);
        });
    }
}

impl Gravity for DirectSum {
    const SELF_GRAVITY: bool = true;

    fn accelerate(&mut self, s: Sources<'_>, acc: &mut [DVec3]) {
        let mut potential = std::mem::take(&mut self.potential);
        potential.resize(s.positions.len(), 0.0);
        acc.par_iter_mut().zip(potential.par_iter_mut()).enumerate().with_min_len(16).for_each(|(i, (a, phi))| {
            let (g, p) = self.field_at(&s, i);
            *a += g;
            *phi = p;
        });
        self.last_potential_energy = Some(0.5 * ordered_sum(potential.len(), |i| s.masses[i] * potential[i]));
        self.potential = potential;
    }

    fn accelerate_softened(&mut self, s: Sources<'_>, acc: &mut [DVec3], dphi_dh: &mut [f64]) {
        let mut potential = std::mem::take(&mut self.potential);
        potential.resize(s.positions.len(), 0.0);
        acc.par_iter_mut()
            .zip(potential.par_iter_mut())
            .zip(dphi_dh.par_iter_mut())
            .enumerate()
            .with_min_len(16)
            .for_each(|(i, ((a, phi), dh))| {
                let (g, p, d) = self.field_and_derivative_at::<true>(&s, i);
                *a += g;
                *phi = p;
                *dh = d;
            });
        self.last_potential_energy = Some(0.5 * ordered_sum(potential.len(), |i| s.masses[i] * potential[i]));
        self.potential = potential;
    }

    fn potential_energy(&self, s: Sources<'_>) -> f64 {
        let n = s.positions.len();
        let mut acc = vec![DVec3::ZERO; n];
        let mut pot = vec![0.0; n];
        self.field(s, &mut acc, &mut pot);
        0.5 * ordered_sum(pot.len(), |i| s.masses[i] * pot[i])
    }

    fn last_potential_energy(&self) -> Option<f64> {
        self.last_potential_energy
    }

    fn name(&self) -> &'static str {
        "direct"
    }
}

/// `Σ f(k)` over `0..n` in a fixed order (chunks of 1024 summed serially),
/// independent of the thread count.
pub(crate) fn ordered_sum(n: usize, f: impl Fn(usize) -> f64) -> f64 {
    (0..n.div_ceil(1024)).map(|c| (c * 1024..((c + 1) * 1024).min(n)).map(&f).sum::<f64>()).sum()
}
