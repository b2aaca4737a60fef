//! A viscosity whose strength follows the flow (Morris & Monaghan 1997,
//! J. Comput. Phys. 136, 41, eq. 12–14; the source limited by `α_max − α`
//! as Rosswog et al. 2000, A&A 360, 171, eq. 9): every particle carries its
//! own coefficient `α`, which grows where the flow converges and decays
//! towards `α_min` a few smoothing lengths behind,
//!
//! `dα/dt = −(α − α_min)/τ + max(−∇·v, 0) (α_max − α)`, `τ = h/(ℓ c)`,
//!
//! and the wrapped viscosity's pair force is scaled by `ᾱ_ij = (α_i + α_j)/2`.
//! Wrapped around `ArtificialViscosity { alpha: 1, beta: 2, .. }` a pair
//! sees `α = ᾱ_ij` and `β = 2ᾱ_ij`, Morris & Monaghan's choice. A shock
//! keeps `α` near `α_max` where it passes; a slow, subsonic convergence
//! (`|∇·v| ≪ ℓ c/h`) holds `α` near `α_min + (α_max − α_min) |∇·v| τ`.

use super::{Finish, Own, OwnX2, Pair, PairTerm, PairX2, Particle};
use sped_kernels::Kernel;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::lanes::{SymTensorx2, Vec3x2, f64x2, pack};
use sped_math::{DVec3, Dimension, ModelState, ParameterError, SymTensor, error::require_non_negative};

/// The viscosity coefficient `α` a particle carries ([`MorrisMonaghan`]'s
/// state; snapshots name it `viscosity_alpha`).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct ViscosityAlpha(pub f64);

impl ModelState for ViscosityAlpha {
    const FIELD_COUNT: usize = 1;

    fn field_name(_k: usize) -> &'static str {
        "viscosity_alpha"
    }

    #[inline(always)]
    fn advance(&mut self, rate: &Self, dt: f64) {
        self.0 += rate.0 * dt;
    }

    fn field(&self, _k: usize) -> f64 {
        self.0
    }

    fn encode(&self, out: &mut Encoder) {
        out.f64(self.0);
    }

    fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(Self(input.f64()?))
    }
}

/// Morris & Monaghan's time-dependent coefficient around the viscosity `V`
/// (see the module documentation). The signal speed of the Courant limit
/// stays the unscaled viscosity's (the safe side).
///
/// ```
/// use sped_sph::terms::{ArtificialViscosity, MorrisMonaghan, PairTerm};
/// let switched = MorrisMonaghan::new(ArtificialViscosity::default());
/// assert_eq!((switched.alpha_min, switched.alpha_max, switched.decay), (0.1, 1.0, 0.1));
/// assert!(switched.validate().is_ok());
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MorrisMonaghan<V> {
    /// The viscosity whose pair force is scaled, with its coefficients at
    /// `α = 1`.
    pub viscosity: V,
    /// `α_min`: where `α` decays to away from convergence (and where every
    /// particle starts). Morris & Monaghan's `α* = 0.1`.
    pub alpha_min: f64,
    /// `α_max`: the limit of the growth in a shock; 1 keeps a shock's
    /// viscosity that of the constant `α = 1`.
    pub alpha_max: f64,
    /// `ℓ` of the decay time `τ = h/(ℓ c)`: Morris & Monaghan take 0.1–0.2,
    /// a decay over 5–10 smoothing lengths behind a shock at the sound
    /// speed; 0.1 is the slower decay.
    pub decay: f64,
}

impl<V> MorrisMonaghan<V> {
    /// The switch around `viscosity` with `α_min = 0.1`, `α_max = 1`, `ℓ = 0.1`.
    pub fn new(viscosity: V) -> Self {
        Self { viscosity, alpha_min: 0.1, alpha_max: 1.0, decay: 0.1 }
    }

    /// No switch: `α_min = α_max = 1`, so every particle's `α` stays 1
    /// (its rate is exactly 0) and the pair forces are `viscosity`'s own,
    /// bit for bit.
    pub fn constant(viscosity: V) -> Self {
        Self { viscosity, alpha_min: 1.0, alpha_max: 1.0, decay: 0.1 }
    }

    /// True when `α` cannot move (`α_min = α_max`).
    pub fn is_constant(&self) -> bool {
        self.alpha_min == self.alpha_max
    }

    /// True when every `α` stays at 1 ([`MorrisMonaghan::constant`]).
    #[inline(always)]
    fn is_unit(&self) -> bool {
        self.alpha_min == 1.0 && self.alpha_max == 1.0
    }

