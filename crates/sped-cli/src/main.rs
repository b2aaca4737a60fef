//! `sped`: run scene files, planetesimal collisions and sweeps; analyse
//! snapshots; resume from checkpoints.

use clap::{Parser, Subcommand};
use sped::collision::sweep::{self, Grid};
use sped::collision::{self, CollisionParams};
use sped::parse::{impact_angle, impact_speed, positive};
use sped::prelude::*;
use sped_cli::analyze::{AnalyzeOptions, analyze};
use sped_cli::error::{CliError, EXIT_OK};
use sped_cli::runner::{Existing, check_memory, output_folder, writable_dir};
use sped_cli::{RunOptions, Scene, run_scene};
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
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        checkpoint_every: Option<u64>,
        /// Check everything before the first step and stop: the scene file,
        /// the memory its particles need, the output folder (nothing is
        /// written), and its first state built.
        #[arg(long)]
        check: bool,
        #[command(flatten)]
        existing: ExistingFlags,
    },
    /// Two equal 50 km basalt planetesimals collide (Sugiura et al. 2018).
    #[command(allow_negative_numbers = true)]
    Collide {
        /// Impact speed (m/s, > 0, at most 1e5).
        #[arg(long, default_value_t = 200.0, value_parser = impact_speed)]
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
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        checkpoint_every: Option<u64>,
        #[command(flatten)]
        existing: ExistingFlags,
    },
    /// The v–θ sweep of collisions (resumable: finished cases are skipped).
    #[command(allow_negative_numbers = true)]
    Sweep {
        /// `small` (5 speeds × 4 angles) or `full` (8 × 9).
        #[arg(long, default_value = "small", conflicts_with_all = ["speeds", "angles"])]
        grid: String,
        /// A grid of your own: impact speeds (m/s, comma-separated), with
        /// `--angles`.
        #[arg(long, value_delimiter = ',', value_parser = impact_speed, requires = "angles")]
        speeds: Vec<f64>,
        /// Impact angles (degrees, comma-separated), with `--speeds`.
        #[arg(long, value_delimiter = ',', value_parser = impact_angle, requires = "speeds")]
        angles: Vec<f64>,
        /// Particles per body (at least 50).
        #[arg(long, default_value_t = 1000, value_parser = particles_per_body)]
        particles: usize,
        /// Run only case I (row-major over v, θ, from 0), for job arrays.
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
        /// Replace the files of an earlier `--write` into DIR.
        #[arg(long)]
        force: bool,
    },
    /// Continue a run from its checkpoint, writing into the checkpoint's
    /// folder (where the run wrote it).
    Resume {
        /// The checkpoint file.
        checkpoint: PathBuf,
        /// Write the rest of the run into DIR instead (its series starts at
        /// the resume time; the checkpoint's folder is left as it is).
        #[arg(long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// With --output: what to do when DIR holds another run's output.
        #[command(flatten)]
        existing: ExistingFlags,
    },
}

/// What to do when the output folder already holds a run's output.
#[derive(clap::Args, Debug, Clone, Copy)]
#[group(multiple = false)]
struct ExistingFlags {
    /// Replace the earlier run's output in the folder (its snapshots, index
    /// and checkpoint are removed first; other files are kept).
    #[arg(long)]
    force: bool,
    /// Write into a fresh numbered folder beside it (DIR-2, DIR-3, …).
    #[arg(long)]
    output_new: bool,
}

impl ExistingFlags {
    fn policy(self) -> Existing {
        match (self.force, self.output_new) {
            (true, _) => Existing::Replace,
            (_, true) => Existing::NewFolder,
            _ => Existing::Refuse,
        }
    }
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
    // The last state, to analyse again or open in ParaView.
    p.final_snapshot = Some(output.join(format!("final_v{v}_theta{theta}.csv")));
    p.progress = !quiet;
    if let Some(n) = checkpoint_every {
        let user = serde_json::json!({"command": "collide", "v": v, "theta": theta, "particles": particles,
            "settle": p.settle_time, "output": output.display().to_string(), "checkpoint_every": n});
        p.checkpoint =
            Some((output.join("checkpoint.sped"), CheckpointEvery::Steps(n.max(1)), user.to_string().into_bytes()));
    }
    p
}

/// The files of an earlier collision in `output` that this one would
/// write: the remnant picture, the energy history and the final snapshot
/// of its case, and the checkpoint when it writes one.
fn collision_files(p: &CollisionParams, output: &Path) -> Vec<PathBuf> {
    let (v, theta) = (p.scene.speed, p.scene.angle_deg);
    let case = |what: &str, ext: &str| output.join(format!("{what}_v{v}_theta{theta}.{ext}"));
    let mut files = vec![case("remnant", "png"), case("remnant", "svg"), case("energy", "csv"), case("energy", "svg")];
    files.extend([case("energy", "png"), case("final", "csv"), case("final", "json")]);
    if p.checkpoint.is_some() {
        files.push(output.join("checkpoint.sped"));
    }
    files.retain(|f| f.exists());
    files
}

