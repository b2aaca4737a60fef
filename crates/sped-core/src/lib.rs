//! The core of sped: the [`Simulation`] driver that composes kernels,
//! equations of state, rheologies, gravity and integrators, all as type
//! parameters, and integrates the SPH system of [`sped_sph`]; the observers
//! called during a run ([`Observer`], [`Snapshots`], [`Progress`]); and, re-exported under the
//! paths they always had, the SPH system itself (the particle store,
//! neighbour search, pair terms, scenes: [`sped_sph`]) and its files
//! (snapshots and checkpoints: [`sped_io`]).
//!
//! The equations, for particle `i` with neighbours `j`, are those of
//! [`sped_sph`]: the velocity gradient, continuity, momentum and energy
//! equations of elastic SPH (Libersky & Petschek 1990), Hooke's law with
//! the Jaumann rate from [`sped_rheology`], the Monaghan (1992) viscosity
//! and the Monaghan (2000) / Gray et al. (2001) artificial stress.
#![warn(missing_docs)]

pub mod observer;
mod simulation;

pub use sped_sph::{
    config, diagnostics, error, material, memory, neighbours, particles, quadratic, scene, scheme, terms,
};

/// Snapshots of every particle field as CSV and VTU (ParaView), written
/// atomically ([`sped_io::snapshot`]), and the observer that writes a
/// numbered series of them during a run ([`Snapshots`]).
pub mod snapshot {
    pub use crate::observer::{Formats, Snapshots};
    pub use sped_io::snapshot::*;
}

/// Checkpoints: the whole state of a run in a versioned binary file
/// ([`sped_io::checkpoint`], where the format is described), from which
/// [`crate::SimulationBuilder::resume`] continues bit for bit, and the
/// policy of [`crate::Simulation::checkpoint_every`] ([`CheckpointEvery`]).
pub mod checkpoint {
    pub use crate::observer::{CheckpointEvery, CheckpointUserData};
    pub use sped_io::checkpoint::*;
}

/// The XDMF index of an HDF5 series, written and read as text (no HDF5
/// library needed to list a series' frames; [`sped_io::xdmf`]).
pub mod xdmf {
    pub use sped_io::xdmf::*;
}

/// HDF5 snapshots with an XDMF time-series index (feature `hdf5`;
/// [`sped_io::hdf5_output`]), and the observer that writes them during a
/// run ([`Hdf5Snapshots`]).
#[cfg(feature = "hdf5")]
pub mod hdf5_output {
    pub use crate::observer::Hdf5Snapshots;
    pub use sped_io::hdf5_output::*;
}

pub use checkpoint::{Checkpoint, CheckpointEvery, CheckpointHeader, CheckpointUserData};
pub use config::{
    ArtificialStress, ArtificialViscosity, DensityMode, KernelCorrection, Periodicity, SignalSpeed, SmoothingMode,
    SphConfig,
};
pub use diagnostics::{Conserved, StageTimes};
pub use error::SpedError;
#[cfg(feature = "hdf5")]
pub use hdf5_output::Hdf5Snapshots;
pub use material::Material;
pub use neighbours::{CellList, KdTree, NeighbourLists, NeighbourSearch, SearchRadii};
pub use observer::{Observation, Observer, Progress, Schedule, StepInfo};
pub use particles::{ParticleInit, ParticleKind, Particles};
pub use scheme::{EosStateOf, MaterialStateOf, Models, RheologyStateOf, Scheme, StateOf};
pub use simulation::{Built, RunSummary, Simulation, SimulationBuilder, StopReason};
pub use snapshot::{FieldSet, Formats, SnapshotTable, Snapshots};
pub use sped_sph::SphSystem;
