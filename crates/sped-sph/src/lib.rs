//! The SPH system of sped: the struct-of-arrays particle store, neighbour
//! search, the pair terms and the elastic SPH right-hand side (Libersky &
//! Petschek 1990) of [`SphSystem`], composed of kernels, equations of
//! state, rheologies and gravity, all as type parameters. The simulation
//! driver that integrates it is `sped_core::Simulation`.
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

pub mod config;
pub mod diagnostics;
pub mod error;
pub mod material;
pub mod memory;
pub mod neighbours;
pub mod particles;
pub mod quadratic;
mod ragged;
pub mod scene;
pub mod scheme;
mod system;
pub mod terms;

pub use config::{
    ArtificialStress, ArtificialViscosity, DensityMode, KernelCorrection, Periodicity, SignalSpeed, SmoothingMode,
    SphConfig,
};
pub use diagnostics::{Conserved, StageTimes};
pub use error::SpedError;
pub use material::Material;
pub use neighbours::{CellList, KdTree, NeighbourLists, NeighbourSearch, SearchRadii};
pub use particles::{ParticleInit, ParticleKind, Particles};
pub use scheme::{EosStateOf, MaterialStateOf, Models, RheologyStateOf, Scheme, StateOf, TermStateOf};
pub use system::SphSystem;