/// Everything a collision checks before its first step: the memory of its
/// particles, its output folder (writable; the files it would write not
/// there already, unless `existing` says otherwise), and a font for the
/// picture (without one the picture is skipped, with a warning now).
/// Returns the folder it writes into and whether to draw.
fn collide_preflight(
    p: &mut CollisionParams,
    output: &Path,
    existing: Existing,
    resuming: bool,
) -> Result<(PathBuf, bool), CliError> {
    let per_body = p.scene.target_particles;
    check_memory(3, 2.0 * per_body as f64, true, &format!("--particles {per_body} (per body, two bodies)"))?;
    // (A resumed collision goes on writing its own files.)
    let existing = if resuming { Existing::Replace } else { existing };
    let dir = output_folder(output, existing, "--output", |d| collision_files(p, d))?;
    writable_dir(&dir, "--output", true)?;
    if let Some((path, _, _)) = &mut p.checkpoint {
        *path = dir.join("checkpoint.sped");
    }
    // (So is the final snapshot: `--output-new` moves it with the rest.)
    if let Some(path) = &mut p.final_snapshot
        && let Some(name) = path.file_name()
    {
        *path = dir.join(name);
    }
    let draw = sped::plot::png_font();
    if !draw {
        eprintln!(
            "sped: warning: no TrueType font found: the remnant picture will be skipped (set SPED_FONT to a .ttf file); the result line is printed as usual"
        );
    }
    Ok((dir, draw))
}

fn collide(p: &CollisionParams, output: &Path, draw: bool, checkpoint: Option<&Checkpoint>) -> Result<(), CliError> {
    let (v, theta) = (p.scene.speed, p.scene.angle_deg);
    let r = collision::run_from(p, checkpoint)?;
    // The result first; the picture last, its failure a warning.
    eprintln!("{}", r.describe(v, theta));
    let mut line = r.headline(v, theta, p.scene.target_particles).to_json();
    line["output"] = output.display().to_string().into();
    emit(&line)?;
    if let Err(e) = r.write_energy(output, &format!("energy_v{v}_theta{theta}")) {
        eprintln!("sped: warning: the energy history was not written: {e}");
    }
    if draw && let Err(e) = r.picture(&output.join(format!("remnant_v{v}_theta{theta}.svg")), v, theta) {
        eprintln!("sped: warning: the remnant picture was not drawn: {e}");
    }
    Ok(())
}

/// Print a result line on stdout; a stdout that cannot take it (a full
/// disk, a closed pipe) is an I/O error (exit 3), not a panic.
fn emit(line: &serde_json::Value) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")
        .and_then(|_| out.flush())
        .map_err(|e| CliError::Io(format!("writing the result line to standard output: {e}; the result was: {line}")))
}

fn read_scene(path: &Path) -> Result<Scene, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::InvalidData {
            CliError::Usage(format!("{}: not a text file (a scene file is UTF-8 TOML)", path.display()))
        } else {
            CliError::Io(format!("{}: {e}", path.display()))
        }
    })?;
    Scene::parse(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))
}

