//! Integration tests of elastic solids and fluids at CI resolution: the
//! longitudinal wave, the oscillating plate, the rubber rings, the Sod
//! shock tube, conservation, and the kernel-gradient corrections. Each
//! tolerance says why.

use crate::common::{block_config, random_block};
use sped::prelude::*;
use sped_validation::cases::{conservation, elastic_wave, oscillating_plate, rubber_rings};

#[test]
fn elastic_wave_travels_at_longitudinal_speed() {
    let _cores = crate::common::all_cores();
    use elastic_wave::{Sides, WaveParams};
    let r = elastic_wave::run(WaveParams::ci(Sides::Periodic)).unwrap();
    let err = (r.speed - r.reference).abs() / r.reference;
    eprintln!("uniaxial strain: {:.1} m/s vs c_L {:.1} m/s ({:.2} %)", r.speed, r.reference, 100.0 * err);
    // The bound. At this resolution (pulse half-width 8 spacings)
    // the pulse is under-resolved by ~2 %; it converges to 0.8 % at 16.
    assert!(err < 0.03, "front speed {} vs {}", r.speed, r.reference);
    let bar = elastic_wave::run(WaveParams::ci(Sides::Free)).unwrap();
    eprintln!("thin bar: {:.1} m/s vs c_bar {:.1} m/s", bar.speed, bar.reference);
    // Free sides let the bar expand laterally: it must be clearly slower
    // than uniaxial strain (c_bar/c_L = 0.965 in theory).
    assert!(bar.speed < 0.98 * r.speed, "thin bar {} not slower than {}", bar.speed, r.speed);
}

#[test]
fn momentum_and_fluid_angular_momentum_to_round_off() {
    let _cores = crate::common::all_cores();
    use conservation::ConservationParams;
    // A spinning cube with random velocities on top: the angular momentum
    // is measured against the body's own |L|. Pair forces are antisymmetric
    // to the last bit (same operands in the same order for i and j), so only
    // the summation round-off remains: ~1e-16 per step, far below 1e-10.
    // The consistent form's stress exerts no torque where the moment matrix
    // is inverted (all of an intact cube), and the fluid's pressure forces
    // are central, so both keep |L| to round-off too.
    let solid = conservation::run(ConservationParams::new(8, 22.7e9)).unwrap();
    eprintln!("solid, consistent: {solid:?}");
    assert!(solid.momentum_error < 1e-10, "{}", solid.momentum_error);
    assert!(solid.angular_momentum_error < 1e-10, "{}", solid.angular_momentum_error);
    assert!(solid.mass_error == 0.0);
    let fluid = conservation::run(ConservationParams::new(8, 0.0)).unwrap();
    eprintln!("fluid, consistent: {fluid:?}");
    assert!(fluid.momentum_error < 1e-10);
    assert!(fluid.angular_momentum_error < 1e-10, "{}", fluid.angular_momentum_error);
    let fluid_plain = conservation::run(ConservationParams {
        kernel_correction: KernelCorrection::None,
        ..ConservationParams::new(8, 0.0)
    })
    .unwrap();
    eprintln!("fluid, plain: {fluid_plain:?}");
    assert!(fluid_plain.angular_momentum_error < 1e-10, "{}", fluid_plain.angular_momentum_error);
    // Energy: the semi-discrete equations conserve Σ m(½v² + u) exactly
    // (viscous heating included), so what remains is leapfrog's time error.
    // The plain form: 7.8e-5 (solid) and 3.1e-4 (fluid) of KE₀ over 1000
    // steps at Courant 0.3; bound 1e-3. The consistent form raises the
    // frequency of the shortest modes near the faces, which this random,
    // grid-scale velocity field excites: 3.6e-3 (solid) and 8.2e-4 (fluid)
    // at Courant 0.3, 3.8e-4 at 0.15 (half the time, ×1/9.5: faster than
    // second order). So the consistent solid is checked for convergence in
    // dt (≤ 1/4 at half the step) and for the same 1e-3 at Courant 0.15.
    assert!(fluid_plain.energy_error < 1e-3 && fluid.energy_error < 1e-3, "{fluid_plain:?} {fluid:?}");
    let plain = conservation::run(ConservationParams {
        kernel_correction: KernelCorrection::None,
        ..ConservationParams::new(8, 22.7e9)
    })
    .unwrap();
    assert!(plain.energy_error < 1e-3, "{plain:?}");
    let half = conservation::run(ConservationParams { courant: 0.15, ..ConservationParams::new(8, 22.7e9) }).unwrap();
    eprintln!("solid, consistent, Courant 0.15: {half:?}");
    assert!(half.energy_error < 1e-3 && half.energy_error < 0.25 * solid.energy_error, "{half:?} vs {solid:?}");
    assert!(half.angular_momentum_error < 1e-10, "{half:?}");
}

