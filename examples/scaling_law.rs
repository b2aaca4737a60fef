//! Disruption against the gravity regime's scaling law: equal-mass head-on
//! collisions of two 50 km basalt bodies (strengthless by default), the
//! largest remnant over the total mass against `Q_R / Q*_RD`, beside
//! Leinhardt & Stewart's (2012) law for both values of `c*`.
//!
//! ```text
//! cargo run --release --example scaling_law -- [--particles N] [--ratios 0.25,0.5,1,1.5 | --speeds V,…]
//!     [--integrity strengthless|shattered|intact] [--alpha A] [--beta B]
//!     [--alpha-min A --alpha-max A] [--output DIR] [--report]
//! ```
//! `--alpha-min`/`--alpha-max` below 1 turn on Morris & Monaghan's switch
//! (each particle's `α` between the two; `--alpha` and `--beta` are then
//! the coefficients at `α = 1`).
//! Each case is a row of `DIR/scaling.csv` as soon as it has run; cases
//! already there (same speed, resolution, rock and viscosity) are skipped,
//! and a case under way checkpoints to `DIR/checkpoint_v….ck` every ten
//! minutes, so an interrupted sweep continues where it stopped. The speeds are those
//! of each ratio for `c* = 1.9` and for `c* = 5`. Each case's energy
//! history goes to `DIR/energy_v…csv` (and its plot), with the internal
//! energy the artificial viscosity made. Draws `DIR/scaling.svg` (and PNG)
//! from every row of the CSV; ends with one JSON line.

use clap::{Parser, ValueEnum};
use sped::analysis::scaling::{
    C_STAR_STRENGTHLESS, C_STAR_STRONG, catastrophic_threshold, equal_mass_speed, largest_remnant_fraction,
    specific_energy,
};
use sped::collision::{self, CollisionParams, Integrity};
use sped::core::terms::MorrisMonaghan;
use sped::plot::{Scale, Series, plot, write_text};
use sped::prelude::*;
use sped_validation::output;
use std::path::{Path, PathBuf};

#[derive(Copy, Clone, Debug, ValueEnum, PartialEq)]
enum IntegrityName {
    /// Intact rock with its flaws (the seed's).
    Intact,
    /// Fully damaged, with the rock's friction.
    Shattered,
    /// Fully damaged, no friction: held by gravity alone.
    Strengthless,
}

/// Equal-mass head-on collisions against Leinhardt & Stewart's disruption law.
#[derive(Parser, Debug)]
struct Args {
    /// Particles per body (at least 50).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(50..))]
    particles: u64,
    /// Q_R / Q*_RD of the cases, each for c* = 1.9 and c* = 5 (comma-separated, > 0).
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.25, 0.5, 1.0, 1.5], value_parser = positive)]
    ratios: Vec<f64>,
    /// Impact speeds (m/s, comma-separated), instead of --ratios.
    #[arg(long, value_delimiter = ',', value_parser = positive, conflicts_with = "ratios")]
    speeds: Option<Vec<f64>>,
    /// The bodies at the start.
    #[arg(long, value_enum, default_value_t = IntegrityName::Strengthless)]
    integrity: IntegrityName,
    /// Artificial viscosity's linear coefficient α (≥ 0; the collision's 1).
    #[arg(long, default_value_t = collision::COLLISION_VISCOSITY.alpha, value_parser = non_negative)]
    alpha: f64,
    /// Artificial viscosity's quadratic coefficient β (≥ 0; the collision's 2).
    #[arg(long, default_value_t = collision::COLLISION_VISCOSITY.beta, value_parser = non_negative)]
    beta: f64,
    /// Morris & Monaghan's α_min: where each particle's α decays to (with
    /// --alpha-max, both 1 for a constant viscosity).
    #[arg(long, default_value_t = 1.0, value_parser = non_negative)]
    alpha_min: f64,
    /// Morris & Monaghan's α_max: the limit of α in a shock (≥ --alpha-min).
    #[arg(long, default_value_t = 1.0, value_parser = non_negative)]
    alpha_max: f64,
    /// Output folder (default output/scaling_law).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Only draw the plot from the CSV.
    #[arg(long)]
    report: bool,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v >= 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a number ≥ 0")),
    }
}

const HEADER: &str = "v_m_s,particles_per_body,integrity,alpha,beta,alpha_min,alpha_max,q_r_J_kg,ratio_c1.9,ratio_c5,law_c1.9,law_c5,\
m_lr_over_m_tot,second_over_m_tot,class,outcome,viscous_over_impact_energy,end_time_s,stop,steps,wall_s";

