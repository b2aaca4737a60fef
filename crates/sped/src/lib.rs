//! # sped — Smoothed Particle Elastic Dynamics
//!
//! SPH for elastic solids (Libersky & Petschek 1990) built to simulate
//! collisions of rocky bodies. Every model is a type parameter, so a scene is
//! compiled for exactly the physics it uses.
//!
//! ```
//! use sped::prelude::*;
//!
//! // A 2D plane-strain elastic square, squeezed along x, for 20 steps.
//! let dx = 0.1;
//! let h = 1.3 * dx;
//! let eos = LinearElastic::new(1000.0, 1e6).unwrap();
//! let hooke = HookeElastic::new(5e5).unwrap();
//! let mut particles = Particles::new();
//! Body::block(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0))
//!     .spacing(dx)
//!     .smoothing_length(h)
//!     .density(1000.0)
//!     .add_with::<D2, _>(&mut particles, |p| p.velocity = DVec3::new(-0.1 * (p.position.x - 0.5), 0.0, 0.0))
//!     .unwrap();
//! let materials = vec![Material::new("rubber", eos, hooke)];
//! let mut sim = SimulationBuilder::new(D2, CubicSpline, materials, particles).build().unwrap();
//! let summary = sim.run_steps(20).unwrap();
//! assert_eq!(summary.steps, 20);
//! ```
//!
//! A collision of two 50 km basalt bodies, the seed study's case (the
//! workflow, from placement to the remnant's shape, is [`collision`]):
//!
//! ```no_run
//! use sped::collision::{self, CollisionParams};
//!
//! // 1 000 particles per body, 200 m/s at 15°, until the remnant settles.
//! let result = collision::run(&CollisionParams::new(1000, 200.0, 15.0))?;
//! println!("M_lr/M_target {:.3}, {}", result.mass_fraction, result.class.name());
//! # Ok::<(), sped::core::SpedError>(())
//! ```
//!
//! Beyond the facade: [`collision`] (the planetesimal collision workflow:
//! scene, run, remnant analysis, resumable sweep), [`parse`] (command-line
//! value parsers), [`summary`] (the one-line JSON result) and, with the
//! cargo feature `plot`, `plot` (SVG/PNG plots with `plotters`). Elastic
//! structures that deform moderately and do not break have a second solver,
//! [`total_lagrangian`]. The crates behind the facade, each re-exported
//! under its short name: [`core`] (the solver: particles, passes, the
//! simulation and its observers, checkpoints, snapshots), [`kernels`],
//! [`eos`] (linear elastic, Tillotson, ideal gas, P–α), [`rheology`]
//! (Hooke, fracture, strength and friction), [`gravity`] (direct and
//! Barnes–Hut), [`integrators`] (and the time-step control), [`analysis`]
//! (remnants, shapes, scaling laws, the seed's estimates) and [`math`].
//!
//! The command `sped` (crate `sped-cli` in the repository) runs scene
//! files, collisions and sweeps without writing Rust. The repository's
//! `docs/user-guide.md` is the user guide (install, first run, scene files,
//! checkpoints, output); `docs/physics.md` gives each equation with its
//! paper, `docs/architecture.md` the crates and how to add a model.
#![warn(missing_docs)]

pub mod collision;
pub mod parse;
#[cfg(feature = "plot")]
pub mod plot;
pub mod summary;

pub use sped_analysis as analysis;
pub use sped_core as core;
pub use sped_eos as eos;
pub use sped_gravity as gravity;
pub use sped_integrators as integrators;
pub use sped_kernels as kernels;
pub use sped_math as math;
pub use sped_rheology as rheology;
pub use sped_total_lagrangian as total_lagrangian;

/// The common names.
pub mod prelude {
    pub use sped_core::scene::Body;
    pub use sped_core::terms::{Balsara, PairTerm, StandardTerms, Xsph};
    pub use sped_core::{
        ArtificialStress, ArtificialViscosity, CellList, Checkpoint, CheckpointEvery, Conserved, DensityMode, FieldSet,
        Formats, KdTree, KernelCorrection, Material, MaterialStateOf, Models, NeighbourSearch, Observation, Observer,
        ParticleInit, ParticleKind, Particles, Periodicity, Progress, RunSummary, Schedule, Scheme, SignalSpeed,
        Simulation, SimulationBuilder, SmoothingMode, Snapshots, SpedError, SphConfig, StepInfo, StopReason, scene,
    };
    pub use sped_eos::{
        AnyEos, Compaction, EosState, EquationOfState, IdealGas, LinearElastic, PAlpha, StatePair, Tillotson,
        TillotsonParameters,
    };
    pub use sped_gravity::{
        AnyGravity, BarnesHut, DirectSum, GRAVITATIONAL_CONSTANT, Gravity, Multipole, NoGravity, UniformGravity,
        UpdatePolicy,
    };
    pub use sped_integrators::{AnyIntegrator, Criterion, Integrator, Leapfrog, MidpointRk2, TimeStepControl};
    pub use sped_kernels::{CubicSpline, Gaussian, Kernel, WendlandC2, WendlandC4, smoothing_length_for_neighbours};
    pub use sped_math::{D1, D2, D3, DVec3, Dimension, SymTensor};
    pub use sped_rheology::{
        AnyYield, BenzAsphaug, Collins, DamageState, Fluid, Friction, HookeElastic, NoFracture, Rheology, Solid,
        StVenantKirchhoff, Unlimited, VonMises, Weibull, deal_flaws,
    };
}
