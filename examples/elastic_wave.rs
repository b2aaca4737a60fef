//! A longitudinal pulse in a basalt bar: front speed against c_L (periodic
//! sides, uniaxial strain) and against the bar speed (free thin bar).
//!
//! `cargo run --release --example elastic_wave`

use clap::Parser;
use sped::summary::{Headline, print};
use sped_validation::cases::elastic_wave::{self, Sides, WaveParams};

/// This example takes no options (`--help` describes it).
#[derive(Parser, Debug)]
#[command(about = "A longitudinal pulse in a basalt bar: front speed against c_L and the bar speed")]
struct Args {}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    Args::parse();
    let mut runs = Vec::new();
    for (sides, name) in [(Sides::Periodic, "uniaxial_strain"), (Sides::Free, "thin_bar")] {
        eprintln!("elastic_wave: {name} ...");
        let r = elastic_wave::run(WaveParams::example(sides))?;
        eprintln!(
            "  speed {:.1} m/s, reference {:.1} m/s, {} particles, {} steps, {:.1} s",
            r.speed, r.reference, r.particles, r.steps, r.wall_s
        );
        let mut h = Headline {
            case: format!("elastic_wave/{name}"),
            resolution: serde_json::json!({"particles": r.particles, "dx_m": WaveParams::example(sides).dx}),
            measured: r.speed,
            reference: r.reference,
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        h.extra.insert("quantity".into(), "front speed (m/s)".into());
        runs.push(h);
    }
    print(&runs, Default::default());
    Ok(())
}
