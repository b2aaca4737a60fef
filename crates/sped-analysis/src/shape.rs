//! Shape classes of a remnant, by rules on its caliper axes, its mass and
//! two geometric tests.
//!
//! In order, the first rule that holds decides:
//! 1. **disrupted**: the collision was catastrophic (its
//!    [`Outcome`]: the largest remnant holds less than half
//!    of the total mass and the impactor did not leave as a body of its
//!    own), so the remnant is a fragment;
//! 2. **bi-lobe**: the mass profile along the long axis (particle counts in
//!    `slabs` slabs of equal width) has a neck — an interior minimum between
//!    20 % and 80 % of the length, below `neck_ratio` (0.6) of the smaller of
//!    the two lobe maxima on either side;
//! 3. **hemispherical**: round in plan (`b/a ≥ round`, 0.7) and lopsided
//!    across the short axis: the centre of mass sits off the middle of the
//!    caliper extent along `c` by more than `hemisphere_offset` (0.06) of
//!    `c` (a half ball: 1/8 = 0.125; any body symmetric about its mid-plane:
//!    0);
//! 4. **spherical**: `c/a ≥ round` (0.7);
//! 5. **flat** (oblate): `b/a ≥ round`;
//! 6. **elongated** (prolate): otherwise (`b/a < round`).

use crate::Outcome;
use crate::axes::Axes;
use sped_math::DVec3;

/// A remnant's shape class.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum ShapeClass {
    /// Catastrophic disruption.
    Disrupted,
    /// Two lobes joined by a neck.
    BiLobe,
    /// Half a sphere: round in plan, flat on one side.
    Hemispherical,
    /// Round.
    Spherical,
    /// Oblate.
    Flat,
    /// Prolate.
    Elongated,
}

impl ShapeClass {
    /// Every class, in the order of the rules.
    pub const ALL: [ShapeClass; 6] = [
        ShapeClass::Disrupted,
        ShapeClass::BiLobe,
        ShapeClass::Hemispherical,
        ShapeClass::Spherical,
        ShapeClass::Flat,
        ShapeClass::Elongated,
    ];

    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            ShapeClass::Disrupted => "disrupted",
            ShapeClass::BiLobe => "bilobe",
            ShapeClass::Hemispherical => "hemispherical",
            ShapeClass::Spherical => "spherical",
            ShapeClass::Flat => "flat",
            ShapeClass::Elongated => "elongated",
        }
    }
}

/// Thresholds of the rules (see the module documentation).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ShapeRules {
    /// Axis ratio at and above which a pair of axes counts as equal.
    pub round: f64,
    /// Neck depth relative to the smaller lobe for a bi-lobe.
    pub neck_ratio: f64,
    /// Slabs of the long-axis profile.
    pub slabs: usize,
    /// Centre-of-mass offset across `c`, over `c`, for a hemisphere.
    pub hemisphere_offset: f64,
}

impl Default for ShapeRules {
    fn default() -> Self {
        Self { round: 0.7, neck_ratio: 0.6, slabs: 24, hemisphere_offset: 0.06 }
    }
}

/// Counts of points in `slabs` equal slabs along `dir`.
fn profile(points: &[DVec3], dir: DVec3, slabs: usize) -> Vec<f64> {
    let (lo, hi) =
        points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(dir.dot(*x)), h.max(dir.dot(*x))));
    let mut counts = vec![0.0; slabs];
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    for x in points {
        let k = (((dir.dot(*x) - lo) / span * slabs as f64) as usize).min(slabs - 1);
        counts[k] += 1.0;
    }
    counts
}

/// True when the long-axis profile has a neck.
pub fn has_neck(points: &[DVec3], axes: &Axes, rules: &ShapeRules) -> bool {
    let p = profile(points, axes.directions[0], rules.slabs);
    // Three-slab running mean against lattice noise.
    let n = p.len();
    let s: Vec<f64> = (0..n).map(|k| (p[k.saturating_sub(1)] + p[k] + p[(k + 1).min(n - 1)]) / 3.0).collect();
    let (from, to) = ((n as f64 * 0.2) as usize, (n as f64 * 0.8).ceil() as usize);
    (from..to.min(n)).any(|k| {
        let left = s[..k].iter().copied().fold(0.0, f64::max);
        let right = s[k + 1..].iter().copied().fold(0.0, f64::max);
        s[k] < rules.neck_ratio * left.min(right)
    })
}

