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

use plotters::style::RGBColor;
use sped::analysis::estimates;
use sped_validation::cases::collision::{self, CollisionParams};
use sped_validation::cases::sweep::{self, Grid};
use sped_validation::output;
use std::path::PathBuf;

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok())
}

fn class_colour(name: &str) -> RGBColor {
    match name {
        "bilobe" => RGBColor(230, 159, 0),
        "spherical" => RGBColor(86, 180, 233),
        "flat" => RGBColor(0, 158, 115),
        "elongated" => RGBColor(213, 94, 0),
        "hemispherical" => RGBColor(204, 121, 167),
        "disrupted" => RGBColor(120, 120, 120),
        _ => RGBColor(255, 255, 255),
    }
}

fn report(csv: &PathBuf) -> Result<(), Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(csv)?;
    let rows: Vec<Vec<String>> = text.lines().skip(1).map(|l| l.split(',').map(String::from).collect()).collect();
    let num = |r: &Vec<String>, k: usize| r.get(k).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
    let mut speeds: Vec<f64> = rows.iter().map(|r| num(r, 0)).collect();
    let mut angles: Vec<f64> = rows.iter().map(|r| num(r, 1)).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    angles.sort_by(f64::total_cmp);
    angles.dedup();
    let step = |v: &[f64]| v.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min).min(1e9);
    let (ds, da) = (step(&speeds).min(50.0), step(&angles).min(10.0));
    let mass: Vec<_> = rows
        .iter()
        .map(|r| {
            let f = num(r, 3);
            let t = (f / 2.0).clamp(0.0, 1.0);
            let c = RGBColor((255.0 * (1.0 - t)) as u8, (120.0 + 100.0 * t) as u8, (255.0 * t) as u8);
            (num(r, 1), num(r, 0), c, format!("{f:.2}"))
        })
        .collect();
    let dir = csv.parent().map(PathBuf::from).unwrap_or_default();
    // This library's versions of the seed's two estimates (blue lines).
    let body = estimates::Body::sphere(50e3, 2700.0);
    let g = sped::prelude::GRAVITATIONAL_CONSTANT;
    let (_, v_crit) = estimates::critical_impact_speed(g, body, body, 40f64.to_radians().tan());
    let (_, _, shear_crit) = estimates::critical_shear_speed(g, body, body, 0.3);
    let lines = (v_crit, shear_crit);
    output::impact_map(&dir.join("mass_fraction.svg"), "M_lr / M_target", &mass, da, ds, lines)?;
    let classes: Vec<_> = rows
        .iter()
        .map(|r| {
            let name = r.get(11).cloned().unwrap_or_default();
            (num(r, 1), num(r, 0), class_colour(&name), name)
        })
        .collect();
    output::impact_map(&dir.join("shape_class.svg"), "shape class of the largest remnant", &classes, da, ds, lines)?;
    eprintln!("maps written beside {}", csv.display());
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let csv: PathBuf = arg(&args, "--csv").unwrap_or_else(|| output::dir("collision_sweep").join("sweep.csv"));
    if args.iter().any(|a| a == "--report") {
        return report(&csv);
    }
    let grid = match arg::<String>(&args, "--grid").as_deref() {
        Some("full") => Grid::full(),
        _ => Grid::small(),
    };
    let particles: usize = arg(&args, "--particles").unwrap_or(1000);
    let only: Option<usize> = arg(&args, "--index");
    let start = std::time::Instant::now();
    let n = sweep::run(&csv, &grid, only, |v, th| -> Result<String, Box<dyn std::error::Error>> {
        let r = collision::run(&CollisionParams::new(particles, v, th))?;
        eprintln!("v = {v}, θ = {th}: M_lr/M_target {:.3}, {}, {:.0} s", r.mass_fraction, r.class.name(), r.wall_s);
        Ok(format!(
            "{v},{th},{particles},{:.5},{:.5},{:.1},{:.1},{:.1},{:.1},{:.1},{:.1},{},{},{:.1},{},{:.1}",
            r.mass_fraction,
            r.body_fraction,
            r.calipers.a,
            r.calipers.b,
            r.calipers.c,
            r.inertia.a,
            r.inertia.b,
            r.inertia.c,
            r.class.name(),
            if r.settled { "settled" } else { "end_time" },
            r.end_time,
            r.steps,
            r.wall_s
        ))
    })?;
    println!(
        "{}",
        serde_json::json!({"case": "collision_sweep", "resolution": {"particles_per_body": particles, "cases": grid.len()},
            "measured": n, "reference": grid.len(), "rel_err": serde_json::Value::Null, "quantity": "cases run this sitting",
            "wall_s": start.elapsed().as_secs_f64(), "steps": 0, "csv": csv.display().to_string()})
    );
    Ok(())
}
