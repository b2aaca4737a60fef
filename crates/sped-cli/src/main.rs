//! `sped`: run scene files, planetesimal collisions and sweeps; analyse
//! snapshots; resume from checkpoints.

use clap::{Parser, Subcommand};
use sped::prelude::*;
use sped_cli::analyze::{AnalyzeOptions, analyze};
use sped_cli::error::{CliError, EXIT_OK};
use sped_cli::{RunOptions, Scene, run_scene};
use sped_validation::cases::collision::{self, CollisionParams};
use sped_validation::cases::sweep::{self, Grid};
use sped_validation::cli::{impact_angle, positive};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Particles per body of a collision: an integer of at least 50 (fewer
/// cannot resolve a body's shape: the remnant's axes would be noise).
fn particles_per_body(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 50 => Ok(n),
        Ok(n) => Err(format!("{n} particles per body cannot resolve a body's shape: at least 50")),
        Err(_) => Err(format!("`{s}` is not a particle count")),
    }
}

const EXIT_CODES: &str = "Exit codes: 0 finished (end time, step budget or settled); 1 the simulation \
stopped with an error (non-finite state, collapsing time step, energy blow-up); 2 bad arguments, scene \
file or parameters; 3 a file could not be read or written; 4 a checkpoint is unreadable or belongs to \
another scene.";

#[derive(Parser, Debug)]
#[command(name = "sped", version, about = "Smoothed Particle Elastic Dynamics", after_help = EXIT_CODES)]
struct Cli {
    /// No progress bars (batch jobs); the JSON summary line is still printed.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene file (TOML).
    Run {
        /// The scene file.
        scene: PathBuf,
        /// Output folder (default: the scene's `output.dir`).
        #[arg(long)]
        output: Option<PathBuf>,
        /// Write a checkpoint every N steps (default: the scene's setting).
        #[arg(long)]
        checkpoint_every: Option<u64>,
        /// Only parse and check the scene file.
        #[arg(long)]
        check: bool,
    },
    /// Two equal 50 km basalt planetesimals collide (Sugiura et al. 2018).
    #[command(allow_negative_numbers = true)]
    Collide {
        /// Impact speed (m/s, > 0).
        #[arg(long, default_value_t = 200.0, value_parser = positive)]
        v: f64,
        /// Impact angle (degrees, 0 = head-on, below 90).
        #[arg(long, default_value_t = 15.0, value_parser = impact_angle)]
        theta: f64,
        /// Particles per body (at least 50).
        #[arg(long, default_value_t = 2000, value_parser = particles_per_body)]
        particles: usize,
        /// Longest run after contact (s, > 0).
        #[arg(long, value_parser = positive)]
        settle: Option<f64>,
        /// Output folder.
        #[arg(long, default_value = "output/collide")]
        output: PathBuf,
        /// Write a checkpoint every N steps to OUTPUT/checkpoint.sped.
        #[arg(long)]
        checkpoint_every: Option<u64>,
    },
    /// The v–θ sweep of collisions (resumable: finished cases are skipped).
    #[command(allow_negative_numbers = true)]
    Sweep {
        /// `small` (5 speeds × 4 angles) or `full` (8 × 9).
        #[arg(long, default_value = "small")]
        grid: String,
        /// Particles per body (at least 50).
        #[arg(long, default_value_t = 1000, value_parser = particles_per_body)]
        particles: usize,
        /// Run only case I (row-major over v, θ), for job arrays.
        #[arg(long)]
        index: Option<usize>,
        /// The results file.
        #[arg(long, default_value = "output/sweep/sweep.csv")]
        csv: PathBuf,
        /// Draw the maps from the CSV instead of running.
        #[arg(long)]
        report: bool,
    },
    /// The largest remnant of a CSV snapshot: mass, axes, shape class.
    #[command(allow_negative_numbers = true)]
    Analyze {
        /// A snapshot written by sped (CSV, with mass, density, velocity
        /// and smoothing length).
        snapshot: PathBuf,
        /// Friends-of-friends linking length over the mean smoothing length (> 0).
        #[arg(long, default_value_t = 1.5, value_parser = positive)]
        linking: f64,
        /// Target mass (kg, > 0); default: the mass of material 0.
        #[arg(long, value_parser = positive)]
        target_mass: Option<f64>,
        /// Write the snapshot again into DIR with `clump` and
        /// `remnant_body` columns (CSV and VTU, for ParaView).
        #[arg(long, value_name = "DIR")]
        write: Option<PathBuf>,
    },
    /// Continue a run from its checkpoint.
    Resume {
        /// The checkpoint file.
        checkpoint: PathBuf,
    },
}

fn collide_params(
    v: f64,
    theta: f64,
    particles: usize,
    settle: Option<f64>,
    quiet: bool,
    output: &Path,
    checkpoint_every: Option<u64>,
) -> CollisionParams {
    let mut p = CollisionParams::new(particles, v, theta);
    if let Some(s) = settle {
        p.settle_time = s;
    }
    p.progress = !quiet;
    if let Some(n) = checkpoint_every {
        let user = serde_json::json!({"command": "collide", "v": v, "theta": theta, "particles": particles,
            "settle": p.settle_time, "output": output.display().to_string(), "checkpoint_every": n});
        p.checkpoint =
            Some((output.join("checkpoint.sped"), CheckpointEvery::Steps(n.max(1)), user.to_string().into_bytes()));
    }
    p
}