    /// `dα/dt` of a particle with coefficient `alpha`, velocity divergence
    /// `divergence`, sound speed `c` and smoothing length `h`.
    #[inline(always)]
    pub fn alpha_rate(&self, alpha: f64, divergence: f64, sound_speed: f64, smoothing_length: f64) -> f64 {
        let decay = (alpha - self.alpha_min) * self.decay * sound_speed / smoothing_length;
        (-divergence).max(0.0) * (self.alpha_max - alpha) - decay
    }
}

impl<V: PairTerm> PairTerm for MorrisMonaghan<V> {
    /// `α_i` and the inner term's record.
    type Record = (f64, V::Record);
    type Setup = V::Setup;
    type Sum = V::Sum;
    type State = (ViscosityAlpha, V::State);

    fn validate(&self) -> Result<(), ParameterError> {
        self.viscosity.validate()?;
        require_non_negative("MorrisMonaghan", "alpha_min", self.alpha_min)?;
        if !(self.alpha_max.is_finite() && self.alpha_max >= self.alpha_min) {
            return Err(ParameterError::new("MorrisMonaghan", "alpha_max", self.alpha_max, "finite and ≥ alpha_min"));
        }
        sped_math::error::require_positive("MorrisMonaghan", "decay", self.decay)?;
        Ok(())
    }

    fn setup<D: Dimension, K: Kernel>(&self) -> V::Setup {
        self.viscosity.setup::<D, K>()
    }

    fn needs_kernel_values(&self) -> bool {
        self.viscosity.needs_kernel_values()
    }

    fn adds_pair_stress(&self, setup: &V::Setup) -> bool {
        self.viscosity.adds_pair_stress(setup)
    }

    fn corrects_drift(&self) -> bool {
        self.viscosity.corrects_drift()
    }

    fn meters_heating(&self) -> bool {
        self.viscosity.meters_heating()
    }

    fn initial_state(&self) -> Self::State {
        (ViscosityAlpha(self.alpha_min), self.viscosity.initial_state())
    }

    #[inline(always)]
    fn record(&self, setup: &V::Setup, state: &Self::State, p: &Particle) -> Self::Record {
        (state.0.0, self.viscosity.record(setup, &state.1, p))
    }

    #[inline(always)]
    fn state_rate(&self, setup: &V::Setup, state: &Self::State, p: &Particle) -> Self::State {
        let g = &p.velocity_gradient.m;
        let divergence = g[0][0] + g[1][1] + g[2][2];
        let rate = self.alpha_rate(state.0.0, divergence, p.sound_speed, p.smoothing_length);
        (ViscosityAlpha(rate), self.viscosity.state_rate(setup, &state.1, p))
    }