fn main_inner(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run { scene, output, checkpoint_every, check, existing } => {
            let s = read_scene(&scene)?;
            let opts = RunOptions {
                quiet: cli.quiet,
                output_dir: output,
                checkpoint_every_steps: checkpoint_every,
                existing: existing.policy(),
                check_only: check,
            };
            let r = run_scene(&s, &opts, None)?;
            if check {
                use sped::core::memory::{estimated_bytes, human_bytes, peak_bytes};
                let estimate = estimated_bytes(s.file.dimension, r.particles as f64, s.tree_gravity());
                let peak = peak_bytes().map_or("unknown".to_string(), |b| human_bytes(b as f64));
                eprintln!(
                    "{}: valid: {} particles built, peak memory {peak} (estimated {} for the run); output into {}",
                    scene.display(),
                    r.particles,
                    human_bytes(estimate),
                    r.output_dir.display()
                );
                return Ok(());
            }
            emit(&r.json("run"))?;
        }
        Command::Collide { v, theta, particles, settle, output, checkpoint_every, existing } => {
            let mut p = collide_params(v, theta, particles, settle, cli.quiet, &output, checkpoint_every);
            let (dir, draw) = collide_preflight(&mut p, &output, existing.policy(), false)?;
            if dir != output {
                eprintln!("sped: writing into {}", dir.display());
                p = collide_params(v, theta, particles, settle, cli.quiet, &dir, checkpoint_every);
            }
            collide(&p, &dir, draw, None)?;
        }
        Command::Sweep { grid, speeds, angles, particles, index, csv, report } => {
            if report {
                return sped::plot::sweep_report(&csv)
                    .map_err(|e| CliError::Other(format!("--csv {}: {e}", csv.display())));
            }
            let repeated = |v: &[f64]| v.iter().enumerate().find(|&(k, x)| v[..k].contains(x)).map(|(_, x)| *x);
            if let Some(x) = repeated(&speeds) {
                return Err(CliError::Usage(format!("--speeds: {x} given twice (a case would run twice)")));
            }
            if let Some(x) = repeated(&angles) {
                return Err(CliError::Usage(format!("--angles: {x} given twice (a case would run twice)")));
            }
            let (g, grid) = if !speeds.is_empty() {
                (Grid { speeds, angles }, "--speeds × --angles")
            } else {
                match grid.as_str() {
                    "small" => (Grid::small(), "small"),
                    "full" => (Grid::full(), "full"),
                    other => return Err(CliError::Usage(format!("--grid {other}: expected small or full"))),
                }
            };
            if let Some(i) = index.filter(|&i| i >= g.len()) {
                return Err(CliError::Usage(format!(
                    "--index {i}: the {grid} grid has {} cases (--index 0 to {})",
                    g.len(),
                    g.len() - 1
                )));
            }
            check_memory(3, 2.0 * particles as f64, true, &format!("--particles {particles} (per body, two bodies)"))?;
            // The results file's folder before the first case (its header
            // is checked by `sweep::run`, also before the first case).
            if csv.is_dir() {
                return Err(CliError::Io(format!("--csv {}: is a folder, not a file", csv.display())));
            }
            let folder = csv.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            writable_dir(folder, "--csv", true)?;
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
            emit(
                &serde_json::json!({"case": "sweep", "resolution": {"particles_per_body": particles, "cases": g.len()},
                    "measured": n, "reference": g.len(), "rel_err": null, "quantity": "cases run this sitting",
                    "wall_s": start.elapsed().as_secs_f64(), "steps": 0, "csv": csv.display().to_string()}),
            )?;
        }
        Command::Analyze { snapshot, linking, target_mass, write, force } => {
            let o = AnalyzeOptions { linking, target_mass, write, force, ..Default::default() };
            emit(&analyze(&snapshot, &o)?)?;
        }
        Command::Resume { checkpoint, output, existing } => {
            let ck = Checkpoint::read(&checkpoint)?;
            // The run wrote its checkpoint into its output folder: go on there.
            let folder = checkpoint.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let redirected = output.is_some();
            let output = output.unwrap_or_else(|| folder.to_path_buf());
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
                    let s = Scene::parse(&text("scene")).map_err(|e| {
                        CliError::Simulation(SpedError::Checkpoint {
                            path: checkpoint.display().to_string(),
                            message: format!("the scene file stored in it is not valid: {e}"),
                        })
                    })?;
                    let opts = RunOptions {
                        quiet: cli.quiet,
                        output_dir: Some(output),
                        checkpoint_every_steps: None,
                        existing: if redirected { existing.policy() } else { Existing::Replace },
                        check_only: false,
                    };
                    let r = run_scene(&s, &opts, Some(&ck))?;
                    emit(&r.json("run"))?;
                }
                Some("collide") => {
                    // The run description is checked as the flags were.
                    let stored = [
                        ("v", impact_speed(&num("v").to_string()).is_ok()),
                        ("theta", impact_angle(&num("theta").to_string()).is_ok()),
                        ("particles", num("particles") >= 50.0 && num("particles").fract() == 0.0),
                        ("settle", positive(&num("settle").to_string()).is_ok()),
                    ];
                    if let Some((key, _)) = stored.iter().find(|(_, ok)| !ok) {
                        return Err(CliError::Simulation(SpedError::Checkpoint {
                            path: checkpoint.display().to_string(),
                            message: format!(
                                "its collision description has no valid `{key}` ({}): not written by `sped collide`",
                                user.get(*key).map_or("missing".to_string(), |v| v.to_string())
                            ),
                        }));
                    }
                    let mut p = collide_params(
                        num("v"),
                        num("theta"),
                        num("particles") as usize,
                        Some(num("settle")),
                        cli.quiet,
                        &output,
                        user.get("checkpoint_every").and_then(|v| v.as_u64()),
                    );
                    let (dir, draw) = collide_preflight(&mut p, &output, existing.policy(), !redirected)?;
                    collide(&p, &dir, draw, Some(&ck))?;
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
