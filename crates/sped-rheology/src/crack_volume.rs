//! Damage as the summed volume of growing cracks (Grady & Kipp 1980;
//! Melosh, Ryan & Asphaug 1992): the alternative growth law to
//! Benz & Asphaug's (1995) summed crack radii.
//!
//! Flaws, their thresholds and their activation are those of
//! [`crate::BenzAsphaug`] (the same [`crate::DamageState`] flaws dealt by
//! [`crate::deal_flaws`]). Each activated flaw j grows a crack of radius
//! `c_g (t − t_j)`; the damage is the crack volume over the particle's,
//!
//! `D = Σ_j r_j³`, `r_j = c_g (t − t_j) / R_s`, capped at 1,
//!
//! integrated without storing the activation times through the moments
//! `s1 = Σ r_j`, `s2 = Σ r_j²`: `ds1/dt = g n_act`, `ds2/dt = 2 g s1`,
//! `dD/dt = 3 g s2`, `g = c_g/R_s`. Benz & Asphaug grow `D^{1/3}` at
//! `n_act g`, i.e. `D = (Σ r_j)³`, which for n_act ∝ ε^m under a constant
//! strain rate gives a failure stress ∝ ε̇^{1/(m+1)} once several flaws are
//! active; summing volumes gives D ∝ ε̇^m t^{m+3} and the Grady–Kipp
//! σ ∝ ε̇^{3/(m+3)}. There is no `(n_act/n)^{1/3}` cap: a crack volume
//! needs none. 40 bytes per particle.

use crate::fracture::{BenzAsphaug, DamageState, FractureModel};
use crate::{RheologyState, StressInput};
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::{ParameterError, SymTensor};

/// Per-particle state of [`CrackVolume`].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct CrackState {
    /// Damage `D = Σ r_j³`.
    pub damage: f64,
    /// `Σ r_j` over the active flaws.
    pub radius_sum: f64,
    /// `Σ r_j²`.
    pub radius_square_sum: f64,
    /// The flaws (`damage_cbrt` unused).
    pub flaws: DamageState,
}

impl From<DamageState> for CrackState {
    fn from(flaws: DamageState) -> Self {
        Self { damage: flaws.damage().min(1.0), radius_sum: 0.0, radius_square_sum: 0.0, flaws }
    }
}

impl RheologyState for CrackState {
    const FIELD_COUNT: usize = 3;
    fn field_name(k: usize) -> &'static str {
        ["damage", "active_flaws", "flaws"][k]
    }
    fn field_is_integer(k: usize) -> bool {
        k > 0
    }
    #[inline]
    fn advance(&mut self, rate: &Self, dt: f64) {
        let f = &mut self.flaws;
        f.active = f.active.max(rate.flaws.active).min(f.flaws);
        self.radius_sum += rate.radius_sum * dt;
        self.radius_square_sum += rate.radius_square_sum * dt;
        self.damage = (self.damage + rate.damage * dt).clamp(self.damage, 1.0);
    }
    fn field(&self, k: usize) -> f64 {
        match k {
            0 => self.damage,
            1 => self.flaws.active as f64,
            _ => self.flaws.flaws as f64,
        }
    }
    fn is_finite(&self) -> bool {
        self.damage.is_finite() && self.radius_sum.is_finite() && self.radius_square_sum.is_finite()
    }
    fn encode(&self, out: &mut Encoder) {
        out.f64(self.damage);
        out.f64(self.radius_sum);
        out.f64(self.radius_square_sum);
        self.flaws.encode(out);
    }
    fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(Self {
            damage: input.f64()?,
            radius_sum: input.f64()?,
            radius_square_sum: input.f64()?,
            flaws: DamageState::decode(input)?,
        })
    }
}

/// The crack-volume damage model (see the module documentation).
///
/// ```
/// use sped_rheology::{CrackVolume, Weibull};
/// let f = CrackVolume::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m)?;
/// assert!((f.crack_speed() - 0.4 * ((26.7e9 + 4.0 / 3.0 * 22.7e9) / 2700.0f64).sqrt()).abs() < 1e-9);
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CrackVolume {
    /// Moduli, crack speed and flaw activation: those of Benz & Asphaug.
    activation: BenzAsphaug,
}

