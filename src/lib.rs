//! Shared scene set-ups and checks of the validation examples, tests and
//! benchmarks: each case is one function that an example runs at its default
//! resolution and a test runs at a small one, so both exercise the same code.
//!
//! The collision workflow, the plots, the command-line value parsers and
//! the JSON summary line are the `sped` crate's (`sped::collision`,
//! `sped::plot`, `sped::parse`, `sped::summary`), shared with the `sped`
//! command.
#![warn(missing_docs)]

pub mod bench;
pub mod cases;
pub mod output;
