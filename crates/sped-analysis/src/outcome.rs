//! The outcome regime of a collision, from the masses of what is left.
//!
//! The regimes are those of Leinhardt & Stewart (2012, ApJ 745, 79) and
//! Benz & Asphaug (1999): a collision is catastrophic when the largest
//! remnant holds less than half of the total mass, super-catastrophic
//! below a tenth. A grazing impact whose impactor leaves as a body of its
//! own (hit-and-run) can leave a largest remnant below half the total (two
//! equal bodies that both survive hold about half each) without disrupting
//! anything: it is told apart by the origin of the two largest remnants,
//! each of which keeps most of one body.
//!
//! The target is the larger body (Leinhardt & Stewart's convention; the
//! roles are swapped where the impactor is larger), the masses of each
//! remnant split by origin. In order, the first that holds decides:
//!
//! 1. **accretion**: `M_lr > M_target` (the target gained mass: a merger or
//!    partial accretion);
//! 2. **hit-and-run**: the two largest remnants are the two bodies: one
//!    holds at least half of the target's own material, the other at least
//!    half of the impactor's;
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

    /// The regime of a collision that left a largest remnant of masses
    /// `largest = [from the target, from the impactor]` (with what is bound
    /// to it) and a second-largest of `second` (likewise), from a target of
    /// `target` and an impactor of `impactor`. A body on its own (`impactor`
    /// 0) that holds all its mass is erosion (nothing lost); masses equal
    /// to 1e-9 relative count as equal (sums of the same particles in
    /// another order).
    pub fn of(largest: [f64; 2], second: [f64; 2], target: f64, impactor: f64) -> Self {
        // The larger body is the target.
        let (big, small, l, s) = if impactor > target {
            (impactor, target, [largest[1], largest[0]], [second[1], second[0]])
        } else {
            (target, impactor, largest, second)
        };
        let (total, m_lr) = (big + small, l[0] + l[1]);
        let two_bodies =
            small > 0.0 && ((l[0] >= 0.5 * big && s[1] >= 0.5 * small) || (l[1] >= 0.5 * small && s[0] >= 0.5 * big));
        if m_lr > big * (1.0 + 1e-9) {
            Outcome::Accretion
        } else if two_bodies {
            Outcome::HitAndRun
        } else if m_lr >= 0.5 * total * (1.0 - 1e-9) {
            Outcome::Erosion
        } else if m_lr >= 0.1 * total {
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
        // Two equal bodies (1 + 1), masses [from the target, from the
        // impactor]: a merger; a graze whose bodies both survive (each
        // below half the total, not disrupted), whichever is the larger;
        // a head-on break-up into two mixed fragments; dust.
        assert_eq!(Outcome::of([1.0, 0.95], [0.01, 0.0], 1.0, 1.0), Outcome::Accretion);
        assert_eq!(Outcome::of([0.85, 0.0], [0.0, 0.80], 1.0, 1.0), Outcome::HitAndRun);
        assert_eq!(Outcome::of([0.0, 0.81], [0.80, 0.0], 1.0, 1.0), Outcome::HitAndRun);
        assert_eq!(Outcome::of([0.35, 0.35], [0.30, 0.25], 1.0, 1.0), Outcome::Disruption);
        assert_eq!(Outcome::of([0.10, 0.05], [0.08, 0.02], 1.0, 1.0), Outcome::SuperCatastrophic);
        // Half the total exactly is not yet catastrophic (LS12: M_lr ≤ M/2
        // at Q*_RD; the boundary is taken on the side of the remnant).
        assert_eq!(Outcome::of([0.5, 0.5], [0.0, 0.0], 1.0, 1.0), Outcome::Erosion);
        // A small impactor (1 : 0.1): a crater; the impactor's escape; the
        // target broken, a spall of its own rock second (not a hit-and-run).
        assert_eq!(Outcome::of([0.97, 0.0], [0.01, 0.0], 1.0, 0.1), Outcome::Erosion);
        assert_eq!(Outcome::of([0.99, 0.0], [0.0, 0.06], 1.0, 0.1), Outcome::HitAndRun);
        assert_eq!(Outcome::of([0.40, 0.0], [0.06, 0.0], 1.0, 0.1), Outcome::Disruption);
        // A larger impactor is the target of the rules: it sweeps up a
        // small body, or passes it by.
        assert_eq!(Outcome::of([0.5, 1.9], [0.0, 0.0], 0.5, 2.0), Outcome::Accretion);
        assert_eq!(Outcome::of([0.0, 1.95], [0.45, 0.0], 0.5, 2.0), Outcome::HitAndRun);
        // A body alone keeps its mass, to round-off either way.
        assert_eq!(Outcome::of([1.0, 0.0], [0.0, 0.0], 1.0, 0.0), Outcome::Erosion);
        assert_eq!(Outcome::of([1.0 + 2e-16, 0.0], [0.0, 0.0], 1.0, 0.0), Outcome::Erosion);
        assert!(Outcome::Disruption.is_catastrophic() && !Outcome::HitAndRun.is_catastrophic());
        let names: Vec<&str> = Outcome::ALL.iter().map(|o| o.name()).collect();
        assert_eq!(names, ["accretion", "hit_and_run", "erosion", "disruption", "super_catastrophic"]);
    }
}
