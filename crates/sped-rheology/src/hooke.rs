//! Hooke's law for the deviatoric stress with the Jaumann rate.

use crate::{Rheology, StressInput, StressResponse};
use sped_math::{ParameterError, SymTensor, error::require_non_negative};

/// Linear elasticity in rate form (Libersky & Petschek 1990; the seed
/// document's "time evolution equation of deviatoric stress tensor"):
///
/// `dS^αβ/dt = 2μ (ε̇^αβ − ⅓ δ^αβ ε̇^γγ) + S^αγ R^βγ + S^βγ R^αγ`.
///
/// The rotation terms make the rate objective (a rigidly rotating body keeps
/// its stress in the body frame). In 2D plane strain the 3×3 tensor carries
/// `S_zz = −(S_xx + S_yy)`, whose rate `−⅔ μ tr ε̇` follows from `ε̇_zz = 0`.
///
/// ```
/// use sped_math::{Spin, SymTensor};
/// use sped_rheology::{HookeElastic, StressInput};
/// let hooke = HookeElastic::new(30e9)?;
/// // Pure shear ε̇_xy = 1e-3 /s from zero stress: dS_xy/dt = 2μ ε̇_xy.
/// let mut strain_rate = SymTensor::ZERO;
/// strain_rate.xy = 1e-3;
/// let input = StressInput {
///     density: 2700.0,
///     energy: 0.0,
///     pressure: 0.0,
///     sound_speed: 3000.0,
///     strain_rate,
///     rotation_rate: Spin::ZERO,
///     smoothing_length: 0.1,
/// };
/// let rate = hooke.stress_rate(&input, &SymTensor::ZERO);
/// assert!((rate.xy - 6e7).abs() < 1e-6);
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct HookeElastic {
    shear_modulus: f64,
}

impl HookeElastic {
    /// A material with shear modulus `μ ≥ 0`.
    pub fn new(shear_modulus: f64) -> Result<Self, ParameterError> {
        Ok(Self { shear_modulus: require_non_negative("HookeElastic", "shear_modulus", shear_modulus)? })
    }

    /// From Young's modulus and Poisson's ratio: `μ = E / (2(1 + ν))`.
    pub fn from_young(young: f64, poisson: f64) -> Result<Self, ParameterError> {
        if !(poisson.is_finite() && poisson > -1.0 && poisson < 0.5) {
            return Err(ParameterError::new("HookeElastic", "poisson", poisson, "in (-1, 0.5)"));
        }
        Self::new(young / (2.0 * (1.0 + poisson)))
    }

    /// Deviatoric stress rate for a strain rate, rotation rate and stress.
    #[inline(always)]
    pub fn stress_rate(&self, input: &StressInput, stress: &SymTensor) -> SymTensor {
        input.strain_rate.deviatoric() * (2.0 * self.shear_modulus) + stress.jaumann(&input.rotation_rate)
    }
}

impl Rheology for HookeElastic {
    fn stable_name() -> String {
        "hooke".into()
    }
    type State = ();

    fn shear_modulus(&self) -> f64 {
        self.shear_modulus
    }

    #[inline(always)]
    fn evaluate(&self, input: &StressInput, stress: &mut SymTensor, _: &mut (), _: &mut ()) -> StressResponse {
        StressResponse {
            pressure: input.pressure,
            deviatoric_stress: *stress,
            stress_rate: self.stress_rate(input, stress),
        }
    }

    fn name(&self) -> &'static str {
        "hooke"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::Spin;

    #[test]
    fn uniaxial_strain_rate() {
        // ε̇ = diag(1, 0, 0): dS/dt = 2μ diag(2/3, −1/3, −1/3).
        let h = HookeElastic::new(3.0).unwrap();
        let input = StressInput { strain_rate: SymTensor::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0), ..Default::default() };
        let r = h.stress_rate(&input, &SymTensor::ZERO);
        assert!((r.xx - 4.0).abs() < 1e-15 && (r.yy + 2.0).abs() < 1e-15 && (r.zz + 2.0).abs() < 1e-15);
        assert!(r.trace().abs() < 1e-15);
    }

    #[test]
    fn plane_strain_carries_szz() {
        // 2D shear-free compression ε̇ = diag(−1, 1, 0) has tr = 0; S_zz rate
        // is zero. With ε̇ = diag(1, 1, 0), S_zz rate = −(4/3)μ.
        let h = HookeElastic::new(1.5).unwrap();
        let input = StressInput { strain_rate: SymTensor::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0), ..Default::default() };
        let r = h.stress_rate(&input, &SymTensor::ZERO);
        assert!((r.zz + 2.0).abs() < 1e-15);
        assert!((r.xx + r.yy + r.zz).abs() < 1e-15);
    }

    #[test]
    fn rigid_rotation_keeps_invariants() {
        let h = HookeElastic::new(1.0).unwrap();
        let s = SymTensor::new(2.0, -1.0, -1.0, 0.5, 0.0, 0.0);
        let input = StressInput { rotation_rate: Spin { xy: 0.7, xz: 0.0, yz: 0.0 }, ..Default::default() };
        let r = h.stress_rate(&input, &s);
        // d(J2)/dt = S : dS/dt = 0 for a pure rotation.
        assert!(s.double_dot(&r).abs() < 1e-14);
    }

    #[test]
    fn young_poisson() {
        // Basalt: E = 53.1 GPa, ν = 0.169 gives μ ≈ 22.7 GPa.
        let h = HookeElastic::from_young(53.1e9, 0.169).unwrap();
        assert!((h.shear_modulus() - 22.71e9).abs() < 0.02e9);
        assert!(HookeElastic::new(-1.0).is_err());
        assert!(HookeElastic::from_young(1.0, 0.5).is_err());
    }
}
