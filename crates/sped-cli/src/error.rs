//! Errors of the command and the exit codes they map to.

use crate::scene_file::SceneError;
use sped::prelude::SpedError;
use std::fmt;

/// Exit code: the run finished (end time, step budget or settle condition).
pub const EXIT_OK: u8 = 0;
/// Exit code: the simulation stopped with an error (non-finite state, a
/// collapsing time step, an energy blow-up).
pub const EXIT_SIMULATION: u8 = 1;
/// Exit code: a bad command line, scene file or parameter.
pub const EXIT_USAGE: u8 = 2;
/// Exit code: reading or writing a file failed.
pub const EXIT_IO: u8 = 3;
/// Exit code: a checkpoint is unreadable or belongs to another scene.
pub const EXIT_CHECKPOINT: u8 = 4;

/// Why a command failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum CliError {
    /// The scene file.
    Scene(SceneError),
    /// The simulation.
    Simulation(SpedError),
    /// A bad argument.
    Usage(String),
    /// File access.
    Io(String),
    /// Anything else (plots).
    Other(String),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Scene(_) | CliError::Usage(_) => EXIT_USAGE,
            CliError::Io(_) | CliError::Other(_) => EXIT_IO,
            CliError::Simulation(e) => match e {
                SpedError::Checkpoint { .. } => EXIT_CHECKPOINT,
                SpedError::Io { .. } | SpedError::Read { .. } => EXIT_IO,
                SpedError::Parameter(_)
                | SpedError::InvalidParticle { .. }
                | SpedError::CoincidentParticles { .. }
                | SpedError::Configuration(_) => EXIT_USAGE,
                _ => EXIT_SIMULATION,
            },
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Scene(e) => write!(f, "scene file: {e}"),
            CliError::Simulation(e) => write!(f, "{e}"),
            CliError::Usage(m) | CliError::Io(m) | CliError::Other(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for CliError {}

impl From<SceneError> for CliError {
    fn from(e: SceneError) -> Self {
        CliError::Scene(e)
    }
}

impl From<SpedError> for CliError {
    fn from(e: SpedError) -> Self {
        CliError::Simulation(e)
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::Io(e.to_string())
    }
}
