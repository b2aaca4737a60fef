//! Throughput table of the elastic step: a 3D basalt block of ~1e5
//! particles, cubic spline, ~57 neighbours, linear elastic + Hooke +
//! artificial viscosity and stress, no gravity; on 1 and 2 threads.
//!
//! `cargo run --release --example bench [-- --particles N] [--first STEPS]`

use clap::Parser;
use sped::gravity::Sources;
use sped::prelude::*;
use sped_validation::bench::{
    block, block_with_gravity, collision_config, rock_block, rock_block_configured, rock_block_with, side_for,
};
use sped_validation::cases::gravity as gcase;
use std::time::Instant;

/// Floating-point operations per neighbour pair, counted from the source
/// (pass 1: distance 8, kernel gradient 12, velocity gradient 9 FMA = 18;
/// pass 2: distance 8, gradient 12, stress sum 6, artificial stress 6 + 12 + 3,
/// tensor·vector 15, viscosity 14, accumulation 10). FMA counts as 2.
const FLOPS_PER_PAIR: f64 = 38.0 + 86.0;

/// The rows of the table: the elastic block with either search, and the
/// seed's rock with the block's settings (artificial stress) and with the
/// collision's (no artificial stress), each with the default consistent
/// form and with the plain kernel gradient.
const ROWS: [&str; 6] = [
    "cell_list",
    "kd_tree",
    "cell_list, seed's rock",
    "cell_list, seed's rock, plain gradient",
    "cell_list, seed's rock, collision settings",
    "cell_list, seed's rock, collision settings, plain gradient",
];

fn time<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    f();
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    t.elapsed().as_secs_f64() / reps as f64
}

/// Throughput of the elastic step on 1 and 2 threads.
#[derive(Parser, Debug)]
struct Args {
    /// Particles in the block (rounded to a cube).
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(8..))]
    particles: u64,
    /// Time this many steps of the first row only (1 thread, cell list)
    /// and stop, for profilers.
    #[arg(long)]
    first: Option<usize>,
    /// Run only the rows whose name contains this text (e.g. `collision`).
    #[arg(long)]
    rows: Option<String>,
    /// Run on these thread counts only.
    #[arg(long, value_delimiter = ',', default_values_t = [1u16, 2], value_parser = clap::value_parser!(u16).range(1..))]
    threads: Vec<u16>,
    /// Skip the gravity table.
    #[arg(long)]
    no_gravity: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let n = args.particles as usize;
    let side = side_for(n);
    let first = args.first;
    let step_reps = first.unwrap_or(5);
    let mut rows = Vec::new();
    println!(
        "| threads | search | particles | neighbours | search (ms) | rhs (ms) | step (ms) | µs/particle-step | particle-steps/s/thread | bytes/particle | GFLOP/s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for threads in args.threads.iter().map(|&t| usize::from(t)) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        pool.install(|| -> Result<(), SpedError> {
            for kind in ROWS {
                if args.rows.as_ref().is_some_and(|r| !kind.contains(r.as_str())) {
                    continue;
                }
                eprintln!("bench: {threads} thread(s), {kind} ...");
                let (search_s, rhs_s, step_s, np, pairs, bytes) = match kind {
                    "cell_list" => measure(block::<CellList>(side), step_reps)?,
                    "kd_tree" => measure(block::<KdTree>(side), step_reps)?,
                    "cell_list, seed's rock" => measure(rock_block::<CellList>(side), step_reps)?,
                    "cell_list, seed's rock, plain gradient" => {
                        measure(rock_block_with::<CellList>(side, KernelCorrection::None), step_reps)?
                    }
                    "cell_list, seed's rock, collision settings" => measure(
                        rock_block_configured::<CellList>(side, collision_config(KernelCorrection::Consistent)),
                        step_reps,
                    )?,
                    _ => measure(
                        rock_block_configured::<CellList>(side, collision_config(KernelCorrection::None)),
                        step_reps,
                    )?,
                };
                let per = step_s / np as f64 * 1e6;
                let gflops = FLOPS_PER_PAIR * pairs as f64 / rhs_s / 1e9;
                println!(
                    "| {threads} | {kind} | {np} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.3e} | {:.0} | {:.2} |",
                    pairs as f64 / np as f64,
                    search_s * 1e3,
                    rhs_s * 1e3,
                    step_s * 1e3,
                    per,
                    1.0 / (per * 1e-6) / threads as f64,
                    bytes,
                    gflops
                );
                if first.is_some() {
                    std::process::exit(0);
                }
                rows.push(serde_json::json!({"threads": threads, "search": kind, "particles": np, "search_ms": search_s * 1e3, "rhs_ms": rhs_s * 1e3, "step_ms": step_s * 1e3, "us_per_particle_step": per, "bytes_per_particle": bytes, "gflops": gflops}));
            }
            Ok(())
        })?;
    }
    let gravity_rows = if args.no_gravity { Vec::new() } else { gravity_table(side)? };
    let Some(first) = rows.first() else {
        return Err(format!("--rows {:?} matches none of {ROWS:?}", args.rows).into());
    };
    println!(
        "{}",
        serde_json::json!({
            "case": "bench/elastic_step",
            "resolution": {"particles": first["particles"]},
            "measured": first["us_per_particle_step"],
            "reference": 2.5,
            "rel_err": (first["us_per_particle_step"].as_f64().unwrap_or(f64::NAN) - 2.5) / 2.5,
            "quantity": "µs per particle-step, 1 thread, cell list (reference: the 2.5 µs target)",
            "wall_s": 0.0,
            "steps": 0,
            "runs": rows,
            "gravity": gravity_rows,
        })
    );
    Ok(())
}

