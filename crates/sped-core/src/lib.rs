//! The core of sped: the struct-of-arrays particle store, neighbour search,
//! the elastic SPH right-hand side (Libersky & Petschek 1990) and the
//! [`Simulation`] driver that composes kernels, equations of state,
//! rheologies, gravity and integrators, all as type parameters.
//!
//! The equations, for particle `i` with neighbours `j`, `∇_i W_ij` the kernel
//! gradient at `h̄ = (h_i + h_j)/2`, `σ = −P δ + S`:
//! - velocity gradient `∂v^α/∂x^β = Σ_j (m_j/ρ_j)(v_j − v_i)^α ∂_β W_ij`;
//! - continuity `dρ_i/dt = −ρ_i ∂v^α/∂x^α`;
//! - momentum `dv_i/dt = Σ_j m_j (σ_i/ρ_i² + σ_j/ρ_j² − Π_ij δ + f_ij^n (R_i + R_j))·∇_i W_ij`;
//! - energy `du_i/dt = −½ Σ_j m_j (v_i − v_j)·[(…)·∇_i W_ij]` with the same
//!   bracket, which conserves `Σ m(½v² + u)` exactly in the semi-discrete
//!   system (Monaghan 1992; for the pressure part it is the seed's
//!   `½ Σ m_j (P_i/ρ_i² + P_j/ρ_j²) v_ij·∇W`);
//! - Hooke's law with the Jaumann rate from [`sped_rheology`];
//! - `Π_ij` the Monaghan (1992) viscosity and `R` the Monaghan (2000) /
//!   Gray et al. (2001) artificial stress.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod config;
pub mod diagnostics;
pub mod error;
#[cfg(feature = "hdf5")]
pub mod hdf5_output;
pub mod material;
pub mod memory;
pub mod neighbours;
pub mod observer;
pub mod particles;
pub mod quadratic;
pub mod scene;
pub mod scheme;
mod simulation;
pub mod snapshot;
mod system;
pub mod terms;

pub use checkpoint::{Checkpoint, CheckpointEvery, CheckpointHeader};
pub use config::{
    ArtificialStress, ArtificialViscosity, DensityMode, KernelCorrection, Periodicity, SmoothingMode, SphConfig,
};
pub use diagnostics::{Conserved, StageTimes};
pub use error::SpedError;
#[cfg(feature = "hdf5")]
pub use hdf5_output::Hdf5Snapshots;
pub use material::Material;
pub use neighbours::{CellList, KdTree, NeighbourLists, NeighbourSearch};
pub use observer::{Observation, Observer, Progress, Schedule, StepInfo};
pub use particles::{ParticleInit, ParticleKind, Particles};
pub use scheme::{EosStateOf, MaterialStateOf, Models, RheologyStateOf, Scheme, StateOf};
pub use simulation::{Built, RunSummary, Simulation, SimulationBuilder, StopReason};
pub use snapshot::{FieldSet, Formats, SnapshotTable, Snapshots};
pub use system::SphSystem;
