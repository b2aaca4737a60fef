//! The oscillating plate (Gray, Monaghan & Swift 2001): period against
//! thin-plate theory (0.2541 s) at dx = H/10, in the total-Lagrangian
//! solver for elastic structures (the headline) and in the
//! updated-Lagrangian solver the collisions use; `--convergence` adds H/5
//! and H/20 with the run time of each.
//!
//! `cargo run --release --example oscillating_plate [-- --convergence] [--formulation both|total|updated] [--rows N] [--h H] [--hourglass A] [--epsilon E] [--correction none|velocity|full|quadratic]`
//!
//! `--rows N` runs dx = H/N alone; `--h` is h/dx (1.3); `--hourglass` the
//! total-Lagrangian hourglass stiffness (1); `--epsilon E` the
//! updated-Lagrangian artificial stress's strength (0.3, Gray et al. 2001;
//! 0 turns it off) and `--correction` its kernel-gradient correction
//! (velocity gradient).

use clap::{Parser, ValueEnum};
use sped::parse::{non_negative, positive};
use sped::plot::{self, Scale, Series};
use sped::summary::{Headline, print};
use sped_validation::cases::oscillating_plate::{self, Formulation, PlateParams};
use sped_validation::output;

/// Which solver runs the plate.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum FormulationArg {
    Both,
    Total,
    Updated,
}

/// The updated-Lagrangian solver's kernel-gradient correction.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum CorrectionArg {
    None,
    Velocity,
    Full,
    Quadratic,
}

/// The oscillating plate against thin-plate theory.
#[derive(Parser, Debug)]
#[command(about = "The oscillating plate (Gray, Monaghan & Swift 2001): period against thin-plate theory")]
struct Args {
    /// Add dx = H/5 and H/20, with the run time of each.
    #[arg(long)]
    convergence: bool,
    /// Run dx = H/N alone.
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..))]
    rows: Option<u32>,
    /// Which solver.
    #[arg(long, value_enum, default_value = "both")]
    formulation: FormulationArg,
    /// h/dx.
    #[arg(long, default_value_t = 1.3, value_parser = positive)]
    h: f64,
    /// The total-Lagrangian hourglass stiffness.
    #[arg(long, default_value_t = 1.0, value_parser = non_negative)]
    hourglass: f64,
    /// The updated-Lagrangian artificial stress's strength (0: off).
    #[arg(long, default_value_t = 0.3, value_parser = non_negative)]
    epsilon: f64,
    /// The updated-Lagrangian kernel-gradient correction.
    #[arg(long, value_enum, default_value = "velocity")]
    correction: CorrectionArg,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let rows: Vec<usize> = match args.rows {
        Some(r) => vec![r as usize],
        None if args.convergence => vec![10, 5, 20],
        None => vec![10],
    };
    let (epsilon, h_over_dx, hourglass) = (args.epsilon, args.h, args.hourglass);
    let formulations = match args.formulation {
        FormulationArg::Total => vec![Formulation::TotalLagrangian],
        FormulationArg::Updated => vec![Formulation::UpdatedLagrangian],
        FormulationArg::Both => vec![Formulation::TotalLagrangian, Formulation::UpdatedLagrangian],
    };
    let kernel_correction = match args.correction {
        CorrectionArg::None => sped::prelude::KernelCorrection::None,
        CorrectionArg::Full => sped::prelude::KernelCorrection::Full,
        CorrectionArg::Quadratic => sped::prelude::KernelCorrection::Quadratic,
        CorrectionArg::Velocity => sped::prelude::KernelCorrection::VelocityGradient,
    };
    let mut runs = Vec::new();
    let mut csv = String::from("formulation,rows,t_s,tip_deflection_m\n");
    let mut series = Vec::new();
    for (formulation, r) in formulations.iter().flat_map(|&f| rows.iter().map(move |&r| (f, r))) {
        let params = PlateParams {
            formulation,
            hourglass,
            rows: r,
            artificial_stress: epsilon > 0.0,
            artificial_stress_epsilon: epsilon,
            h_over_dx,
            kernel_correction,
            ..PlateParams::example()
        };
        eprintln!("oscillating_plate: {}, dx = H/{r} ...", formulation.name());
        let res = oscillating_plate::run(params)?;
        eprintln!(
            "  period {:.4} s (thin plate {:.4} s), tip amplitude {:.2e} m, {} particles, {} steps, {:.1} s, energy error {:.2e}",
            res.period, res.reference, res.amplitude, res.particles, res.steps, res.wall_s, res.energy_error
        );
        for &(t, y) in &res.tip_history {
            csv.push_str(&format!("{},{r},{t:e},{y:e}\n", formulation.name()));
        }
        series.push(Series {
            name: format!("{}, H/{r}: T = {:.4} s", formulation.name().replace('_', "-"), res.period),
            points: res.tip_history.clone(),
        });
        let mut h = Headline {
            case: "oscillating_plate".into(),
            resolution: serde_json::json!({"rows": r, "dx_m": oscillating_plate::THICKNESS / r as f64, "particles": res.particles}),
            measured: res.period,
            reference: res.reference,
            wall_s: res.wall_s,
            steps: res.steps,
            ..Default::default()
        };
        h.extra.insert("quantity".into(), "period (s)".into());
        h.extra.insert("formulation".into(), formulation.name().into());
        h.extra.insert("vf".into(), params.vf.into());
        h.extra.insert("tip_amplitude_m".into(), res.amplitude.into());
        h.extra.insert("energy_error".into(), res.energy_error.into());
        runs.push(h);
    }
    let vf = PlateParams::example().vf;
    let end = series.iter().flat_map(|s| s.points.last()).map(|p| p.0).fold(0.0, f64::max);
    series.push(Series {
        name: format!("thin plate: T = {:.4} s", oscillating_plate::thin_plate_period()),
        points: (0..=200)
            .map(|k| end * k as f64 / 200.0)
            .map(|t| (t, oscillating_plate::thin_plate_tip(t, vf)))
            .collect(),
    });
    let dir = output::dir("oscillating_plate");
    std::fs::create_dir_all(&dir)?;
    plot::write_text(&dir.join("tip_deflection.csv"), &csv)?;
    plot::plot(
        &dir.join("tip_deflection.svg"),
        "Oscillating plate (V_f = 0.01): tip deflection",
        "t (s)",
        "tip deflection (m)",
        (Scale::Linear, Scale::Linear),
        &series,
    )?;
    eprintln!("oscillating_plate: wrote {}/tip_deflection.{{csv,svg,png}}", dir.display());
    print(&runs, Default::default());
    Ok(())
}