/// Offset of the centre of mass from the middle of the extent along the
/// short axis, over the extent.
pub fn short_axis_offset(points: &[DVec3], masses: &[f64], axes: &Axes) -> f64 {
    let n = axes.directions[2];
    let m: f64 = masses.iter().sum();
    let com = points.iter().zip(masses).map(|(x, w)| n.dot(*x) * w).sum::<f64>() / m;
    let (lo, hi) =
        points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(n.dot(*x)), h.max(n.dot(*x))));
    (com - 0.5 * (lo + hi)).abs() / (hi - lo).max(f64::MIN_POSITIVE)
}

/// Classify a remnant from its particles, caliper axes and the collision's
/// outcome regime.
///
/// ```
/// use sped_analysis::{Outcome, ShapeClass, ShapeRules, caliper_axes, classify};
/// use sped_math::DVec3;
/// // A lattice ball: spherical.
/// let mut pts = Vec::new();
/// for i in -5..=5 {
///     for j in -5..=5 {
///         for k in -5..=5 {
///             let p = DVec3::new(i as f64, j as f64, k as f64);
///             if p.length() <= 5.0 {
///                 pts.push(p);
///             }
///         }
///     }
/// }
/// let m = vec![1.0; pts.len()];
/// let axes = caliper_axes(&pts, 1.0);
/// let outcome = Outcome::Erosion;
/// assert_eq!(classify(&pts, &m, &axes, outcome, &ShapeRules::default()), ShapeClass::Spherical);
/// ```
pub fn classify(points: &[DVec3], masses: &[f64], axes: &Axes, outcome: Outcome, rules: &ShapeRules) -> ShapeClass {
    if outcome.is_catastrophic() {
        return ShapeClass::Disrupted;
    }
    if has_neck(points, axes, rules) {
        return ShapeClass::BiLobe;
    }
    if axes.b_over_a() >= rules.round && short_axis_offset(points, masses, axes) > rules.hemisphere_offset {
        return ShapeClass::Hemispherical;
    }
    if axes.c_over_a() >= rules.round {
        ShapeClass::Spherical
    } else if axes.b_over_a() >= rules.round {
        ShapeClass::Flat
    } else {
        ShapeClass::Elongated
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axes::caliper_axes;
    use crate::axes::tests::filled;

    fn class_of(points: &[DVec3]) -> ShapeClass {
        let m = vec![1.0; points.len()];
        let axes = caliper_axes(points, 0.1);
        classify(points, &m, &axes, Outcome::Accretion, &ShapeRules::default())
    }

    fn ellipsoid(a: f64, b: f64, c: f64) -> Vec<DVec3> {
        filled(a.max(b).max(c) + 0.2, 0.1, |p| (p.x / a).powi(2) + (p.y / b).powi(2) + (p.z / c).powi(2) <= 1.0)
    }

    #[test]
    fn each_rule_on_a_body_of_known_shape() {
        assert_eq!(class_of(&ellipsoid(1.0, 1.0, 1.0)), ShapeClass::Spherical);
        assert_eq!(class_of(&ellipsoid(1.5, 1.4, 0.6)), ShapeClass::Flat);
        assert_eq!(class_of(&ellipsoid(2.0, 0.8, 0.7)), ShapeClass::Elongated);
        let two = filled(2.2, 0.1, |p| {
            (p - DVec3::new(-1.0, 0.0, 0.0)).length() <= 1.0 || (p - DVec3::new(1.0, 0.0, 0.0)).length() <= 1.0
        });
        assert_eq!(class_of(&two), ShapeClass::BiLobe);
        let half = filled(1.2, 0.1, |p| p.length() <= 1.0 && p.z >= 0.0);
        assert_eq!(class_of(&half), ShapeClass::Hemispherical);
        // Disrupted by the outcome alone, whatever the shape; a body that
        // survived a hit-and-run keeps its shape class.
        let s = ellipsoid(1.0, 1.0, 1.0);
        let axes = caliper_axes(&s, 0.1);
        let class = |o| classify(&s, &vec![1.0; s.len()], &axes, o, &ShapeRules::default());
        assert_eq!(class(Outcome::Disruption), ShapeClass::Disrupted);
        assert_eq!(class(Outcome::SuperCatastrophic), ShapeClass::Disrupted);
        assert_eq!(class(Outcome::HitAndRun), ShapeClass::Spherical);
        // A capsule (cylinder with round ends) is long without a neck.
        let capsule = filled(2.0, 0.1, |p| {
            let x = (p.x.abs() - 1.2).max(0.0);
            x * x + p.y * p.y + p.z * p.z <= 0.36
        });
        assert_eq!(class_of(&capsule), ShapeClass::Elongated);
    }

    /// The body a grazing hit-and-run leaves: a sphere that lost a cap of a
    /// fifth of its mass to the impactor sheared across one side (the
    /// 45°, 350 m/s collision of two 50 km bodies at 1000 particles each
    /// keeps 0.81 of a body; its remnant's centre of mass sits 0.075 of the
    /// extent off the middle across its short axis, measured). Cut at
    /// `z = 1 − h` with `h²(3 − h)/4 = 1/5` (h = 0.5743), the centre of mass
    /// is 0.091 of the extent off (exact: the cap's moment `π h²(2 − h)²/4`
    /// over the rest), above the rule's 0.06: hemispherical (without the
    /// offset rule it would pass for spherical, c/a = 0.71), while the
    /// same mass lost from both poles leaves a flat body.
    #[test]
    fn a_sphere_sheared_on_one_side_is_hemispherical() {
        let h = 0.5743;
        assert!((h * h * (3.0 - h) / 4.0 - 0.2f64).abs() < 1e-4);
        let cut = filled(1.2, 0.05, |p| p.length() <= 1.0 && p.z <= 1.0 - h);
        let m = vec![1.0; cut.len()];
        let axes = caliper_axes(&cut, 0.05);
        // The short axis is the cut's normal (`filled` turns the lattice
        // off its axes: the normal is where it takes z); the offset is the
        // solid's.
        let normal = filled(1.0, 1.0, |p| p == DVec3::Z)[0];
        assert!(axes.directions[2].dot(normal).abs() > 0.999, "{axes:?}");
        let cap_moment = std::f64::consts::PI * h * h * (2.0 - h).powi(2) / 4.0;
        let rest = 4.0 / 3.0 * std::f64::consts::PI * 0.8;
        let exact = (cap_moment / rest - h / 2.0).abs() / (2.0 - h);
        assert!((exact - 0.0912).abs() < 1e-3, "{exact}");
        let offset = short_axis_offset(&cut, &m, &axes);
        // (The extremes are lattice points, up to a spacing inside the
        // solid's surface, so the middle moves by up to half a spacing:
        // 0.018 of the extent of 28 spacings. Measured 0.102.)
        assert!((offset - exact).abs() < 0.02, "{offset} against {exact}");
        assert_eq!(class_of(&cut), ShapeClass::Hemispherical);
        // The same fifth lost from both poles (a cap of a tenth each,
        // `h²(3 − h)/4 = 1/10`): symmetric about its mid-plane, flat.
        let h2 = 0.3916;
        assert!((h2 * h2 * (3.0 - h2) / 4.0 - 0.1f64).abs() < 1e-4);
        let both = filled(1.2, 0.05, |p| p.length() <= 1.0 && p.z.abs() <= 1.0 - h2);
        let axes = caliper_axes(&both, 0.05);
        assert!(short_axis_offset(&both, &vec![1.0; both.len()], &axes) < 0.01);
        assert_eq!(
            classify(&both, &vec![1.0; both.len()], &axes, Outcome::HitAndRun, &ShapeRules::default()),
            ShapeClass::Flat
        );
    }
}
