//! Integration tests of fracture and friction: the seed's rock stretched
//! to failure, the tensile bar's strain-rate scaling, granular columns and
//! piles, and a short collision. Each tolerance says why.

use crate::common::{block_config, random_block, stretched_rock};
use sped::prelude::*;

#[test]
fn stretched_rock_fractures_reproducibly() {
    // ε̇ = 50 /s: the tension ~ρ c_L ε̇ L/2 ≈ 190 MPa exceeds the weakest
    // flaws' E ε_min ≈ 7 MPa within a few wave crossings.
    let mut sim = stretched_rock(50.0, 3);
    sim.run_steps(300).unwrap();
    let d: Vec<f64> = sim.particles().rheology_state.iter().map(|s| s.damage()).collect();
    assert!(d.iter().all(|d| (0.0..=1.0).contains(d)));
    let damaged = d.iter().filter(|&&d| d > 0.5).count();
    assert!(damaged > d.len() / 10, "only {damaged} of {} particles damaged", d.len());
    // Tension is not carried by fully damaged particles.
    let p = sim.particles();
    for i in 0..p.len() {
        assert!(p.rheology_state[i].active <= p.rheology_state[i].flaws);
    }
    // Same seed, same run; another seed, another run.
    let mut again = stretched_rock(50.0, 3);
    again.run_steps(300).unwrap();
    assert_eq!(sim.state_hash(), again.state_hash());
    let mut other = stretched_rock(50.0, 4);
    other.run_steps(300).unwrap();
    assert_ne!(sim.state_hash(), other.state_hash());
    // Damage is a snapshot field.
    let path = std::env::temp_dir().join(format!("sped-damage-{}.csv", std::process::id()));
    sped::core::snapshot::write_snapshot(
        &path,
        sped::core::snapshot::Format::Csv,
        sim.particles(),
        sim.time(),
        &Default::default(),
    )
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.lines().next().unwrap().contains("damage"), "{}", text.lines().next().unwrap());
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_file(sped::core::snapshot::metadata_path(&path)).unwrap();
}

#[test]
fn scenes_without_fracture_pay_nothing_for_it() {
    let (materials, particles) = random_block(4);
    let hooke = SimulationBuilder::new(D3, CubicSpline, materials, particles).build().unwrap();
    let (_, particles) = random_block(4);
    let solid = Solid::new(HookeElastic::new(22.7e9).unwrap(), Unlimited, NoFracture);
    let eos = LinearElastic::new(2700.0, 26.7e9).unwrap();
    let plain =
        SimulationBuilder::new(D3, CubicSpline, vec![Material::new("b", eos, solid)], particles).build().unwrap();
    assert_eq!(hooke.bytes_per_particle(), plain.bytes_per_particle());
    // The fracture state (24 B) is stored and has its rate: two copies
    // before the first step (the integrator's saved copy, a third, is
    // allocated when the first step saves the state).
    let rock = stretched_rock(1.0, 1);
    let (_, particles) = random_block(6);
    let (materials, _) = random_block(6);
    let same_size =
        SimulationBuilder::new(D3, CubicSpline, materials, particles).config(block_config()).build().unwrap();
    let extra = rock.bytes_per_particle() - same_size.bytes_per_particle();
    assert!((extra - 48.0).abs() < 1e-9, "{extra}");
    assert_eq!(std::mem::size_of::<DamageState>(), 24);
}

#[test]
fn tensile_bar_strength_rises_with_strain_rate_and_is_reproducible() {
    use sped_validation::cases::tensile_bar::{self, BarParams};
    let slow = tensile_bar::run(BarParams::new(1e3)).unwrap();
    let fast = tensile_bar::run(BarParams::new(1e4)).unwrap();
    // Rate dependence: measured 5.93e7 → 8.83e7 Pa (200 particles); the
    // bar breaks (mean damage well above zero) in both.
    assert!(fast.peak_stress > 1.2 * slow.peak_stress, "{slow:?} {fast:?}");
    assert!(slow.mean_damage > 0.3 && fast.mean_damage > 0.3, "{slow:?} {fast:?}");
    // Peak strain above the weakest flaw's: damage needs time to grow.
    assert!(slow.peak_strain > slow.first_flaw_strain);
    assert_eq!(slow.hash, tensile_bar::run(BarParams::new(1e3)).unwrap().hash);
}

#[test]
#[ignore = "known gap of the specified (Benz–Asphaug radius-sum) growth law: local slope 0.08–0.12 below 1e4 /s, 0.5+ above (issue 3)"]
fn tensile_bar_follows_grady_kipp_scaling() {
    use sped_validation::cases::tensile_bar::{self, BarParams};
    let rates = [1e3, 3e3, 1e4, 3e4];
    let r: Vec<_> = rates.iter().map(|&e| tensile_bar::run(BarParams::new(e)).unwrap()).collect();
    // "Follows σ ∝ ε̇^{3/(m+3)}": every local slope within 15 % of 0.25, not
    // just a straight fit through a bending curve (which gives 0.28 here).
    for w in r.windows(2) {
        let slope = (w[1].peak_stress / w[0].peak_stress).ln() / (w[1].strain_rate / w[0].strain_rate).ln();
        assert!(
            (slope - 0.25).abs() < 0.15 * 0.25,
            "slope {slope} between {} and {} /s",
            w[0].strain_rate,
            w[1].strain_rate
        );
    }
}

