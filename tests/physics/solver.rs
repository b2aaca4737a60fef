//! Integration tests of the solver itself: parallel runs equal serial ones
//! bit for bit, both neighbour searches agree, bad input and non-finite
//! states are typed errors, snapshots, stiff and extreme cases, and
//! checkpoints (bit-identical resume, damaged or foreign checkpoints
//! rejected, a run killed while writing).

use crate::common::{block_config, random_block, stretched_rock, stretched_rock_scene};
use sped::prelude::*;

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
fn metering_the_viscosity_changes_nothing_and_reports_its_heating() {
    use sped::core::terms::Metered;
    // A block with random velocities of a few m/s: approaching pairs that
    // the viscosity brakes; the same state under three terms.
    type Block<T> = Simulation<Models<D3, CubicSpline, LinearElastic, HookeElastic, NoGravity, Leapfrog, CellList, T>>;
    fn block<T: PairTerm>(terms: T) -> Block<T> {
        let (materials, particles) = random_block(6);
        SimulationBuilder::new(D3, CubicSpline, materials, particles)
            .config(block_config())
            .terms(terms)
            .build()
            .unwrap()
    }
    let visc = ArtificialViscosity::default();
    let (mut plain, mut metered, mut none) = (block(visc), block(Metered(visc)), block(()));
    metered.evaluate().unwrap();
    none.evaluate().unwrap();
    // The heating reported is the kinetic energy the viscous forces take,
    // `−Σ m_i v_i · a_i^visc` (the pair forces are antisymmetric, so each
    // pair's work on the two velocities is its heat): the same sum taken
    // two ways. `a^visc` is the difference of two evaluations whose
    // accelerations the stress divergence dominates, so its round-off is
    // about 1e-16 of `|a|`, not of `|a^visc|`: 1e-9 of the sum's scale
    // leaves room for `|a|/|a^visc|` up to 1e6 (a sign error or a missing
    // half is a relative error of order one).
    let p = metered.particles();
    let (mut work, mut scale) = (0.0, 0.0);
    for i in 0..p.len() {
        let w = p.mass[i] * p.velocity[i].dot(metered.accelerations()[i] - none.accelerations()[i]);
        work += w;
        scale += w.abs();
    }
    let power = metered.dissipation_power();
    assert!(power > 0.0, "approaching pairs heat: {power}");
    assert!((power + work).abs() < 1e-9 * scale, "reported {power:e} W, removed {:e} W (scale {scale:e})", -work);
    // Metering changes no bit of the run, and an unmetered scene reports
    // nothing.
    plain.run_steps(20).unwrap();
    metered.run_steps(20).unwrap();
    assert_eq!(plain.state_hash(), metered.state_hash());
    assert!(metered.dissipated_energy() > 0.0);
    assert_eq!((plain.dissipated_energy(), plain.dissipation_power()), (0.0, 0.0));
}

