//! Two rubber rings collide, bounce and separate (Gray, Monaghan & Swift
//! 2001). With the artificial stress they stay whole; without it the same
//! detector reports the tearing of the tensile instability.
//!
//! `cargo run --release --example rubber_rings`

use clap::Parser;
use sped::summary::{Headline, print};
use sped_validation::cases::rubber_rings::{self, RingParams};

/// This example takes no options (`--help` describes it).
#[derive(Parser, Debug)]
#[command(
    about = "Two rubber rings collide and separate (Gray, Monaghan & Swift 2001), with and without artificial stress"
)]
struct Args {}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    Args::parse();
    let mut runs = Vec::new();
    for remedy in [true, false] {
        let params = RingParams::example(remedy);
        let r = rubber_rings::run(params)?;
        for (k, ring) in r.rings.iter().enumerate() {
            eprintln!(
                "remedy={remedy} ring {k}: max gap {:.2} dx, {} pieces, {} detached, vx {:+.4} -> {:+.4} ({})",
                ring.max_gap,
                ring.pieces,
                ring.detached,
                ring.vx_start,
                ring.vx_end,
                if ring.whole() && ring.reversed() { "whole, bounced" } else { "TORN or not bounced" }
            );
        }
        eprintln!(
            "  energy error {:.2e} of KE0, {} particles, {} steps, {:.1} s",
            r.energy_error, r.particles, r.steps, r.wall_s
        );
        let whole = r.rings.iter().all(|g| g.whole() && g.reversed());
        let mut h = Headline {
            case: format!("rubber_rings/{}", if remedy { "artificial_stress" } else { "no_remedy" }),
            resolution: serde_json::json!({"particles": r.particles, "dx": params.dx, "h_over_dx": params.h_over_dx}),
            measured: r.rings.iter().map(|g| g.max_gap).fold(0.0, f64::max),
            reference: 2.0,
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        h.extra.insert(
            "quantity".into(),
            "largest nearest-neighbour gap within a ring (spacings); whole if <= reference".into(),
        );
        h.extra.insert("whole_and_bounced".into(), whole.into());
        h.extra.insert("pieces".into(), serde_json::json!([r.rings[0].pieces, r.rings[1].pieces]));
        h.extra.insert("energy_error".into(), r.energy_error.into());
        runs.push(h);
    }
    print(&runs, Default::default());
    Ok(())
}