/// The crack-volume growth law (Grady & Kipp 1980) follows the 3/(m+3)
/// scaling where several flaws grow at once: measured local slopes 0.230
/// (3e2–1e3 /s) and 0.259 (1e3–3e3 /s) for the 200-particle bar, each within
/// 15 % of 0.25 — one decade, bounded below by single-flaw failure (slope
/// 0.17 at 1e2–3e2) and above by the particles' last flaw (0.47 at 3e3–1e4,
/// where the strain passes ε_max). The same seed gives the same bar twice.
#[test]
fn crack_volume_damage_follows_grady_kipp_over_a_decade() {
    use sped_validation::cases::tensile_bar::{self, BarParams, Growth};
    let bar = |rate| tensile_bar::run(BarParams { growth: Growth::CrackVolume, ..BarParams::new(rate) }).unwrap();
    let r: Vec<_> = [3e2, 1e3, 3e3].iter().map(|&e| bar(e)).collect();
    for w in r.windows(2) {
        let slope = (w[1].peak_stress / w[0].peak_stress).ln() / (w[1].strain_rate / w[0].strain_rate).ln();
        assert!((slope - 0.25).abs() < 0.15 * 0.25, "slope {slope} from {} /s", w[0].strain_rate);
    }
    assert!(r.iter().all(|b| b.mean_damage > 0.3), "{r:?}");
    assert_eq!(r[1].hash, bar(1e3).hash);
}

#[test]
fn granular_column_runout_matches_lube_on_both_branches() {
    let _cores = crate::common::all_cores();
    use sped_validation::cases::granular::{self, GranularParams, lube_runout};
    for a in [1.0, 4.0] {
        let r = granular::run(GranularParams::column(a)).unwrap();
        // The bound: within 20 % of Lube et al. (2005) at a = 1 (linear
        // branch) and a = 4 (power branch). Measured at 12 particles across
        // the half-width: 1.10 vs 1.20 and 4.32 vs 4.79 (the runout grows
        // with resolution: 3.42 at 8 across for a = 4).
        let reference = lube_runout(a);
        assert!((r.runout() - reference).abs() < 0.2 * reference, "a = {a}: {} vs {reference}", r.runout());
        assert_eq!(r.detached, 0, "a = {a}");
        assert!(r.kinetic_over_potential < 1e-3, "a = {a}: still moving, {r:?}");
    }
}

#[test]
fn granular_piles_stand_at_the_friction_angle() {
    let _cores = crate::common::all_cores();
    use sped_validation::cases::granular::{self, GranularParams, MU_D};
    // sin φ = μ_d for √J2 ≤ μ_d P in plane strain (derivation in
    // examples/angle_of_repose.rs): φ = 22.46°.
    let phi = MU_D.asin().to_degrees();
    // With the plain gradient: the consistent form (the default for solids)
    // lets the same pile slump to 18.7° at 12 and 16 particles in the height
    // (open, see docs/verification.md); the pile does not spin, and the
    // plain gradient's torque error does not matter here.
    let plain = |angle| GranularParams {
        resolution: 12,
        kernel_correction: KernelCorrection::None,
        ..GranularParams::wedge(angle)
    };
    let steep = granular::run(plain(35.0)).unwrap();
    // The bound: slumps to within 3° of φ (measured 22.8° at this
    // resolution, 20.8° at 16 particles in the height).
    assert!((steep.final_slope_deg - phi).abs() < 3.0, "{steep:?}");
    assert_eq!(steep.detached, 0);
    let gentle = granular::run(plain(15.0)).unwrap();
    // Stays: its slope unchanged to a degree and its kinetic energy below
    // 1e-6 of its potential energy above the floor (measured 6e-10).
    assert!((gentle.final_slope_deg - 15.0).abs() < 1.0, "{gentle:?}");
    assert!(gentle.kinetic_over_potential < 1e-6, "{gentle:?}");
    assert_eq!(gentle.detached, 0);
}

#[test]
fn short_collision_conserves_mass_and_momenta() {
    let _cores = crate::common::all_cores();
    use sped::collision::{self, CollisionParams};
    let mut p = CollisionParams::new(150, 200.0, 30.0);
    // Through contact and 600 s of the impact.
    p.settle_time = 600.0;
    let r = collision::run(&p).unwrap();
    assert!(r.end_time > r.contact_time);
    assert_eq!(r.mass_error, 0.0);
    // Barnes–Hut forces are not exactly antisymmetric (net force ~1e-5 of
    // Σ|ma|, see the gravity tests) and the gravity field is reused for up
    // to 20 evaluations: momentum to 1e-3 of Σ m|v|.
    assert!(r.momentum_error < 1e-3, "{r:?}");
    // Angular momentum against the orbital |L0|: the consistent form's
    // stress exerts no torque where the correction applies in full, so what
    // is left is the tree's torque (measured separately, its integral) and
    // the fallback particles'. Before the consistent form this bound was
    // 5e-2 of Σ m|x||v| at 150 particles per body; now 4.06e-5, all of it
    // the tree's (the rest 8e-16: no particle in the fallback's blend band),
    // energy 8.7e-6 of |E0| measured.
    eprintln!(
        "|ΔL|/|L0| {:.2e}, tree's share {:.2e}, the rest {:.2e}, energy {:.2e}",
        r.orbital_angular_momentum_error, r.tree_angular_momentum_error, r.sph_angular_momentum_error, r.energy_error
    );
    assert!(r.orbital_angular_momentum_error < 1e-3, "{r:?}");
    assert!(r.sph_angular_momentum_error < 1e-12, "{r:?}");
    assert!(r.energy_error < 1e-3, "{r:?}");
    assert!(!r.energy.is_empty() && r.energy[0].time == 0.0, "{:?}", r.energy.first());
}
