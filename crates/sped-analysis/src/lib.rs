//! Analysis of collision outcomes: which particles form the largest remnant,
//! how long its axes are, and what shape class it falls in.
//!
//! - [`clumps`]: friends-of-friends groups (Davis et al. 1985) merged when
//!   gravitationally bound to each other (a two-body energy test).
//! - [`axes`]: axis lengths `a ≥ b ≥ c` by Fujiwara's (1978) calipers and by
//!   the inertia ellipsoid.
//! - [`outcome`]: the collision's regime (accretion, hit-and-run, erosion,
//!   disruption) from the remnants' masses (Leinhardt & Stewart 2012).
//! - [`shape`]: shape classes (bi-lobe, spherical, flat, elongated,
//!   hemispherical, disrupted) by documented rules.
//! - [`estimates`]: the seed document's critical impact and shear speeds.
#![warn(missing_docs)]

pub mod axes;
pub mod clumps;
pub mod estimates;
pub mod outcome;
pub mod rotation;
pub mod scaling;
pub mod shape;

pub use axes::{Axes, caliper_axes, inertia_axes};
pub use clumps::{Clump, find_clumps, merge_bound};
pub use outcome::Outcome;
pub use rotation::{Rotation, rotation};
pub use shape::{ShapeClass, ShapeRules, classify, short_axis_offset};
