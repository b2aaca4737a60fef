//! Collapse of a fully damaged granular column (Jutzi 2015 friction,
//! μ_d = 0.382) for aspect ratios a ∈ {0.5, 1, 2, 4, 8}: runout
//! (L∞ − L0)/L0 beside Lube et al. (2005), deposit profiles as CSV and SVG
//! in `output/cliff_collapse/`.
//!
//! `cargo run --release --example cliff_collapse [-- --aspects 1,4]`

use clap::Parser;
use sped::parse::positive;
use sped::plot::{self, Scale, Series};
use sped::summary::{Headline, print};
use sped_validation::cases::granular::{self, GranularParams, lube_runout};
use sped_validation::output;

/// Granular column collapse against Lube et al. (2005).
#[derive(Parser, Debug)]
struct Args {
    /// Aspect ratios H0/L0 of the columns, comma-separated (each > 0).
    #[arg(long, value_delimiter = ',', default_values_t = [0.5, 1.0, 2.0, 4.0, 8.0], value_parser = positive)]
    aspects: Vec<f64>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let aspects = Args::parse().aspects;
    let dir = output::dir("cliff_collapse");
    let mut runs = Vec::new();
    let mut series = Vec::new();
    let mut csv = String::from("aspect,x_over_L0,height_over_L0\n");
    for &a in &aspects {
        let r = granular::run(GranularParams::column(a))?;
        let reference = lube_runout(a);
        eprintln!(
            "a = {a}: runout {:.3} (Lube {:.3}), final height {:.3} L0, {} particles, {} detached, KE/PE {:.1e}, {} steps, {:.1} s",
            r.runout(),
            reference,
            r.final_height,
            r.particles,
            r.detached,
            r.kinetic_over_potential,
            r.steps,
            r.wall_s
        );
        for (x, y) in &r.profile {
            csv += &format!("{a},{x:.5},{y:.5}\n");
        }
        series.push(Series { name: format!("a = {a}"), points: r.profile.clone() });
        let mut h = Headline {
            case: format!("cliff_collapse/runout_a{a}"),
            resolution: serde_json::json!({"particles": r.particles}),
            measured: r.runout(),
            reference,
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        h.extra.insert("aspect".into(), a.into());
        h.extra.insert("final_height_over_L0".into(), r.final_height.into());
        h.extra.insert("detached".into(), r.detached.into());
        h.extra.insert("kinetic_over_potential".into(), r.kinetic_over_potential.into());
        h.extra.insert("pass_mark".into(), if a == 1.0 || a == 4.0 { "within 20 %" } else { "reported only" }.into());
        runs.push(h);
    }
    plot::write_text(&dir.join("profiles.csv"), &csv)?;
    plot::plot(
        &dir.join("profiles.svg"),
        "Column collapse, μ_d = 0.382: deposits at rest",
        "x / L0",
        "height / L0",
        (Scale::Linear, Scale::Linear),
        &series,
    )?;
    print(&runs, Default::default());
    Ok(())
}
