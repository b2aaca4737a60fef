//! Two equal 50 km basalt planetesimals collide (Sugiura et al. 2018):
//! Tillotson, Hooke, Benz–Asphaug fracture, Collins strength with friction
//! μ_d = tan 40°, Barnes–Hut self-gravity, artificial viscosity. Runs until
//! the largest remnant settles (or 8 free-fall times after contact), then
//! measures its mass, axes (calipers and inertia ellipsoid) and shape class.
//! Writes a picture of the remnant coloured by damage (three projections in
//! its caliper frame) to `output/planetesimal_collision/`.
//!
//! `cargo run --release --example planetesimal_collision -- --v 200 --theta 15 [--particles N] [--settle S]`

use sped_validation::cases::collision::{self, CollisionParams};
use sped_validation::output;
use sped_validation::summary::{Headline, print};

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let v: f64 = arg(&args, "--v").unwrap_or(200.0);
    let theta: f64 = arg(&args, "--theta").unwrap_or(15.0);
    let particles: usize = arg(&args, "--particles").unwrap_or(2000);
    let mut params = CollisionParams::new(particles, v, theta);
    if let Some(s) = arg::<f64>(&args, "--settle") {
        params.settle_time = s;
    }
    let r = collision::run(&params)?;
    let dir = output::dir("planetesimal_collision");
    let name = format!("remnant_v{v}_theta{theta}.svg");
    output::projections(
        &dir.join(&name),
        &format!("largest remnant, v = {v} m/s, θ = {theta}°: {} (colour: damage)", r.class.name()),
        &r.remnant_positions,
        &r.remnant_damage,
        r.calipers.directions,
    )?;
    eprintln!(
        "v = {v} m/s, θ = {theta}°: M_lr/M_target {:.3} (connected body {:.3}), calipers a {:.1} b {:.1} c {:.1} km (b/a {:.2}, c/a {:.2}), \
         inertia b/a {:.2} c/a {:.2}, class {}, {} at t = {:.0} s, {} steps, {:.0} s",
        r.mass_fraction,
        r.body_fraction,
        r.calipers.a / 1e3,
        r.calipers.b / 1e3,
        r.calipers.c / 1e3,
        r.calipers.b_over_a(),
        r.calipers.c_over_a(),
        r.inertia.b_over_a(),
        r.inertia.c_over_a(),
        r.class.name(),
        if r.settled { "settled" } else { "end time" },
        r.end_time,
        r.steps,
        r.wall_s
    );
    let st = r.stage_times;
    let per = r.wall_s / (r.steps as f64 * r.particles as f64) * 1e6;
    let threads = rayon::current_num_threads();
    eprintln!(
        "{per:.2} µs per particle-step of wall time on {threads} threads ({:.2} per thread); shares of the run: \
         neighbours {:.0} %, pass 1 {:.0} %, pass 2 {:.0} %, gravity {:.0} %, checks {:.0} %, analysis {:.1} %",
        per * threads as f64,
        100.0 * st.neighbours / r.wall_s,
        100.0 * st.pass1 / r.wall_s,
        100.0 * st.pass2 / r.wall_s,
        100.0 * st.gravity / r.wall_s,
        100.0 * st.checks / r.wall_s,
        100.0 * r.analysis_s / r.wall_s
    );
    let mut h = Headline {
        case: "planetesimal_collision".into(),
        resolution: serde_json::json!({"particles": r.particles, "per_body": particles}),
        measured: r.mass_fraction,
        reference: f64::NAN,
        wall_s: r.wall_s,
        steps: r.steps,
        ..Default::default()
    };
    let e = &mut h.extra;
    e.insert("quantity".into(), "M_lr / M_target".into());
    e.insert("v".into(), v.into());
    e.insert("theta".into(), theta.into());
    e.insert("body_fraction".into(), r.body_fraction.into());
    e.insert("a_caliper_m".into(), r.calipers.a.into());
    e.insert("b_caliper_m".into(), r.calipers.b.into());
    e.insert("c_caliper_m".into(), r.calipers.c.into());
    e.insert("a_inertia_m".into(), r.inertia.a.into());
    e.insert("b_inertia_m".into(), r.inertia.b.into());
    e.insert("c_inertia_m".into(), r.inertia.c.into());
    e.insert("class".into(), r.class.name().into());
    e.insert("end_time_s".into(), r.end_time.into());
    e.insert("stop".into(), if r.settled { "settled" } else { "end_time" }.into());
    e.insert("momentum_error".into(), r.momentum_error.into());
    e.insert("us_per_particle_step_per_thread".into(), (per * threads as f64).into());
    e.insert(
        "time_shares".into(),
        serde_json::json!({"neighbours": st.neighbours / r.wall_s, "pass1": st.pass1 / r.wall_s, "pass2": st.pass2 / r.wall_s,
            "gravity": st.gravity / r.wall_s, "checks": st.checks / r.wall_s, "analysis": r.analysis_s / r.wall_s}),
    );
    e.insert("angular_momentum_error".into(), r.angular_momentum_error.into());
    print(&[h], Default::default());
    Ok(())
}
