//! The outcome regime of a collision, from the masses of what is left.
//!
//! The regimes are those of Leinhardt & Stewart (2012, ApJ 745, 79) and
//! Benz & Asphaug (1999): a collision is catastrophic when the largest
//! remnant holds less than half of the total mass, super-catastrophic
//! below a tenth. A grazing impact whose impactor leaves as a body of its
//! own (hit-and-run) can leave a largest remnant below half the total (two
//! equal bodies that both survive hold about half each) without disrupting
//! anything: it is told apart by the second-largest remnant, which keeps a
//! large part of the impactor. In order, the first that holds decides:
//!
//! 1. **accretion**: `M_lr > M_target` (the target gained mass: a merger or
//!    partial accretion);
//! 2. **hit-and-run**: the second-largest remnant (not bound to the
//!    largest) holds at least half of the impactor's mass;
//! 3. **erosion**: `M_lr ≥ M_total / 2` (the target lost mass, or kept it:
//!    cratering);
//! 4. **disruption**: `M_lr ≥ M_total / 10`;
//! 5. **super-catastrophic**: below.

/// The outcome regime (see the module documentation).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Outcome {
    /// The target gained mass.
    Accretion,
    /// The impactor left as a body of its own.
    HitAndRun,
    /// The target kept at least half of the total mass and gained none.
    Erosion,
    /// Catastrophic: the largest remnant holds less than half of the total.
    Disruption,
    /// Below a tenth of the total.
    SuperCatastrophic,
}

impl Outcome {
    /// Every regime, in the order of the rules.
    pub const ALL: [Outcome; 5] =
        [Outcome::Accretion, Outcome::HitAndRun, Outcome::Erosion, Outcome::Disruption, Outcome::SuperCatastrophic];

    /// Lower-case name (with `_`).
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Accretion => "accretion",
            Outcome::HitAndRun => "hit_and_run",
            Outcome::Erosion => "erosion",
            Outcome::Disruption => "disruption",
            Outcome::SuperCatastrophic => "super_catastrophic",
        }
    }

    /// True for the catastrophic regimes: the largest remnant is a
    /// fragment, not a body whose shape the collision made.
    pub fn is_catastrophic(&self) -> bool {
        matches!(self, Outcome::Disruption | Outcome::SuperCatastrophic)
    }

    /// The regime of a collision that left a largest remnant of mass
    /// `largest` (with what is bound to it) and a second-largest of
    /// `second`, from a target of `target` and an impactor of `impactor`.
    /// A body on its own (`impactor` 0) that holds all its mass is erosion
    /// (nothing lost).
    pub fn of(largest: f64, second: f64, target: f64, impactor: f64) -> Self {
        let total = target + impactor;
        if largest > target {
            Outcome::Accretion
        } else if impactor > 0.0 && second >= 0.5 * impactor {
            Outcome::HitAndRun
        } else if largest >= 0.5 * total {
            Outcome::Erosion
        } else if largest >= 0.1 * total {
            Outcome::Disruption
        } else {
            Outcome::SuperCatastrophic
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_regimes_of_equal_and_unequal_bodies() {
        // Two equal bodies (1 + 1): a merger, two survivors of a graze
        // (each below half the total, not disrupted), a remnant of a third
        // of the total with dust beside it, and dust.
        assert_eq!(Outcome::of(1.95, 0.01, 1.0, 1.0), Outcome::Accretion);
        assert_eq!(Outcome::of(0.85, 0.80, 1.0, 1.0), Outcome::HitAndRun);
        assert_eq!(Outcome::of(0.60, 0.05, 1.0, 1.0), Outcome::Disruption);
        assert_eq!(Outcome::of(0.15, 0.10, 1.0, 1.0), Outcome::SuperCatastrophic);
        // Half the total exactly is not yet catastrophic (LS12: M_lr ≤ M/2
        // at Q*_RD; the boundary is taken on the side of the remnant).
        assert_eq!(Outcome::of(1.0, 0.0, 1.0, 1.0), Outcome::Erosion);
        // A small impactor (1 : 0.1): a crater, the impactor's escape, a
        // disruption of the target.
        assert_eq!(Outcome::of(0.97, 0.01, 1.0, 0.1), Outcome::Erosion);
        assert_eq!(Outcome::of(0.99, 0.06, 1.0, 0.1), Outcome::HitAndRun);
        assert_eq!(Outcome::of(0.40, 0.03, 1.0, 0.1), Outcome::Disruption);
        // A body alone keeps its mass.
        assert_eq!(Outcome::of(1.0, 0.0, 1.0, 0.0), Outcome::Erosion);
        assert!(Outcome::Disruption.is_catastrophic() && !Outcome::HitAndRun.is_catastrophic());
        let names: Vec<&str> = Outcome::ALL.iter().map(|o| o.name()).collect();
        assert_eq!(names, ["accretion", "hit_and_run", "erosion", "disruption", "super_catastrophic"]);
    }
}
