//! Rigid rotation stays rigid: a spinning elastic sphere keeps its own
//! angular momentum to round-off with the consistent form (the default for
//! solids), loses it with the plain gradient, and the correction's fallback
//! keeps sparse and degenerate neighbourhoods (isolated particles, pairs,
//! lines, planes) finite and free of amplified strain rates.

use sped::prelude::*;
use sped_validation::cases::spin::{self, SpinParams};

#[test]
fn spinning_elastic_sphere_keeps_its_spin() {
    let _cores = crate::common::all_cores();
    for shear in [0.5, 0.01] {
        // The default for solids (the consistent form): the stress exerts no
        // torque where the moment matrix is inverted, which is every particle
        // of the intact sphere, so over 20 000 steps (6.3 and 7.1 turns)
        // |ΔL|/L stays at round-off: 3.5e-15 and 3.4e-15 measured against
        // the issue's 1e-6. The energy drift is leapfrog's time error on the
        // centrifugal oscillation: 3.3e-6 and 2.9e-6 of KE₀.
        let r = spin::run(SpinParams::new(shear, 20_000)).unwrap();
        eprintln!("μ = {shear} ρc², consistent: {r:?}");
        assert!(r.angular_momentum_error < 1e-6, "{r:?}");
        assert!(r.energy_error < 1e-4, "{r:?}");
        assert!(r.turns > 6.0, "{r:?}");
        // The plain gradient brakes the body within 2000 steps (0.6 of a
        // turn): |ΔL|/L = 1.55 (μ = 0.5) and 0.18 (μ = 0.01) measured. The
        // corrected velocity gradient alone leaves the torque of the
        // centrifugal stress through the plain momentum equation: 4.0e-5 and
        // 5.7e-4.
        let short = |kernel_correction| spin::run(SpinParams { kernel_correction, ..SpinParams::new(shear, 2000) });
        let plain = short(KernelCorrection::None).unwrap();
        let gradient = short(KernelCorrection::VelocityGradient).unwrap();
        eprintln!("μ = {shear} ρc², plain: {plain:?}\nvelocity gradient only: {gradient:?}");
        assert!(plain.angular_momentum_error > 0.1, "{plain:?}");
        assert!(gradient.angular_momentum_error > 1e-5 && gradient.angular_momentum_error < 1e-3, "{gradient:?}");
    }
}

#[test]
fn spinning_elastic_sphere_keeps_its_spin_with_midpoint_rk2() {
    let _cores = crate::common::all_cores();
    // The midpoint corrector's trapezoidal position update makes the step
    // conserve angular momentum for torque-free forces, as leapfrog does.
    let r = spin::run(SpinParams { rk2: true, ..SpinParams::new(0.5, 4000) }).unwrap();
    eprintln!("midpoint RK2: {r:?}");
    assert!(r.angular_momentum_error < 1e-12, "{r:?}");
}

/// A rigidly rotating set of points of the given shape, a few steps: every
/// field stays finite and the stress stays at the scale of `2 μ ω t`, far
/// below what an inverted near-singular moment matrix would give.
fn rotate_points(points: &[DVec3], dx: f64) -> f64 {
    let omega = 0.1;
    let shear = 1.0;
    let mut particles = Particles::new();
    Body::points(points)
        .spacing(dx)
        .density(1.0)
        .add_with::<D3, _>(&mut particles, |q| {
            q.velocity = DVec3::new(-omega * q.position.y, omega * q.position.x, 0.0);
        })
        .unwrap();
    let materials = vec![Material::new(
        "elastic",
        LinearElastic::from_sound_speed(1.0, 1.0).unwrap(),
        HookeElastic::new(shear).unwrap(),
    )];
    let config = SphConfig { kernel_correction: KernelCorrection::VelocityGradient, ..Default::default() };
    let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build().unwrap();
    sim.run_steps(20).unwrap();
    let smax = sim.particles().deviatoric_stress.iter().map(|s| s.norm()).fold(0.0, f64::max);
    smax / (2.0 * shear * omega * sim.time())
}

