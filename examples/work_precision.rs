//! Work–precision: error against run time and particle count for the cases
//! with an exact or analytic reference, for each kernel (at equal neighbour
//! number) and each integrator, with a time-step-factor scan, fitted
//! convergence orders, CSV and log–log SVG plots in
//! `output/work_precision/`, and the table of `docs/verification.md`'s
//! work–precision section regenerated from the runs.
//!
//! `cargo run --release --example work_precision [-- --quick] [--plate] [--from-csv PATH]`
//!
//! `--from-csv` rebuilds the table, the plots and the docs section from the CSV
//! of an earlier run without running anything.

use clap::Parser;
use sped::kernels::Kernel;
use sped::plot::{self, Scale, Series};
use sped::prelude::*;
use sped_validation::cases::elastic_wave::{self, Sides, WaveParams};
use sped_validation::cases::granular::{self, GranularParams};
use sped_validation::cases::gravity;
use sped_validation::cases::linear_fit;
use sped_validation::cases::oscillating_plate::{self, PlateParams};
use sped_validation::cases::rubber_rings::{self, RingParams};
use sped_validation::cases::sod;
use sped_validation::output;
use std::fmt::Write as _;

/// One measured point.
#[derive(Clone, Debug)]
struct Point {
    case: &'static str,
    method: String,
    particles: usize,
    error: f64,
    wall_s: f64,
}

fn sod_points<K: Kernel, I: Integrator + Default>(
    name: &str,
    resolutions: &[usize],
    out: &mut Vec<Point>,
) -> Result<(), SpedError> {
    for &n in resolutions {
        let r = sod::run::<K, I>(n, 5.0, 0.3)?;
        eprintln!(
            "sod {name} n={n}: L1 {:.3e} ({} particles, {} steps, {:.2} s)",
            r.l1_density, r.particles, r.steps, r.wall_s
        );
        out.push(Point {
            case: "sod_l1_density",
            method: name.into(),
            particles: r.particles,
            error: r.l1_density,
            wall_s: r.wall_s,
        });
    }
    Ok(())
}

/// P-wave speed error at pulse widths of `widths` spacings (bar 25 pulse
/// widths long, periodic sides), kernel `K` at the cubic spline's neighbour
/// number for h = 1.3 dx.
fn wave_points<K: Kernel, I: Integrator + Default>(
    name: &str,
    widths: &[f64],
    out: &mut Vec<Point>,
) -> Result<(), SpedError> {
    let neighbours = sped::kernels::neighbours_for_smoothing_length::<CubicSpline, D3>(1.3);
    let h_over_dx = smoothing_length_for_neighbours::<K, D3>(neighbours, 1.0);
    for &w in widths {
        let p = WaveParams {
            length_cells: (25.0 * w) as usize,
            pulse_width_cells: w,
            h_over_dx,
            ..WaveParams::example(Sides::Periodic)
        };
        let r = elastic_wave::run_with::<K, I>(p)?;
        let err = (r.speed - r.reference).abs() / r.reference;
        eprintln!(
            "wave {name} width {w}: {:.1} m/s, error {err:.3e} ({} particles, {:.1} s)",
            r.speed, r.particles, r.wall_s
        );
        out.push(Point {
            case: "p_wave_speed",
            method: name.into(),
            particles: r.particles,
            error: err,
            wall_s: r.wall_s,
        });
    }
    Ok(())
}

/// Bending period error of the oscillating plate at `rows` particles across,
/// kernel `K` at the cubic spline's 2D neighbour number for h = 1.3 dx.
fn plate_points<K: Kernel, I: Integrator + Default>(
    name: &str,
    rows: &[usize],
    out: &mut Vec<Point>,
) -> Result<(), SpedError> {
    let neighbours = sped::kernels::neighbours_for_smoothing_length::<CubicSpline, D2>(1.3);
    let h_over_dx = smoothing_length_for_neighbours::<K, D2>(neighbours, 1.0);
    for &r in rows {
        let res = oscillating_plate::run_with::<K, I>(PlateParams { rows: r, h_over_dx, ..PlateParams::example() })?;
        out.push(plate_point(name, r, &res));
    }
    Ok(())
}

/// One plate run as a point: its period error against thin-plate theory.
fn plate_point(name: &str, rows: usize, res: &oscillating_plate::PlateResult) -> Point {
    let err = (res.period - res.reference).abs() / res.reference;
    eprintln!("plate {name} rows {rows}: period {:.4} s, error {err:.3e} ({:.1} s)", res.period, res.wall_s);
    Point { case: "plate_period", method: name.into(), particles: res.particles, error: err, wall_s: res.wall_s }
}