/// One row of the CSV.
#[derive(Clone, Debug)]
struct Row {
    v: f64,
    per_body: u64,
    integrity: String,
    alpha: f64,
    beta: f64,
    alpha_min: f64,
    alpha_max: f64,
    q_r: f64,
    /// The law's M_lr/M_tot for c* = 5 at this row's Q_R.
    law5: f64,
    m_lr: f64,
    viscous: f64,
}

/// The header before the switch's columns (rows of a constant viscosity).
const HEADER_WITHOUT_SWITCH: &str = "v_m_s,particles_per_body,integrity,alpha,beta,q_r_J_kg,ratio_c1.9,ratio_c5,\
law_c1.9,law_c5,m_lr_over_m_tot,second_over_m_tot,class,outcome,viscous_over_impact_energy,end_time_s,stop,steps,wall_s";

/// A CSV of the header without the switch's columns, rewritten with them
/// (1 and 1: the constant viscosity its rows ran with).
fn migrate(csv: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let Ok(text) = std::fs::read_to_string(csv) else { return Ok(()) };
    if text.lines().next() != Some(HEADER_WITHOUT_SWITCH) {
        return Ok(());
    }
    let mut out = format!("{HEADER}\n");
    for line in text.lines().skip(1) {
        let mut f: Vec<&str> = line.split(',').collect();
        if f.len() > 5 {
            f.splice(5..5, ["1", "1"]);
        }
        out.push_str(&f.join(","));
        out.push('\n');
    }
    write_text(csv, &out)?;
    Ok(())
}