#[test]
fn solid_angular_momentum_drift_shrinks_with_resolution() {
    let _cores = crate::common::all_cores();
    use conservation::ConservationParams;
    // With shear stress and the plain gradient the pair forces are not
    // central; the drift of the body's own |L| is a discretisation error and
    // must fall as the body gets more particles. The consistent form keeps it
    // to round-off at both resolutions.
    let plain = |cells| ConservationParams {
        steps: 300,
        kernel_correction: KernelCorrection::None,
        ..ConservationParams::new(cells, 22.7e9)
    };
    let coarse = conservation::run(plain(6)).unwrap();
    let fine = conservation::run(plain(10)).unwrap();
    eprintln!("plain dL/L: 6³ {:.2e}, 10³ {:.2e}", coarse.angular_momentum_error, fine.angular_momentum_error);
    assert!(fine.angular_momentum_error < 0.5 * coarse.angular_momentum_error);
    for cells in [6, 10] {
        let c = conservation::run(ConservationParams { steps: 300, ..ConservationParams::new(cells, 22.7e9) }).unwrap();
        eprintln!("consistent dL/L: {cells}³ {:.2e}", c.angular_momentum_error);
        assert!(c.angular_momentum_error < 1e-10, "{c:?}");
    }
}

#[test]
fn rubber_rings_bounce_whole_only_with_artificial_stress() {
    let _cores = crate::common::all_cores();
    use rubber_rings::RingParams;
    let with = rubber_rings::run(RingParams::ci(true)).unwrap();
    for r in &with.rings {
        eprintln!("remedy: {r:?}");
        assert!(r.whole(), "ring torn with the remedy: {r:?}");
        assert!(r.reversed(), "ring did not bounce: {r:?}");
    }
    // No remedy: the tensile instability tears the rings, and the same
    // detector must see it (so the check above can fail).
    let without = rubber_rings::run(RingParams::ci(false)).unwrap();
    for r in &without.rings {
        eprintln!("plain: {r:?}");
    }
    assert!(without.rings.iter().any(|r| !r.whole()), "tearing not detected");
    // Energy is conserved to the time-discretisation error.
    assert!(with.energy_error < 1e-4, "{}", with.energy_error);
    // Morris & Monaghan's viscosity switch in place of the constant α = 1:
    // the rings still bounce whole, and keep their energy.
    let switched = rubber_rings::run(RingParams { viscosity_alpha_min: Some(0.1), ..RingParams::ci(true) }).unwrap();
    for r in &switched.rings {
        eprintln!("remedy, viscosity switch: {r:?}");
        assert!(r.whole() && r.reversed(), "with the switch: {r:?}");
    }
    assert!(switched.energy_error < 1e-4, "{}", switched.energy_error);
}

