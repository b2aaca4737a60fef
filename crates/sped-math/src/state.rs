//! Per-particle internal variables of a model (a rheology's damage, an
//! equation of state's compaction history), stored by the core in one
//! column beside the particle fields and written to snapshots and
//! checkpoints.

use crate::bytes::{DecodeError, Decoder, Encoder};
use std::fmt::Debug;

/// Per-particle internal variables of a model. A rheology's state is
/// integrated in time by the core as `state += rate · dt`; `()` is the
/// state of a model without one and occupies no memory.
pub trait ModelState: Copy + Clone + Debug + Default + PartialEq + Send + Sync + 'static {
    /// Number of scalar fields written to snapshots.
    const FIELD_COUNT: usize;
    /// Snapshot name of field `k < FIELD_COUNT`.
    fn field_name(k: usize) -> &'static str;
    /// `self += rate · dt`.
    fn advance(&mut self, rate: &Self, dt: f64);
    /// `self = base + rate · dt`.
    fn advance_from(&mut self, base: &Self, rate: &Self, dt: f64) {
        *self = *base;
        self.advance(rate, dt);
    }
    /// Value of field `k < FIELD_COUNT`.
    fn field(&self, k: usize) -> f64;
    /// True when field `k` is a count (snapshots write it as an integer).
    fn field_is_integer(_k: usize) -> bool {
        false
    }
    /// True when every field is finite.
    fn is_finite(&self) -> bool {
        (0..Self::FIELD_COUNT).all(|k| self.field(k).is_finite())
    }
    /// Append the exact bits of the state (for checkpoints).
    fn encode(&self, out: &mut Encoder);
    /// Read back what [`ModelState::encode`] wrote.
    fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError>;
}

impl ModelState for () {
    const FIELD_COUNT: usize = 0;
    fn field_name(_k: usize) -> &'static str {
        ""
    }
    #[inline(always)]
    fn advance(&mut self, _rate: &Self, _dt: f64) {}
    #[inline(always)]
    fn advance_from(&mut self, _base: &Self, _rate: &Self, _dt: f64) {}
    fn field(&self, _k: usize) -> f64 {
        0.0
    }
    fn is_finite(&self) -> bool {
        true
    }
    fn encode(&self, _out: &mut Encoder) {}
    fn decode(_input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(())
    }
}

/// Tuples of states, member by member (the state of a composition of
/// models, such as a tuple of pair terms): snapshot fields in order,
/// checkpoints member after member.
macro_rules! tuple_states {
    ($($t:ident $k:tt),+) => {
        impl<$($t: ModelState),+> ModelState for ($($t,)+) {
            const FIELD_COUNT: usize = 0 $(+ $t::FIELD_COUNT)+;

            fn field_name(k: usize) -> &'static str {
                let mut first = 0;
                $(
                    if k < first + $t::FIELD_COUNT {
                        return $t::field_name(k - first);
                    }
                    first += $t::FIELD_COUNT;
                )+
                let _ = first;
                ""
            }

            #[inline(always)]
            fn advance(&mut self, rate: &Self, dt: f64) {
                $(self.$k.advance(&rate.$k, dt);)+
            }

            #[inline(always)]
            fn advance_from(&mut self, base: &Self, rate: &Self, dt: f64) {
                $(self.$k.advance_from(&base.$k, &rate.$k, dt);)+
            }

            fn field(&self, k: usize) -> f64 {
                let mut first = 0;
                $(
                    if k < first + $t::FIELD_COUNT {
                        return self.$k.field(k - first);
                    }
                    first += $t::FIELD_COUNT;
                )+
                let _ = first;
                0.0
            }

            fn field_is_integer(k: usize) -> bool {
                let mut first = 0;
                $(
                    if k < first + $t::FIELD_COUNT {
                        return $t::field_is_integer(k - first);
                    }
                    first += $t::FIELD_COUNT;
                )+
                let _ = first;
                false
            }

            fn is_finite(&self) -> bool {
                true $(&& self.$k.is_finite())+
            }

            fn encode(&self, out: &mut Encoder) {
                $(self.$k.encode(out);)+
            }

            fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
                Ok(($($t::decode(input)?,)+))
            }
        }
    };
}

tuple_states!(A 0);
tuple_states!(A 0, B 1);
tuple_states!(A 0, B 1, C 2);
tuple_states!(A 0, B 1, C 2, E 3);
tuple_states!(A 0, B 1, C 2, E 3, F 4);

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-field state for the tuple tests.
    #[derive(Copy, Clone, Debug, Default, PartialEq)]
    struct Level(f64);

    impl ModelState for Level {
        const FIELD_COUNT: usize = 1;
        fn field_name(_k: usize) -> &'static str {
            "level"
        }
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

    #[test]
    fn a_tuple_of_states_is_its_members_in_order() {
        type T = ((), Level, (), Level);
        assert_eq!(T::FIELD_COUNT, 2);
        assert_eq!(std::mem::size_of::<((), ())>(), 0);
        let mut s: T = ((), Level(1.0), (), Level(-2.0));
        s.advance(&((), Level(3.0), (), Level(4.0)), 0.5);
        assert_eq!(s, ((), Level(2.5), (), Level(0.0)));
        assert_eq!((T::field_name(0), T::field_name(1), T::field_name(2)), ("level", "level", ""));
        assert_eq!((s.field(0), s.field(1)), (2.5, 0.0));
        let mut from = s;
        from.advance_from(&((), Level(1.0), (), Level(1.0)), &((), Level(2.0), (), Level(2.0)), 1.0);
        assert_eq!(from, ((), Level(3.0), (), Level(3.0)));
        let mut out = Encoder::new();
        s.encode(&mut out);
        let bytes = out.into_bytes();
        let back = T::decode(&mut Decoder::new(&bytes)).unwrap();
        assert_eq!(back, s);
        assert!(!((), Level(f64::NAN), (), Level(0.0)).is_finite());
    }
}