#[test]
fn correction_falls_back_where_neighbourhoods_cannot_support_it() {
    let dx = 0.1;
    let isolated = vec![DVec3::new(0.3, 0.0, 0.0), DVec3::new(-0.3, 0.2, 0.0), DVec3::new(0.0, -0.5, 0.1)];
    let pairs = vec![
        DVec3::new(0.3, 0.0, 0.0),
        DVec3::new(0.4, 0.0, 0.0),
        DVec3::new(-0.5, 0.5, 0.0),
        DVec3::new(-0.5, 0.6, 0.0),
    ];
    let line: Vec<DVec3> = (0..12).map(|k| DVec3::new(-0.55 + k as f64 * dx, 0.02, 0.0)).collect();
    let plane = scene::lattice::<D2>(DVec3::splat(-0.5), DVec3::splat(0.5), dx, |_| true);
    let plane: Vec<DVec3> = plane.iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect();
    let tilted: Vec<DVec3> = plane.iter().map(|p| DVec3::new(p.x, 0.3 * p.x + 0.01, p.y)).collect();
    for (name, pts) in
        [("isolated", isolated), ("pairs", pairs), ("line", line), ("plane", plane), ("tilted plane", tilted)]
    {
        let ratio = rotate_points(&pts, dx);
        eprintln!("{name}: max |S| / (2 μ ω t) = {ratio:.3}");
        // The plain gradient of a rotation in a degenerate neighbourhood is
        // at most of the order of ω (|M| ≤ ~1): a ratio of order one. A
        // near-singular inverse would multiply it by 1/q, 10⁶ and more.
        assert!(ratio.is_finite() && ratio < 5.0, "{name}: stress {ratio} × 2μωt");
    }
}

#[test]
fn spinning_damaged_sphere_keeps_its_spin_under_friction_and_gravity() {
    let _cores = crate::common::all_cores();
    use spin::DamagedSpinParams;
    // A fully damaged 25 km basalt sphere (the collision's rock: friction
    // μ_d = tan 40°), 195 particles, spinning at half the break-up rate,
    // one rotation. With direct gravity (exact pairwise forces) and the
    // consistent form nothing exerts a torque: |ΔL|/L at round-off. With the
    // collision's tree (θ = 0.4, reuse extrapolated) the tree's torque is
    // the error. The ignored test below runs the issue's five rotations.
    let direct = spin::run_damaged(DamagedSpinParams::new(1.0)).unwrap();
    eprintln!("direct gravity, 1 rotation: {direct:?}");
    assert!(direct.angular_momentum_error < 1e-10, "{direct:?}");
    assert!(direct.energy_error < 1e-4, "{direct:?}");
    // Measured 4.5e-15 and 3.6e-9 of |E0|.
    //
    // With the collision's tree (θ = 0.4, reuse extrapolated) |ΔL|/L was
    // 1.55e-4 after one rotation: the tree's own torque (its force error at
    // 195 particles is 2e-4 and barely falls with θ between 0.5 and 0.25,
    // where the softening bound `d > b + κh` decides which nodes are
    // accepted). The issue's 1e-4 over five rotations holds for the solver
    // and not for this tree: checked here is that the tree's integrated
    // torque is all of the error, the rest being round-off.
    let tree = spin::run_damaged(DamagedSpinParams { direct_gravity: false, ..DamagedSpinParams::new(1.0) }).unwrap();
    eprintln!("tree gravity, 1 rotation: {tree:?}");
    // Measured: the tree's share 1.40e-4 at the end, the rest 1.7e-15.
    assert!(tree.rest < 1e-10, "{tree:?}");
    assert!(tree.gravity_share > 1e-6, "{tree:?}");
    assert!(tree.energy_error < 1e-4, "{tree:?}");
}

#[test]
#[ignore = "five rotations: about 2 minutes per gravity solver"]
fn spinning_damaged_sphere_five_rotations() {
    let _cores = crate::common::all_cores();
    use spin::DamagedSpinParams;
    let r = spin::run_damaged(DamagedSpinParams::new(5.0)).unwrap();
    eprintln!("direct gravity, 5 rotations: {r:?}");
    assert!(r.angular_momentum_error < 1e-4, "{r:?}");
    let t = spin::run_damaged(DamagedSpinParams { direct_gravity: false, ..DamagedSpinParams::new(5.0) }).unwrap();
    eprintln!("tree gravity, 5 rotations: {t:?}");
    assert!(t.rest < 1e-10, "{t:?}");
}