/// (search s, rhs s, step s, particles, pairs, bytes/particle).
fn measure<E: EquationOfState, R: Rheology, N: NeighbourSearch>(
    mut sim: Simulation<Models<D3, CubicSpline, E, R, NoGravity, Leapfrog, N>>,
    step_reps: usize,
) -> Result<(f64, f64, f64, usize, usize, f64), SpedError> {
    let np = sim.particles().len();
    let reps = 3;
    let mut err = None;
    // Search alone: rebuild the lists from the current positions.
    let positions = sim.particles().position.clone();
    let radius = sped::kernels::CubicSpline::SUPPORT * sim.particles().smoothing_length[0] * 1.1;
    let mut search = N::default();
    let search_s = time(reps, || {
        if let Err(e) = search.build::<D3>(&positions, sped::core::SearchRadii::Uniform(radius), &Periodicity::NONE) {
            err = Some(e);
        }
    });
    let pairs = search.lists().pairs();
    // Right-hand side with fresh lists each time (the worst case).
    let rhs_s = time(reps, || {
        sim.invalidate_neighbours();
        if let Err(e) = sim.evaluate() {
            err = Some(e);
        }
    });
    let rhs_s = rhs_s - search_s;
    // Whole steps as they run (lists reused within the Verlet skin).
    let before = sim.stage_times();
    let step_s = time(step_reps, || {
        if let Err(e) = sim.step() {
            err = Some(e);
        }
    });
    if let Some(e) = err {
        return Err(e);
    }
    // Stage times of those steps (the first, untimed one included), on stderr.
    let (after, per) = (sim.stage_times(), 1e6 / ((step_reps + 1) as f64 * np as f64));
    eprintln!(
        "bench: stages, µs per particle-step: neighbours {:.3}, pass 1 {:.3}, pass 2 {:.3}, checks {:.3}",
        (after.neighbours - before.neighbours) * per,
        (after.pass1 - before.pass1) * per,
        (after.pass2 - before.pass2) * per,
        (after.checks - before.checks) * per
    );
    Ok((search_s, rhs_s, step_s, np, pairs, sim.bytes_per_particle()))
}

fn steps_time<G: Gravity>(side: usize, g: G, steps: usize) -> Result<(f64, String), SpedError> {
    let mut sim = block_with_gravity::<CellList, G>(side, g);
    sim.step()?;
    let t = Instant::now();
    for _ in 0..steps {
        sim.step()?;
    }
    let per = t.elapsed().as_secs_f64() / steps as f64;
    Ok((per, sim.gravity().name().to_string()))
}

