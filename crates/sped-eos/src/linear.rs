//! The linear elastic equation of state of the seed document.

use crate::{EosValues, EquationOfState};
use sped_math::{ParameterError, error::require_positive};

/// `P = C_s² (ρ − ρ0)`, `C_s² = K/ρ0` (Libersky & Petschek 1990; the seed
/// document's "pressure for elastic body"). Independent of `u`; the sound
/// speed is the constant bulk speed `C_s`. Pressure is negative in tension.
///
/// ```
/// use sped_eos::{EquationOfState, LinearElastic};
/// let eos = LinearElastic::new(1000.0, 2.25e9)?;
/// let s = eos.evaluate(1001.0, 0.0);
/// assert!((s.pressure - 2.25e6).abs() < 1e-6);
/// assert!((s.sound_speed - 1500.0).abs() < 1e-9);
/// # Ok::<(), sped_eos::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::LinearElasticParams", into = "crate::LinearElasticParams"))]
pub struct LinearElastic {
    reference_density: f64,
    bulk_sound_speed: f64,
}

impl LinearElastic {
    /// From the reference density `ρ0` and bulk modulus `K`.
    pub fn new(reference_density: f64, bulk_modulus: f64) -> Result<Self, ParameterError> {
        let rho0 = require_positive("LinearElastic", "reference_density", reference_density)?;
        let k = require_positive("LinearElastic", "bulk_modulus", bulk_modulus)?;
        Ok(Self { reference_density: rho0, bulk_sound_speed: (k / rho0).sqrt() })
    }

    /// From the reference density and the bulk sound speed `C_s`.
    pub fn from_sound_speed(reference_density: f64, sound_speed: f64) -> Result<Self, ParameterError> {
        let rho0 = require_positive("LinearElastic", "reference_density", reference_density)?;
        let cs = require_positive("LinearElastic", "sound_speed", sound_speed)?;
        Ok(Self { reference_density: rho0, bulk_sound_speed: cs })
    }

    /// Bulk sound speed `C_s`.
    pub fn sound_speed(&self) -> f64 {
        self.bulk_sound_speed
    }
}

impl EquationOfState for LinearElastic {
    const NAME: &'static str = "linear_elastic";
    type State = ();
    #[inline(always)]
    fn evaluate(&self, density: f64, _energy: f64) -> EosValues {
        let c = self.bulk_sound_speed;
        EosValues { pressure: c * c * (density - self.reference_density), sound_speed: c }
    }
    fn reference_density(&self) -> f64 {
        self.reference_density
    }
    fn bulk_modulus(&self) -> f64 {
        self.reference_density * self.bulk_sound_speed * self.bulk_sound_speed
    }
    fn name(&self) -> &'static str {
        "linear_elastic"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basalt_bulk_speed() {
        // K = 26.7 GPa, ρ0 = 2700: c_B = 3145 m/s (reference sheet).
        let e = LinearElastic::new(2700.0, 26.7e9).unwrap();
        assert!((e.sound_speed() - 3144.6).abs() < 0.5);
        assert_eq!(e.evaluate(2700.0, 0.0).pressure, 0.0);
        assert!(e.evaluate(2600.0, 0.0).pressure < 0.0);
        assert!((e.bulk_modulus() - 26.7e9).abs() < 1.0);
    }

    #[test]
    fn rejects_invalid() {
        assert!(LinearElastic::new(0.0, 1.0).is_err());
        assert!(LinearElastic::new(1.0, f64::NAN).is_err());
        assert!(LinearElastic::from_sound_speed(1.0, -1.0).is_err());
    }
}
