//! The models of one scene, named once.
//!
//! A [`Scheme`] names the dimension, kernel, equation of state, rheology,
//! gravity, integrator, neighbour search and pair terms of a scene, so that
//! [`crate::SphSystem`] and `sped_core::Simulation` carry one type parameter
//! and one bound. [`Models`] is the scheme of eight given types;
//! `sped_core::SimulationBuilder` assembles it as its methods choose each
//! model, and `build` returns a `Simulation<Models<…>>`.

use crate::neighbours::{CellList, NeighbourSearch};
use crate::terms::{PairTerm, StandardTerms};
use sped_eos::{EosState, EquationOfState};
use sped_gravity::{Gravity, NoGravity};
use sped_integrators::{Integrator, Leapfrog};
use sped_kernels::Kernel;
use sped_math::Dimension;
use sped_rheology::Rheology;
use std::marker::PhantomData;

/// The models of a scene (see the module documentation).
pub trait Scheme: 'static {
    /// Spatial dimension.
    type Dim: Dimension;
    /// Smoothing kernel.
    type Kernel: Kernel;
    /// Equation of state.
    type Eos: EquationOfState;
    /// Rheology (stress response, damage, …).
    type Rheology: Rheology;
    /// Gravity.
    type Gravity: Gravity;
    /// Time integrator.
    type Integrator: Integrator;
    /// Neighbour search.
    type Search: NeighbourSearch;
    /// Pair terms beside the stress divergence.
    type Terms: PairTerm;
}

/// The per-particle state of a scheme: its EOS's and its rheology's
/// together ([`EosState::With`]; the rheology's alone when the EOS has
/// none).
pub type StateOf<S> = MaterialStateOf<<S as Scheme>::Eos, <S as Scheme>::Rheology>;

/// The per-particle state of a material of EOS `E` and rheology `R`.
pub type MaterialStateOf<E, R> = <<E as EquationOfState>::State as EosState>::With<<R as Rheology>::State>;

/// The state a scheme's pair terms carry per particle
/// ([`crate::terms::PairTerm::State`]).
pub type TermStateOf<S> = <<S as Scheme>::Terms as crate::terms::PairTerm>::State;

/// The EOS's part of a scheme's per-particle state.
pub type EosStateOf<S> = <<S as Scheme>::Eos as EquationOfState>::State;

/// The rheology's part of a scheme's per-particle state.
pub type RheologyStateOf<S> = <<S as Scheme>::Rheology as Rheology>::State;

/// The scheme of the models `D, K, E, R, G, I, N, T` (the defaults: no
/// gravity, leapfrog, a cell list, the standard terms).
pub struct Models<D, K, E, R, G = NoGravity, I = Leapfrog, N = CellList, T = StandardTerms>(
    PhantomData<(D, K, E, R)>,
    PhantomData<(G, I, N, T)>,
);

impl<D, K, E, R, G, I, N, T> std::fmt::Debug for Models<D, K, E, R, G, I, N, T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Models")
    }
}

impl<D, K, E, R, G, I, N, T> Scheme for Models<D, K, E, R, G, I, N, T>
where
    D: Dimension,
    K: Kernel,
    E: EquationOfState,
    R: Rheology,
    G: Gravity,
    I: Integrator,
    N: NeighbourSearch,
    T: PairTerm,
{
    type Dim = D;
    type Kernel = K;
    type Eos = E;
    type Rheology = R;
    type Gravity = G;
    type Integrator = I;
    type Search = N;
    type Terms = T;
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_eos::{Compaction, LinearElastic, PAlpha, StatePair, Tillotson};
    use sped_kernels::CubicSpline;
    use sped_math::D3;
    use sped_rheology::{BenzAsphaug, Collins, DamageState, Fluid, Solid};

    /// Compiles only where both arguments have one type.
    fn same<T>(_: PhantomData<T>, _: PhantomData<T>) {}

    #[test]
    fn the_store_holds_what_the_models_declare() {
        // A stateless EOS adds nothing: the state is the rheology's own, so
        // the store, checkpoints and digests are those of a rheology alone.
        same(
            PhantomData::<StateOf<Models<D3, CubicSpline, Tillotson, Solid<Collins, BenzAsphaug>>>>,
            PhantomData::<DamageState>,
        );
        same(PhantomData::<StateOf<Models<D3, CubicSpline, Tillotson, Fluid>>>, PhantomData::<()>);
        // An EOS with a history pairs it with the rheology's.
        same(
            PhantomData::<StateOf<Models<D3, CubicSpline, PAlpha<LinearElastic>, Solid<Collins, BenzAsphaug>>>>,
            PhantomData::<StatePair<Compaction, DamageState>>,
        );
        assert_eq!(std::mem::size_of::<StateOf<Models<D3, CubicSpline, Tillotson, Fluid>>>(), 0);
    }
}
