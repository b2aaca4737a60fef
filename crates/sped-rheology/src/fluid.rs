//! No deviatoric stress: an inviscid fluid.

use crate::{Rheology, StressInput, StressResponse};
use sped_math::SymTensor;

/// An inviscid fluid (μ = 0): only the pressure is transmitted. The core
/// skips the stress integration for it.
///
/// ```
/// use sped_rheology::{Fluid, Rheology};
/// // No deviatoric stress: the core skips the stress integration.
/// assert!(!Fluid::HAS_DEVIATORIC_STRESS);
/// assert_eq!(Fluid.shear_modulus(), 0.0);
/// ```
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Fluid;

impl Rheology for Fluid {
    fn stable_name() -> String {
        "fluid".into()
    }
    type State = ();
    const HAS_DEVIATORIC_STRESS: bool = false;

    fn shear_modulus(&self) -> f64 {
        0.0
    }

    #[inline(always)]
    fn evaluate(&self, input: &StressInput, _: &mut SymTensor, _: &mut (), _: &mut ()) -> StressResponse {
        StressResponse { pressure: input.pressure, ..Default::default() }
    }

    fn name(&self) -> &'static str {
        "fluid"
    }
}