/// The same plate in the total-Lagrangian solver (leapfrog at half its
/// stability limit, hourglass α = 1, no viscosity or artificial stress).
fn plate_tl_points<K: Kernel>(name: &str, rows: &[usize], out: &mut Vec<Point>) -> Result<(), SpedError> {
    let neighbours = sped::kernels::neighbours_for_smoothing_length::<CubicSpline, D2>(1.3);
    let h_over_dx = smoothing_length_for_neighbours::<K, D2>(neighbours, 1.0);
    for &r in rows {
        let res = oscillating_plate::run_total_lagrangian::<K>(PlateParams {
            rows: r,
            h_over_dx,
            ..PlateParams::total_lagrangian()
        })?;
        out.push(plate_point(name, r, &res));
    }
    Ok(())
}

/// Observed order: slope of log error against log spacing (N^{-1/d}).
fn order(points: &[&Point], dim: f64) -> f64 {
    let x: Vec<f64> = points.iter().map(|p| -(p.particles as f64).ln() / dim).collect();
    let y: Vec<f64> = points.iter().map(|p| p.error.ln()).collect();
    linear_fit(&x, &y).0
}

/// The cases of the table, in order.
const CASES: [&str; 9] = [
    "sod_l1_density",
    "sod_courant_scan",
    "p_wave_speed",
    "plate_period",
    "tree_force_p99",
    "sphere_binding_energy",
    "cliff_runout_a1",
    "cliff_runout_a4",
    "rubber_rings_energy",
];

/// Read the points of an earlier run back from its CSV.
fn read_points(path: &std::path::Path) -> Result<Vec<Point>, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path)?;
    let mut pts = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || format!("{}: line {}: expected case,method,particles,error,wall_s", path.display(), k + 1);
        if f.len() != 5 {
            return Err(bad().into());
        }
        let case = CASES.iter().find(|c| **c == f[0]).ok_or_else(bad)?;
        pts.push(Point {
            case,
            method: f[1].to_string(),
            particles: f[2].parse()?,
            error: f[3].parse()?,
            wall_s: f[4].parse()?,
        });
    }
    Ok(pts)
}

