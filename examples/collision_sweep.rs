//! The v–θ sweep of planetesimal collisions, resumable and addressable by
//! case index, and its maps.
//!
//! ```text
//! cargo run --release --example collision_sweep -- [--grid small|full] [--particles N] [--index I] [--csv PATH]
//! cargo run --release --example collision_sweep -- --report [--csv PATH]
//! ```
//! Cases are numbered row-major over (v, θ); `--index I` runs case I only
//! (a job array), otherwise every case not yet in the CSV runs in turn.
//! `--report` draws `mass_fraction.svg` and `shape_class.svg` beside the CSV
//! with the seed's lines v = 100 m/s, v sin θ = 30 m/s and θ = 30° (black)
//! and this library's estimates of the first two (blue).

use clap::{CommandFactory, Parser, ValueEnum};
use sped::collision::sweep::{self, Grid};
use sped::collision::{self, CollisionParams};
use sped_validation::output;
use std::path::PathBuf;

/// Which (v, θ) grid to sweep.
#[derive(Copy, Clone, Debug, ValueEnum)]
enum GridName {
    /// The small grid.
    Small,
    /// The full grid of the seed's figure.
    Full,
}

/// The v–θ sweep of planetesimal collisions, resumable, and its maps.
#[derive(Parser, Debug)]
struct Args {
    /// The grid of cases.
    #[arg(long, value_enum, default_value_t = GridName::Small)]
    grid: GridName,
    /// Particles per body (at least 50).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(50..))]
    particles: u64,
    /// Run only case I (row-major over v, θ), for job arrays.
    #[arg(long)]
    index: Option<usize>,
    /// The results CSV (appended; cases already in it are skipped).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Draw the maps from the CSV instead of running cases.
    #[arg(long)]
    report: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let csv: PathBuf = args.csv.unwrap_or_else(|| output::dir("collision_sweep").join("sweep.csv"));
    if args.report {
        return sped::plot::sweep_report(&csv);
    }
    let grid = match args.grid {
        GridName::Full => Grid::full(),
        GridName::Small => Grid::small(),
    };
    let particles = args.particles as usize;
    let only = args.index;
    if let Some(i) = only
        && i >= grid.len()
    {
        let message = format!("--index {i} is beyond the grid's {} cases (0..{})", grid.len(), grid.len());
        Args::command().error(clap::error::ErrorKind::ValueValidation, message).exit();
    }
    let start = std::time::Instant::now();
    let params = |v, th| {
        let mut p = CollisionParams::new(particles, v, th);
        p.progress = false;
        p
    };
    // Every case of the grid has the key of the first (the speed and angle
    // are not in it).
    let key = sweep::CaseKey::of(&params(200.0, 15.0));
    let n = sweep::run(&csv, &grid, &key, only, |v, th| -> Result<String, Box<dyn std::error::Error>> {
        let r = collision::run(&params(v, th))?;
        eprintln!("v = {v}, θ = {th}: M_lr/M_target {:.3}, {}, {:.0} s", r.mass_fraction, r.class.name(), r.wall_s);
        Ok(sweep::line(v, th, &key, &r))
    })?;
    println!(
        "{}",
        serde_json::json!({"case": "collision_sweep", "resolution": {"particles_per_body": particles, "cases": grid.len()},
            "measured": n, "reference": grid.len(), "rel_err": serde_json::Value::Null, "quantity": "cases run this sitting",
            "wall_s": start.elapsed().as_secs_f64(), "steps": 0, "csv": csv.display().to_string()})
    );
    Ok(())
}
