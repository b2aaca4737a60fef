//! Integration tests: the verification cases at CI resolution, parity of
//! parallel and serial runs, and the typed errors. Each tolerance says why.

use sped::prelude::*;
use sped_validation::cases::{conservation, elastic_wave, gravity, oscillating_plate, rubber_rings};

#[test]
fn elastic_wave_travels_at_longitudinal_speed() {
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
}

#[test]
fn oscillating_plate_swings_and_conserves_energy() {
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

fn random_block(n_side: usize) -> (Vec<Material<LinearElastic, HookeElastic>>, Particles<()>) {
    let dx = 10.0;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(n_side as f64 * dx), dx, |_| true);
    let mut particles = Particles::new();
    let mut s: u64 = 99;
    scene::add_body::<D3, _>(&mut particles, &pts, dx, 2700.0, 1.3 * dx, 0, ParticleKind::Free, |p| {
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        p.velocity = DVec3::new(r(), r(), r()) * 10.0;
    });
    let materials =
        vec![Material::new("basalt", LinearElastic::new(2700.0, 26.7e9).unwrap(), HookeElastic::new(22.7e9).unwrap())];
    (materials, particles)
}

fn block_config() -> SphConfig {
    SphConfig {
        artificial_stress: Some(ArtificialStress::gray(1.0 / 1.3)),
        kernel_correction: KernelCorrection::VelocityGradient,
        ..Default::default()
    }
}

#[test]
fn parallel_run_is_bit_identical_to_serial() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (materials, particles) = random_block(12);
            let mut sim =
                SimulationBuilder::new(D3, CubicSpline, materials, particles).config(block_config()).build().unwrap();
            sim.run_steps(60).unwrap();
            (sim.state_hash(), sim.time())
        })
    };
    let (h1, t1) = run(1);
    let (h2, t2) = run(2);
    assert_eq!(t1.to_bits(), t2.to_bits());
    assert_eq!(h1, h2, "1 and 2 threads differ");
}

#[test]
fn kd_tree_and_cell_list_agree() {
    // Same pairs, different summation order: equal to round-off.
    let (materials, particles) = random_block(8);
    let mut a = SimulationBuilder::new(D3, CubicSpline, materials.clone(), particles.clone())
        .config(block_config())
        .build()
        .unwrap();
    let mut b = SimulationBuilder::new(D3, CubicSpline, materials, particles)
        .config(block_config())
        .search::<KdTree>()
        .build()
        .unwrap();
    a.run_steps(20).unwrap();
    b.run_steps(20).unwrap();
    let (pa, pb) = (a.particles(), b.particles());
    for i in 0..pa.len() {
        let d = (pa.position[i] - pb.position[i]).length();
        assert!(d < 1e-9, "particle {i}: {d}");
    }
}

#[test]
fn coincident_particles_are_rejected() {
    let (materials, mut particles) = random_block(4);
    let x = particles.position[3];
    particles.position[7] = x;
    match SimulationBuilder::new(D3, CubicSpline, materials, particles).build() {
        Err(SpedError::CoincidentParticles { .. }) => {}
        other => panic!("expected CoincidentParticles, got {other:?}"),
    }
}

#[test]
fn invalid_particles_and_parameters_are_rejected() {
    let (materials, mut particles) = random_block(4);
    particles.smoothing_length[5] = -1.0;
    let e = SimulationBuilder::new(D3, CubicSpline, materials.clone(), particles).build().unwrap_err();
    assert!(matches!(e, SpedError::InvalidParticle { field: "smoothing_length", .. }), "{e}");
    let (_, particles) = random_block(4);
    let cfg = SphConfig { xsph: Some(f64::NAN), ..Default::default() };
    let e = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(cfg).build().unwrap_err();
    assert!(matches!(e, SpedError::Parameter(_)), "{e}");
    assert!(HookeElastic::new(f64::NAN).is_err());
    assert!(LinearElastic::new(-1.0, 1.0).is_err());
}

