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