    #[inline(always)]
    fn pair_stress<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: &Self::Record,
        pair: &Pair,
    ) -> Option<SymTensor> {
        self.viscosity.pair_stress::<D>(setup, &i.1, &j.1, pair)
    }

    #[inline(always)]
    fn pair_stress_x2<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: [&Self::Record; 2],
        pair: &PairX2,
        t: &mut SymTensorx2,
    ) {
        self.viscosity.pair_stress_x2::<D>(setup, &i.1, [&j[0].1, &j[1].1], pair, t);
    }

    #[inline(always)]
    fn pair<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: &Self::Record,
        own: &Own,
        pair: &Pair,
        force: &mut DVec3,
        sum: &mut V::Sum,
    ) {
        if self.is_unit() {
            // (α = 1 on every particle: the inner force as it is, the same
            // bits as scaling it by 1.)
            self.viscosity.pair::<D>(setup, &i.1, &j.1, own, pair, force, sum);
            return;
        }
        let mut inner = DVec3::ZERO;
        self.viscosity.pair::<D>(setup, &i.1, &j.1, own, pair, &mut inner, sum);
        *force += inner * (0.5 * (i.0 + j.0));
    }

    #[inline(always)]
    fn pair_x2<D: Dimension>(
        &self,
        setup: &V::Setup,
        i: &Self::Record,
        j: [&Self::Record; 2],
        own: &OwnX2,
        pair: &PairX2,
        force: &mut Vec3x2,
        sum: &mut [V::Sum; 2],
    ) {
        if self.is_unit() {
            self.viscosity.pair_x2::<D>(setup, &i.1, [&j[0].1, &j[1].1], own, pair, force, sum);
            return;
        }
        let mut inner = Vec3x2::ZERO;
        self.viscosity.pair_x2::<D>(setup, &i.1, [&j[0].1, &j[1].1], own, pair, &mut inner, sum);
        *force += inner * (f64x2::splat(0.5) * (f64x2::splat(i.0) + pack(j[0].0, j[1].0)));
    }

    #[inline(always)]
    fn finish(&self, setup: &V::Setup, own: &Own, sum: [V::Sum; 2], out: &mut Finish) {
        self.viscosity.finish(setup, own, sum, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terms::ArtificialViscosity;

    /// Integrate `dα/dt` at a fixed divergence with small explicit steps.
    fn evolve(s: &MorrisMonaghan<ArtificialViscosity>, alpha: f64, divergence: f64, t: f64) -> f64 {
        let (c, h, n) = (1000.0, 1.0, 100_000);
        let dt = t / n as f64;
        (0..n).fold(alpha, |a, _| a + dt * s.alpha_rate(a, divergence, c, h))
    }

    #[test]
    fn alpha_decays_on_its_time_scale_and_rises_in_compression() {
        let s = MorrisMonaghan::new(ArtificialViscosity::default());
        let tau = 1.0 / (s.decay * 1000.0);
        // Without convergence: α − α_min falls by e over τ (the explicit
        // steps of τ/10⁵ make the exponential good to ~1e-5 relative).
        let a = evolve(&s, 1.0, 0.0, tau);
        assert!((a - (0.1 + 0.9 * (-1.0f64).exp())).abs() < 1e-5, "{a}");
        // Expansion is no source.
        assert_eq!(s.alpha_rate(0.1, 5.0, 1000.0, 1.0), 0.0);
        // Steady convergence at rate d: α → (α_min/τ + d α_max)/(1/τ + d).
        let d = 250.0; // |∇·v| = 2.5/τ
        let a = evolve(&s, 0.1, -d, 20.0 * tau);
        let steady = (0.1 / tau + d * 1.0) / (1.0 / tau + d);
        assert!((a - steady).abs() < 1e-6, "{a} against {steady}");
        // A shock (|∇·v| ≫ 1/τ) takes α to α_max and no further.
        let a = evolve(&s, 0.1, -1e5, 10.0 * tau);
        assert!(a <= 1.0 && a > 0.999, "{a}");
    }

    #[test]
    fn the_pair_sees_the_mean_coefficient() {
        let s = MorrisMonaghan::new(ArtificialViscosity::default());
        let own = Own { density: 2700.0, sound_speed: 3000.0, smoothing_length: 1.0 };
        let pair = Pair {
            separation: DVec3::new(0.8, 0.1, 0.0),
            distance_squared: 0.65,
            gradient: DVec3::new(-0.4, -0.05, 0.0),
            kernel: 0.1,
            smoothing_length: 1.0,
            velocity: DVec3::new(-20.0, 0.0, 0.0),
            mass: 1.0,
            density: 2600.0,
            sound_speed: 2900.0,
        };
        let (mut plain, mut switched, mut m) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        // α_i = 0.2, α_j = 0.6: the force of (α, β) = (0.4, 0.8).
        let scaled = ArtificialViscosity { alpha: 0.4, beta: 0.8, ..Default::default() };
        scaled.pair::<sped_math::D3>(&(), &(), &(), &own, &pair, &mut plain, &mut m);
        s.pair::<sped_math::D3>(&(), &(0.2, ()), &(0.6, ()), &own, &pair, &mut switched, &mut m);
        assert!((switched - plain).length() <= 1e-14 * plain.length(), "{switched} against {plain}");
        assert!(plain.length() > 0.0);
    }

    #[test]
    fn the_switch_checks_its_parameters() {
        let s = MorrisMonaghan::new(ArtificialViscosity::default());
        assert_eq!(MorrisMonaghan { alpha_min: -0.1, ..s }.validate().unwrap_err().name, "alpha_min");
        assert_eq!(MorrisMonaghan { alpha_max: 0.05, ..s }.validate().unwrap_err().name, "alpha_max");
        assert_eq!(MorrisMonaghan { decay: 0.0, ..s }.validate().unwrap_err().name, "decay");
        let bad = ArtificialViscosity { epsilon: 0.0, ..Default::default() };
        assert_eq!(MorrisMonaghan::new(bad).validate().unwrap_err().name, "epsilon");
        assert_eq!(s.initial_state(), (ViscosityAlpha(0.1), ()));
    }
}
