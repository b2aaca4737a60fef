//! The settle rule stops a collision where its outcome no longer moves:
//! on the three cases of the resolution study (2 × 1000 particles; 400 m/s
//! at 5° and 15°, 200 m/s at 15°), each run with the remnant sampled every
//! 100 steps to 16 free-fall times after contact, the outcome where the
//! default run stops (the rule's stop, or the cap at 8 free-fall times)
//! has the regime of the outcome twice as long after contact; where the
//! rule stopped it, the class, M_lr/M_target within the rule's tolerance
//! and the axes and the spin rate within 10 %; at the cap, the class where
//! no satellite is still to land, M_lr where one is. (A stopped run
//! and one twice as long are the same trajectory up to the stop, so one
//! long run gives both.) About 15 minutes on 2 cores: `cargo test
//! --release --test physics settle:: -- --ignored --nocapture`.

use sped::collision::{self, CollisionParams, RemnantSample};

fn rate(s: &RemnantSample) -> f64 {
    let w = 2.0 * std::f64::consts::PI / s.spin_period;
    if w.is_finite() { w } else { 0.0 }
}

#[test]
#[ignore = "three collisions of 2 × 1000 particles to 16 free-fall times: about 15 minutes"]
fn the_outcome_at_the_stop_is_the_outcome_of_a_run_twice_as_long() {
    let _cores = crate::common::all_cores();
    for (v, theta) in [(400.0, 5.0), (400.0, 15.0), (200.0, 15.0)] {
        let mut p = CollisionParams::new(1000, v, theta);
        let rule = p.settle.expect("the default stops when settled");
        let cap = p.settle_time;
        p.settle = None;
        // Twice the default cap (8 free-fall times after contact).
        p.settle_time = 2.0 * cap;
        p.remnant_every = 100;
        p.progress = false;
        let r = collision::run(&p).unwrap();
        let h = &r.remnant_history;
        let contact = r.contact_time;
        // Where the default run stops: the rule's stop, or the cap.
        let nearest = |t: f64| {
            h.iter().min_by(|a, b| (a.time - contact - t).abs().total_cmp(&(b.time - contact - t).abs())).unwrap()
        };
        let settled = rule.settled_at(h, contact).map(|k| &h[k]).filter(|s| s.time - contact <= cap);
        let stop = settled.unwrap_or_else(|| nearest(cap));
        let t_stop = stop.time - contact;
        let twice = nearest(2.0 * t_stop);
        assert!((twice.time - contact) > 1.9 * t_stop, "{v} m/s, {theta}°: the run ended before twice the stop");
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        // The inertia axes, which the rule watches; the calipers, printed,
        // move by a particle spacing (6 % here) with single surface particles.
        let inertia = |s: &RemnantSample| [s.inertia.a, s.inertia.b, s.inertia.c];
        let calipers = |s: &RemnantSample| [s.calipers.a, s.calipers.b, s.calipers.c];
        let change = |f: &dyn Fn(&RemnantSample) -> [f64; 3]| {
            f(stop).iter().zip(f(twice)).map(|(a, b)| rel(*a, b)).fold(0.0, f64::max)
        };
        let (axis_change, caliper_change) = (change(&inertia), change(&calipers));
        let spin_change = (rate(stop) - rate(twice)).abs() / rate(twice).max(rule.rest_rate);
        eprintln!(
            "{v} m/s, {theta}°: {} {:.0} s after contact ({:.2} t_ff), M_lr {:.4} → {:.4}, inertia axes {:.1} %, \
             calipers {:.1} %, spin {:.1} %, {} {} → {} {}",
            if settled.is_some() { "settled" } else { "cap" },
            t_stop,
            // (The rule's window is one free-fall time.)
            t_stop / rule.window,
            stop.mass_fraction,
            twice.mass_fraction,
            100.0 * axis_change,
            100.0 * caliper_change,
            100.0 * spin_change,
            stop.class.name(),
            stop.outcome.name(),
            twice.class.name(),
            twice.outcome.name()
        );
        // The regime holds from the stop on, and so does the class where
        // the rule stopped the run or where the run reached its cap with no
        // satellite still to land. Where the rule stopped it, M_lr holds to
        // the rule's own tolerance (10 particles of 1000) and the shape and
        // spin, which go on creeping as the rubble pile compacts, to 10 %:
        // below the spread between resolutions (inertia b/a 0.32 at 500 and
        // 0.37 at 1000 particles per body at 200 m/s, 15°: 15 %,
        // docs/collisions.md). Where the run reached its cap unsettled, its
        // JSON line says so (`stop`: `end_time`); with a satellite still to
        // land (its orbit reaching the body) the shape is provisional, as
        // the line's `satellite_fraction` warns (at 200 m/s, 15° a satellite
        // of 0.4 of a body lands at 11 t_ff), but M_lr, which counts every
        // bound clump, holds to the rule's tolerance.
        assert_eq!(stop.outcome, twice.outcome, "{v} m/s, {theta}°");
        if settled.is_some() {
            assert_eq!(stop.class, twice.class, "{v} m/s, {theta}°");
            assert!((stop.mass_fraction - twice.mass_fraction).abs() <= rule.mass, "{v} m/s, {theta}°");
            assert!(axis_change <= 0.1, "{v} m/s, {theta}°");
            assert!(spin_change <= 0.1, "{v} m/s, {theta}°");
        } else if stop.satellite_fraction > rule.satellite {
            eprintln!(
                "  unsettled at the cap: satellite {:.3} of the target still to land (the shape provisional)",
                stop.satellite_fraction
            );
            assert!((stop.mass_fraction - twice.mass_fraction).abs() <= rule.mass, "{v} m/s, {theta}°");
        } else {
            eprintln!("  unsettled at the cap, no satellite still to land ({:.3})", stop.satellite_fraction);
            assert_eq!(stop.class, twice.class, "{v} m/s, {theta}°");
        }
    }
}
