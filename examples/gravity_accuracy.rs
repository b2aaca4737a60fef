//! Barnes–Hut force accuracy against direct summation for uniform spheres of
//! 1e4 and 1e5 particles at θ ∈ {0.3, 0.5, 0.7, 1.0}, monopole and
//! quadrupole (median and 99th percentile of the relative error, time per
//! particle on 1 and 2 threads), the binding energy against −3GM²/(5R), and
//! the net force of the tree. Writes `output/gravity_accuracy/` (CSV and an
//! error-against-time SVG).
//!
//! `cargo run --release --example gravity_accuracy [-- --quick]`

use clap::Parser;
use sped::plot::{self, Scale, Series};
use sped::prelude::*;
use sped::summary::{Headline, print};
use sped_validation::cases::gravity::{self, AccuracyRow};
use sped_validation::output;
use std::time::Instant;

/// Barnes–Hut accuracy against direct summation.
#[derive(Parser, Debug)]
struct Args {
    /// Only the 1e4-particle sphere.
    #[arg(long)]
    quick: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let quick = Args::parse().quick;
    let sizes: &[usize] = if quick { &[10_000] } else { &[10_000, 100_000] };
    let thetas = [0.3, 0.5, 0.7, 1.0];
    let dir = output::dir("gravity_accuracy");
    let mut csv = String::from("particles,threads,theta,multipole,median,p99,max,seconds_per_particle,net_force\n");
    let mut rows: Vec<(usize, AccuracyRow)> = Vec::new();
    let mut direct_cost = Vec::new();
    for &n in sizes {
        let (pos, mass, h, _) = gravity::unit_sphere(n);
        let stride = (pos.len() / 2000).max(1);
        eprintln!("N = {}: direct reference on {} particles ...", pos.len(), pos.len().div_ceil(stride));
        let (sample, reference, direct_per_target) = gravity::direct_sample(&pos, &mass, &h, stride);
        // Direct summation costs N evaluations of this per-target time.
        direct_cost.push((pos.len(), direct_per_target));
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
            pool.install(|| {
                for &theta in &thetas {
                    for m in [Multipole::Monopole, Multipole::Quadrupole] {
                        let r = gravity::accuracy(&pos, &mass, &h, &sample, &reference, theta, m);
                        csv += &format!(
                            "{},{threads},{theta},{:?},{:.4e},{:.4e},{:.4e},{:.4e},{:.3e}\n",
                            r.particles, r.multipole, r.median, r.p99, r.max, r.seconds_per_particle, r.net_force
                        );
                        rows.push((threads, r));
                    }
                }
            });
        }
    }
    println!("| N | threads | θ | multipole | median | 99th pct | max | µs/particle | |Σma|/Σ|ma| |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (t, r) in &rows {
        println!(
            "| {} | {t} | {} | {:?} | {:.2e} | {:.2e} | {:.2e} | {:.2} | {:.1e} |",
            r.particles,
            r.theta,
            r.multipole,
            r.median,
            r.p99,
            r.max,
            r.seconds_per_particle * 1e6,
            r.net_force
        );
    }
    for (n, per) in &direct_cost {
        println!("direct summation, N = {n}: {:.1} µs per particle (2 threads)", per * 1e6);
    }
    plot::write_text(&dir.join("accuracy.csv"), &csv)?;
    let mut series = Vec::new();
    for &n in sizes {
        for m in [Multipole::Monopole, Multipole::Quadrupole] {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|(t, r)| *t == 1 && r.multipole == m && (r.particles as f64 / n as f64 - 1.0).abs() < 0.1)
                .map(|(_, r)| (r.seconds_per_particle * 1e6, r.p99))
                .collect();
            series.push(Series { name: format!("N≈{n} {m:?} (θ = 1 … 0.3)"), points: pts });
        }
    }
    plot::plot(
        &dir.join("accuracy.svg"),
        "Barnes–Hut: 99th-percentile force error against time (1 thread)",
        "time per particle (µs)",
        "99th percentile |Δa|/|a|",
        (Scale::Log, Scale::Log),
        &series,
    )?;
    // Binding energy: tree and direct (with and without softening) against
    // the continuum sphere of equal volume.
    let be = gravity::binding_energy(10_000, true);
    let be_err = (be.tree - be.reference).abs() / be.reference.abs();
    eprintln!(
        "binding energy N={}: tree {:.6}, direct softened {:.6}, direct Newtonian {:.6}, −3GM²/5R {:.6} (tree error {:.2e})",
        be.particles,
        be.tree,
        be.direct.unwrap_or(f64::NAN),
        be.newtonian.unwrap_or(f64::NAN),
        be.reference,
        be_err
    );
    let key = rows
        .iter()
        .find(|(t, r)| *t == 2 && r.theta == 0.5 && r.multipole == Multipole::Quadrupole && r.particles > 50_000)
        .or_else(|| rows.iter().find(|(t, r)| *t == 2 && r.theta == 0.5 && r.multipole == Multipole::Quadrupole))
        .map(|(_, r)| r.clone())
        .ok_or("no θ = 0.5 quadrupole row")?;
    let mut h = Headline {
        case: "gravity_accuracy/p99_theta_0.5_quadrupole".into(),
        resolution: serde_json::json!({"particles": key.particles}),
        measured: key.p99,
        reference: 1e-2,
        wall_s: start.elapsed().as_secs_f64(),
        steps: 0,
        ..Default::default()
    };
    h.extra.insert("note".into(), "reference is the bound: pass if measured < reference".into());
    h.extra.insert("median".into(), key.median.into());
    h.extra.insert("net_force".into(), key.net_force.into());
    h.extra.insert("us_per_particle_2_threads".into(), (key.seconds_per_particle * 1e6).into());
    let mut e = Headline {
        case: "gravity_accuracy/binding_energy".into(),
        resolution: serde_json::json!({"particles": be.particles}),
        measured: be.tree,
        reference: be.reference,
        wall_s: start.elapsed().as_secs_f64(),
        steps: 0,
        ..Default::default()
    };
    e.extra.insert("direct_softened".into(), be.direct.unwrap_or(f64::NAN).into());
    e.extra.insert("direct_newtonian".into(), be.newtonian.unwrap_or(f64::NAN).into());
    e.extra.insert("units".into(), "G = M = 1, R = radius of the sphere of equal volume".into());
    print(&[h, e], Default::default());
    Ok(())
}
