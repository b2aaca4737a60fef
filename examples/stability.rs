//! Stiff and extreme cases, each printing what happened (finished, or the
//! typed error it stopped with), and a table for `docs/verification.md`.
//!
//! `cargo run --release --example stability [-- --quick]`

use clap::Parser;
use sped_validation::cases::stability::{self, Outcome};

/// Stiff and extreme cases.
#[derive(Parser, Debug)]
#[command(about = "Stiff and extreme cases: what each run did (finished, or the typed error it stopped with)")]
struct Args {
    /// Each case at a tenth of its steps or particles.
    #[arg(long)]
    quick: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = Args::parse().quick;
    let k = if quick { 10 } else { 1 };
    let runs: Vec<Outcome> = vec![
        stability::expansion_into_vacuum(2000 / k)?,
        stability::slow_spin(100_000 / k)?,
        stability::extreme_poisson(1e9, 1e11, 2000 / k)?,
        stability::extreme_poisson(1e12, 1e9, 2000 / k)?,
        stability::hypervelocity_impact(2000 / k)?,
        stability::rubble_pile(2000 / k)?,
    ];
    println!("| case | particles | steps | energy error | momentum error | outcome | NaN/Inf reached | note |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &runs {
        println!(
            "| {} | {} | {} | {:.2e} | {:.2e} | {} | {} | {} |",
            r.case,
            r.particles,
            r.steps,
            r.energy_error,
            r.momentum_error,
            r.outcome,
            if r.non_finite { "yes" } else { "no" },
            r.note
        );
    }
    let clean = runs.iter().filter(|r| !r.non_finite).count();
    println!(
        "{}",
        serde_json::json!({"case": "stability", "resolution": {"cases": runs.len()}, "measured": clean, "reference": runs.len(),
            "rel_err": (runs.len() - clean) as f64 / runs.len() as f64, "quantity": "cases that never reached NaN/Inf",
            "wall_s": 0.0, "steps": runs.iter().map(|r| r.steps).sum::<u64>(),
            "runs": runs.iter().map(|r| serde_json::json!({"case": r.case, "steps": r.steps, "energy_error": r.energy_error, "outcome": r.outcome, "note": r.note})).collect::<Vec<_>>()})
    );
    Ok(())
}
