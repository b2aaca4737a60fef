//! Artificial stress against the tensile instability (Monaghan 2000,
//! J. Comput. Phys. 159, 290; Gray, Monaghan & Swift 2001, Comput. Methods
//! Appl. Mech. Engrg. 190, 6641).

use super::{Pair, PairTerm, PairX2, Particle};
use sped_kernels::Kernel;
use sped_math::lanes::{self, SymTensorx2, f64x2};
use sped_math::{Dimension, ParameterError, SymTensor, error::require_non_negative, error::require_positive};

/// Artificial stress: each particle's tensile principal stresses give
/// `R^{a'a'} = −ε σ^{a'a'}/ρ²` (zero in compression), rotated back to the
/// lab frame; the pair stress `f_ij^n (R_i + R_j)` with
/// `f_ij = W(r_ij, h̄)/W(Δp, h̄)` joins the momentum equation.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ArtificialStress {
    /// ε (0.2–0.3).
    pub epsilon: f64,
    /// Exponent n (4).
    pub exponent: i32,
    /// Initial particle spacing over smoothing length, `Δp/h`.
    pub spacing_over_h: f64,
}

impl ArtificialStress {
    /// Gray et al. (2001) values: ε = 0.3, n = 4, for a lattice with
    /// `Δp = spacing_over_h · h`.
    pub fn gray(spacing_over_h: f64) -> Self {
        Self { epsilon: 0.3, exponent: 4, spacing_over_h }
    }
}

/// The artificial stress's constants for one kernel and dimension.
#[derive(Copy, Clone, Debug)]
pub struct ArtificialStressSetup {
    /// `1/(σ_d f(Δp/h))`, so that `f_ij = W(r, h̄) h̄^d /(σ_d f(Δp/h))`.
    inv_w_dp: f64,
    /// False where the kernel vanishes at the spacing (`Δp ≥ κ h`): then
    /// `f_ij` is undefined and the term adds nothing.
    active: bool,
}

impl PairTerm for ArtificialStress {
    /// `R` of the particle.
    type Record = SymTensor;
    type Setup = ArtificialStressSetup;
    type Sum = ();
    type State = ();

    fn validate(&self) -> Result<(), ParameterError> {
        require_non_negative("ArtificialStress", "epsilon", self.epsilon)?;
        require_positive("ArtificialStress", "spacing_over_h", self.spacing_over_h)?;
        if self.exponent < 1 {
            return Err(ParameterError::new("ArtificialStress", "exponent", self.exponent as f64, ">= 1"));
        }
        Ok(())
    }

    fn setup<D: Dimension, K: Kernel>(&self) -> ArtificialStressSetup {
        let shape = K::shape(self.spacing_over_h, D::DIM);
        ArtificialStressSetup { inv_w_dp: 1.0 / (shape * K::normalisation(D::DIM)), active: shape > 0.0 }
    }

    fn needs_kernel_values(&self) -> bool {
        true
    }

    fn adds_pair_stress(&self, setup: &ArtificialStressSetup) -> bool {
        setup.active
    }

    #[inline(always)]
    fn record(&self, _: &ArtificialStressSetup, _: &(), p: &Particle) -> SymTensor {
        artificial_stress(&p.stress, self.epsilon * (1.0 / (p.density * p.density)))
    }

    #[inline(always)]
    fn pair_stress<D: Dimension>(
        &self,
        setup: &ArtificialStressSetup,
        i: &SymTensor,
        j: &SymTensor,
        pair: &Pair,
    ) -> Option<SymTensor> {
        if !setup.active {
            return None;
        }
        // (The lane helpers' operations, so both forms agree bit for bit.)
        let one = |x: f64x2| x.to_array()[0];
        let h_d = one(lanes::pow_dim(f64x2::splat(pair.smoothing_length), D::DIM));
        let f = pair.kernel * h_d * setup.inv_w_dp;
        Some((*i + *j) * one(lanes::small_power(f64x2::splat(f), self.exponent)))
    }

    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(
        &self,
        setup: &ArtificialStressSetup,
        i: &SymTensor,
        j: [&SymTensor; 2],
        pair: &PairX2,
        t: &mut SymTensorx2,
    ) {
        if setup.active {
            // f_ij = W(r, h̄)/W(Δp, h̄) = W(r, h̄) h̄^d / (σ_d f(Δp/h)).
            let f = pair.kernel * lanes::pow_dim(pair.smoothing_length, D::DIM) * f64x2::splat(setup.inv_w_dp);
            *t += (SymTensorx2::splat(i) + SymTensorx2::new(j[0], j[1])) * lanes::small_power(f, self.exponent);
        }
    }
}

/// Artificial stress of one particle (Gray, Monaghan & Swift 2001, eq. 16):
/// in the principal frame of `σ`, `R^{a'a'} = −ε σ^{a'a'}/ρ²` where
/// `σ^{a'a'} > 0` (tension) and 0 otherwise, rotated back. `scale = ε/ρ²`.
#[inline]
pub fn artificial_stress(sigma: &SymTensor, scale: f64) -> SymTensor {
    // Fast exit: no tensile principal stress when every Gershgorin bound
    // of the largest eigenvalue is ≤ 0.
    let g = [
        sigma.xx + sigma.xy.abs() + sigma.xz.abs(),
        sigma.yy + sigma.xy.abs() + sigma.yz.abs(),
        sigma.zz + sigma.xz.abs() + sigma.yz.abs(),
    ];
    if g[0] <= 0.0 && g[1] <= 0.0 && g[2] <= 0.0 {
        return SymTensor::ZERO;
    }
    sigma.positive_part() * (-scale)
}
