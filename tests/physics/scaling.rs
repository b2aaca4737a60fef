//! Whole outcomes against the literature's laws: the scaling-law
//! verification of docs/verification.md ("Disruption against the gravity
//! regime's scaling law"), repeated.

use sped::analysis::scaling::{
    C_STAR_STRENGTHLESS, catastrophic_threshold, equal_mass_speed, largest_remnant_fraction, specific_energy,
};
use sped::collision::{self, COLLISION_VISCOSITY, CollisionParams, Integrity};
use sped::core::terms::MorrisMonaghan;

/// Strengthless equal-mass head-on collisions of two 50 km basalt bodies,
/// 1 000 particles per body, at `Q_R/Q*_RD` = 0.5 and 1 of the
/// strengthless law (`c* = 5`, Leinhardt & Stewart 2012): the largest
/// remnant within ±0.1 of the total mass of the law's
/// `1 − Q_R/(2 Q*_RD)`, the goal. Measured with the collision's
/// viscosity (α = 1, β = 2): 0.994 and 0.944 against 0.750 and 0.500, so
/// it fails until the viscosity stops taking the impact's energy (with
/// Morris & Monaghan's switch, `α_min` = 0.1: 0.844 and 0.390, the second
/// 0.110 below).
#[test]
#[ignore = "known gap (issue 39): the viscosity keeps the mass the law disperses; two collisions of 2 × 1 000 particles, about 5 minutes"]
fn strengthless_disruption_follows_the_gravity_regimes_law() {
    let _cores = crate::common::all_cores();
    let base = CollisionParams::new(1000, 100.0, 0.0);
    let strengthless = |p: &mut CollisionParams| {
        p.scene.target = p.scene.target.with_integrity(Integrity::Strengthless);
        p.scene.impactor = p.scene.impactor.with_integrity(Integrity::Strengthless);
    };
    let mut scene = base.clone();
    strengthless(&mut scene);
    let (particles, _) = scene.scene.particles().unwrap();
    let m1: f64 = (0..particles.len()).filter(|&i| particles.material[i] == 0).map(|i| particles.mass[i]).sum();
    let m_tot: f64 = particles.mass.iter().sum();
    let g = scene.scene.gravitational_constant;
    let mut misses = Vec::new();
    for ratio in [0.5, 1.0] {
        let v = (equal_mass_speed(ratio, C_STAR_STRENGTHLESS, g, m_tot) * 10.0).round() / 10.0;
        let mut p = CollisionParams::new(1000, v, 0.0);
        strengthless(&mut p);
        let r = collision::run(&p).unwrap();
        let m_lr = r.mass_fraction * m1 / m_tot;
        let q = specific_energy(m1, m_tot - m1, v) / catastrophic_threshold(C_STAR_STRENGTHLESS, g, m_tot);
        let law = largest_remnant_fraction(q);
        eprintln!("{v} m/s: Q_R/Q*_RD {q:.3}, M_lr/M_tot {m_lr:.3} against the law's {law:.3}");
        if (m_lr - law).abs() > 0.1 {
            misses.push((v, m_lr, law));
        }
    }
    assert!(misses.is_empty(), "more than 0.1 from the law (v, M_lr/M_tot, law): {misses:?}");
}

/// Friction raises the catastrophic threshold (Jutzi 2015): head-on at
/// 158.9 and 224.7 m/s (`Q_R/Q*_RD` = 0.5 and 1 of the strengthless law),
/// 1 000 particles per body, with Morris & Monaghan's switch (`α_min` =
/// 0.1, where the strengthless bodies lose mass), the collision's own rock
/// (intact, with its flaws and the damaged rock's friction) keeps more of
/// the total mass than strengthless rock. Measured: 1.000 against 0.844
/// and 0.964 against 0.390 of the total; the margin asserted, 0.05 of the
/// total mass (0.1 of the target's), is five times the settle rule's
/// tolerance on M_lr (10 particles of 1 000, docs/collisions.md), and the
/// strengthless bodies must have lost at least 1 % of the total mass.
#[test]
#[ignore = "four collisions of 2 × 1 000 particles, about 10 minutes"]
fn the_rocks_friction_keeps_more_mass_than_strengthless_rock() {
    let _cores = crate::common::all_cores();
    for v in [158.9, 224.7] {
        let run = |integrity| {
            let mut p = CollisionParams::new(1000, v, 0.0);
            p.scene.target = p.scene.target.with_integrity(integrity);
            p.scene.impactor = p.scene.impactor.with_integrity(integrity);
            p.viscosity = MorrisMonaghan::new(COLLISION_VISCOSITY);
            p.progress = false;
            collision::run(&p).unwrap().mass_fraction
        };
        // Over the target's mass (the same for both rocks: the same lattice).
        let (strengthless, rock) = (run(Integrity::Strengthless), run(Integrity::Intact));
        eprintln!("{v} m/s: M_lr/M_target strengthless {strengthless:.3}, the collision's rock {rock:.3}");
        assert!(strengthless < 1.98, "{v} m/s: the strengthless bodies lost nothing ({strengthless})");
        assert!(rock > strengthless + 0.1, "{v} m/s: {rock} against strengthless {strengthless}");
    }
}
