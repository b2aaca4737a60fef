//! The gravity regime's disruption law of Leinhardt & Stewart (2012, ApJ
//! 745, 79): the largest remnant of a collision from its specific energy.
//!
//! - `Q_R = ½ μ v² / M_tot` (their eq. 1), `μ` the reduced mass: for equal
//!   bodies `v²/8`.
//! - The catastrophic threshold of equal bodies, head-on,
//!   `Q*_RD = c* (4/5) π ρ₁ G R_C²` (eq. 28), `ρ₁ = 1 000 kg/m³` and `R_C`
//!   the radius of the combined mass at that density, `c*` the
//!   dimensionless energy of the material: 1.9 ± 0.3 for small bodies with
//!   strength (the fit to Benz & Asphaug's and their own strong bodies),
//!   5 ± 2 for strengthless hydrodynamic bodies (eq. 28 and Table 3).
//! - `M_lr / M_tot = 1 − Q_R/(2 Q*_RD)` up to about `1.8 Q*_RD` (their
//!   universal law, eq. 5), then the super-catastrophic power law
//!   `(0.1/1.8^{−1.5}) (Q_R/Q*_RD)^{−1.5}` (eq. 44), which meets it there.

use std::f64::consts::PI;

/// Leinhardt & Stewart's reference density `ρ₁` (kg/m³).
pub const RHO_1: f64 = 1000.0;

/// `c*` for small bodies with strength (Leinhardt & Stewart 2012: 1.9 ± 0.3).
pub const C_STAR_STRONG: f64 = 1.9;

/// `c*` for strengthless (hydrodynamic) bodies (5 ± 2).
pub const C_STAR_STRENGTHLESS: f64 = 5.0;

/// The specific impact energy `Q_R = ½ μ v²/M_tot` (J/kg) of bodies of
/// masses `m1`, `m2` meeting at `v`.
pub fn specific_energy(m1: f64, m2: f64, v: f64) -> f64 {
    let mu = m1 * m2 / (m1 + m2);
    0.5 * mu * v * v / (m1 + m2)
}

/// `R_C`: the radius of `total_mass` at `ρ₁` (m).
pub fn combined_radius(total_mass: f64) -> f64 {
    (3.0 * total_mass / (4.0 * PI * RHO_1)).cbrt()
}

/// The catastrophic threshold of equal bodies, head-on,
/// `Q*_RD = c* (4/5) π ρ₁ G R_C²` (J/kg).
pub fn catastrophic_threshold(c_star: f64, g: f64, total_mass: f64) -> f64 {
    let rc = combined_radius(total_mass);
    c_star * 0.8 * PI * RHO_1 * g * rc * rc
}

/// `μ̄`, the velocity exponent of the coupling parameter (Leinhardt &
/// Stewart 2012: 0.36 ± 0.01, after Housen & Holsapple).
pub const MU_BAR: f64 = 0.36;

/// The catastrophic threshold of bodies of mass ratio `gamma = M_p/M_t`
/// (≤ 1), head-on, from the equal bodies' `q_equal` of the same total mass:
/// `Q*'_RD = Q*_RD,γ=1 ((1 + γ)²/(4γ))^{2/(3μ̄) − 1}` (their eq. 23). An
/// oblique impact's interacting mass (their eqs. 11–16) is not included.
pub fn unequal_mass_threshold(q_equal: f64, gamma: f64) -> f64 {
    q_equal * ((1.0 + gamma).powi(2) / (4.0 * gamma)).powf(2.0 / (3.0 * MU_BAR) - 1.0)
}

/// The mutual escape speed of two bodies in contact, `sqrt(2 G (M1 + M2)/(R1 + R2))` (m/s).
pub fn mutual_escape_speed(g: f64, (m1, r1): (f64, f64), (m2, r2): (f64, f64)) -> f64 {
    (2.0 * g * (m1 + m2) / (r1 + r2)).sqrt()
}

