//! Two small self-gravitating bodies ten radii apart on a circular orbit:
//! the time for their separation to turn by 2π against the Kepler period.
//!
//! `cargo run --release --example kepler_orbit`

use clap::Parser;
use sped::summary::{Headline, print};
use sped_validation::cases::gravity::{self, KeplerParams};

/// This example takes no options (`--help` describes it).
#[derive(Parser, Debug)]
#[command(about = "Two self-gravitating bodies on a circular orbit: period against Kepler's")]
struct Args {}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    Args::parse();
    let params = KeplerParams::example();
    let r = gravity::kepler(params)?;
    eprintln!(
        "{} particles, {} steps, {:.1} s: period {:.4} (Kepler {:.4}), orbit energy error {:.2e}",
        r.particles, r.steps, r.wall_s, r.period, r.reference, r.energy_error
    );
    let mut h = Headline {
        case: "kepler_orbit/period".into(),
        resolution: serde_json::json!({"particles": r.particles, "dx_over_radius": params.dx}),
        measured: r.period,
        reference: r.reference,
        wall_s: r.wall_s,
        steps: r.steps,
        ..Default::default()
    };
    h.extra.insert("units".into(), "G = 1, body mass ≈ 1, body radius 1".into());
    h.extra.insert("orbit_energy_error".into(), r.energy_error.into());
    print(&[h], Default::default());
    Ok(())
}
