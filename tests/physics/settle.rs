//! The settle rule stops a collision where its outcome no longer moves:
//! on the three cases of the resolution study (2 × 1000 particles; 400 m/s
//! at 5° and 15°, 200 m/s at 15°), each run with the default stop (the
//! rule's, the cap at 8 free-fall times after contact, or later while a
//! satellite is still to land, up to 16) and the remnant sampled every 100
//! steps, then continued from its final checkpoint to twice its time after
//! contact, the outcome at the stop has the regime of the outcome twice as
//! late; where the rule stopped it, the class, M_lr/M_target within the
//! rule's tolerance and the axes and the spin rate within 10 %; at the cap
//! or after a landing, the class; at the landing limit, M_lr.
//! About 12 minutes on 2 cores: `cargo test --release --test physics
//! settle:: -- --ignored --nocapture`.

use sped::collision::{self, CollisionParams, RemnantSample, Stop};
use sped::prelude::{Checkpoint, CheckpointEvery};

fn rate(s: &RemnantSample) -> f64 {
    let w = 2.0 * std::f64::consts::PI / s.spin_period;
    if w.is_finite() { w } else { 0.0 }
}

#[test]
#[ignore = "three collisions of 2 × 1000 particles to twice their stop: about 12 minutes"]
fn the_outcome_at_the_stop_is_the_outcome_of_a_run_twice_as_long() {
    let _cores = crate::common::all_cores();
    for (v, theta) in [(400.0, 5.0), (400.0, 15.0), (200.0, 15.0)] {
        let mut p = CollisionParams::new(1000, v, theta);
        let rule = p.settle.expect("the default stops when settled");
        let cap = p.settle_time;
        p.remnant_every = 100;
        p.progress = false;
        // The final state, to continue from (no checkpoint before it).
        let path = std::env::temp_dir().join(format!("sped-settle-test-{}-{v}-{theta}.ck", std::process::id()));
        p.checkpoint = Some((path.clone(), CheckpointEvery::WallSeconds(1e9), Vec::new()));
        let r = collision::run(&p).unwrap();
        let contact = r.contact_time;
        let t_stop = r.end_time - contact;
        let stop = r.remnant_history.last().unwrap().clone();
        // The same run on to twice that time after contact, with no stop
        // rule (the same trajectory: a resumed run equals the straight one).
        let checkpoint = Checkpoint::read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let mut long = p.clone();
        (long.settle, long.checkpoint, long.settle_time) = (None, None, 2.0 * t_stop);
        let twice = collision::run_from(&long, Some(&checkpoint)).unwrap().remnant_history.last().unwrap().clone();
        assert!((twice.time - contact) >= 2.0 * t_stop * (1.0 - 1e-9), "{v} m/s, {theta}°: the long run ended early");
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        // The inertia axes, which the rule watches; the calipers, printed,
        // move by a particle spacing (6 % here) with single surface particles.
        let inertia = |s: &RemnantSample| [s.inertia.a, s.inertia.b, s.inertia.c];
        let calipers = |s: &RemnantSample| [s.calipers.a, s.calipers.b, s.calipers.c];
        let change = |f: &dyn Fn(&RemnantSample) -> [f64; 3]| {
            f(&stop).iter().zip(f(&twice)).map(|(a, b)| rel(*a, b)).fold(0.0, f64::max)
        };
        let (axis_change, caliper_change) = (change(&inertia), change(&calipers));
        let spin_change = (rate(&stop) - rate(&twice)).abs() / rate(&twice).max(rule.rest_rate);
        eprintln!(
            "{v} m/s, {theta}°: {} {:.0} s after contact ({:.2} t_ff; cap {:.0} s), M_lr {:.4} → {:.4}, inertia axes \
             {:.1} %, calipers {:.1} %, spin {:.1} %, {} {} → {} {}, satellite still to land {:.3} → {:.3}",
            r.stop.name(),
            t_stop,
            // (The rule's window is one free-fall time.)
            t_stop / rule.window,
            cap,
            stop.mass_fraction,
            twice.mass_fraction,
            100.0 * axis_change,
            100.0 * caliper_change,
            100.0 * spin_change,
            stop.class.name(),
            stop.outcome.name(),
            twice.class.name(),
            twice.outcome.name(),
            stop.satellite_fraction,
            twice.satellite_fraction
        );
        // The regime holds from the stop on, everywhere. Where the rule
        // stopped the run, M_lr holds to the rule's own tolerance (10
        // particles of 1000) and so does the class, and the shape and spin,
        // which go on creeping as the rubble pile compacts, to 10 %: below
        // the spread between resolutions (inertia b/a 0.32 at 500 and 0.37
        // at 1000 particles per body at 200 m/s, 15°: 15 %,
        // docs/collisions.md). At the cap with nothing to land, or once the
        // satellites have landed, the class holds (the creep of the shape
        // and spin, 1–3 % per free-fall time, and lasting satellites that
        // leave M_lr, 0.04 at 400 m/s, 5° between 8 and 16 t_ff, are why
        // the rule did not stop it). At the
        // landing limit the shape is provisional, as the JSON line's `stop`
        // and `satellite_fraction` say, but M_lr, which counts every bound
        // clump, holds to the rule's tolerance.
        assert_eq!(stop.outcome, twice.outcome, "{v} m/s, {theta}°");
        let mass_holds = (stop.mass_fraction - twice.mass_fraction).abs() <= rule.mass;
        match r.stop {
            Stop::Settled => {
                assert!(mass_holds, "{v} m/s, {theta}°: M_lr");
                assert_eq!(stop.class, twice.class, "{v} m/s, {theta}°");
                assert!(axis_change <= 0.1, "{v} m/s, {theta}°");
                assert!(spin_change <= 0.1, "{v} m/s, {theta}°");
            }
            Stop::EndTime | Stop::Landed => {
                // At the end time the run stops at its first sample past
                // the cap; after a landing it has waited past that one.
                let h = &r.remnant_history;
                let before = h[h.len() - 2].time - contact;
                assert!(t_stop >= cap, "{v} m/s, {theta}°: stopped before the cap");
                assert_eq!(before >= cap, r.stop == Stop::Landed, "{v} m/s, {theta}°: {:?}", r.stop);
                assert_eq!(stop.class, twice.class, "{v} m/s, {theta}°");
            }
            Stop::LandingLimit => {
                assert!(t_stop >= p.landing_time() * (1.0 - 1e-9), "{v} m/s, {theta}°: before the landing limit");
                assert!(mass_holds, "{v} m/s, {theta}°: M_lr");
            }
            other => panic!("{v} m/s, {theta}°: stopped by {other:?}"),
        }
    }
}