impl CrackVolume {
    /// From the bulk and shear moduli, the reference density and the
    /// Weibull exponent `m`, as [`BenzAsphaug::new`] (whose name its
    /// parameter errors carry).
    pub fn new(bulk_modulus: f64, shear_modulus: f64, density: f64, m: f64) -> Result<Self, ParameterError> {
        Ok(Self { activation: BenzAsphaug::new(bulk_modulus, shear_modulus, density, m)? })
    }

    /// Crack growth speed `c_g = 0.4 c_L`.
    pub fn crack_speed(&self) -> f64 {
        self.activation.crack_speed()
    }
}

impl FractureModel for CrackVolume {
    fn stable_name() -> String {
        "crack_volume".into()
    }
    type State = CrackState;
    const ACTIVE: bool = true;

    #[inline(always)]
    fn damage(&self, state: &CrackState) -> f64 {
        state.damage.min(1.0)
    }

    #[inline]
    fn grow(
        &self,
        input: &StressInput,
        pressure: f64,
        deviatoric: &SymTensor,
        damage: f64,
        state: &CrackState,
        rate: &mut CrackState,
    ) {
        let active = self.activation.active_flaws(pressure, deviatoric, damage, &state.flaws);
        let g = self.crack_speed() / input.smoothing_length;
        let growing = state.damage < 1.0;
        *rate = CrackState {
            damage: if growing { 3.0 * g * state.radius_square_sum } else { 0.0 },
            radius_sum: if growing { g * active as f64 } else { 0.0 },
            radius_square_sum: if growing { 2.0 * g * state.radius_sum } else { 0.0 },
            flaws: DamageState { active, ..DamageState::default() },
        };
    }

    fn name(&self) -> &'static str {
        "crack_volume"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::Spin;

    /// One flaw active from t = 0: D(t) = (g t)³ exactly in the limit of
    /// small steps (the moments are polynomials of t).
    #[test]
    fn one_crack_grows_as_the_cube_of_its_radius() {
        let model = CrackVolume::new(26.7e9, 22.7e9, 2700.0, 9.0).unwrap();
        let flaws = DamageState { damage_cbrt: 0.0, min_strain: 1e-4, max_strain: 1e-4, flaws: 1, active: 1 };
        let mut s = CrackState::from(flaws);
        let input = StressInput {
            density: 2700.0,
            energy: 0.0,
            pressure: 0.0,
            sound_speed: 3000.0,
            strain_rate: SymTensor::ZERO,
            rotation_rate: Spin::ZERO,
            smoothing_length: 0.1,
        };
        let g = model.crack_speed() / 0.1;
        let t_end = 0.5 / g;
        let n = 20_000;
        let dt = t_end / n as f64;
        for _ in 0..n {
            // Midpoint rule, as the integrators do.
            let mut r = CrackState::default();
            model.grow(&input, 0.0, &SymTensor::ZERO, s.damage, &s, &mut r);
            let mut half = s;
            half.advance(&r, 0.5 * dt);
            model.grow(&input, 0.0, &SymTensor::ZERO, half.damage, &half, &mut r);
            s.advance(&r, dt);
        }
        // Second order in dt: 1e-8 relative at 2e4 steps.
        assert!((s.damage - 0.125).abs() < 1e-6, "{}", s.damage);
        assert!((s.radius_sum - 0.5).abs() < 1e-9);
    }

    #[test]
    fn damage_stops_at_one_and_round_trips() {
        let mut s = CrackState { damage: 0.99, ..Default::default() };
        s.advance(&CrackState { damage: 1.0, ..Default::default() }, 1.0);
        assert_eq!(s.damage, 1.0);
        let mut e = Encoder::new();
        s.encode(&mut e);
        let b = e.into_bytes();
        assert_eq!(CrackState::decode(&mut Decoder::new(&b)).unwrap(), s);
    }
}