/// Gravity: the elastic step with and without tree gravity, and tree build
/// and walk time per particle for spheres of 1e5 and 1e6 particles beside
/// direct summation at 1e4.
fn gravity_table(side: usize) -> Result<Vec<serde_json::Value>, Box<dyn std::error::Error>> {
    let mut out = Vec::new();
    println!();
    println!("| threads | gravity | step (ms) | step / step without gravity |");
    println!("|---|---|---|---|");
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        pool.install(|| -> Result<(), SpedError> {
            let steps = 21;
            eprintln!("bench: {threads} thread(s), step with and without gravity ...");
            let (base, _) = steps_time(side, NoGravity, steps)?;
            let always = BarnesHut::new::<CubicSpline>(0.5)?;
            let (t_always, _) = steps_time(side, always, steps)?;
            let policy = UpdatePolicy::Displacement { fraction: 0.05, max_reuse: 20 };
            let reuse = BarnesHut::new::<CubicSpline>(0.5)?.with_update(policy)?;
            let (t_reuse, _) = steps_time(side, reuse, steps)?;
            for (name, t) in [
                ("none", base),
                ("barnes_hut θ=0.5 quadrupole, every step", t_always),
                ("barnes_hut θ=0.5, reuse while moved < 0.05 h (≤ 20)", t_reuse),
            ] {
                println!("| {threads} | {name} | {:.1} | {:.2} |", t * 1e3, t / base);
                out.push(
                    serde_json::json!({"threads": threads, "gravity": name, "step_ms": t * 1e3, "ratio": t / base}),
                );
            }
            Ok(())
        })?;
    }
    println!();
    println!(
        "| threads | particles | tree build (µs/particle) | build + walk (µs/particle) | multipoles/particle | pairs/particle |"
    );
    println!("|---|---|---|---|---|---|");
    for n in [100_000usize, 1_000_000] {
        let (pos, mass, h, _) = gcase::unit_sphere(n);
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
            pool.install(|| -> Result<(), SpedError> {
                eprintln!("bench: tree on {} particles, {threads} thread(s) ...", pos.len());
                let build = gcase::build_time(&pos, &mass, &h);
                let mut tree = BarnesHut::new::<CubicSpline>(0.5)?.with_constant(1.0)?;
                let mut acc = vec![DVec3::ZERO; pos.len()];
                let s = Sources { positions: &pos, masses: &mass, smoothing_lengths: &h };
                let reps = if n > 500_000 { 1 } else { 3 };
                let walk = time(reps, || tree.accelerate(s, &mut acc)) / pos.len() as f64;
                let st = tree.stats();
                println!(
                    "| {threads} | {} | {:.3} | {:.2} | {:.0} | {:.0} |",
                    pos.len(),
                    build * 1e6,
                    walk * 1e6,
                    st.nodes_per_particle,
                    st.pairs_per_particle
                );
                out.push(serde_json::json!({"threads": threads, "particles": pos.len(), "build_us": build * 1e6, "build_walk_us": walk * 1e6}));
                Ok(())
            })?;
        }
    }
    let (pos, mass, h, _) = gcase::unit_sphere(10_000);
    let direct = DirectSum::new::<CubicSpline>().with_constant(1.0)?;
    let mut acc = vec![DVec3::ZERO; pos.len()];
    let mut pot = vec![0.0; pos.len()];
    let s = Sources { positions: &pos, masses: &mass, smoothing_lengths: &h };
    let t = time(1, || direct.field(s, &mut acc, &mut pot)) / pos.len() as f64;
    println!(
        "direct summation, N = {}: {:.1} µs per particle ({} threads)",
        pos.len(),
        t * 1e6,
        rayon::current_num_threads()
    );
    out.push(serde_json::json!({"direct_particles": pos.len(), "direct_us": t * 1e6}));
    Ok(out)
}
