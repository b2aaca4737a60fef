//! Shared scene set-ups and checks of the validation examples, tests and
//! benchmarks: each case is one function that an example runs at its default
//! resolution and a test runs at a small one, so both exercise the same code.
#![warn(missing_docs)]

pub mod bench;
pub mod cases;
pub mod cli;
pub mod output;
pub mod summary;