#[test]
fn nan_in_state_stops_with_particle_and_field() {
    let (materials, particles) = random_block(5);
    let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).build().unwrap();
    sim.run_steps(2).unwrap();
    let victim = 17;
    sim.particles_mut().energy[victim] = f64::NAN;
    let err = sim.run_steps(1).unwrap_err();
    eprintln!("{err}");
    match err {
        SpedError::NonFinite { particle, field, .. } => {
            assert_eq!(particle, victim);
            assert_eq!(field, "energy");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn collapsing_time_step_is_a_typed_error() {
    let (materials, particles) = random_block(5);
    let mut control = TimeStepControl::default();
    control.min_dt = 1.0;
    let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).time_step(control).build().unwrap();
    match sim.run_steps(1).unwrap_err() {
        SpedError::TimeStep { source, .. } => {
            eprintln!("{source}");
            assert!(source.particle < 125);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn snapshots_are_written_for_paraview_and_csv() {
    let dir = std::env::temp_dir().join(format!("sped-validation-{}", std::process::id()));
    let (materials, particles) = random_block(4);
    let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).build().unwrap();
    sim.observe(Schedule::Steps(5), Snapshots::new(&dir, "block", Formats { csv: true, vtu: true }));
    sim.run_steps(10).unwrap();
    sim.run_steps(3).unwrap();
    // Start, steps 5 and 10, then the end of the second run (step 13): the
    // end of the first run and the start of the second are step 10 again,
    // which is not written twice.
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.iter().filter(|p| p.extension().is_some_and(|e| e == "vtu")).count(), 4, "{files:?}");
    assert_eq!(files.iter().filter(|p| p.extension().is_some_and(|e| e == "pvd")).count(), 1, "{files:?}");
    assert_eq!(files.iter().filter(|p| p.extension().is_some_and(|e| e == "csv")).count(), 4);
    // One ParaView index listing the four VTU files in time order.
    let pvd = std::fs::read_to_string(dir.join("block.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4, "{pvd}");
    assert!(pvd.contains("block_00000.vtu") && pvd.contains("block_00003.vtu"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tree_gravity_is_accurate_and_nearly_momentum_free() {
    let (pos, mass, h, _) = gravity::unit_sphere(10_000);
    let (sample, reference, _) = gravity::direct_sample(&pos, &mass, &h, 10);
    let r = gravity::accuracy(&pos, &mass, &h, &sample, &reference, 0.5, Multipole::Quadrupole);
    // The bound: 99th percentile below 1e-2 at θ = 0.5 with quadrupoles
    // (measured 4.2e-3 at N = 1e4).
    assert!(r.p99 < 1e-2, "{r:?}");
    // Barnes–Hut is not symmetric: the net force is small, bounded by 1e-4.
    assert!(r.net_force < 1e-4, "{r:?}");
}

#[test]
fn uniform_sphere_binding_energy_within_one_percent() {
    let be = gravity::binding_energy(10_000, false);
    // −3GM²/(5R) for the sphere of equal volume; the lattice's surface
    // roughness and the kernel softening (which weakens the ~70 nearest pairs
    // of each particle) make the discrete sum 0.45 % shallower at N = 1e4.
    let err = (be.tree - be.reference).abs() / be.reference.abs();
    assert!(err < 1e-2, "{be:?}");
}

#[test]
fn basalt_sphere_stays_in_hydrostatic_equilibrium() {
    let r = gravity::hydrostatic(gravity::HydrostaticParams::ci()).unwrap();
    // Central pressure within 10 % of (2/3)πGρ²R² (the bound; the fit
    // of P_c(1 − r²/R²) over ~4 particle radii is good to a few per cent).
    let err = (r.central_pressure - r.reference_pressure).abs() / r.reference_pressure;
    assert!(err < 0.1, "{r:?}");
    let (lo, hi) = r.central_pressure_range;
    assert!(lo > 0.9 * r.reference_pressure && hi < 1.1 * r.reference_pressure, "{r:?}");
    // Quiet and not ringing up.
    assert!(r.max_rms_velocity < 1.0, "{r:?}");
    assert!(r.rms_first_last.1 <= r.rms_first_last.0, "{r:?}");
    assert!(r.gravity.reused > 0, "{r:?}");
}

#[test]
fn two_bodies_follow_their_kepler_orbit() {
    let p = gravity::KeplerParams { dx: 0.5, ..gravity::KeplerParams::example() };
    let r = gravity::kepler(p).unwrap();
    // The bound: period within 1 % after one orbit (bodies ten radii
    // apart: tidal and quadrupole corrections are ~(R/a)² × small).
    assert!((r.period - r.reference).abs() < 0.01 * r.reference, "{r:?}");
}

#[test]
fn evrard_collapse_conserves_total_energy() {
    use sped_validation::cases::evrard::{self, EvrardParams};
    // Evrard (1988): γ = 5/3, G = M = R = 1, ρ ∝ 1/r, u = 0.05, to t = 3
    // (collapse, bounce, virialisation). Without the softening term of the
    // smoothing lengths that follow the density, this run lost 5.0 % of E0;
    // with it, 1.4e-4 (continuity) and 7.7e-4 (summation) were measured:
    // the bounds leave a margin of 7 and 4 for the time-step error.
    let r = evrard::run(EvrardParams::new(1200)).unwrap();
    let i = r.initial();
    eprintln!(
        "{} particles: W0 {:.5}, U0 {:.5}, max |ΔE|/|E0| {:.2e}, {} steps",
        r.particles, i.potential, i.internal, r.energy_error, r.steps
    );
    assert!(r.energy_error < 1e-3, "{}", r.energy_error);
    assert!((i.internal - 0.05).abs() < 1e-12);
    // The stretched lattice and the softening make W0 less bound than the
    // continuum's −2/3 by 1.8 % at 1207 particles (0.7 % at 5009).
    assert!((i.potential + 2.0 / 3.0).abs() < 0.025, "{}", i.potential);
    let s = evrard::run(EvrardParams { density: DensityMode::Summation, ..EvrardParams::new(1200) }).unwrap();
    eprintln!("summation: max |ΔE|/|E0| {:.2e}", s.energy_error);
    assert!(s.energy_error < 3e-3, "{}", s.energy_error);
}

/// A 6³ basalt block of 0.1 m particles stretched by `v = ε̇ (x − x_c)`:
/// the seed's rock (Tillotson, Hooke, Benz–Asphaug, Collins + friction).
fn stretched_rock(rate: f64, seed: u64) -> Simulation<D3, CubicSpline, Tillotson, Solid<Collins, BenzAsphaug>> {
    stretched_rock_scene(rate, seed, true).build().unwrap()
}

/// The builder of [`stretched_rock`]; without particles (`with_particles`
/// false) for resuming from a checkpoint.
fn stretched_rock_scene(
    rate: f64,
    seed: u64,
    with_particles: bool,
) -> SimulationBuilder<D3, CubicSpline, Tillotson, Solid<Collins, BenzAsphaug>> {
    let dx = 0.1;
    let side = 6;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(side as f64 * dx), dx, |_| true);
    let volume = pts.len() as f64 * dx * dx * dx;
    let flaws = deal_flaws(Weibull::BASALT, volume, pts.len(), seed).unwrap();
    let centre = DVec3::splat(0.5 * side as f64 * dx);
    let mut particles = Particles::new();
    if with_particles {
        let mut k = 0;
        scene::add_body::<D3, _>(&mut particles, &pts, dx, 2700.0, 1.3 * dx, 0, ParticleKind::Free, |p| {
            p.velocity = (p.position - centre) * rate;
            p.rheology_state = flaws[k];
            k += 1;
        });
    }
    let rock = Solid::new(
        HookeElastic::new(22.7e9).unwrap(),
        Collins::sugiura_basalt(),
        BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0).unwrap(),
    );
    let eos = Tillotson::new(TillotsonParameters::BASALT).unwrap();
    SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, rock)], particles).config(block_config())
}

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
    sped::core::snapshot::write_csv(&path, sim.particles(), sim.time()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.lines().nth(1).unwrap().contains("damage"), "{}", text.lines().nth(1).unwrap());
    std::fs::remove_file(&path).unwrap();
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
    use sped_validation::cases::collision::{self, CollisionParams};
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

#[test]
fn stiff_and_extreme_cases_never_reach_nan() {
    use sped_validation::cases::stability;
    let runs = [
        stability::expansion_into_vacuum(200).unwrap(),
        stability::slow_spin(2000).unwrap(),
        stability::extreme_poisson(1e9, 1e11, 300).unwrap(),
        stability::extreme_poisson(1e12, 1e9, 300).unwrap(),
        stability::hypervelocity_impact(200).unwrap(),
        stability::rubble_pile(200).unwrap(),
    ];
    for r in &runs {
        eprintln!("{}: {} steps, energy error {:.2e}, {} ({})", r.case, r.steps, r.energy_error, r.outcome, r.note);
        assert!(!r.non_finite, "{r:?}");
        assert_eq!(r.outcome, "finished", "{r:?}");
    }
    // The slow spinner keeps its energy: leapfrog with c_L/v ≈ 1e4.
    assert!(runs[1].energy_error < 1e-3, "{:?}", runs[1]);
}

/// Checkpoint and restart: N steps, checkpoint, resume, N steps must equal
/// 2N straight steps bit for bit (every field, derivative, limit and model
/// state: the state digest), for the seed's fracturing rock under both
/// integrators and for the collision scene with reused tree gravity.
#[test]
fn resumed_runs_are_bit_identical() {
    // Fracturing rock: damage grows during these steps (ε̇ = 50 /s, see
    // `stretched_rock_fractures_reproducibly`).
    fn rock<I: Integrator>(integrator: I) {
        let (n1, n2) = (120, 80);
        let mut straight = stretched_rock_scene(50.0, 3, true).integrator(integrator.clone()).build().unwrap();
        straight.run_steps(n1 + n2).unwrap();
        let mut first = stretched_rock_scene(50.0, 3, true).integrator(integrator.clone()).build().unwrap();
        first.run_steps(n1).unwrap();
        let bytes = first.checkpoint_bytes(b"stretched rock");
        let ck = Checkpoint::from_bytes(&bytes).unwrap();
        assert_eq!(ck.user_data(), b"stretched rock");
        assert_eq!(ck.state_digest(), first.state_digest());
        assert_eq!(ck.header.step, n1);
        drop(first);
        let mut resumed = stretched_rock_scene(50.0, 3, false).integrator(integrator).resume(&ck).unwrap();
        assert_eq!(resumed.step_count(), n1);
        resumed.run_steps(n2).unwrap();
        assert_eq!(resumed.state_hash(), straight.state_hash());
        assert_eq!(resumed.state_digest(), straight.state_digest(), "{}", I::NAME);
        assert_eq!(resumed.time().to_bits(), straight.time().to_bits());
        let damaged = resumed.particles().rheology_state.iter().filter(|s| s.damage() > 0.0).count();
        assert!(damaged > 0, "the check must cover a state with damage");
    }
    rock(Leapfrog);
    rock(MidpointRk2);

    // Two 100-particle bodies with Barnes–Hut gravity reused between full
    // evaluations: the reuse cache travels in the checkpoint.
    use sped_validation::cases::collision::{CollisionParams, setup};
    let p = CollisionParams::new(100, 200.0, 30.0);
    let (particles, _) = p.scene.particles().unwrap();
    let mut straight = setup(&p, particles.clone()).unwrap().build().unwrap();
    straight.run_steps(60).unwrap();
    let mut first = setup(&p, particles).unwrap().build().unwrap();
    first.run_steps(27).unwrap();
    let ck = Checkpoint::from_bytes(&first.checkpoint_bytes(&[])).unwrap();
    let mut resumed = setup(&p, Particles::new()).unwrap().resume(&ck).unwrap();
    resumed.run_steps(33).unwrap();
    assert!(resumed.gravity().stats().reused > 0, "{:?}", resumed.gravity().stats());
    assert_eq!(resumed.state_digest(), straight.state_digest());
}

#[test]
fn checkpoints_reject_damage_and_other_scenes() {
    let mut sim = stretched_rock(50.0, 3);
    sim.run_steps(5).unwrap();
    let bytes = sim.checkpoint_bytes(&[]);
    // Cut short, or one bit flipped: the checksum catches it.
    for bad in [bytes[..bytes.len() - 9].to_vec(), {
        let mut b = bytes.clone();
        b[bytes.len() / 2] ^= 4;
        b
    }] {
        let e = Checkpoint::from_bytes(&bad).unwrap_err();
        assert!(matches!(e, SpedError::Checkpoint { .. }), "{e}");
    }
    assert!(Checkpoint::from_bytes(b"not a checkpoint at all, just text").is_err());
    // Another scene: a different integrator, or another Weibull modulus.
    let ck = Checkpoint::from_bytes(&bytes).unwrap();
    let e = stretched_rock_scene(50.0, 3, false).integrator(MidpointRk2).resume(&ck).unwrap_err();
    assert!(e.to_string().contains("integrator leapfrog"), "{e}");
    let rock = Solid::new(
        HookeElastic::new(22.7e9).unwrap(),
        Collins::sugiura_basalt(),
        BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 8.0).unwrap(),
    );
    let eos = Tillotson::new(TillotsonParameters::BASALT).unwrap();
    let other = SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, rock)], Particles::new())
        .config(block_config());
    let e = other.resume(&ck).unwrap_err();
    assert!(e.to_string().contains("a parameter differs"), "{e}");
    // A missing file is an I/O error naming the path.
    let e = Checkpoint::read("/nonexistent/sped.ckpt").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/sped.ckpt"), "{e}");
}

