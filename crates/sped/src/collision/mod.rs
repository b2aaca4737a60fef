//! Collisions of two self-gravitating bodies, the seed's planetesimal
//! science workflow: the scene, the run until the remnant settles, the
//! analysis of the largest remnant and the resumable sweep over impact
//! speed and angle.
//!
//! - the scene ([`place_bodies`], [`CollisionBuilder`], [`Rock`]): two
//!   bodies placed by back-integration so that they meet at the intended
//!   speed and angle;
//! - the run ([`CollisionParams`], [`run`], [`run_from`], [`CollisionResult`]):
//!   up to an end time after contact (later while a satellite is still to
//!   land), or until the largest remnant settles;
//! - the remnant ([`largest_remnant`], [`measure_remnant`],
//!   [`remnant_rotation`]): the friends-of-friends body with its bound
//!   clumps, its axes, spin and class, sampled as a time series;
//! - the settle rule ([`SettleRule`]): the run stops when the remnant's
//!   mass, axes, spin and class have stopped changing;
//! - the sweep ([`sweep`]): a v–θ grid of runs appended to one CSV, resumable
//!   case by case.
//!
//! The pictures of a result (the remnant, the energy budget) and the maps
//! of a sweep are in `sped::plot` behind the cargo feature `plot`.
//!
//! ```no_run
//! use sped::collision::{self, CollisionParams};
//!
//! // Two 50 km basalt bodies of 1000 particles each, 200 m/s at 15°.
//! let mut params = CollisionParams::new(1000, 200.0, 15.0);
//! params.progress = false;
//! let result = collision::run(&params)?;
//! println!("M_lr/M_target = {:.3}, {}", result.mass_fraction, result.class.name());
//! # Ok::<(), sped::core::SpedError>(())
//! ```

mod history;
mod remnant;
mod run;
mod scene;
mod settle;
pub mod sweep;

pub use history::{ENERGY_CSV_HEADER, EnergySample, HistoryFiles};
pub use remnant::{
    REMNANT_CSV_HEADER, RemnantBody, RemnantEnergy, RemnantSample, largest_remnant, measure_remnant, remnant_csv,
    remnant_csv_line, remnant_energy, remnant_rotation,
};
pub use run::{
    COLLISION_COURANT, COLLISION_GRAVITY_UPDATE, COLLISION_REORDER_EVERY, COLLISION_VISCOSITY, CollisionIntegrator,
    CollisionModels, CollisionParams, CollisionResult, CollisionSetup, CollisionSimulation, CollisionSnapshots,
    CollisionTerms, run, run_from, setup, sph_config,
};
pub use scene::{
    CollisionBody, CollisionBuilder, CollisionSummary, Integrity, MIN_PARTICLES_PER_BODY, PlacedBody, Placement, Rock,
    RockPreset, place_bodies, two_body_until,
};
pub use settle::{SettleRule, Stop, checkpoint_data, split_checkpoint_data};
