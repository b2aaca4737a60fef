//! The Evrard (1988) collapse of a cold gas sphere under its own gravity:
//! the total energy K + U + W must stay what it was. Writes the energy
//! history (CSV and plot) to `output/evrard_collapse/`.
//!
//! `cargo run --release --example evrard_collapse -- [--particles N] [--end T] [--gravity direct|tree] [--density continuity|summation]`
//!
//! `--convergence` runs 1 200, 2 500 and 5 000 particles (tree gravity) and
//! plots the relative change of the total energy of all three.

use clap::{Parser, ValueEnum};
use sped::plot::{self, Scale, Series};
use sped::prelude::DensityMode;
use sped::summary::{Headline, print};
use sped_validation::cases::evrard::{self, EvrardGravity, EvrardParams};
use sped_validation::output;

#[derive(Copy, Clone, Debug, ValueEnum)]
enum GravityArg {
    Direct,
    Tree,
}

#[derive(Copy, Clone, Debug, ValueEnum)]
enum DensityArg {
    Continuity,
    Summation,
}

/// The Evrard collapse.
#[derive(Parser, Debug)]
#[command(about = "The Evrard collapse: energy conservation of self-gravitating SPH")]
struct Args {
    /// About this many particles.
    #[arg(long, default_value_t = 1200)]
    particles: usize,
    /// End time (units of sqrt(R³/GM)).
    #[arg(long, default_value_t = 3.0)]
    end: f64,
    /// Courant factor.
    #[arg(long, default_value_t = 0.3)]
    courant: f64,
    /// Gravity solver.
    #[arg(long, value_enum, default_value = "direct")]
    gravity: GravityArg,
    /// Opening angle of the tree.
    #[arg(long, default_value_t = 0.5)]
    theta: f64,
    /// Density.
    #[arg(long, value_enum, default_value = "continuity")]
    density: DensityArg,
    /// h = eta (m/ρ)^(1/3).
    #[arg(long, default_value_t = 1.2)]
    eta: f64,
    /// Keep the initial smoothing lengths.
    #[arg(long)]
    constant_h: bool,
    /// Run 1 200, 2 500 and 5 000 particles and plot them together.
    #[arg(long)]
    convergence: bool,
}

fn convergence(a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let dir = output::dir("evrard_collapse");
    std::fs::create_dir_all(&dir)?;
    let mut series = Vec::new();
    let mut runs = Vec::new();
    let mut csv = String::from("particles,W0,U0,E0,max_energy_error,steps,wall_s\n");
    for n in [1200, 2500, 5000] {
        let mut p = EvrardParams::new(n);
        p.end_time = a.end;
        p.courant = a.courant;
        p.gravity = EvrardGravity::Tree(a.theta);
        let r = evrard::run(p)?;
        let i = r.initial();
        let e0 = i.total();
        eprintln!(
            "{} particles: W0 {:.5} (−2/3), U0 {:.5}, E0 {:.5}; max |ΔE|/|E0| {:.2e}; {} steps, {:.0} s",
            r.particles, i.potential, i.internal, e0, r.energy_error, r.steps, r.wall_s
        );
        csv.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            r.particles, i.potential, i.internal, e0, r.energy_error, r.steps, r.wall_s
        ));
        series.push(Series {
            name: format!("{} particles", r.particles),
            points: r.history.iter().map(|s| (s.time, (s.total() - e0) / e0.abs())).collect(),
        });
        let mut h = Headline {
            case: "evrard_collapse".into(),
            resolution: serde_json::json!({"particles": r.particles}),
            measured: r.history.last().map_or(f64::NAN, |s| s.total()),
            reference: e0,
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        h.extra.insert("max_energy_error".into(), r.energy_error.into());
        h.extra.insert("W0".into(), i.potential.into());
        runs.push(h);
    }
    plot::write_text(&dir.join("convergence.csv"), &csv)?;
    plot::plot(
        &dir.join("convergence.svg"),
        "Evrard collapse: relative change of the total energy",
        "t (sqrt(R³/GM))",
        "(E − E0)/|E0|",
        (Scale::Linear, Scale::Linear),
        &series,
    )?;
    print(&runs, Default::default());
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    if a.convergence {
        return convergence(&a);
    }
    let mut p = EvrardParams::new(a.particles);
    p.end_time = a.end;
    p.courant = a.courant;
    p.eta = a.eta;
    p.constant_h = a.constant_h;
    p.gravity = match a.gravity {
        GravityArg::Direct => EvrardGravity::Direct,
        GravityArg::Tree => EvrardGravity::Tree(a.theta),
    };
    p.density = match a.density {
        DensityArg::Continuity => DensityMode::Continuity,
        DensityArg::Summation => DensityMode::Summation,
    };
    let r = evrard::run(p)?;
    let i = r.initial();
    eprintln!(
        "{} particles: W0 {:.5} (exact −2/3), U0 {:.5} (0.05), E0 {:.5} (−0.61667); max |ΔE|/|E0| {:.3e}; {} steps, {:.1} s",
        r.particles,
        i.potential,
        i.internal,
        i.total(),
        r.energy_error,
        r.steps,
        r.wall_s
    );
    let dir = output::dir("evrard_collapse");
    std::fs::create_dir_all(&dir)?;
    let mut csv = String::from("time,kinetic,internal,potential,total\n");
    for s in &r.history {
        csv.push_str(&format!("{},{},{},{},{}\n", s.time, s.kinetic, s.internal, s.potential, s.total()));
    }
    let tag = format!("{}_{:?}_{:?}", r.particles, a.gravity, a.density).to_lowercase();
    plot::write_text(&dir.join(format!("energy_{tag}.csv")), &csv)?;
    let line = |name: &str, f: &dyn Fn(&evrard::EvrardSample) -> f64| Series {
        name: name.into(),
        points: r.history.iter().map(|s| (s.time, f(s))).collect(),
    };
    plot::plot(
        &dir.join(format!("energy_{tag}.svg")),
        &format!("Evrard collapse, {} particles: max |ΔE|/|E0| = {:.2e}", r.particles, r.energy_error),
        "t (sqrt(R³/GM))",
        "energy (GM²/R)",
        (Scale::Linear, Scale::Linear),
        &[
            line("kinetic", &|s| s.kinetic),
            line("internal", &|s| s.internal),
            line("gravitational", &|s| s.potential),
            line("total", &|s| s.total()),
        ],
    )?;
    let mut h = Headline {
        case: "evrard_collapse".into(),
        resolution: serde_json::json!({"particles": r.particles}),
        measured: r.history.last().map_or(f64::NAN, |s| s.total()),
        reference: i.total(),
        wall_s: r.wall_s,
        steps: r.steps,
        ..Default::default()
    };
    h.extra.insert("quantity".into(), "total energy at the end against the start".into());
    h.extra.insert("max_energy_error".into(), r.energy_error.into());
    h.extra.insert("W0".into(), i.potential.into());
    h.extra.insert("U0".into(), i.internal.into());
    print(&[h], Default::default());
    Ok(())
}