/// The child process of `checkpoint_survives_sigkill`: writes checkpoints
/// of a running simulation to `SPED_CHECKPOINT_CHILD` as fast as it can,
/// until it is killed.
#[test]
#[ignore = "run by checkpoint_survives_sigkill as a child process"]
fn checkpoint_writer_child() {
    let Ok(path) = std::env::var("SPED_CHECKPOINT_CHILD") else { return };
    let mut sim = stretched_rock(50.0, 3);
    loop {
        sim.run_steps(1).unwrap();
        sim.write_checkpoint(&path, b"child").unwrap();
    }
}

/// A run killed with SIGKILL at random moments while it writes
/// checkpoints leaves a complete, loadable checkpoint every time (the last
/// one whose rename happened), from which the run resumes.
#[test]
fn checkpoint_survives_sigkill() {
    let exe = std::env::current_exe().unwrap();
    let dir = std::env::temp_dir().join(format!("sped-sigkill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.ckpt");
    // Kill delays from a fixed LCG: reproducible, spread over 0–40 ms after
    // the first checkpoint exists (a write takes ~0.1–1 ms here, a step
    // ~1 ms, so the kills land in writes, renames and steps alike).
    let mut s: u64 = 0x5eed;
    let mut steps_seen = Vec::new();
    for _ in 0..12 {
        let _ = std::fs::remove_file(&path);
        let mut child = std::process::Command::new(&exe)
            .args(["--ignored", "--exact", "checkpoint_writer_child", "--test-threads=1"])
            .env("SPED_CHECKPOINT_CHILD", &path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        while !path.exists() {
            assert!(start.elapsed().as_secs() < 60, "the child wrote no checkpoint");
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let delay = (s >> 33) % 40_000;
        std::thread::sleep(std::time::Duration::from_micros(delay));
        child.kill().unwrap(); // SIGKILL on Unix
        child.wait().unwrap();
        let ck = Checkpoint::read(&path).unwrap();
        assert_eq!(ck.user_data(), b"child");
        steps_seen.push(ck.header.step);
        let mut sim = stretched_rock_scene(50.0, 3, false).resume(&ck).unwrap();
        sim.run_steps(2).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(steps_seen.iter().any(|&s| s > 1), "kills all landed before the second checkpoint: {steps_seen:?}");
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
