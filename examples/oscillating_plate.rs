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

use sped_validation::cases::oscillating_plate::{self, Formulation, PlateParams};
use sped_validation::output::{self, Scale, Series};
use sped_validation::summary::{Headline, print};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let convergence = args.iter().any(|a| a == "--convergence");
    let rows: Vec<usize> = match arg("--rows").and_then(|r| r.parse().ok()) {
        Some(r) => vec![r],
        None if convergence => vec![10, 5, 20],
        None => vec![10],
    };
    let epsilon: f64 = arg("--epsilon").and_then(|e| e.parse().ok()).unwrap_or(0.3);
    let h_over_dx: f64 = arg("--h").and_then(|e| e.parse().ok()).unwrap_or(1.3);
    let hourglass: f64 = arg("--hourglass").and_then(|e| e.parse().ok()).unwrap_or(1.0);
    let formulations = match arg("--formulation").as_deref() {
        Some("total") => vec![Formulation::TotalLagrangian],
        Some("updated") => vec![Formulation::UpdatedLagrangian],
        _ => vec![Formulation::TotalLagrangian, Formulation::UpdatedLagrangian],
    };
    let kernel_correction = match arg("--correction").as_deref() {
        Some("none") => sped::prelude::KernelCorrection::None,
        Some("full") => sped::prelude::KernelCorrection::Full,
        Some("quadratic") => sped::prelude::KernelCorrection::Quadratic,
        _ => sped::prelude::KernelCorrection::VelocityGradient,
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
    output::write_text(&dir.join("tip_deflection.csv"), &csv)?;
    output::plot(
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
