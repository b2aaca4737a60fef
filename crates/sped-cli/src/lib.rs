//! The `sped` command's library: scene files ([`scene_file`]), collision
//! scene files ([`collision_file`]), the rheology type they run with
//! ([`family`]), running them ([`runner`]), remnant analysis of snapshots
//! ([`analyze`]), the signals that stop a run at a step's end
//! ([`interrupt`]) and the exit codes ([`error`]). The command itself
//! (`src/main.rs`) only parses arguments and calls these.
#![warn(missing_docs)]

pub mod analyze;
pub mod collision_file;
pub mod error;
pub mod family;
pub mod interrupt;
pub mod runner;
pub mod scene_file;

pub use error::CliError;
pub use runner::{RunOptions, RunReport, run_scene};
pub use scene_file::{Scene, SceneError};
