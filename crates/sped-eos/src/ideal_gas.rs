//! The ideal gas, for hydrodynamic verification.

use crate::{EosValues, EquationOfState};
use sped_math::{ParameterError, error::require_positive};

/// `P = (γ − 1) ρ u`, `c = sqrt(γ P/ρ)`. Negative energies are treated as
/// zero (no pressure), so a numerical undershoot cannot produce NaN.
///
/// ```
/// use sped_eos::{EquationOfState, IdealGas};
/// let gas = IdealGas::new(1.4, 1.0)?;
/// let s = gas.evaluate(1.0, 2.5);
/// assert!((s.pressure - 1.0).abs() < 1e-12);
/// assert!((s.sound_speed - 1.4f64.sqrt()).abs() < 1e-12);
/// # Ok::<(), sped_eos::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::IdealGasParams", into = "crate::IdealGasParams"))]
pub struct IdealGas {
    gamma: f64,
    reference_density: f64,
}

impl IdealGas {
    /// A gas with adiabatic index `gamma > 1`; `reference_density` is used only
    /// to initialise bodies.
    pub fn new(gamma: f64, reference_density: f64) -> Result<Self, ParameterError> {
        if !(gamma.is_finite() && gamma > 1.0) {
            return Err(ParameterError::new("IdealGas", "gamma", gamma, "finite and > 1"));
        }
        let rho0 = require_positive("IdealGas", "reference_density", reference_density)?;
        Ok(Self { gamma, reference_density: rho0 })
    }

    /// The adiabatic index γ.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
}

impl EquationOfState for IdealGas {
    const NAME: &'static str = "ideal_gas";
    type State = ();
    #[inline(always)]
    fn evaluate(&self, density: f64, energy: f64) -> EosValues {
        let u = energy.max(0.0);
        let rho = density.max(0.0);
        let p = (self.gamma - 1.0) * rho * u;
        EosValues { pressure: p, sound_speed: (self.gamma * (self.gamma - 1.0) * u).sqrt() }
    }
    fn reference_density(&self) -> f64 {
        self.reference_density
    }
    fn bulk_modulus(&self) -> f64 {
        0.0
    }
    fn name(&self) -> &'static str {
        "ideal_gas"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sod_left_state() {
        // Sod (1978): ρ = 1, P = 1, γ = 1.4 → u = 2.5, c = sqrt(1.4).
        let g = IdealGas::new(1.4, 1.0).unwrap();
        let s = g.evaluate(1.0, 2.5);
        assert!((s.pressure - 1.0).abs() < 1e-15);
        assert!((s.sound_speed - 1.4f64.sqrt()).abs() < 1e-15);
        assert!(IdealGas::new(1.0, 1.0).is_err());
    }
}