#[test]
fn oscillating_plate_swings_and_conserves_energy() {
    let _cores = crate::common::all_cores();
    let r = oscillating_plate::run(oscillating_plate::PlateParams::ci()).unwrap();
    eprintln!("plate H/5: period {:.4} s vs {:.4} s, amplitude {:.3e} m", r.period, r.reference, r.amplitude);
    // A clean first-mode swing: the tip crosses zero twice within 1.3 T and
    // swings like a harmonic oscillator started with velocity V = V_f c0,
    // amplitude V/ω at its own measured ω (higher modes and the viscous
    // damping move this by a few per cent; 15 % leaves room for them).
    assert!(r.period.is_finite());
    let v_tip = 0.01 * (2e6f64 / (3.0 * (1.0 - 2.0 * 0.3975)) / 1000.0).sqrt();
    let omega = 2.0 * std::f64::consts::PI / r.period;
    assert!((r.amplitude * omega / v_tip - 1.0).abs() < 0.15, "amplitude {} vs {}", r.amplitude, v_tip / omega);
    assert!(r.energy_error < 1e-3, "{}", r.energy_error);
}

/// The quadratic-consistent velocity gradient removes the part of the
/// plate's softness that comes from the surface rows' strain (evaluated at
/// their neighbourhood's centroid by the first-order gradient): at H/5 the
/// period drops from 0.3375 s to 0.3200 s (33 % → 26 % long). 0.97 leaves
/// room for round-off-level changes and fails if the fit changes nothing;
/// the swing stays clean and energy conserved as in the test above.
#[test]
fn quadratic_gradient_stiffens_the_plate() {
    let _cores = crate::common::all_cores();
    use oscillating_plate::PlateParams;
    let first = oscillating_plate::run(PlateParams::ci()).unwrap();
    let quadratic =
        oscillating_plate::run(PlateParams { kernel_correction: KernelCorrection::Quadratic, ..PlateParams::ci() })
            .unwrap();
    eprintln!("plate H/5: first order {:.4} s, quadratic {:.4} s", first.period, quadratic.period);
    assert!(quadratic.period < 0.97 * first.period, "{} vs {}", quadratic.period, first.period);
    assert!(quadratic.period > quadratic.reference, "{} vs {}", quadratic.period, quadratic.reference);
    assert!(quadratic.energy_error < 1e-3, "{}", quadratic.energy_error);
}

/// The target for the plate: period within 5 % of thin-plate theory
/// at dx = H/10. The total-Lagrangian solver for elastic structures meets
/// it: 2.8 % long (H/5 6.3 %, H/7 4.2 %, H/20 1.5 %, converging at order ≈ 1.3 towards
/// ≈ 0.7 % above thin-plate theory, which neglects shear deformation and
/// rotary inertia). The updated-Lagrangian solver is 15 % long here (12.5 %
/// with the quadratic gradient; docs/verification.md). Besides the 5 % of
/// the issue, the error must shrink from H/5 to H/10 and the energy hold
/// to the leapfrog's error (measured 7e-7 of the kinetic energy; 1e-5).
#[test]
fn oscillating_plate_period_within_5_percent() {
    let _cores = crate::common::all_cores();
    use oscillating_plate::PlateParams;
    let fine = oscillating_plate::run(PlateParams::total_lagrangian()).unwrap();
    let coarse = oscillating_plate::run(PlateParams { rows: 5, ..PlateParams::total_lagrangian() }).unwrap();
    let err = |r: &oscillating_plate::PlateResult| (r.period / r.reference - 1.0).abs();
    eprintln!(
        "total-Lagrangian plate: H/5 {:.4} s, H/10 {:.4} s (thin plate {:.4} s)",
        coarse.period, fine.period, fine.reference
    );
    assert!(err(&fine) < 0.05, "period {} vs {}", fine.period, fine.reference);
    assert!(err(&fine) < err(&coarse), "no convergence: {} then {}", coarse.period, fine.period);
    assert!(fine.energy_error < 1e-5, "{}", fine.energy_error);
}