fn read_rows(csv: &Path) -> Result<Vec<Row>, Box<dyn std::error::Error>> {
    migrate(csv)?;
    let Ok(text) = std::fs::read_to_string(csv) else { return Ok(Vec::new()) };
    let mut lines = text.lines();
    if lines.next().is_some_and(|h| h != HEADER) {
        return Err(format!("{}: not this example's CSV (its header differs)", csv.display()).into());
    }
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || format!("{}: line {} is not a row of this CSV", csv.display(), k + 2);
        if f.len() != HEADER.split(',').count() {
            return Err(bad().into());
        }
        let num = |i: usize| f[i].parse::<f64>().map_err(|_| bad());
        rows.push(Row {
            v: num(0)?,
            per_body: f[1].parse().map_err(|_| bad())?,
            integrity: f[2].to_string(),
            alpha: num(3)?,
            beta: num(4)?,
            alpha_min: num(5)?,
            alpha_max: num(6)?,
            q_r: num(7)?,
            law5: num(11)?,
            m_lr: num(12)?,
            viscous: num(16)?,
        });
    }
    Ok(rows)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    if args.alpha_max < args.alpha_min {
        eprintln!("error: --alpha-max {} is below --alpha-min {}", args.alpha_max, args.alpha_min);
        std::process::exit(2);
    }
    let switch = MorrisMonaghan {
        alpha_min: args.alpha_min,
        alpha_max: args.alpha_max,
        ..MorrisMonaghan::constant(ArtificialViscosity {
            alpha: args.alpha,
            beta: args.beta,
            ..collision::COLLISION_VISCOSITY
        })
    };
    let this = |r: &Row| {
        r.per_body == args.particles
            && r.alpha == args.alpha
            && r.beta == args.beta
            && r.alpha_min == args.alpha_min
            && r.alpha_max == args.alpha_max
    };
    let dir = args.output.clone().unwrap_or_else(|| output::dir("scaling_law"));
    std::fs::create_dir_all(&dir)?;
    let csv = dir.join("scaling.csv");
    let integrity = match args.integrity {
        IntegrityName::Intact => Integrity::Intact,
        IntegrityName::Shattered => Integrity::Shattered,
        IntegrityName::Strengthless => Integrity::Strengthless,
    };
    let per_body = args.particles;
    let start = std::time::Instant::now();
    let mut steps = 0;
    if !args.report {
        let mut rows = read_rows(&csv)?;
        // The bodies' masses as placed (the hydrostatic lattice's), for Q_R
        // and Q*_RD.
        let base = CollisionParams::new(per_body as usize, 100.0, 0.0);
        let mut scene = base.scene.clone();
        scene.target = scene.target.with_integrity(integrity);
        scene.impactor = scene.impactor.with_integrity(integrity);
        let (p, _) = scene.particles()?;
        let m1: f64 = (0..p.len()).filter(|&i| p.material[i] == 0).map(|i| p.mass[i]).sum();
        let m_tot: f64 = p.mass.iter().sum();
        let g = scene.gravitational_constant;
        let mut speeds: Vec<f64> = match &args.speeds {
            Some(v) => v.clone(),
            None => [C_STAR_STRONG, C_STAR_STRENGTHLESS]
                .iter()
                .flat_map(|&c| args.ratios.iter().map(move |&r| (r, c)))
                .map(|(r, c)| (equal_mass_speed(r, c, g, m_tot) * 10.0).round() / 10.0)
                .collect(),
        };
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        for v in speeds {
            let same = |r: &Row| r.v == v && r.integrity == integrity.name() && this(r);
            if rows.iter().any(same) {
                eprintln!("scaling_law: {v} m/s already in {}", csv.display());
                continue;
            }
            let mut p = CollisionParams::new(per_body as usize, v, 0.0);
            p.scene.target = p.scene.target.with_integrity(integrity);
            p.scene.impactor = p.scene.impactor.with_integrity(integrity);
            p.viscosity = switch;
            p.progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
            // A checkpoint every ten minutes of wall time, so that a long
            // case (4 000 per body and up) goes on from where an interrupted
            // sweep left it; removed once its row is written.
            let mut stem = format!("v{v}_{per_body}_{}_alpha{}_beta{}", integrity.name(), args.alpha, args.beta);
            if !switch.is_constant() || args.alpha_min != 1.0 {
                stem.push_str(&format!("_mm{}-{}", args.alpha_min, args.alpha_max));
            }
            let checkpoint = dir.join(format!("checkpoint_{stem}.ck"));
            p.checkpoint = Some((checkpoint.clone(), CheckpointEvery::WallSeconds(600.0), Vec::new()));
            let resumed = if checkpoint.exists() {
                let c = Checkpoint::read(&checkpoint)?;
                eprintln!("scaling_law: {v} m/s goes on from {} (step {})", checkpoint.display(), c.header.step);
                Some(c)
            } else {
                None
            };
            let r = collision::run_from(&p, resumed.as_ref())?;
            steps += r.steps;
            let q_r = specific_energy(m1, m_tot - m1, v);
            let (q1, q5) = (
                catastrophic_threshold(C_STAR_STRONG, g, m_tot),
                catastrophic_threshold(C_STAR_STRENGTHLESS, g, m_tot),
            );
            let m_lr = r.mass_fraction * m1 / m_tot;
            // The impact's kinetic energy at contact, `½ μ v²`, and what
            // the viscosity made of it (and of the gravitational energy
            // released as the bodies fall together) by the end.
            let impact = 0.5 * m1 * (m_tot - m1) / m_tot * v * v;
            let viscous = r.energy.last().map_or(f64::NAN, |s| s.viscous) / impact;
            let line = format!(
                "{v},{per_body},{},{},{},{},{},{q_r:e},{},{},{},{},{m_lr},{},{},{},{viscous},{},{},{},{:.1}",
                integrity.name(),
                args.alpha,
                args.beta,
                args.alpha_min,
                args.alpha_max,
                q_r / q1,
                q_r / q5,
                largest_remnant_fraction(q_r / q1),
                largest_remnant_fraction(q_r / q5),
                r.second_fraction * m1 / m_tot,
                r.class.name(),
                r.outcome.name(),
                r.end_time,
                r.stop.name(),
                r.steps,
                r.wall_s
            );
            eprintln!(
                "scaling_law: {v} m/s, Q_R/Q*_RD {:.2} (c* 1.9) {:.2} (c* 5): M_lr/M_tot {m_lr:.3} against {:.3} / {:.3}; \
                 viscous heat {viscous:.2} of the impact energy",
                q_r / q1,
                q_r / q5,
                largest_remnant_fraction(q_r / q1),
                largest_remnant_fraction(q_r / q5)
            );
            append(&csv, &line)?;
            if let Err(e) = std::fs::remove_file(&checkpoint)
                && e.kind() != std::io::ErrorKind::NotFound
            {
                eprintln!("scaling_law: warning: {} was not removed: {e}", checkpoint.display());
            }
            // The case's energy history, with the viscosity's share.
            if let Err(e) = r.write_energy(&dir, &format!("energy_{stem}")) {
                eprintln!("scaling_law: warning: the energy history was not written: {e}");
            }
            rows = read_rows(&csv)?;
        }
    }
    let rows = read_rows(&csv)?;
    draw(&dir, &rows)?;
    // The headline: this resolution's and viscosity's largest distance from
    // the strengthless law (c* = 5), the quantity the issue bounds by 0.1.
    let mine: Vec<&Row> = rows.iter().filter(|r| r.integrity == integrity.name() && this(r)).collect();
    let worst = mine.iter().map(|r| (r.m_lr - r.law5).abs()).fold(f64::NAN, f64::max);
    let json = serde_json::json!({
        "case": "scaling_law",
        "resolution": {"per_body": per_body},
        "measured": worst,
        "quantity": "max |M_lr/M_tot − law(c* = 5)| over the cases",
        "reference": 0.1,
        "rel_err": worst / 0.1 - 1.0,
        "cases": mine.len(),
        "integrity": integrity.name(),
        "alpha": args.alpha,
        "beta": args.beta,
        "alpha_min": args.alpha_min,
        "alpha_max": args.alpha_max,
        "viscous_over_impact_energy": mine.iter().map(|r| r.viscous).collect::<Vec<_>>(),
        "m_lr_over_m_tot": mine.iter().map(|r| r.m_lr).collect::<Vec<_>>(),
        "v_m_s": mine.iter().map(|r| r.v).collect::<Vec<_>>(),
        "wall_s": start.elapsed().as_secs_f64(),
        "steps": steps,
        "csv": csv.display().to_string(),
    });
    println!("{json}");
    Ok(())
}