#[test]
fn a_constant_switch_is_the_plain_viscosity_bit_for_bit() {
    use sped::core::terms::{Metered, MorrisMonaghan};
    // Morris & Monaghan's switch with α_min = α_max = 1 holds every α at
    // exactly 1 (its rate is 0), so each pair force is the plain
    // viscosity's times 1.0: the same bits (the collision's default).
    type Block<T> = Simulation<Models<D3, CubicSpline, LinearElastic, HookeElastic, NoGravity, Leapfrog, CellList, T>>;
    fn block<T: PairTerm>(terms: T) -> Block<T> {
        let (materials, particles) = random_block(6);
        SimulationBuilder::new(D3, CubicSpline, materials, particles)
            .config(block_config())
            .terms(terms)
            .build()
            .unwrap()
    }
    let visc = ArtificialViscosity { alpha: 0.7, beta: 1.3, ..Default::default() };
    let (mut plain, mut constant) = (block(Metered(visc)), block(Metered(MorrisMonaghan::constant(visc))));
    plain.run_steps(20).unwrap();
    constant.run_steps(20).unwrap();
    let bits = |s: &[DVec3]| s.iter().flat_map(|v| v.to_array().map(f64::to_bits)).collect::<Vec<_>>();
    let (a, b) = (plain.particles(), constant.particles());
    assert_eq!(bits(&a.position), bits(&b.position));
    assert_eq!(bits(&a.velocity), bits(&b.velocity));
    assert_eq!(
        a.energy.iter().map(|e| e.to_bits()).collect::<Vec<_>>(),
        b.energy.iter().map(|e| e.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(plain.dissipated_energy().to_bits(), constant.dissipated_energy().to_bits());
    assert!(constant.term_state().iter().all(|s| s.0.0 == 1.0));
    // With the switch free, α leaves 1 (the block's random motions are
    // subsonic: α decays towards α_min where nothing converges fast).
    let mut switched = block(Metered(MorrisMonaghan::new(ArtificialViscosity::default())));
    switched.run_steps(20).unwrap();
    let alphas: Vec<f64> = switched.term_state().iter().map(|s| s.0.0).collect();
    assert!(alphas.iter().all(|&a| (0.1..=1.0).contains(&a)), "{alphas:?}");
    assert!(alphas.iter().any(|&a| a > 0.1), "converging pairs raise α: {alphas:?}");
}

#[test]
fn the_deviatoric_stress_work_is_the_elastic_energy_it_stores() {
    // Hooke's law without yielding, from zero stress: the deviatoric
    // stress's work `∫ Σ m S : ∇v / ρ dt` is the shear energy it holds,
    // `Σ m S : S / (4 μ ρ)` (dS/dt = 2μ ε̇' plus a rotation that keeps
    // S : S), up to the density's change inside `m/ρ` (below 1.2e-3 here)
    // and the integrator's error, which halves with the step: a wrong
    // factor in the work's rate would stay as the step shrinks.
    let mismatch = |courant: f64| {
        let (materials, particles) = random_block(6);
        let mut control = TimeStepControl::default();
        control.courant = courant;
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles)
            .config(block_config())
            .time_step(control)
            .build()
            .unwrap();
        sim.run_until(0.02).unwrap();
        let mu = 22.7e9;
        let p = sim.particles();
        let stored: f64 = (0..p.len())
            .map(|i| p.mass[i] * p.deviatoric_stress[i].double_dot(&p.deviatoric_stress[i]) / (4.0 * mu * p.density[i]))
            .sum();
        assert!(stored > 0.0);
        (sim.deviatoric_work() / stored - 1.0).abs()
    };
    let (coarse, fine) = (mismatch(0.3), mismatch(0.15));
    eprintln!("deviatoric work against stored shear energy: {coarse:e} (Courant 0.3), {fine:e} (0.15)");
    assert!(coarse < 2e-2 && fine < 0.6 * coarse, "{coarse:e} → {fine:e}");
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

/// The Verlet skin is shared by a pair's two displacements: the lists are
/// rebuilt once the two largest displacements (of two particles) add up to
/// the skin. A particle flying past a block at 500 m/s (the debris of a
/// collision) gains and loses neighbours while the block barely moves:
/// the run is bit for bit the run that rebuilds its lists every step (no
/// pair is ever missed), and it rebuilds about once per skin of the fast
/// particle's travel, half as often as the rule on twice the largest
/// displacement did.
#[test]
fn the_skin_is_used_by_a_pairs_two_displacements_together() {
    let build = |skin: f64| {
        let (materials, mut particles) = random_block(8);
        let n = particles.len();
        let (mut hi, mut lo) = (DVec3::splat(f64::NEG_INFINITY), DVec3::splat(f64::INFINITY));
        for x in &particles.position {
            (hi, lo) = (hi.max(*x), lo.min(*x));
        }
        let h = particles.smoothing_length[0];
        // 12 m off the block's last layer in x (inside the 2h = 26 m
        // support), starting well outside the lists' reach in y.
        let start = DVec3::new(hi.x + 12.0, lo.y - 2.0 * h - 0.2 * h - 2.0, 0.5 * (lo.z + hi.z));
        let mut fast = ParticleInit::new(start, particles.mass[0], 2700.0, h, 0);
        fast.velocity = DVec3::new(0.0, 500.0, 0.0);
        particles.push(fast);
        assert_eq!(particles.len(), n + 1);
        let config = SphConfig { neighbour_skin: skin, ..block_config() };
        SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build().unwrap()
    };
    let steps = 400;
    let mut every = build(0.0);
    let mut skin = build(0.2);
    every.run_steps(steps).unwrap();
    // The fast particle (the build sorts the particles): its path, step by step.
    let p = skin.particles();
    let k = (0..p.len()).max_by(|&a, &b| p.velocity[a].length().total_cmp(&p.velocity[b].length())).unwrap();
    let (mut path, mut closest) = (0.0, f64::INFINITY);
    for _ in 0..steps {
        let before = skin.particles().position[k];
        skin.run_steps(1).unwrap();
        let p = skin.particles();
        path += (p.position[k] - before).length();
        let others = (0..p.len()).filter(|&j| j != k);
        closest = others.map(|j| (p.position[j] - p.position[k]).length()).fold(closest, f64::min);
    }
    assert_eq!(every.neighbour_rebuilds(), steps + 1, "a zero skin rebuilds every evaluation");
    assert_eq!(every.state_hash(), skin.state_hash(), "a pair was missed between rebuilds");
    // It came within the support of the block's particles (and went on).
    let h = skin.particles().smoothing_length[0];
    assert!(closest < 2.0 * h, "closest approach {closest} m, support {} m", 2.0 * h);
    // Rebuilds: one per `0.2 h` of the fast particle's path, less the
    // block's own motion (±5 m/s, 1 % of its speed); twice as many under
    // the rule on twice the largest displacement.
    let per_skin = path / (0.2 * h);
    let rebuilds = skin.neighbour_rebuilds() as f64;
    assert!(rebuilds <= 1.1 * per_skin + 2.0, "{rebuilds} rebuilds for {per_skin:.1} skins of travel");
    assert!(rebuilds >= 0.9 * per_skin, "{rebuilds} rebuilds for {per_skin:.1} skins of travel");
}

/// The rule's second term: two particles passing each other at ±500 m/s
/// close on each other twice as fast as either moves, so a rule on the
/// largest displacement alone lets such a pair, unlisted at one build,
/// come within the support before the next one (the first pair below,
/// 1 m beyond the lists' radius, comes to about 25 m, inside the 26 m
/// support, before that rule's first rebuild; the others meet the
/// rebuilds at phases spread over 2.4 skins).
/// The run is bit for bit the run that rebuilds every step; each pair
/// passes within the support of its partner and of no other particle; and
/// the lists are rebuilt once per half skin of one particle's travel.
#[test]
fn pairs_passing_each_other_share_the_skin_and_are_never_missed() {
    let pairs = 8;
    let build = |skin: f64| {
        let (materials, mut particles) = random_block(4);
        let hi = particles.position.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, x| a.max(*x));
        let h = particles.smoothing_length[0];
        let (m, radius) = (particles.mass[0], 2.0 * h + 0.2 * h);
        for k in 0..pairs {
            // Pairs 60 m apart in x (47 m between their nearest members,
            // well beyond the support as their encounters push them
            // apart), the partners h apart across their paths and 1 m to
            // 1 m + 2.4 skins beyond the lists' radius.
            let x = hi.x + 60.0 + 60.0 * k as f64;
            let distance = radius + 1.0 + 2.4 * 0.2 * h * k as f64 / (pairs - 1) as f64;
            let gap = (distance * distance - h * h).sqrt();
            for (dx, dy, vy) in [(0.0, -0.5 * gap, 500.0), (h, 0.5 * gap, -500.0)] {
                let mut p = ParticleInit::new(DVec3::new(x + dx, dy, 0.5 * hi.z), m, 2700.0, h, 0);
                p.velocity = DVec3::new(0.0, vy, 0.0);
                particles.push(p);
            }
        }
        let config = SphConfig { neighbour_skin: skin, ..block_config() };
        SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build().unwrap()
    };
    let steps = 300;
    let mut every = build(0.0);
    let mut skin = build(0.2);
    every.run_steps(steps).unwrap();
    // The fast particles (the build sorts the particles, once) and their
    // partners, the nearest fast particle in x (13 m against 47 m).
    let fast: Vec<usize> = {
        let p = skin.particles();
        (0..p.len()).filter(|&i| p.velocity[i].y.abs() > 400.0).collect()
    };
    assert_eq!(fast.len(), 2 * pairs);
    let partners: Vec<usize> = {
        let p = skin.particles();
        let dx = |i: usize, j: usize| (p.position[j].x - p.position[i].x).abs();
        fast.iter()
            .map(|&i| *fast.iter().filter(|&&j| j != i).min_by(|&&a, &&b| dx(i, a).total_cmp(&dx(i, b))).unwrap())
            .collect()
    };
    let across = |p: &Particles<()>, k: usize| p.position[partners[k]].y - p.position[fast[k]].y;
    let start: Vec<f64> = (0..fast.len()).map(|k| across(skin.particles(), k)).collect();
    let (mut path, mut closest, mut others) = (0.0, vec![f64::INFINITY; fast.len()], vec![f64::INFINITY; fast.len()]);
    for _ in 0..steps {
        let before = skin.particles().position[fast[0]];
        skin.run_steps(1).unwrap();
        let p = skin.particles();
        path += (p.position[fast[0]] - before).length();
        for (k, (&i, &j)) in fast.iter().zip(&partners).enumerate() {
            closest[k] = closest[k].min((p.position[i] - p.position[j]).length());
            let rest = (0..p.len()).filter(|&l| l != i && l != j);
            others[k] = rest.map(|l| (p.position[l] - p.position[i]).length()).fold(others[k], f64::min);
        }
    }
    assert_eq!(every.neighbour_rebuilds(), steps + 1, "a zero skin rebuilds every evaluation");
    assert_eq!(every.state_hash(), skin.state_hash(), "a passing pair was missed between rebuilds");
    let h = skin.particles().smoothing_length[0];
    for k in 0..fast.len() {
        // (h = 13 m without forces; the encounter's pressure and
        // viscosity push the partners apart. At 0.5 h apart they bounce.)
        assert!(closest[k] < 2.0 * h, "fast particle {k}: closest approach {} m, support {} m", closest[k], 2.0 * h);
        assert!(others[k] > 2.0 * h, "fast particle {k} came within {} m of a particle not its partner", others[k]);
        let end = across(skin.particles(), k);
        assert!(start[k] * end < 0.0, "fast particle {k} did not pass its partner: {} m then {end} m", start[k]);
    }
    // One rebuild per 0.1 h of one particle's path (a pair closes at
    // twice its speed); the slack covers fast particles of other pairs
    // outrunning `fast[0]` while its own encounter slows it.
    let per_half_skin = path / (0.1 * h);
    let rebuilds = skin.neighbour_rebuilds() as f64;
    eprintln!(
        "{rebuilds} rebuilds for {per_half_skin:.1} half skins; closest approaches {closest:.2?} m, \
         to any other particle {others:.1?} m"
    );
    assert!(rebuilds <= 1.1 * per_half_skin + 2.0, "{rebuilds} rebuilds for {per_half_skin:.1} half skins");
    assert!(rebuilds >= 0.9 * per_half_skin, "{rebuilds} rebuilds for {per_half_skin:.1} half skins");
}

#[test]
fn coincident_particles_are_rejected() {
    let (materials, mut particles) = random_block(4);
    let x = particles.position[3];
    particles.position[7] = x;
    // A third particle a hair away (the same Morton key, so between the two
    // in sort order): the check still finds the pair, named by the caller's
    // indices.
    particles.position[5] = x + DVec3::splat(1e-9);
    match SimulationBuilder::new(D3, CubicSpline, materials, particles).build() {
        Err(SpedError::CoincidentParticles { first: 3, second: 7, .. }) => {}
        other => panic!("expected CoincidentParticles of 3 and 7, got {other:?}"),
    }
    // Duplicates in different materials.
    let (mut materials, mut particles) = random_block(4);
    materials.push(materials[0].clone());
    particles.material[10] = 1;
    particles.position[10] = particles.position[2];
    match SimulationBuilder::new(D3, CubicSpline, materials, particles).build() {
        Err(SpedError::CoincidentParticles { first: 2, second: 10, .. }) => {}
        other => panic!("expected CoincidentParticles of 2 and 10 across materials, got {other:?}"),
    }
}

#[test]
fn invalid_particles_and_parameters_are_rejected() {
    let (materials, mut particles) = random_block(4);
    particles.smoothing_length[5] = -1.0;
    let e = SimulationBuilder::new(D3, CubicSpline, materials.clone(), particles).build().unwrap_err();
    assert!(matches!(e, SpedError::InvalidParticle { field: "smoothing_length", .. }), "{e}");
    // Ids are identities (snapshot rows, renumbering): two alike are refused,
    // naming the second particle and the id.
    let (_, mut particles) = random_block(4);
    particles.id[9] = particles.id[3];
    let e = SimulationBuilder::new(D3, CubicSpline, materials.clone(), particles).build().unwrap_err();
    assert!(matches!(e, SpedError::InvalidParticle { particle: 9, field: "id", value: 3.0, .. }), "{e}");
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
        SpedError::TimeStep { source, id, .. } => {
            eprintln!("{source}");
            assert!(source.particle < 125);
            // The error names the particle by its id too (the snapshots'
            // row order), and it is that particle's.
            assert_eq!(id, Some(sim.particles().id[source.particle]));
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
fn stiff_and_extreme_cases_never_reach_nan() {
    let _cores = crate::common::all_cores();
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
        let mut resumed = stretched_rock_scene(50.0, 3, false).integrator(integrator.clone()).resume(&ck).unwrap();
        assert_eq!(resumed.step_count(), n1);
        resumed.run_steps(n2).unwrap();
        assert_eq!(resumed.state_hash(), straight.state_hash());
        assert_eq!(resumed.state_digest(), straight.state_digest(), "{}", integrator.name());
        assert_eq!(resumed.time().to_bits(), straight.time().to_bits());
        let damaged = resumed.particles().rheology_state.iter().filter(|s| s.damage() > 0.0).count();
        assert!(damaged > 0, "the check must cover a state with damage");
    }
    rock(Leapfrog);
    rock(MidpointRk2);

    // Two 100-particle bodies with Barnes–Hut gravity reused between full
    // evaluations: the reuse cache travels in the checkpoint.
    use sped::collision::{CollisionParams, setup};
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

/// Each material's particles reversed: an order far from the Z-order
/// curve's, so that every particle changes its place.
fn reversed_within_materials(material: &[u32]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..material.len()).collect();
    let mut start = 0;
    while start < material.len() {
        let end = start + material[start..].iter().take_while(|&&m| m == material[start]).count();
        order[start..end].reverse();
        start = end;
    }
    order
}

/// The ids of the particles that set the last evaluation's step limits.
fn limit_setters<S: Scheme>(sim: &Simulation<S>) -> [u64; 3] {
    let l = sim.step_limits();
    [l.courant.particle, l.force.particle, l.relative_change.particle].map(|k| sim.particles().id[k])
}

/// Where each id sits in the store.
fn places(id: &[u64]) -> Vec<usize> {
    let mut at = vec![0; id.len()];
    for (k, &i) in id.iter().enumerate() {
        at[i as usize] = k;
    }
    at
}

/// Two runs of the same particles agree particle by particle (matched by
/// id) to round-off: the order of the sums over neighbours is all that
/// differs between them. The bounds are 1e-9 of each field's scale (the
/// bodies' radius, the impact speed, the largest stress): 63 steps of an
/// approach leave round-off near 1e-13, and a rate left in another
/// particle's place for one kick moves a particle by a metre.
fn assert_same_particles(a: &Particles<DamageState>, b: &Particles<DamageState>, what: &str) {
    let (pa, pb) = (places(&a.id), places(&b.id));
    let stress_scale = a.deviatoric_stress.iter().map(|s| s.norm()).fold(0.0, f64::max);
    assert!(stress_scale > 0.0, "the check must cover a stressed state");
    for id in 0..a.len() {
        let (i, j) = (pa[id], pb[id]);
        let dx = (a.position[i] - b.position[j]).length();
        let dv = (a.velocity[i] - b.velocity[j]).length();
        let ds = (a.deviatoric_stress[i] - b.deviatoric_stress[j]).norm();
        let drho = (a.density[i] - b.density[j]).abs() / a.density[i];
        let dd = (a.rheology_state[i].damage() - b.rheology_state[j].damage()).abs();
        assert!(dx < 1e-9 * 50e3, "{what}: particle {id} moved {dx} m apart");
        assert!(dv < 1e-9 * 200.0, "{what}: particle {id} velocity {dv} m/s apart");
        assert!(ds < 1e-9 * stress_scale, "{what}: particle {id} stress {ds} Pa apart (scale {stress_scale})");
        assert!(drho < 1e-9, "{what}: particle {id} density {drho} apart");
        assert!(dd < 1e-9, "{what}: particle {id} damage {dd} apart");
    }
}

/// Renumbering the particles moves everything they carry with them: the
/// store, the rates of the last evaluation that the next kick reads, and
/// the gravity's reused field with the positions its reuse test measures
/// from. Two 100-particle bodies with Barnes–Hut gravity reused between
/// full fields, one run renumbered (each material reversed) every 7 steps:
/// the same particles as the plain run to round-off, the same full and
/// reused gravity fields, and its snapshot rows in the order of the ids.
#[test]
fn renumbered_particles_carry_their_state() {
    use sped::collision::{CollisionParams, setup, sph_config};
    let p = CollisionParams::new(100, 200.0, 30.0);
    let (particles, _) = p.scene.particles().unwrap();
    let config = SphConfig { reorder_every: 0, ..sph_config(&p) };
    let mut plain = setup(&p, particles.clone()).unwrap().config(config).build().unwrap();
    let mut renumbered = setup(&p, particles).unwrap().config(config).build().unwrap();
    for _ in 0..9 {
        plain.run_steps(7).unwrap();
        renumbered.run_steps(7).unwrap();
        let order = reversed_within_materials(&renumbered.particles().material);
        // The limits the next step is chosen from name their particles by
        // index: after the renumbering, the same particles.
        let before = limit_setters(&renumbered);
        renumbered.renumber(&order).unwrap();
        assert_eq!(limit_setters(&renumbered), before, "the step limits' particles after a renumbering");
    }
    plain.run_steps(7).unwrap();
    renumbered.run_steps(7).unwrap();
    assert_ne!(plain.particles().id, renumbered.particles().id, "the orders must differ");
    assert_same_particles(plain.particles(), renumbered.particles(), "renumbered every 7 steps");
    let (gp, gr) = (plain.gravity().stats(), renumbered.gravity().stats());
    assert!(gr.reused > 0, "{gr:?}");
    assert_eq!((gp.full, gp.reused), (gr.full, gr.reused));

    // A bad order is refused before anything moves.
    let n = renumbered.particles().len();
    let mut bad: Vec<usize> = (0..n).collect();
    bad.swap(0, n - 1);
    assert!(renumbered.renumber(&bad).is_err(), "across materials");
    bad.swap(0, n - 1);
    bad[1] = 0;
    assert!(renumbered.renumber(&bad).is_err(), "not a permutation");
    assert!(renumbered.renumber(&bad[1..]).is_err(), "too short");

    // The snapshot's rows go by id whatever the store's order.
    let dir = std::env::temp_dir().join(format!("sped-renumbered-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("renumbered.csv");
    let q = renumbered.particles();
    sped::core::snapshot::write_snapshot(
        &path,
        sped::core::snapshot::Format::Csv,
        q,
        renumbered.time(),
        &Default::default(),
    )
    .unwrap();
    let table = sped::core::SnapshotTable::read_csv(&path).unwrap();
    let at = places(&q.id);
    let (ids, xs) = (table.column("id").unwrap(), table.column("x").unwrap());
    for (row, (&id, &x)) in ids.iter().zip(xs).enumerate() {
        assert_eq!(id, row as f64);
        assert_eq!(x, q.position[at[row]].x);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A collision renumbers its particles along the Z-order curve on its
/// schedule (`SphConfig::reorder_every`, here every 10 steps): the order
/// changes, the particles are the unrenumbered run's to round-off, and a
/// run resumed from a checkpoint between two renumberings is the straight
/// run bit for bit.
#[test]
fn collisions_renumber_on_schedule_and_resume_across_it() {
    use sped::collision::{CollisionParams, setup, sph_config};
    let p = CollisionParams::new(100, 200.0, 30.0);
    let (particles, _) = p.scene.particles().unwrap();
    let every = SphConfig { reorder_every: 10, ..sph_config(&p) };
    let never = SphConfig { reorder_every: 0, ..sph_config(&p) };
    let mut straight = setup(&p, particles.clone()).unwrap().config(every).build().unwrap();
    straight.run_steps(60).unwrap();
    let mut plain = setup(&p, particles.clone()).unwrap().config(never).build().unwrap();
    plain.run_steps(60).unwrap();
    assert_ne!(plain.particles().id, straight.particles().id, "the schedule must have renumbered");
    assert_same_particles(plain.particles(), straight.particles(), "renumbered every 10 steps");
    let mut first = setup(&p, particles).unwrap().config(every).build().unwrap();
    first.run_steps(27).unwrap();
    let ck = Checkpoint::from_bytes(&first.checkpoint_bytes(&[])).unwrap();
    let mut resumed = setup(&p, Particles::new()).unwrap().config(every).resume(&ck).unwrap();
    resumed.run_steps(33).unwrap();
    assert_eq!(resumed.state_digest(), straight.state_digest());
}

/// Morris & Monaghan's switch on the collision: α moves, renumbers with
/// the store, and travels in the checkpoint (a resumed run is the
/// straight one bit for bit, α included: the state hash covers it).
#[test]
fn a_switched_collision_renumbers_and_resumes_with_its_alpha() {
    use sped::collision::{COLLISION_VISCOSITY, CollisionParams, setup, sph_config};
    use sped::core::terms::MorrisMonaghan;
    let mut p = CollisionParams::new(100, 200.0, 30.0);
    p.viscosity = MorrisMonaghan::new(COLLISION_VISCOSITY);
    let (particles, _) = p.scene.particles().unwrap();
    let every = SphConfig { reorder_every: 10, ..sph_config(&p) };
    let mut straight = setup(&p, particles.clone()).unwrap().config(every).build().unwrap();
    straight.run_steps(60).unwrap();
    let mut first = setup(&p, particles).unwrap().config(every).build().unwrap();
    first.run_steps(27).unwrap();
    let ck = Checkpoint::from_bytes(&first.checkpoint_bytes(&[])).unwrap();
    let mut resumed = setup(&p, Particles::new()).unwrap().config(every).resume(&ck).unwrap();
    resumed.run_steps(33).unwrap();
    assert_eq!(resumed.state_hash(), straight.state_hash());
    assert_eq!(resumed.state_digest(), straight.state_digest());
    let alphas: Vec<f64> = straight.term_state().iter().map(|s| s.0.0).collect();
    assert!(alphas.iter().all(|&a| (0.1..=1.0).contains(&a)), "{alphas:?}");
    assert!(alphas.iter().any(|&a| a > 0.1), "the bodies settle under gravity and meet: α rises somewhere");
    // A checkpoint of the switched run does not resume a constant one.
    let constant = CollisionParams::new(100, 200.0, 30.0);
    assert!(setup(&constant, Particles::new()).unwrap().config(every).resume(&ck).is_err());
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
    // The header names the models by their stable names, not by type paths
    // (a moved module would otherwise invalidate every checkpoint).
    assert_eq!((ck.header.eos.as_str(), ck.header.rheology.as_str()), ("tillotson", "solid(collins, benz_asphaug)"));
    assert_eq!((ck.header.kernel.as_str(), ck.header.integrator.as_str()), ("cubic_spline", "leapfrog"));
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
            .args(["--ignored", "--exact", "solver::checkpoint_writer_child", "--test-threads=1"])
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

/// The run's own options are checked before the first step (issue 17): a
/// NaN end time returns an error instead of running forever or running the
/// step budget silently; a bad time-step factor or energy-guard limit stops
/// the build, naming the parameter.
#[test]
fn run_options_are_checked_before_the_first_step() {
    let build = |control: TimeStepControl| {
        let (materials, particles) = random_block(4);
        SimulationBuilder::new(D3, CubicSpline, materials, particles).config(block_config()).time_step(control).build()
    };
    let name_of = |e: SpedError| match e {
        SpedError::Parameter(p) => p.name,
        other => panic!("expected a parameter error, got {other}"),
    };
    for (field, value) in [("courant", f64::NAN), ("courant", -1.0), ("force", 0.0), ("growth", 0.5), ("fixed_dt", 0.0)]
    {
        let mut c = TimeStepControl::default();
        match field {
            "courant" => c.courant = value,
            "force" => c.force = value,
            "growth" => c.growth = value,
            _ => c.fixed_dt = Some(value),
        }
        let Err(e) = build(c) else { panic!("{field} = {value} accepted") };
        assert_eq!(name_of(e), field, "{field} = {value}");
    }
    let (materials, particles) = random_block(4);
    let guarded = SimulationBuilder::new(D3, CubicSpline, materials, particles).energy_guard(f64::NAN).build();
    let Err(e) = guarded else { panic!("a NaN energy guard accepted") };
    assert_eq!(name_of(e), "energy_guard");

    let mut sim = build(TimeStepControl::default()).unwrap();
    assert_eq!(name_of(sim.run_until(f64::NAN).unwrap_err()), "end");
    assert_eq!(name_of(sim.run(Some(f64::NAN), Some(200), |_, _| false).unwrap_err()), "end");
    assert_eq!(sim.step_count(), 0, "no step was taken");
    // A finite end still runs.
    sim.run(Some(1e-3), Some(3), |_, _| false).unwrap();
    assert_eq!(sim.step_count(), 3);
}

/// A checkpoint written mid-run carries the wall time its stage times were
/// measured in (it carried the wall time of the runs before, so after a
/// resume the JSON line's `time_shares` summed to 1.82); a resume that does
/// not fit names the file it was read from; an empty scene is named as such.
#[test]
fn checkpoints_keep_wall_time_and_name_their_file() {
    let dir = std::env::temp_dir().join(format!("sped-wall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (path, copy) = (dir.join("run.sped"), dir.join("mid.sped"));
    let mut sim = stretched_rock(50.0, 3);
    sim.checkpoint_every(&path, CheckpointEvery::Steps(10), Vec::new());
    // The checkpoint of step 20 is written after `stop` has seen step 20
    // (it may set the user data that checkpoint stores), before step 21.
    sim.run(None, Some(30), |info, _| {
        if info.step == 21 {
            std::fs::copy(&path, &copy).unwrap();
        }
        false
    })
    .unwrap();
    let ck = Checkpoint::read(&copy).unwrap();
    assert_eq!(ck.header.step, 20);
    let resumed = stretched_rock_scene(50.0, 3, false).resume(&ck).unwrap();
    let st = resumed.stage_times();
    let staged = st.neighbours + st.pass1 + st.pass2 + st.gravity + st.checks;
    assert!(staged > 0.0 && staged <= resumed.wall_seconds(), "stages {staged} s, wall {} s", resumed.wall_seconds());
    assert!(resumed.wall_seconds() < sim.wall_seconds(), "the mid-run wall time is that of 20 of the 30 steps");

    let e = stretched_rock_scene(50.0, 3, false).integrator(MidpointRk2).resume(&ck).unwrap_err();
    assert!(e.to_string().contains(&copy.display().to_string()), "{e}");
    // Reading is worded as reading.
    let e = Checkpoint::read(dir.join("missing.sped")).unwrap_err();
    assert!(matches!(e, SpedError::Read { .. }) && e.to_string().starts_with("reading "), "{e}");
    let _ = std::fs::remove_dir_all(&dir);

    let (materials, _) = random_block(2);
    let e = SimulationBuilder::new(D3, CubicSpline, materials, Particles::<()>::new()).build().unwrap_err();
    assert!(e.to_string().contains("no particles"), "{e}");
}

/// An interrupt (the flag a signal handler raises) stops the run at the
/// end of the step it was raised in, writes the end-of-run checkpoint
/// there, and stops the next run before its first step; resumed from that
/// checkpoint, the run ends in the straight run's state, bit for bit.
#[test]
fn an_interrupted_run_checkpoints_its_step_and_resumes_bit_for_bit() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = std::env::temp_dir().join(format!("sped-interrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.sped");
    let mut straight = stretched_rock(50.0, 3);
    straight.run_steps(30).unwrap();
    let mut sim = stretched_rock(50.0, 3);
    let flag = Arc::new(AtomicBool::new(false));
    sim.interrupt_on(flag.clone());
    sim.checkpoint_every(&path, CheckpointEvery::AtEnd, b"user".to_vec());
    // (Raised after step 12, as a signal arriving during it would be.)
    let raise = flag.clone();
    let s = sim
        .run(None, Some(30), move |info, _| {
            if info.step == 12 {
                raise.store(true, Ordering::SeqCst);
            }
            false
        })
        .unwrap();
    assert_eq!((s.reason, s.steps, sim.step_count()), (StopReason::Interrupted, 12, 12));
    let ck = Checkpoint::read(&path).unwrap();
    assert_eq!((ck.header.step, ck.user_data()), (12, &b"user"[..]));
    let again = sim.run_steps(5).unwrap();
    assert_eq!((again.reason, again.steps), (StopReason::Interrupted, 0));
    let mut resumed = stretched_rock_scene(50.0, 3, false).resume(&ck).unwrap();
    resumed.run_steps(18).unwrap();
    assert_eq!(resumed.step_count(), 30);
    assert_eq!(resumed.state_hash(), straight.state_hash(), "the resumed run's state is the straight run's");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each particle is searched with its own radius: a 20³ gas lattice with
/// one corner particle's `h` five (and ten) times the rest costs that
/// particle its own long list and nothing more. Before, every list was
/// sized for `2.4 × h_max`: 2.9 → 194 kB per particle (10×: 200 kB).
#[test]
fn one_large_smoothing_length_costs_only_its_own_list() {
    use sped_validation::cases::variable_h::spiked_lattice;
    let mut uniform = spiked_lattice(20, 1.0).unwrap();
    uniform.evaluate().unwrap();
    let (bytes, pairs) = (uniform.bytes_per_particle(), uniform.neighbour_search().lists().pairs());
    for factor in [5.0, 10.0] {
        let mut spiked = spiked_lattice(20, factor).unwrap();
        spiked.evaluate().unwrap();
        let lists = spiked.neighbour_search().lists();
        let (b, p) = (spiked.bytes_per_particle(), lists.pairs());
        eprintln!("h × {factor}: {b:.0} B/particle against {bytes:.0}, {p} listed pairs against {pairs}");
        // The bound: within 10 % of the uniform lattice.
        assert!(b < 1.1 * bytes, "h × {factor}: {b} B per particle against {bytes}");
        assert!((p as f64) < 1.1 * pairs as f64, "h × {factor}: {p} pairs against {pairs}");
        // The large particle lists every particle its support reaches:
        // (κ + skin)(h_big + h)/2 = 2.4 · 1.2 · (1 + factor)/2 lattice
        // spacings from a corner (an octant of that ball, at least).
        let reach = 2.4 * 1.2 * (1.0 + factor) / 2.0;
        let octant = (std::f64::consts::PI / 6.0 * reach.powi(3)) as usize;
        let big = (0..lists.len()).map(|i| lists.of(i).len()).max().unwrap();
        assert!(big > octant / 2 && big < 2 * octant + 100, "h × {factor}: {big} neighbours, octant {octant}");
    }
}

/// With smoothing lengths that differ and change (summation density, `h`
/// following it: a blast wave's evacuated centre grows `h` while its shell
/// shrinks it), the per-particle skin never misses a pair: the run that
/// rebuilds its lists every evaluation and the run that keeps them while
/// the skin lasts are the same bit for bit.
#[test]
fn per_particle_skin_never_misses_a_pair_as_h_changes() {
    use sped_validation::cases::variable_h::{SedovParams, blast};
    let run = |skin: f64| {
        let mut sim = blast(SedovParams::new(12), skin).unwrap();
        sim.run_steps(150).unwrap();
        sim
    };
    let (every, kept) = (run(0.0), run(0.2));
    assert_eq!(every.neighbour_rebuilds(), 151, "a zero skin rebuilds every evaluation");
    // The skin is used (117 rebuilds in 150 steps measured: the shell moves
    // at about the sound speed, 0.3 h per step, more than the 0.2 h skin).
    assert!(kept.neighbour_rebuilds() < 140, "{} rebuilds", kept.neighbour_rebuilds());
    let p = kept.particles();
    let spread = p.smoothing_length.iter().cloned().fold(0.0, f64::max)
        / p.smoothing_length.iter().cloned().fold(f64::INFINITY, f64::min);
    eprintln!("{} rebuilds with the skin; h spread {spread:.2}", kept.neighbour_rebuilds());
    assert!(spread > 2.0, "the blast spreads h by only {spread}");
    assert_eq!(every.state_hash(), kept.state_hash(), "a pair was missed between rebuilds");
}
