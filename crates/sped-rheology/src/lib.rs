//! Stress models: how the deviatoric stress of a particle evolves and which
//! stress it transmits.
//!
//! A [`Rheology`] sees one particle at a time ([`StressInput`]: density,
//! energy, EOS pressure, strain and rotation rates) and its own stored
//! deviatoric stress, and answers with the stress rate and the *effective*
//! pressure and stress that enter the momentum equation ([`StressResponse`]).
//! Models with internal variables (damage, flaw counters) declare them as
//! [`Rheology::State`]; the core stores one per particle and integrates it
//! with the other fields. Stateless models use `()`, which occupies no memory.
//! This is the slot where fracture (Benz & Asphaug 1995), pressure-dependent
//! strength (Collins et al. 2004) and friction (Jutzi 2015) plug in without
//! changes to the solver loop.
//!
//! Beside the rate-form models, [`StVenantKirchhoff`] is a hyperelastic
//! material: its stress is a function of the deformation gradient from a
//! reference configuration, for solvers that keep one (the total-Lagrangian
//! solid of `sped-total-lagrangian`).
#![warn(missing_docs)]

mod crack_volume;
mod fluid;
pub mod fracture;
mod hooke;
mod hyperelastic;
#[cfg(feature = "serde")]
mod serde_params;
mod solid;
pub mod strength;

pub use crack_volume::{CrackState, CrackVolume};
pub use fluid::Fluid;
pub use fracture::{BenzAsphaug, DamageState, FractureModel, NoFracture, Weibull, deal_flaws};
pub use hooke::HookeElastic;
pub use hyperelastic::StVenantKirchhoff;
#[cfg(feature = "serde")]
pub use serde_params::{
    AnyYieldParams, CollinsParams, FlawParams, FractureParams, FrictionParams, VonMisesParams, WeibullParams,
};
pub use solid::Solid;
pub use sped_math::{ModelState, ParameterError, ParamsError};
pub use strength::{AnyYield, Collins, Friction, Unlimited, VonMises, YieldCriterion};

use sped_math::{Spin, SymTensor};
use std::fmt::Debug;

/// What the core knows about one particle when it asks for its stress.
#[derive(Copy, Clone, Debug, Default)]
pub struct StressInput {
    /// Density ρ.
    pub density: f64,
    /// Specific internal energy u.
    pub energy: f64,
    /// Pressure from the equation of state.
    pub pressure: f64,
    /// Sound speed from the equation of state.
    pub sound_speed: f64,
    /// Strain rate `ε̇^αβ = ½(∂v^α/∂x^β + ∂v^β/∂x^α)`.
    pub strain_rate: SymTensor,
    /// Rotation rate `R^αβ = ½(∂v^α/∂x^β − ∂v^β/∂x^α)`.
    pub rotation_rate: Spin,
    /// Smoothing length h.
    pub smoothing_length: f64,
}

/// A rheology's answer for one particle.
#[derive(Copy, Clone, Debug, Default)]
pub struct StressResponse {
    /// Pressure that enters the momentum equation (e.g. damage-reduced).
    pub pressure: f64,
    /// Deviatoric stress that enters the momentum equation.
    pub deviatoric_stress: SymTensor,
    /// `dS/dt` of the stored deviatoric stress.
    pub stress_rate: SymTensor,
}

/// Per-particle internal variables of a rheology (damage, flaw counters),
/// integrated in time by the core as `state += rate · dt`: the models'
/// common state trait, [`ModelState`], under the rheology's name.
pub use sped_math::ModelState as RheologyState;

/// A stress model, evaluated per particle within one material.
pub trait Rheology: Clone + Debug + Send + Sync + 'static {
    /// Internal variables per particle (`()` when none).
    type State: RheologyState;
    /// A stable name (checkpoint headers record it, so renaming a module
    /// or a type does not invalidate checkpoints); a composed model names
    /// its parts, e.g. `solid(collins, benz_asphaug)`.
    fn stable_name() -> String;
    /// False for models without deviatoric stress (fluids): the core then
    /// skips the stress integration.
    const HAS_DEVIATORIC_STRESS: bool = true;

    /// Shear modulus μ, for the longitudinal signal speed
    /// `c_L = sqrt(c² + 4μ/(3ρ))` of the time step.
    fn shear_modulus(&self) -> f64;

    /// Stress rate and effective stress of one particle. `stress` is the
    /// stored deviatoric stress; a model may correct it in place (a plastic
    /// return to the yield surface). `state` likewise; `rate` receives the
    /// time derivative of the state.
    fn evaluate(
        &self,
        input: &StressInput,
        stress: &mut SymTensor,
        state: &mut Self::State,
        rate: &mut Self::State,
    ) -> StressResponse;

    /// True when [`Rheology::return_stress`] may change a stress (a yield
    /// limit): the core then returns the stored stress after every kick.
    /// False (the default) compiles the return away.
    const RETURNS_STRESS: bool = false;

    /// Return the stored deviatoric stress onto the admissible set, given
    /// the EOS `pressure` and specific `energy` of the particle and its
    /// `state`: the radial return of a yield criterion. The core calls it
    /// after every change of the stored stress by the integrator (each
    /// kick), so the stress a step leaves, a snapshot writes and a
    /// checkpoint keeps is admissible. [`Rheology::evaluate`] must apply the
    /// same return in place to the stress it is given (the core relies on it
    /// and skips the return of a predictor kick, whose state is evaluated
    /// next and never kept). The default does nothing.
    #[inline(always)]
    fn return_stress(&self, _pressure: f64, _energy: f64, _state: &Self::State, _stress: &mut SymTensor) {}

    /// The shear modulus that the longitudinal signal speed of the time
    /// step counts for a particle at EOS `pressure`, `energy` and `state`:
    /// [`Rheology::shear_modulus`] by default. A model whose yield stress at
    /// that state is zero (fully damaged rock without confining pressure)
    /// carries no deviatoric stress at all, so shear waves do not limit its
    /// step; counting them would let `4μ/(3ρ)` of a particle of a thinning
    /// debris cloud (ρ → 0) set the step of the whole run.
    #[inline(always)]
    fn signal_shear_modulus(&self, _pressure: f64, _energy: f64, _state: &Self::State) -> f64 {
        self.shear_modulus()
    }

    /// Short name for reports.
    fn name(&self) -> &'static str;
}
