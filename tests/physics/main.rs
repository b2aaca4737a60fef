//! The physics tests: one binary (one link, and the solver types the files
//! share compiled once), one module per concept. Run one with
//! `cargo test --release --test physics rotation::`.
//!
//! The allocation count (`tests/allocation.rs`) stays a binary of its own:
//! it installs a counting global allocator.

mod common;
mod continuum;
mod fracture_and_friction;
mod gravity;
mod plasticity;
mod porosity;
mod rotation;
mod scaling;
mod settle;
mod solver;
