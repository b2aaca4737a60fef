//! Conservation of mass, momentum, angular momentum and energy in a free 3D
//! body with random initial velocities on a rigid spin, 1000 steps; the
//! angular momentum is measured against the body's own. Solids with the
//! consistent form (the default) and with the plain gradient.
//!
//! `cargo run --release --example conservation`

use clap::Parser;
use sped::prelude::KernelCorrection;
use sped::summary::{Headline, print};
use sped_validation::cases::conservation::{self, ConservationParams};

/// This example takes no options (`--help` describes it).
#[derive(Parser, Debug)]
#[command(about = "Conservation of mass, momentum, angular momentum and energy in a spinning free body")]
struct Args {}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    Args::parse();
    let mut runs = Vec::new();
    // A fluid (μ = 0): central forces, so angular momentum to round-off.
    let fluid = conservation::run(ConservationParams::new(12, 0.0))?;
    eprintln!(
        "fluid  N={:5}: |dP|/P {:.2e}  |dL|/L {:.2e}  |dE|/KE {:.2e}",
        fluid.particles, fluid.momentum_error, fluid.angular_momentum_error, fluid.energy_error
    );
    let mut h = Headline {
        case: "conservation/fluid_angular_momentum".into(),
        resolution: serde_json::json!({"particles": fluid.particles}),
        measured: fluid.angular_momentum_error,
        reference: 1e-10,
        wall_s: fluid.wall_s,
        steps: fluid.steps,
        ..Default::default()
    };
    h.extra.insert("momentum_error".into(), fluid.momentum_error.into());
    h.extra.insert("energy_error".into(), fluid.energy_error.into());
    h.extra.insert("note".into(), "measured and reference are bounds: pass if measured < reference".into());
    runs.push(h);
    // A solid: angular momentum to round-off with the consistent form; with
    // the plain gradient it drifts at the discretisation error.
    for (cells, kernel_correction) in
        [8, 12, 16].into_iter().flat_map(|c| [(c, KernelCorrection::Consistent), (c, KernelCorrection::None)])
    {
        let r = conservation::run(ConservationParams { kernel_correction, ..ConservationParams::new(cells, 22.7e9) })?;
        eprintln!(
            "solid ({kernel_correction:?}) N={:5}: |dP|/P {:.2e}  |dL|/L {:.2e}  |dE|/KE {:.2e}  ({:.1} s)",
            r.particles, r.momentum_error, r.angular_momentum_error, r.energy_error, r.wall_s
        );
        let mut h = Headline {
            case: "conservation/solid_momentum".into(),
            resolution: serde_json::json!({"particles": r.particles, "kernel_correction": format!("{kernel_correction:?}")}),
            measured: r.momentum_error,
            reference: 1e-10,
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        h.extra.insert("angular_momentum_drift".into(), r.angular_momentum_error.into());
        h.extra.insert("energy_error".into(), r.energy_error.into());
        runs.push(h);
    }
    print(&runs, Default::default());
    Ok(())
}
