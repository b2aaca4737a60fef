//! Monaghan's artificial viscosity (Monaghan & Gingold 1983; Monaghan 1992,
//! ARA&A 30, 543, eq. 4.1), with the signal speed it adds to the Courant
//! limit (Monaghan 1992, eq. 10.3 with the factor 1.2 of Monaghan &
//! Lattanzio's step).

use super::{Finish, Own, OwnX2, Pair, PairTerm, PairX2};
use sped_kernels::Kernel;
use sped_math::lanes::{Vec3x2, f64x2, pack};
use sped_math::{DVec3, Dimension, ParameterError, error::require_non_negative, error::require_positive};

/// Monaghan (1992) artificial viscosity
/// `Π_ij = (−α c̄ μ_ij + β μ_ij²)/ρ̄` for approaching pairs,
/// `μ_ij = h̄ v_ij·x_ij / (|x_ij|² + ε h̄²)`, as the pair force
/// `−Π_ij ∇_i W_ij` per unit mass of `j`. It adds
/// `1.2 (α c_i + β max_j |μ_ij|)` to the signal speed.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ArtificialViscosity {
    /// Linear coefficient α.
    pub alpha: f64,
    /// Quadratic coefficient β.
    pub beta: f64,
    /// Regulariser ε (0.01).
    pub epsilon: f64,
}

impl Default for ArtificialViscosity {
    fn default() -> Self {
        Self { alpha: 1.0, beta: 2.0, epsilon: 0.01 }
    }
}

impl PairTerm for ArtificialViscosity {
    type Record = ();
    type Setup = ();
    /// The largest `−μ_ij` (approaching pairs) of the particle.
    type Sum = f64;
    type State = ();

    fn validate(&self) -> Result<(), ParameterError> {
        require_non_negative("ArtificialViscosity", "alpha", self.alpha)?;
        require_non_negative("ArtificialViscosity", "beta", self.beta)?;
        require_positive("ArtificialViscosity", "epsilon", self.epsilon)?;
        Ok(())
    }

    fn setup<D: Dimension, K: Kernel>(&self) {}

    /// `μ = h̄ min(v·x, 0)/(r² + ε h̄²)`; `Π = (−α (c_i + c_j) μ + 2β μ²)/(ρ_i + ρ_j)`
    /// (the means' halves cancelled), in the operations of the two-lane form.
    #[inline(always)]
    fn pair<D: Dimension>(&self, _: &(), _: &(), _: &(), own: &Own, pair: &Pair, force: &mut DVec3, mu_max: &mut f64) {
        let h = pair.smoothing_length;
        let vr = pair.velocity.dot(pair.separation).min(0.0);
        let den = pair.distance_squared + self.epsilon * h * h;
        let rho_sum = own.density + pair.density;
        let q = 1.0 / (den * rho_sum);
        let mu = h * vr * rho_sum * q;
        let c_sum = own.sound_speed + pair.sound_speed;
        let pi = (-self.alpha * c_sum * mu + 2.0 * self.beta * mu * mu) * (den * q);
        *force -= pair.gradient * pi;
        *mu_max = mu_max.max(-mu);
    }

    /// Branch-free: approaching and receding pairs come in no predictable
    /// order, and a mispredicted branch costs more than the arithmetic. One
    /// division for both quotients: `μ = h̄ min(v·x, 0)/den`, `Π = …/ρ̄`.
    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        _: &(),
        _: &(),
        _: [&(); 2],
        own: &OwnX2,
        pair: &PairX2,
        force: &mut Vec3x2,
        mu_max: &mut [f64; 2],
    ) {
        let h = pair.smoothing_length;
        let vr = pair.velocity.dot(pair.separation).fast_min(f64x2::ZERO);
        let den = pair.distance_squared + f64x2::splat(self.epsilon) * h * h;
        let rho_sum = own.density + pair.density;
        let q = f64x2::ONE / (den * rho_sum);
        let mu = h * vr * rho_sum * q;
        let c_sum = own.sound_speed + pair.sound_speed;
        let pi = (f64x2::splat(-self.alpha) * c_sum * mu + f64x2::splat(2.0 * self.beta) * mu * mu) * (den * q);
        *force -= pair.gradient * pi;
        *mu_max = pack(mu_max[0], mu_max[1]).fast_max(-mu).to_array();
    }

    #[inline(always)]
    fn finish(&self, _: &(), own: &Own, mu_max: [f64; 2], out: &mut Finish) {
        let mu_max = mu_max[0].max(mu_max[1]);
        out.signal_speed += 1.2 * (self.alpha * own.sound_speed + self.beta * mu_max);
    }
}
