//! The errors a simulation can stop with.

use sped_integrators::TimeStepError;
use sped_math::ParameterError;

/// Why a simulation could not be built or could not go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpedError {
    /// A model or solver parameter is invalid.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A particle's initial value is invalid.
    #[error("particle {particle}: {field} = {value} is invalid ({expected})")]
    InvalidParticle {
        /// Particle index (in the store's current order).
        particle: usize,
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// Two particles share a position.
    #[error("particles {first} and {second} are at the same position ({x}, {y}, {z})")]
    CoincidentParticles {
        /// First particle.
        first: usize,
        /// Second particle.
        second: usize,
        /// x of the position.
        x: f64,
        /// y of the position.
        y: f64,
        /// z of the position.
        z: f64,
    },
    /// A field became NaN or infinite.
    #[error("non-finite {field} = {value} at particle {particle} (id {id}), step {step}, t = {time:e} s")]
    NonFinite {
        /// Particle index.
        particle: usize,
        /// The particle's persistent id.
        id: u64,
        /// Field name.
        field: &'static str,
        /// Value found.
        value: f64,
        /// Step number.
        step: u64,
        /// Simulated time.
        time: f64,
    },
    /// The time step collapsed.
    #[error("at step {step}, t = {time:e} s: {source}{}", id.map(|id| format!(" (id {id})")).unwrap_or_default())]
    TimeStep {
        /// Step number.
        step: u64,
        /// Simulated time.
        time: f64,
        /// The persistent id of the particle that set the step, if one did
        /// (the controller's report names its index in the store, which a
        /// renumbering changes; snapshots are ordered by id).
        id: Option<u64>,
        /// The controller's report.
        #[source]
        source: TimeStepError,
    },
    /// Total energy grew beyond the allowed bound.
    #[error(
        "total energy {energy:e} J departed from the initial {initial:e} J by more than {limit} of the energy scale at step {step}"
    )]
    EnergyBlowUp {
        /// Current total energy.
        energy: f64,
        /// Initial total energy.
        initial: f64,
        /// Allowed relative change.
        limit: f64,
        /// Step number.
        step: u64,
    },
    /// The configuration cannot be handled (e.g. a periodic box too small
    /// for the kernel support).
    #[error("{0}")]
    Configuration(String),
    /// Neighbour search failed.
    #[error("neighbour search: {0}")]
    Neighbours(String),
    /// An observer failed.
    #[error("observer `{name}`: {message}")]
    Observer {
        /// Observer name.
        name: String,
        /// What went wrong.
        message: String,
    },
    /// A checkpoint could not be read or does not fit this simulation.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// File path (empty when read from memory).
        path: String,
        /// What was wrong.
        message: String,
    },
    /// An I/O error while writing output.
    #[error("writing {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The run was interrupted from outside (a signal) and stopped at the
    /// end of a step; `checkpoint` names the checkpoint written there, from
    /// which it can be resumed.
    #[error(
        "interrupted at step {step}, t = {time:e} s{}",
        checkpoint.as_ref().map(|c| format!("; the state is in the checkpoint {c}")).unwrap_or_default()
    )]
    Interrupted {
        /// Step number.
        step: u64,
        /// Simulated time.
        time: f64,
        /// The checkpoint written at the interrupted step, if any.
        checkpoint: Option<String>,
    },
    /// An I/O error while reading an input (a checkpoint).
    #[error("reading {path}: {source}")]
    Read {
        /// File path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}
