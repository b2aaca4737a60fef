//! The per-particle state of an equation of state and how it joins the
//! rheology's state in the particle store.
//!
//! An equation of state whose pressure depends on the history of a particle
//! (the distention of a porous body, Jutzi et al. 2008) declares that
//! history as [`EquationOfState::State`](crate::EquationOfState::State).
//! The core stores one state per particle *together with* the rheology's
//! state, as [`EosState::With`]: the rheology's state alone when the EOS has
//! none (`()`: the store, the checkpoints and the digests are exactly those
//! of a scene without it), a [`StatePair`] otherwise.
//!
//! An EOS state is a history variable: the EOS updates it where it is
//! evaluated ([`EquationOfState::evaluate_with`](crate::EquationOfState::evaluate_with)),
//! and the integrator leaves it as the last evaluation set it (it has no
//! rate).

use sped_math::ModelState;
use sped_math::bytes::{DecodeError, Decoder, Encoder};

/// The state of an equation of state, and its join with a rheology's state
/// `R` (see the module documentation).
pub trait EosState: ModelState {
    /// The state the core stores per particle for this EOS state and a
    /// rheology state `R`.
    type With<R: ModelState>: ModelState;
    /// Join the two.
    fn join<R: ModelState>(self, rheology: R) -> Self::With<R>;
    /// The EOS part of a joined state.
    fn of<R: ModelState>(joined: &Self::With<R>) -> Self;
    /// Replace the EOS part of a joined state.
    fn set<R: ModelState>(joined: &mut Self::With<R>, value: Self);
    /// The rheology part of a joined state.
    fn rheology<R: ModelState>(joined: &Self::With<R>) -> &R;
    /// The rheology part of a joined state, to update in place.
    fn rheology_mut<R: ModelState>(joined: &mut Self::With<R>) -> &mut R;
}

/// No EOS state: the store holds the rheology's state alone.
impl EosState for () {
    type With<R: ModelState> = R;
    #[inline(always)]
    fn join<R: ModelState>(self, rheology: R) -> R {
        rheology
    }
    #[inline(always)]
    fn of<R: ModelState>(_joined: &R) -> Self {}
    #[inline(always)]
    fn set<R: ModelState>(_joined: &mut R, _value: Self) {}
    #[inline(always)]
    fn rheology<R: ModelState>(joined: &R) -> &R {
        joined
    }
    #[inline(always)]
    fn rheology_mut<R: ModelState>(joined: &mut R) -> &mut R {
        joined
    }
}

/// An EOS state beside a rheology state, for an EOS state type `Q` whose
/// [`EosState::With`] is `StatePair<Q, R>`: snapshot fields the EOS's first,
/// checkpoints the EOS's bytes first. The integrator advances the rheology
/// part and leaves the EOS part (a history the EOS sets when it evaluates).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct StatePair<Q, R> {
    /// The equation of state's part.
    pub eos: Q,
    /// The rheology's part.
    pub rheology: R,
}

impl<Q: ModelState, R: ModelState> ModelState for StatePair<Q, R> {
    const FIELD_COUNT: usize = Q::FIELD_COUNT + R::FIELD_COUNT;
    fn field_name(k: usize) -> &'static str {
        if k < Q::FIELD_COUNT { Q::field_name(k) } else { R::field_name(k - Q::FIELD_COUNT) }
    }
    fn field_is_integer(k: usize) -> bool {
        if k < Q::FIELD_COUNT { Q::field_is_integer(k) } else { R::field_is_integer(k - Q::FIELD_COUNT) }
    }
    #[inline]
    fn advance(&mut self, rate: &Self, dt: f64) {
        self.rheology.advance(&rate.rheology, dt);
    }
    #[inline]
    fn advance_from(&mut self, base: &Self, rate: &Self, dt: f64) {
        self.rheology.advance_from(&base.rheology, &rate.rheology, dt);
    }
    fn field(&self, k: usize) -> f64 {
        if k < Q::FIELD_COUNT { self.eos.field(k) } else { self.rheology.field(k - Q::FIELD_COUNT) }
    }
    fn is_finite(&self) -> bool {
        self.eos.is_finite() && self.rheology.is_finite()
    }
    fn encode(&self, out: &mut Encoder) {
        self.eos.encode(out);
        self.rheology.encode(out);
    }
    fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(Self { eos: Q::decode(input)?, rheology: R::decode(input)? })
    }
}

/// [`EosState`] for an EOS state type that pairs with the rheology's state
/// as a [`StatePair`] (every EOS state but `()`).
#[macro_export]
macro_rules! paired_eos_state {
    ($t:ty) => {
        impl $crate::EosState for $t {
            type With<R: $crate::ModelState> = $crate::StatePair<$t, R>;
            #[inline(always)]
            fn join<R: $crate::ModelState>(self, rheology: R) -> Self::With<R> {
                $crate::StatePair { eos: self, rheology }
            }
            #[inline(always)]
            fn of<R: $crate::ModelState>(joined: &Self::With<R>) -> Self {
                joined.eos
            }
            #[inline(always)]
            fn set<R: $crate::ModelState>(joined: &mut Self::With<R>, value: Self) {
                joined.eos = value;
            }
            #[inline(always)]
            fn rheology<R: $crate::ModelState>(joined: &Self::With<R>) -> &R {
                &joined.rheology
            }
            #[inline(always)]
            fn rheology_mut<R: $crate::ModelState>(joined: &mut Self::With<R>) -> &mut R {
                &mut joined.rheology
            }
        }
    };
}