/// Append a row (the header first into a new file), through a temporary
/// copy renamed over the CSV, so an interrupt never leaves half a row.
fn append(csv: &Path, line: &str) -> std::io::Result<()> {
    let mut text = std::fs::read_to_string(csv).unwrap_or_else(|_| format!("{HEADER}\n"));
    text.push_str(line);
    text.push('\n');
    write_text(csv, &text)
}

/// The plot: every run's M_lr/M_tot against Q_R (one series per
/// resolution, rock and viscosity), the law for both c*.
fn draw(dir: &Path, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    // (The law's lines for the bodies' nominal mass, two 50 km spheres of
    // basalt's 2 700 kg/m³; each row's own ratio uses the placed masses.)
    let m_tot = 2.0 * 2700.0 * 4.0 / 3.0 * std::f64::consts::PI * 50e3f64.powi(3);
    let g = GRAVITATIONAL_CONSTANT;
    let mut series: Vec<Series> = Vec::new();
    let key = |r: &Row| (r.per_body, r.integrity.clone(), r.alpha, r.beta, r.alpha_min, r.alpha_max);
    let mut keys: Vec<(u64, String, f64, f64, f64, f64)> = Vec::new();
    for r in rows {
        if !keys.contains(&key(r)) {
            keys.push(key(r));
        }
    }
    for k in &keys {
        let mut points: Vec<(f64, f64)> = rows.iter().filter(|r| key(r) == *k).map(|r| (r.q_r, r.m_lr)).collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (n, integrity, alpha, beta, lo, hi) = k;
        let viscosity = if lo == hi && *lo == 1.0 {
            format!("α {alpha}, β {beta}")
        } else {
            format!("switch α {lo}–{hi} (× {alpha}, {beta})")
        };
        series.push(Series { name: format!("sped, {n} per body, {integrity}, {viscosity}"), points });
    }
    let q_max = rows.iter().map(|r| r.q_r).fold(1e3, f64::max) * 1.05;
    for (c, name) in [(C_STAR_STRONG, "law, c* = 1.9"), (C_STAR_STRENGTHLESS, "law, c* = 5")] {
        let q = catastrophic_threshold(c, g, m_tot);
        // (A dozen points, and the kink where the law turns
        // super-catastrophic at 1.8 Q*_RD.)
        let mut xs: Vec<f64> = (0..=12).map(|k| q_max * k as f64 / 12.0).collect();
        if 1.8 * q < q_max {
            xs.push(1.8 * q);
        }
        xs.sort_by(f64::total_cmp);
        let points = xs.into_iter().map(|x| (x, largest_remnant_fraction(x / q))).collect();
        series.push(Series { name: name.into(), points });
    }
    plot(
        &dir.join("scaling.svg"),
        "equal 50 km bodies, head-on: largest remnant (Leinhardt & Stewart 2012)",
        "Q_R (J/kg)",
        "M_lr / M_tot",
        (Scale::Linear, Scale::Linear),
        &series,
    )?;
    Ok(())
}