/// Run every case.
fn measure(quick: bool, plate: bool, res: &[usize]) -> Result<Vec<Point>, Box<dyn std::error::Error>> {
    let res = res.to_vec();
    let mut pts = Vec::new();
    sod_points::<CubicSpline, Leapfrog>("cubic_spline/leapfrog", &res, &mut pts)?;
    sod_points::<WendlandC2, Leapfrog>("wendland_c2/leapfrog", &res, &mut pts)?;
    sod_points::<WendlandC4, Leapfrog>("wendland_c4/leapfrog", &res, &mut pts)?;
    sod_points::<Gaussian, Leapfrog>("gaussian/leapfrog", &res, &mut pts)?;
    sod_points::<CubicSpline, MidpointRk2>("cubic_spline/rk2", &res, &mut pts)?;
    let widths: &[f64] = if quick { &[4.0, 6.0, 8.0, 12.0] } else { &[6.0, 8.0, 12.0, 16.0] };
    wave_points::<CubicSpline, Leapfrog>("cubic_spline/leapfrog", widths, &mut pts)?;
    wave_points::<WendlandC2, Leapfrog>("wendland_c2/leapfrog", widths, &mut pts)?;
    wave_points::<WendlandC4, Leapfrog>("wendland_c4/leapfrog", widths, &mut pts)?;
    wave_points::<Gaussian, Leapfrog>("gaussian/leapfrog", widths, &mut pts)?;
    wave_points::<CubicSpline, MidpointRk2>("cubic_spline/rk2", widths, &mut pts)?;
    // The plate is slow (minutes per run at H/10): only with --plate.
    if plate {
        let rows = [4, 5, 7, 10];
        plate_points::<CubicSpline, Leapfrog>("cubic_spline/leapfrog", &rows, &mut pts)?;
        plate_points::<WendlandC2, Leapfrog>("wendland_c2/leapfrog", &rows, &mut pts)?;
        plate_points::<WendlandC4, Leapfrog>("wendland_c4/leapfrog", &rows, &mut pts)?;
        plate_points::<Gaussian, Leapfrog>("gaussian/leapfrog", &rows, &mut pts)?;
        plate_points::<CubicSpline, MidpointRk2>("cubic_spline/rk2", &rows, &mut pts)?;
        let rows = [5, 7, 10, 14, 20];
        plate_tl_points::<CubicSpline>("total_lagrangian/cubic_spline", &rows, &mut pts)?;
        plate_tl_points::<WendlandC4>("total_lagrangian/wendland_c4", &rows, &mut pts)?;
    }
    // Time-step factor scan at one resolution.
    for c in [0.1, 0.2, 0.3, 0.5] {
        let r = sod::run::<CubicSpline, Leapfrog>(200, 5.0, c)?;
        eprintln!("sod courant {c}: L1 {:.3e} ({:.2} s)", r.l1_density, r.wall_s);
        pts.push(Point {
            case: "sod_courant_scan",
            method: format!("courant {c}"),
            particles: r.particles,
            error: r.l1_density,
            wall_s: r.wall_s,
        });
    }
    // Tree force error (99th percentile) against θ: "resolution" is θ.
    let (pos, mass, h, _) = gravity::unit_sphere(if quick { 10_000 } else { 30_000 });
    let (sample, reference, _) = gravity::direct_sample(&pos, &mass, &h, (pos.len() / 2000).max(1));
    for m in [Multipole::Monopole, Multipole::Quadrupole] {
        for theta in [1.0, 0.7, 0.5, 0.3] {
            let r = gravity::accuracy(&pos, &mass, &h, &sample, &reference, theta, m);
            pts.push(Point {
                case: "tree_force_p99",
                method: format!("{m:?}"),
                particles: pos.len(),
                error: r.p99,
                wall_s: r.seconds_per_particle * pos.len() as f64,
            });
        }
    }
    // Binding energy of a uniform sphere against −3GM²/(5R), by N.
    for n in [1_000usize, 3_000, 10_000, 30_000] {
        let t = std::time::Instant::now();
        let b = gravity::binding_energy(n, false);
        pts.push(Point {
            case: "sphere_binding_energy",
            method: "barnes_hut θ=0.5".into(),
            particles: b.particles,
            error: (b.tree - b.reference).abs() / b.reference.abs(),
            wall_s: t.elapsed().as_secs_f64(),
        });
    }
    // Cases with an empirical reference (Lube et al. 2005's runout) or none
    // (the rubber rings' energy error): reported beside the others, with
    // no fitted order.
    let column_resolutions: &[usize] = if quick { &[8, 12] } else { &[8, 12, 16] };
    for &n in column_resolutions {
        for (case, aspect) in [("cliff_runout_a1", 1.0), ("cliff_runout_a4", 4.0)] {
            let t = std::time::Instant::now();
            let r = granular::run(GranularParams { resolution: n, ..GranularParams::column(aspect) })?;
            let lube = granular::lube_runout(aspect);
            let err = (r.runout() - lube).abs() / lube;
            eprintln!("{case} resolution {n}: runout {:.2} vs Lube {lube:.2} ({} particles)", r.runout(), r.particles);
            pts.push(Point {
                case,
                method: "cubic_spline/leapfrog".into(),
                particles: r.particles,
                error: err,
                wall_s: t.elapsed().as_secs_f64(),
            });
        }
    }
    let ring_spacings: &[f64] = if quick { &[0.15] } else { &[0.15, 0.1] };
    for &dx in ring_spacings {
        let r = rubber_rings::run(RingParams { dx, ..RingParams::example(true) })?;
        eprintln!("rubber rings dx {dx}: energy error {:.3e} ({} particles)", r.energy_error, r.particles);
        pts.push(Point {
            case: "rubber_rings_energy",
            method: "cubic_spline/leapfrog".into(),
            particles: r.particles,
            error: r.energy_error.abs(),
            wall_s: r.wall_s,
        });
    }
    Ok(pts)
}