/// The largest remnant over the total mass at `Q_R / Q*_RD = ratio`: the
/// universal law `1 − ratio/2` up to 1.8, the super-catastrophic power law
/// beyond.
pub fn largest_remnant_fraction(ratio: f64) -> f64 {
    if ratio < 1.8 { 1.0 - 0.5 * ratio } else { 0.1 / 1.8f64.powf(-1.5) * ratio.powf(-1.5) }
}

/// The impact speed of equal bodies of `total_mass` at `Q_R = ratio · Q*_RD`
/// (`v = sqrt(8 Q_R)`).
pub fn equal_mass_speed(ratio: f64, c_star: f64, g: f64, total_mass: f64) -> f64 {
    (8.0 * ratio * catastrophic_threshold(c_star, g, total_mass)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 6.674e-11;

    /// Equal 50 km basalt bodies escape each other at 61.4 m/s (the
    /// reference sheet); equal masses keep the equal threshold; an eighth
    /// of the mass raises it by ((9/8)²/(1/2))^{2/1.08 − 1} =
    /// exp(0.851852 · ln 2.53125) = exp(0.791126) = 2.20588 (by hand), and
    /// the factor grows as the impactor shrinks.
    #[test]
    fn escape_speed_and_the_mass_ratios_threshold() {
        let m = 2700.0 * 4.0 / 3.0 * PI * 50e3f64.powi(3);
        let v = mutual_escape_speed(G, (m, 50e3), (m, 50e3));
        assert!((v - 61.4).abs() < 0.05, "{v}");
        assert_eq!(unequal_mass_threshold(1.0, 1.0), 1.0);
        assert!((unequal_mass_threshold(1.0, 0.125) - 2.20588).abs() < 1e-5);
        assert!(unequal_mass_threshold(1.0, 0.01) > unequal_mass_threshold(1.0, 0.1));
    }

    #[test]
    fn two_basalt_bodies_of_50_km() {
        // Two 50 km bodies of 2 700 kg/m³: R_C = 50 km (2 · 2.7)^{1/3} =
        // 87.72 km, Q*_RD = 2.452e3 J/kg (c* = 1.9) and 6.454e3 J/kg
        // (c* = 5), worked by hand from eq. 28 (G = 6.674e-11).
        let m = 2700.0 * 4.0 / 3.0 * PI * 50e3f64.powi(3);
        let rc = combined_radius(2.0 * m);
        assert!((rc / (50e3 * 5.4f64.cbrt()) - 1.0).abs() < 1e-12);
        assert!((rc / 87.72e3 - 1.0).abs() < 1e-4, "{rc}");
        let strong = catastrophic_threshold(C_STAR_STRONG, G, 2.0 * m);
        let weak = catastrophic_threshold(C_STAR_STRENGTHLESS, G, 2.0 * m);
        assert!((strong / 2.452e3 - 1.0).abs() < 1e-3, "{strong}");
        assert!((weak / 6.454e3 - 1.0).abs() < 1e-3, "{weak}");
        // Equal masses: Q_R = v²/8; 150 m/s is 2 813 J/kg.
        assert!((specific_energy(m, m, 150.0) - 150.0f64.powi(2) / 8.0).abs() < 1e-9);
        let v = equal_mass_speed(1.0, C_STAR_STRONG, G, 2.0 * m);
        assert!((specific_energy(m, m, v) / strong - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_law_halves_the_mass_at_the_threshold_and_is_continuous() {
        assert_eq!(largest_remnant_fraction(0.0), 1.0);
        assert_eq!(largest_remnant_fraction(1.0), 0.5);
        // The two branches meet at 1.8 (0.1 there), to rounding.
        let (below, above) = (largest_remnant_fraction(1.8 - 1e-12), largest_remnant_fraction(1.8));
        assert!((below - 0.1).abs() < 1e-9 && (above - 0.1).abs() < 1e-12, "{below} {above}");
        assert!(largest_remnant_fraction(4.0) < 0.05);
    }
}
