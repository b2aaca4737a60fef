//! Equations of state: pressure and sound speed from density and specific
//! internal energy, evaluated together because they share most of the work.
//!
//! - [`LinearElastic`]: `P = C_s²(ρ − ρ0)`, the seed document's elastic body.
//! - [`Tillotson`]: Tillotson (1962) as given by Benz & Asphaug (1999) and
//!   Melosh (1989), with presets for basalt, ice, iron and granite.
//! - [`IdealGas`]: `P = (γ − 1) ρ u`, for hydrodynamic checks (Sod tube).
//! - [`PAlpha`]: a porous body whose matrix follows another EOS, with the
//!   compaction history as per-particle state (Jutzi, Benz & Michel 2008).
//! - [`AnyEos`]: one of the stateless models, so that a scene can mix them
//!   while the per-particle loop stays statically dispatched within each
//!   material.
//!
//! An EOS with a history declares it as [`EquationOfState::State`]
//! ([`state`]); the others use `()`, which the core stores as nothing.
#![warn(missing_docs)]

mod ideal_gas;
mod linear;
mod p_alpha;
#[cfg(feature = "serde")]
mod serde_params;
pub mod state;
mod tillotson;

pub use ideal_gas::IdealGas;
pub use linear::LinearElastic;
pub use p_alpha::{Compaction, PAlpha};
#[cfg(feature = "serde")]
pub use serde_params::{
    AnyEosParams, IdealGasParams, LinearElasticParams, PorosityParams, TILLOTSON_PRESETS, TillotsonParams,
};
pub use sped_math::{ModelState, ParameterError, ParamsError};
pub use state::{EosState, StatePair};
pub use tillotson::{Tillotson, TillotsonParameters};

use std::fmt::Debug;

/// Pressure and adiabatic sound speed of one thermodynamic state.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct EosValues {
    /// Pressure `P` (Pa).
    pub pressure: f64,
    /// Adiabatic sound speed `c = sqrt(∂P/∂ρ|_s)` (m/s), at or above the
    /// model's floor.
    pub sound_speed: f64,
}

/// An equation of state `P(ρ, u)` with its sound speed.
pub trait EquationOfState: Clone + Debug + Send + Sync + 'static {
    /// A stable name (checkpoint headers record it, so renaming a module
    /// or a type does not invalidate checkpoints).
    const NAME: &'static str;
    /// Per-particle history (`()` for none, which occupies no memory).
    type State: EosState;
    /// Pressure and sound speed at density `density` and specific internal
    /// energy `energy`, for a particle without history (the default
    /// [`EquationOfState::State`]).
    fn evaluate(&self, density: f64, energy: f64) -> EosValues;
    /// Pressure and sound speed of a particle with history `state`, which
    /// the model updates (an irreversible compaction): the core calls it
    /// once per particle and evaluation. The default ignores the state.
    #[inline(always)]
    fn evaluate_with(&self, density: f64, energy: f64, _state: &mut Self::State) -> EosValues {
        self.evaluate(density, energy)
    }
    /// The pressure of a particle with history `state`, without updating it
    /// (the plastic return after a kick), bit for bit the pressure
    /// [`EquationOfState::evaluate_with`] gives where it leaves the state
    /// unchanged. The default ignores the state.
    #[inline(always)]
    fn pressure_with(&self, density: f64, energy: f64, _state: &Self::State) -> f64 {
        self.pressure(density, energy)
    }
    /// The pressure of [`EquationOfState::evaluate`] alone, bit for bit,
    /// for callers that need no sound speed (the plastic return after a
    /// kick). The default evaluates both; models whose sound speed costs
    /// more than the pressure compute the pressure alone.
    #[inline]
    fn pressure(&self, density: f64, energy: f64) -> f64 {
        self.evaluate(density, energy).pressure
    }
    /// Reference (zero-pressure) density `ρ0`; used to initialise bodies.
    fn reference_density(&self) -> f64;
    /// Bulk modulus `K = ρ0 ∂P/∂ρ` at the reference state (for signal
    /// speeds and elastic moduli).
    fn bulk_modulus(&self) -> f64;
    /// Short name for reports.
    fn name(&self) -> &'static str;
}

/// Any of the equations of state of this crate.
///
/// ```
/// use sped_eos::{AnyEos, EquationOfState, LinearElastic};
/// let eos = AnyEos::LinearElastic(LinearElastic::new(1000.0, 1e6)?);
/// assert_eq!(eos.reference_density(), 1000.0);
/// # Ok::<(), sped_eos::ParameterError>(())
/// ```
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "AnyEosParams", into = "AnyEosParams"))]
#[non_exhaustive]
pub enum AnyEos {
    /// [`LinearElastic`].
    LinearElastic(LinearElastic),
    /// [`Tillotson`].
    Tillotson(Tillotson),
    /// [`IdealGas`].
    IdealGas(IdealGas),
}

impl EquationOfState for AnyEos {
    const NAME: &'static str = "any_eos";
    type State = ();
    #[inline]
    fn evaluate(&self, density: f64, energy: f64) -> EosValues {
        match self {
            AnyEos::LinearElastic(e) => e.evaluate(density, energy),
            AnyEos::Tillotson(e) => e.evaluate(density, energy),
            AnyEos::IdealGas(e) => e.evaluate(density, energy),
        }
    }
    #[inline]
    fn pressure(&self, density: f64, energy: f64) -> f64 {
        match self {
            AnyEos::LinearElastic(e) => e.pressure(density, energy),
            AnyEos::Tillotson(e) => e.pressure(density, energy),
            AnyEos::IdealGas(e) => e.pressure(density, energy),
        }
    }
    fn reference_density(&self) -> f64 {
        match self {
            AnyEos::LinearElastic(e) => e.reference_density(),
            AnyEos::Tillotson(e) => e.reference_density(),
            AnyEos::IdealGas(e) => e.reference_density(),
        }
    }
    fn bulk_modulus(&self) -> f64 {
        match self {
            AnyEos::LinearElastic(e) => e.bulk_modulus(),
            AnyEos::Tillotson(e) => e.bulk_modulus(),
            AnyEos::IdealGas(e) => e.bulk_modulus(),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            AnyEos::LinearElastic(e) => e.name(),
            AnyEos::Tillotson(e) => e.name(),
            AnyEos::IdealGas(e) => e.name(),
        }
    }
}

impl From<LinearElastic> for AnyEos {
    fn from(e: LinearElastic) -> Self {
        AnyEos::LinearElastic(e)
    }
}
impl From<Tillotson> for AnyEos {
    fn from(e: Tillotson) -> Self {
        AnyEos::Tillotson(e)
    }
}
impl From<IdealGas> for AnyEos {
    fn from(e: IdealGas) -> Self {
        AnyEos::IdealGas(e)
    }
}