/// Work–precision of the cases with an exact or analytic reference.
#[derive(Parser, Debug)]
#[command(about = "Work–precision: error against run time and particle count, per kernel and integrator")]
struct Args {
    /// Fewer and smaller runs.
    #[arg(long)]
    quick: bool,
    /// Add the oscillating plate (minutes per run at H/10).
    #[arg(long)]
    plate: bool,
    /// Rebuild the table, plots and docs from an earlier run's CSV,
    /// running nothing.
    #[arg(long, value_name = "PATH")]
    from_csv: Option<std::path::PathBuf>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let quick = args.quick;
    let res: Vec<usize> = if quick { vec![50, 100, 200, 400] } else { vec![50, 100, 200, 400, 800] };
    let pts = match &args.from_csv {
        Some(path) => read_points(path)?,
        None => measure(quick, args.plate, &res)?,
    };
    let dir = output::dir("work_precision");
    let mut csv = String::from("case,method,particles,error,wall_s\n");
    for p in &pts {
        writeln!(csv, "{},{},{},{:.6e},{:.6e}", p.case, p.method, p.particles, p.error, p.wall_s)?;
    }
    plot::write_text(&dir.join("work_precision.csv"), &csv)?;
    let mut table = String::from(
        "| case | method | finest particles | finest error | observed order | time to error ≤ target (s) |\n|---|---|---|---|---|---|\n",
    );
    let mut summary = Vec::new();
    for case in CASES {
        let mut methods: Vec<String> = pts.iter().filter(|p| p.case == case).map(|p| p.method.clone()).collect();
        methods.dedup();
        if methods.is_empty() {
            continue;
        }
        let mut series = Vec::new();
        let mut by_count = Vec::new();
        // Target: the largest finest-resolution error among the methods, so
        // every method reaches it and the fastest can be named.
        let target = methods
            .iter()
            .filter_map(|m| pts.iter().filter(|p| p.case == case && &p.method == m).map(|p| p.error).reduce(f64::min))
            .fold(0.0, f64::max);
        let mut best: Option<(String, f64)> = None;
        for m in &methods {
            let mine: Vec<&Point> = pts.iter().filter(|p| p.case == case && &p.method == m).collect();
            series.push(Series { name: m.clone(), points: mine.iter().map(|p| (p.wall_s, p.error)).collect() });
            by_count
                .push(Series { name: m.clone(), points: mine.iter().map(|p| (p.particles as f64, p.error)).collect() });
            let finest = mine.iter().max_by_key(|p| p.particles).copied().ok_or("empty")?;
            // Orders against the spacing: Sod and the P-wave bar grow along
            // one axis (particles ∝ 1/dx), the plate in two, the sphere in
            // three; the others have no resolution sequence or no exact
            // reference.
            let dim = match case {
                "sod_l1_density" | "p_wave_speed" => 1.0,
                "plate_period" => 2.0,
                "sphere_binding_energy" => 3.0,
                _ => f64::NAN,
            };
            let ord = if dim.is_finite() { order(&mine, dim) } else { f64::NAN };
            let reach = mine.iter().filter(|p| p.error <= target).map(|p| p.wall_s).fold(f64::INFINITY, f64::min);
            if reach.is_finite() && best.as_ref().is_none_or(|b| reach < b.1) {
                best = Some((m.clone(), reach));
            }
            writeln!(
                table,
                "| {case} | {m} | {} | {:.3e} | {} | {} |",
                finest.particles,
                finest.error,
                if ord.is_finite() { format!("{ord:.2}") } else { "—".into() },
                if reach.is_finite() { format!("{reach:.3}") } else { "—".into() }
            )?;
            if ord.is_finite() {
                summary
                    .push(serde_json::json!({"case": case, "method": m, "order": ord, "finest_error": finest.error}));
            }
        }
        if let Some((m, t)) = best {
            writeln!(table, "| {case} | **fastest to {target:.2e}** | | | | {m}: {t:.3} |")?;
        }
        plot::plot(
            &dir.join(format!("{case}.svg")),
            case,
            "wall time (s)",
            "error",
            (Scale::Log, Scale::Log),
            &series,
        )?;
        plot::plot(
            &dir.join(format!("{case}_by_particles.svg")),
            case,
            "particles",
            "error",
            (Scale::Log, Scale::Log),
            &by_count,
        )?;
    }
    println!("{table}");
    // Regenerate the docs section between its markers.
    let doc = std::path::Path::new("docs/verification.md");
    if let Ok(text) = std::fs::read_to_string(doc) {
        let (a, b) = ("<!-- work-precision:begin -->", "<!-- work-precision:end -->");
        if let (Some(i), Some(j)) = (text.find(a), text.find(b)) {
            let new = format!(
                "{}{a}\n{table}\nMade by `cargo run --release --example work_precision{}`; plots and CSV in `output/work_precision/`.\n{}",
                &text[..i],
                match (quick, pts.iter().any(|p| p.case == "plate_period")) {
                    (true, true) => " -- --quick --plate",
                    (true, false) => " -- --quick",
                    (false, true) => " -- --plate",
                    (false, false) => "",
                },
                &text[j..]
            );
            plot::write_text(doc, &new)?;
        }
    }
    let sod_cubic =
        summary.iter().find(|s| s["method"] == "cubic_spline/leapfrog" && s["case"] == "sod_l1_density").cloned();
    println!(
        "{}",
        serde_json::json!({"case": "work_precision", "resolution": {"sod_resolutions": res}, "measured": sod_cubic.as_ref().map(|s| s["order"].clone()),
            "reference": 1.0, "rel_err": serde_json::Value::Null, "quantity": "observed L1 order of the Sod density, cubic spline + leapfrog",
            "wall_s": pts.iter().map(|p| p.wall_s).sum::<f64>(), "steps": 0, "runs": summary})
    );
    Ok(())
}
