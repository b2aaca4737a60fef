//! A porous body in the solver: an equation of state with a state of its
//! own (the P–α model's compaction, Jutzi, Benz & Michel 2008), stored per
//! particle beside the rheology's, read back from the store, snapshots and
//! checkpoints.

use sped::prelude::*;

/// The porous material: P–α over a linear-elastic matrix, no strength.
type Porous = Material<PAlpha<LinearElastic>, Fluid>;

/// A porous block (α0 = 1.5 over a soft matrix, pores crushing between 1
/// and 100 MPa) with no strength, 10³ particles.
fn porous_block() -> (Vec<Porous>, Particles<StatePair<Compaction, ()>>) {
    let matrix = LinearElastic::new(1500.0, 1e9).expect("valid");
    let eos = PAlpha::new(matrix, 1.5, 1e6, 1e8).expect("valid");
    let dx = 0.1;
    let mut particles = Particles::new();
    Body::block(DVec3::splat(-0.5), DVec3::splat(0.5))
        .spacing(dx)
        .density(eos.reference_density())
        .add::<D3, _>(&mut particles)
        .expect("valid");
    (vec![Material::new("porous", eos, Fluid)], particles)
}

/// Impose the homogeneous velocity field `v = rate · x` (compression for
/// `rate < 0`).
fn impose(p: &mut Particles<StatePair<Compaction, ()>>, rate: f64) {
    for i in 0..p.len() {
        p.velocity[i] = p.position[i] * rate;
    }
}

#[test]
fn compaction_is_stored_irreversible_and_on_the_crush_curve() {
    let (materials, particles) = porous_block();
    let eos = materials[0].eos;
    let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).build().expect("valid scene");
    // What the state holds is the EOS's alone: the rheology (a fluid) has
    // none, and a stateless EOS adds none (the store is the rheology's).
    assert_eq!(std::mem::size_of::<StatePair<Compaction, ()>>(), 8);
    let mut previous: Vec<Compaction> = sim.particles().rheology_state.iter().map(|s| s.eos).collect();
    let mut last: Vec<f64> = sim.particles().pressure.clone();
    let (mut crushing, mut unloading, mut reloading, mut crushing_again) = (0, 0, 0, 0);
    let mut unloaded = vec![false; previous.len()];
    // Compress, release, compress again: each phase shorter than a release
    // wave's crossing of the block, so the middle follows the imposed rate.
    for (rate, steps) in [(-60.0, 12), (60.0, 8), (-60.0, 20)] {
        impose(sim.particles_mut(), rate);
        for _ in 0..steps {
            sim.step().expect("step");
            let p = sim.particles();
            for i in 0..p.len() {
                let now = p.rheology_state[i].eos;
                let pressure = p.pressure[i];
                let alpha = now.distention(&eos);
                let before = previous[i].distention(&eos);
                // Compaction never decreases.
                assert!(now.compaction >= previous[i].compaction, "particle {i} decompacted");
                // The state is never beyond the curve: α ≤ α(P) (to the
                // root's last bits, 1e-12 relative to α).
                assert!(alpha <= eos.crush_curve(pressure) + 1e-12, "particle {i}: α {alpha} at P {pressure}");
                if now.compaction > previous[i].compaction {
                    // Crushing: the stored state sits on the curve at the
                    // stored pressure (the crush curve's own root, 1e-12).
                    assert!(
                        (eos.crush_curve(pressure) - alpha).abs() < 1e-12,
                        "particle {i}: crushed to α {alpha}, curve {} at P {pressure}",
                        eos.crush_curve(pressure)
                    );
                    crushing += 1;
                    if unloaded[i] {
                        crushing_again += 1;
                    }
                } else if now.compaction > 0.0 {
                    // Elastic at a kept distention: below the pressure where
                    // the curve meets it.
                    assert!(eos.crush_curve(pressure) >= before - 1e-12);
                    if pressure < last[i] {
                        unloading += 1;
                        unloaded[i] = true;
                    } else if unloaded[i] {
                        reloading += 1;
                    }
                }
                last[i] = pressure;
                previous[i] = now;
            }
        }
    }
    // The history covers loading, unloading, elastic reloading and crushing
    // resumed after an unloading.
    assert!(
        crushing > 100 && unloading > 100 && reloading > 10 && crushing_again > 10,
        "crushing {crushing}, unloading {unloading}, reloading {reloading}, crushing again {crushing_again}"
    );
    // The middle of the block crushed well into the curve.
    let p = sim.particles();
    let middle = (0..p.len()).min_by(|&a, &b| p.position[a].length().total_cmp(&p.position[b].length())).expect("one");
    assert!(p.rheology_state[middle].eos.compaction > 0.1, "{:?}", p.rheology_state[middle]);
}

#[test]
fn compaction_reaches_snapshots_and_survives_a_checkpoint() {
    let build = || {
        let (materials, mut particles) = porous_block();
        impose(&mut particles, -60.0);
        SimulationBuilder::new(D3, CubicSpline, materials, particles)
    };
    let mut straight = build().build().expect("valid");
    straight.run_steps(16).expect("run");
    let mut first = build().build().expect("valid");
    first.run_steps(10).expect("run");
    let ck = Checkpoint::from_bytes(&first.checkpoint_bytes(b"porous")).expect("reads");
    let mut resumed = build().resume(&ck).expect("resumes");
    resumed.run_steps(6).expect("run");
    assert_eq!(resumed.state_digest(), straight.state_digest(), "the compaction travels in the checkpoint");
    assert!(resumed.particles().rheology_state.iter().any(|s| s.eos.compaction > 0.0));

    let dir = std::env::temp_dir().join(format!("sped-porosity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("porous.csv");
    sped::core::snapshot::write_snapshot(
        &path,
        sped::core::snapshot::Format::Csv,
        resumed.particles(),
        resumed.time(),
        &Default::default(),
    )
    .expect("writes");
    let text = std::fs::read_to_string(&path).expect("reads");
    let header = text.lines().next().expect("a header");
    let columns: Vec<&str> = header.split(',').collect();
    let k = columns.iter().position(|c| *c == "compaction").expect("a compaction column");
    // (The first row is particle id 0, wherever the store keeps it.)
    let row: Vec<&str> = text.lines().nth(1).expect("a row").split(',').collect();
    let value: f64 = row[k].parse().expect("a number");
    let p = resumed.particles();
    let first = p.id.iter().position(|&id| id == 0).expect("particle 0");
    assert_eq!(value, p.rheology_state[first].eos.compaction);
    std::fs::remove_dir_all(&dir).ok();
}