/// Two particles of pressureless gas flying apart from just above the
/// floor, with `h` following the density: while each is in the other's
/// support the continuity equation lowers both densities (by 6 % over the
/// separation), the start of the sparse-debris runaway of
/// docs/collisions.md, whose full feedback needs a third, thinner neighbour.
/// The density floor holds them at the floor, and a particle falling onto
/// the floor does not shrink the step.
#[test]
fn debris_pair_stops_at_the_density_floor() {
    let run = |floor: f64| {
        let (mass, rho) = (2.7e12_f64, 10.3);
        let s = (mass / rho).cbrt();
        let mut particles = Particles::new();
        for (x, v) in [(-0.6 * s, -20.0), (0.6 * s, 20.0)] {
            let mut p = ParticleInit::new(DVec3::new(x, 0.0, 0.0), mass, rho, 1.3 * s, 0);
            p.velocity = DVec3::new(v, 0.0, 0.0);
            particles.push(p);
        }
        let config = SphConfig {
            smoothing: SmoothingMode::FollowDensity { eta: 1.3 },
            density_floor: floor,
            ..Default::default()
        };
        let materials = vec![Material::new("dust", IdealGas::new(5.0 / 3.0, 2700.0).unwrap(), Fluid)];
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build().unwrap();
        // Until well apart (the support is 2.6 s wide).
        sim.run_until(4.0 * s / 40.0).unwrap();
        let rho_min = sim.particles().density.iter().cloned().fold(f64::INFINITY, f64::min);
        (rho_min, sim.step_count())
    };
    let (free, free_steps) = run(0.0);
    let (held, steps) = run(10.0);
    eprintln!("no floor: ρ_min {free} after {free_steps} steps; floor 10: ρ_min {held} after {steps} steps");
    // Without a floor the pair falls below it; with it both sit at the floor
    // exactly (the kick clamps) …
    assert!(free < 9.9, "{free}");
    assert_eq!(held, 10.0);
    // … and the relative-change limit, measured by the distance to the floor,
    // does not crowd steps in front of it.
    assert!(steps <= free_steps, "{steps} steps with the floor, {free_steps} without");
}

/// A zero-shear sphere spinning sheds its surface particles (nothing holds
/// them but the bulk's tension), and the sparse clusters it leaves are
/// where the corrected gradient is ill-conditioned: `‖M⁻¹‖` of a thin
/// neighbourhood makes the corrected operator stiffer than the Courant
/// limit assumes, and from t ≈ 165 the density rate flipped sign from step
/// to step (leapfrog past its stability bound): +0.24 E0 over 2.2 turns at
/// the default Courant factor 0.3 (1 531 particles; the issue's 2 151:
/// +0.47 E0), against 1.6e-7 at Courant 0.1 and 1.5e-6 with the plain
/// gradient. The stiffness cap (docs/physics.md) keeps it to 1.5e-6 with
/// the rotation still exact (6.5e-15): the issue's bound is 1e-4 of E0.
#[test]
fn a_shedding_sphere_keeps_its_energy_at_the_default_courant_factor() {
    let _cores = crate::common::all_cores();
    let r = spin::run_until(SpinParams { dx: 0.1402, ..SpinParams::new(0.0, 0) }, 220.0, 0.3).unwrap();
    eprintln!("shedding sphere: {r:?}");
    assert_eq!(r.particles, 1531);
    assert!(r.energy_error < 1e-4, "{r:?}");
    assert!(r.angular_momentum_error < 1e-12, "{r:?}");
}

/// The issue's own case: 2 151 particles (R/dx = 8), t = 220.
#[test]
#[ignore = "the issue's 2 151 particles: about 12 s"]
fn the_issues_shedding_sphere_keeps_its_energy() {
    let _cores = crate::common::all_cores();
    let r = spin::run_until(SpinParams { dx: 0.125, ..SpinParams::new(0.0, 0) }, 220.0, 0.3).unwrap();
    eprintln!("shedding sphere: {r:?}");
    assert_eq!(r.particles, 2151);
    assert!(r.energy_error < 1e-4, "{r:?}");
}

/// Random sparse clusters of 50 particles in 2D (mean spacing 1, h = 1.3,
/// zero shear, spinning): two of four seeds drifted by 3.2e-3 and 2.3e-3
/// of E0 over t = 100 before the stiffness cap, 7.4e-6 and 1.6e-5 with it
/// (the other two: 2e-5 and 4e-5 before, the same after).
#[test]
fn sparse_clusters_keep_their_energy() {
    let _cores = crate::common::all_cores();
    for seed in [2, 3] {
        let e = spin::sparse_cluster::<D2>(50, 0.0, seed, 100.0, 0.3).unwrap();
        eprintln!("2D cluster, seed {seed}: |ΔE|/E0 = {e:.2e}");
        assert!(e < 1e-4, "seed {seed}: {e}");
    }
}