/// Create `dir` and write (then remove) a probe file in it: a folder the
/// run could not write to is found before the run, not after it.
fn writable_dir(dir: &Path, flag: &str) -> Result<(), CliError> {
    let fail = |e: std::io::Error| CliError::Io(format!("{flag} {}: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(format!(".sped-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

fn collide(p: &CollisionParams, output: &Path, checkpoint: Option<&Checkpoint>) -> Result<(), CliError> {
    let (v, theta) = (p.scene.speed, p.scene.angle_deg);
    writable_dir(output, "--output")?;
    let r = collision::run_from(p, checkpoint)?;
    // The result first; the picture last, its failure a warning.
    eprintln!("{}", r.describe(v, theta));
    println!("{}", r.headline(v, theta, p.scene.target_particles).to_json());
    if let Err(e) = r.picture(&output.join(format!("remnant_v{v}_theta{theta}.svg")), v, theta) {
        eprintln!("sped: warning: the remnant picture was not drawn: {e}");
    }
    Ok(())
}

fn read_scene(path: &Path) -> Result<Scene, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::Io(format!("{}: {e}", path.display())))?;
    Scene::parse(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))
}

fn main_inner(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run { scene, output, checkpoint_every, check } => {
            let s = read_scene(&scene)?;
            if check {
                eprintln!("{}: valid", scene.display());
                return Ok(());
            }
            let opts = RunOptions { quiet: cli.quiet, output_dir: output, checkpoint_every_steps: checkpoint_every };
            let r = run_scene(&s, &opts, None)?;
            println!("{}", r.json("run"));
        }
        Command::Collide { v, theta, particles, settle, output, checkpoint_every } => {
            let p = collide_params(v, theta, particles, settle, cli.quiet, &output, checkpoint_every);
            collide(&p, &output, None)?;
        }
        Command::Sweep { grid, particles, index, csv, report } => {
            if report {
                return sweep::report(&csv).map_err(|e| CliError::Other(e.to_string()));
            }
            let g = match grid.as_str() {
                "small" => Grid::small(),
                "full" => Grid::full(),
                other => return Err(CliError::Usage(format!("--grid {other}: expected small or full"))),
            };
            // The results file's folder before the first case (its header
            // is checked by `sweep::run`, also before the first case).
            if csv.is_dir() {
                return Err(CliError::Io(format!("--csv {}: is a folder, not a file", csv.display())));
            }
            let folder = csv.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            writable_dir(folder, "--csv")?;
            let start = std::time::Instant::now();
            let n = sweep::run(&csv, &g, particles, index, |v, th| -> Result<String, CliError> {
                let mut p = CollisionParams::new(particles, v, th);
                p.progress = !cli.quiet;
                let r = collision::run(&p)?;
                eprintln!(
                    "v = {v}, θ = {th}: M_lr/M_target {:.3}, {}, {:.0} s",
                    r.mass_fraction,
                    r.class.name(),
                    r.wall_s
                );
                Ok(sweep::line(v, th, particles, &r))
            })?;
            println!(
                "{}",
                serde_json::json!({"case": "sweep", "resolution": {"particles_per_body": particles, "cases": g.len()},
                    "measured": n, "reference": g.len(), "rel_err": null, "quantity": "cases run this sitting",
                    "wall_s": start.elapsed().as_secs_f64(), "steps": 0, "csv": csv.display().to_string()})
            );
        }
        Command::Analyze { snapshot, linking, target_mass, write } => {
            let o = AnalyzeOptions { linking, target_mass, write, ..Default::default() };
            println!("{}", analyze(&snapshot, &o)?);
        }
        Command::Resume { checkpoint } => {
            let ck = Checkpoint::read(&checkpoint)?;
            let user: serde_json::Value = serde_json::from_slice(ck.user_data()).map_err(|e| {
                CliError::Simulation(SpedError::Checkpoint {
                    path: checkpoint.display().to_string(),
                    message: format!("no `sped` run description in it ({e}): was it written by the library directly?"),
                })
            })?;
            eprintln!("resuming at t = {:e} s, step {}", ck.header.time, ck.header.step);
            let text = |k: &str| user.get(k).and_then(|v| v.as_str()).unwrap_or_default().to_string();
            let num = |k: &str| user.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
            match user.get("command").and_then(|c| c.as_str()) {
                Some("run") => {
                    let s = Scene::parse(&text("scene")).map_err(|e| CliError::Usage(format!("stored scene: {e}")))?;
                    let opts = RunOptions {
                        quiet: cli.quiet,
                        output_dir: Some(PathBuf::from(text("output_dir"))),
                        checkpoint_every_steps: None,
                    };
                    let r = run_scene(&s, &opts, Some(&ck))?;
                    println!("{}", r.json("run"));
                }
                Some("collide") => {
                    let output = PathBuf::from(text("output"));
                    let p = collide_params(
                        num("v"),
                        num("theta"),
                        num("particles") as usize,
                        Some(num("settle")),
                        cli.quiet,
                        &output,
                        user.get("checkpoint_every").and_then(|v| v.as_u64()),
                    );
                    collide(&p, &output, Some(&ck))?;
                }
                other => {
                    return Err(CliError::Simulation(SpedError::Checkpoint {
                        path: checkpoint.display().to_string(),
                        message: format!("unknown command {other:?} in its run description"),
                    }));
                }
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match main_inner(cli) {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(e) => {
            eprintln!("sped: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