#[test]
fn sod_shock_tube_converges() {
    use sped_validation::cases::sod;
    let r: Vec<_> = [50, 100, 200].iter().map(|&n| sod::run::<CubicSpline, Leapfrog>(n, 5.0, 0.3).unwrap()).collect();
    let x: Vec<f64> = r.iter().map(|r| -(r.particles as f64).ln()).collect();
    let y: Vec<f64> = r.iter().map(|r| r.l1_density.ln()).collect();
    let (order, _) = sped_validation::cases::linear_fit(&x, &y);
    // The L1 error is dominated by the shock and contact, smeared over a few
    // h: at most first order for any SPH scheme; measured 0.74 over these
    // three resolutions (0.68 up to 400). Bound: above 0.55.
    assert!(order > 0.55, "order {order}: {r:?}");
    // Measured 6.34e-3 at 200 particles in the left half.
    assert!(r[2].l1_density < 8e-3, "{r:?}");
}

/// Morris & Monaghan's switch (α between 0.1 and 1, β = 2α) still
/// resolves the Sod tube: its L1 error at 200 particles stays within the
/// bound of the constant α = 1 above (8e-3), beside the constant run's.
#[test]
fn a_viscosity_switch_still_resolves_the_sod_shock() {
    use sped::core::terms::MorrisMonaghan;
    use sped_validation::cases::sod;
    let plain = sod::run::<CubicSpline, Leapfrog>(200, 5.0, 0.3).unwrap();
    let switched = sod::run_with_terms::<CubicSpline, Leapfrog, _>(
        200,
        5.0,
        0.3,
        MorrisMonaghan::new(ArtificialViscosity::default()),
    )
    .unwrap();
    eprintln!("Sod L1 at 200: constant α {:.3e}, switched {:.3e}", plain.l1_density, switched.l1_density);
    assert!(switched.l1_density < 8e-3, "{switched:?} against {plain:?}");
}

/// The quadratic gradient in 3D: a random block stays finite and keeps
/// momentum to round-off (the momentum equation is the symmetric one), and
/// its state differs from the first-order run (the fit is applied).
#[test]
fn quadratic_gradient_conserves_momentum_in_3d() {
    let run = |correction| {
        let (materials, particles) = random_block(5);
        let config = SphConfig { kernel_correction: correction, ..block_config() };
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build().unwrap();
        sim.run_steps(60).unwrap();
        sim
    };
    let q = run(KernelCorrection::Quadratic);
    let (c0, c1) = (q.initial_conserved(), q.conserved());
    // Round-off: 60 steps of sums over ~60 neighbours of 125 particles.
    assert!((c1.momentum - c0.momentum).length() < 1e-12 * c0.momentum_scale, "{c0:?} {c1:?}");
    assert_ne!(q.state_hash(), run(KernelCorrection::VelocityGradient).state_hash());
}

/// The full kernel correction (kept per particle only in scenes that use
/// it) is applied, keeps momentum to round-off (the pair gradient
/// ½(L_i + L_j)·∇W stays antisymmetric) and travels in checkpoints.
#[test]
fn full_kernel_correction_conserves_momentum_and_resumes() {
    let run = |correction, steps| {
        let (materials, particles) = random_block(5);
        let config = SphConfig { kernel_correction: correction, ..block_config() };
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build().unwrap();
        sim.run_steps(steps).unwrap();
        sim
    };
    let full = run(KernelCorrection::Full, 60);
    let c0 = full.initial_conserved();
    let c1 = full.conserved();
    // Round-off: 60 steps of sums over ~60 neighbours of 125 particles.
    assert!((c1.momentum - c0.momentum).length() < 1e-12 * c0.momentum_scale, "{c0:?} {c1:?}");
    assert_ne!(full.state_hash(), run(KernelCorrection::VelocityGradient, 60).state_hash());
    let first = run(KernelCorrection::Full, 25);
    let ck = Checkpoint::from_bytes(&first.checkpoint_bytes(&[])).unwrap();
    let (materials, _) = random_block(5);
    let config = SphConfig { kernel_correction: KernelCorrection::Full, ..block_config() };
    let mut resumed =
        SimulationBuilder::new(D3, CubicSpline, materials, Particles::new()).config(config).resume(&ck).unwrap();
    resumed.run_steps(35).unwrap();
    assert_eq!(resumed.state_digest(), full.state_digest());
}
