//! A 50 km basalt sphere (Tillotson, Hooke, Barnes–Hut gravity θ = 0.5)
//! built in hydrostatic equilibrium and left alone for 5 free-fall times
//! (1.2e4 s): its central pressure stays near (2/3)πGρ²R² = 2.55 MPa and
//! its r.m.s. speed below 1 m/s. `--always` recomputes gravity on every
//! evaluation instead of reusing it while particles move < 0.05 h.
//!
//! `cargo run --release --example hydrostatic_sphere [-- --always]`

use clap::Parser;
use sped::prelude::*;
use sped::summary::{Headline, print};
use sped_validation::cases::gravity::{self, HydrostaticParams};

/// A basalt sphere in hydrostatic equilibrium, left alone.
#[derive(Parser, Debug)]
struct Args {
    /// Recompute gravity on every evaluation instead of reusing it.
    #[arg(long)]
    always: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut params = HydrostaticParams::example();
    if Args::parse().always {
        params.update = UpdatePolicy::Always;
    }
    let r = gravity::hydrostatic(params)?;
    eprintln!(
        "{} particles, {} steps, {:.1} s: central pressure {:.3} MPa (analytic {:.3}), range {:.3}–{:.3} MPa; \
         max rms speed {:.3} m/s (first fifth {:.3}, last fifth {:.3}); |ΔE|/|W| {:.2e}; gravity {} full, {} reused",
        r.particles,
        r.steps,
        r.wall_s,
        r.central_pressure / 1e6,
        r.reference_pressure / 1e6,
        r.central_pressure_range.0 / 1e6,
        r.central_pressure_range.1 / 1e6,
        r.max_rms_velocity,
        r.rms_first_last.0,
        r.rms_first_last.1,
        r.energy_error,
        r.gravity.full,
        r.gravity.reused
    );
    let mut h = Headline {
        case: "hydrostatic_sphere/central_pressure".into(),
        resolution: serde_json::json!({"particles": r.particles, "dx_m": params.dx}),
        measured: r.central_pressure,
        reference: r.reference_pressure,
        wall_s: r.wall_s,
        steps: r.steps,
        ..Default::default()
    };
    h.extra.insert("central_pressure_min".into(), r.central_pressure_range.0.into());
    h.extra.insert("central_pressure_max".into(), r.central_pressure_range.1.into());
    h.extra.insert("max_rms_velocity".into(), r.max_rms_velocity.into());
    h.extra.insert("rms_velocity_first_fifth".into(), r.rms_first_last.0.into());
    h.extra.insert("rms_velocity_last_fifth".into(), r.rms_first_last.1.into());
    h.extra.insert("energy_error_over_binding".into(), r.energy_error.into());
    h.extra.insert("gravity_full".into(), r.gravity.full.into());
    h.extra.insert("gravity_reused".into(), r.gravity.reused.into());
    h.extra.insert("duration_s".into(), params.duration.into());
    print(&[h], Default::default());
    Ok(())
}
