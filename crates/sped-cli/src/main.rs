//! `sped`: run scene files, planetesimal collisions and sweeps; analyse
//! snapshots; resume from checkpoints.

use clap::{Parser, Subcommand};
use sped::collision::sweep::{self, Grid};
use sped::collision::{self, CollisionParams};
use sped::parse::{impact_angle, impact_speed, positive};
use sped::prelude::*;
use sped_cli::analyze::{AnalyzeOptions, analyze};
use sped_cli::collision_file::{BodySection, CollisionFile, CollisionOutput, SolverSection, as_flags};
use sped_cli::error::{CliError, EXIT_OK};
use sped_cli::interrupt::Interrupt;
use sped_cli::runner::{Existing, check_memory, output_folder, run_files, writable_dir};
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

/// Minutes of wall time between checkpoints: a finite number, at least 0.
fn minutes(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(m) if m.is_finite() && m >= 0.0 => Ok(m),
        _ => Err(format!("`{s}` is not a number of minutes (at least 0; 0: a checkpoint only where the run stops)")),
    }
}

const EXIT_CODES: &str = "Exit codes: 0 finished (end time, step budget or settled); 1 the simulation \
stopped with an error (non-finite state, collapsing time step, energy blow-up); 2 bad arguments, scene \
file or parameters; 3 a file could not be read or written; 4 a checkpoint is unreadable or belongs to \
another scene; 130 (SIGINT, Ctrl-C) or 143 (SIGTERM) stopped at the end of a step with its checkpoint \
written (`sped resume` continues; a second signal ends at once).";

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
        /// Write a checkpoint every M minutes of wall time (default: the
        /// scene's setting, else 10; 0: only where the run is interrupted).
        #[arg(long, value_name = "M", value_parser = minutes, conflicts_with = "checkpoint_every")]
        checkpoint_minutes: Option<f64>,
        /// Check everything before the first step and stop: the scene file,
        /// the memory its particles need, the output folder (nothing is
        /// written), and its first state built.
        #[arg(long)]
        check: bool,
        #[command(flatten)]
        existing: ExistingFlags,
    },
    /// Two planetesimals collide: by default two equal 50 km basalt bodies
    /// (Sugiura et al. 2018); any radii, rocks, resolutions and spins by
    /// flag or collision scene file.
    #[command(allow_negative_numbers = true)]
    Collide(Box<CollideArgs>),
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
        /// The bodies and settings of every case from a collision scene
        /// file (its `[collision]` table; the speed and angle are the
        /// grid's; of its `[output]` only `remnant_every` is used: a case
        /// writes its CSV line only).
        #[arg(long, conflicts_with = "particles")]
        scene: Option<PathBuf>,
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
    /// The largest remnant of a snapshot (CSV, VTU or HDF5): mass, axes,
    /// spin, shape class; of a series (.pvd or .xmf), every frame's, as a
    /// time series CSV.
    #[command(allow_negative_numbers = true)]
    Analyze {
        /// A snapshot written by sped (CSV, VTU, or HDF5 with the `hdf5`
        /// feature; with mass, density, velocity and smoothing length), or
        /// its series index (.pvd, .xmf).
        snapshot: PathBuf,
        /// Friends-of-friends linking length over the mean smoothing length (> 0).
        #[arg(long, default_value_t = 1.5, value_parser = positive)]
        linking: f64,
        /// Target mass (kg, > 0); default: the mass of material 0.
        #[arg(long, value_parser = positive)]
        target_mass: Option<f64>,
        /// Write the snapshot again into DIR with `clump` and
        /// `remnant_body` columns (CSV and VTU, for ParaView); for a series,
        /// its time series goes into DIR (default: beside the series).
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

/// The flags of `sped collide`.
#[derive(clap::Args, Debug)]
struct CollideArgs {
    /// A collision scene file (TOML; `--write-scene` writes one from these
    /// flags): its `[collision]` replaces the scene flags, its `[output]`
    /// the output flags; --output and --checkpoint-every still apply.
    #[arg(long, value_name = "FILE", conflicts_with_all = SCENE_FLAGS)]
    scene: Option<PathBuf>,
    /// Impact speed at contact (m/s, > 0, at most 1e5).
    #[arg(long, default_value_t = 200.0, value_parser = impact_speed)]
    v: f64,
    /// Impact angle at contact (degrees, 0 = head-on, below 90).
    #[arg(long, default_value_t = 15.0, value_parser = impact_angle)]
    theta: f64,
    /// Impact parameter at contact over R1 + R2 (sin θ, in [0, 1)), instead
    /// of --theta.
    #[arg(long, value_parser = impact_parameter, conflicts_with = "theta")]
    impact_parameter: Option<f64>,
    /// Particles in the target (at least 50).
    #[arg(long, default_value_t = 2000, value_parser = particles_per_body)]
    particles: usize,
    /// Particles in the impactor (at least 50; default: the target's spacing).
    #[arg(long, value_parser = particles_per_body)]
    impactor_particles: Option<usize>,
    /// Particle spacing of both bodies (m), instead of particle counts.
    #[arg(long, value_parser = positive, conflicts_with_all = ["particles", "impactor_particles"])]
    spacing: Option<f64>,
    /// Target radius (m).
    #[arg(long, default_value_t = 50e3, value_parser = positive)]
    target_radius: f64,
    /// Impactor radius (m).
    #[arg(long, default_value_t = 50e3, value_parser = positive)]
    impactor_radius: f64,
    /// Target rock.
    #[arg(long, default_value = "basalt", value_parser = ROCKS)]
    target_material: String,
    /// Impactor rock.
    #[arg(long, default_value = "basalt", value_parser = ROCKS)]
    impactor_material: String,
    /// Target at the start: intact rock with its flaws, shattered (fully damaged, with the rock's friction) or strengthless (fully damaged, no friction)
    #[arg(long, default_value = "intact", value_parser = INTEGRITIES)]
    target_integrity: String,
    /// Impactor at the start: intact, shattered or strengthless (as --target-integrity)
    #[arg(long, default_value = "intact", value_parser = INTEGRITIES)]
    impactor_integrity: String,
    /// Target spin period (hours, > 0; default: no spin).
    #[arg(long, value_parser = positive)]
    target_spin_period: Option<f64>,
    /// Target spin axis (x,y,z).
    #[arg(long, value_parser = axis, default_value = "0,0,1", requires = "target_spin_period")]
    target_spin_axis: Axis,
    /// Impactor spin period (hours, > 0; default: no spin).
    #[arg(long, value_parser = positive)]
    impactor_spin_period: Option<f64>,
    /// Impactor spin axis (x,y,z).
    #[arg(long, value_parser = axis, default_value = "0,0,1", requires = "impactor_spin_period")]
    impactor_spin_axis: Axis,
    /// Run after contact (s, > 0; default eight free-fall times), longer
    /// while a satellite is still to land (up to --landing-limit).
    #[arg(long, value_parser = positive)]
    settle: Option<f64>,
    /// Longest run after contact while a satellite is still to land or has
    /// just landed (s, not below --settle; default twice --settle, sixteen
    /// free-fall times).
    #[arg(long, value_parser = positive, conflicts_with = "run_to_end")]
    landing_limit: Option<f64>,
    /// Run to that end time, not stopping where the remnant's mass, axes,
    /// spin and class have settled.
    #[arg(long)]
    run_to_end: bool,
    /// A particle snapshot every N steps (into OUTPUT).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    snapshot_every: Option<u64>,
    /// A particle snapshot every DT seconds of simulated time.
    #[arg(long, value_name = "DT", value_parser = positive, conflicts_with = "snapshot_every")]
    snapshot_interval: Option<f64>,
    /// Snapshot formats (comma-separated): vtu (with a .pvd index for
    /// ParaView), csv, hdf5 (with the hdf5 feature).
    #[arg(long, value_delimiter = ',', default_value = "vtu", value_parser = ["vtu", "csv", "hdf5"])]
    snapshot_format: Vec<String>,
    /// Measure the largest remnant every N steps (its time series).
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..))]
    remnant_every: u64,
    /// Courant factor of the time step, in (0, 1] (default 0.5: past it
    /// the remnant drifts with the step; past ≈ 0.9 leapfrog loses the
    /// intact rock's longitudinal wave, docs/verification.md).
    #[arg(long, allow_negative_numbers = true)]
    courant: Option<f64>,
    /// The wave speed at the head of the Courant limit (default
    /// longitudinal, c_L; bulk is the seed code's c).
    #[arg(long, value_parser = ["longitudinal", "bulk"])]
    signal_speed: Option<String>,
    /// Barnes–Hut opening angle, in (0, 1.2] (default 0.4).
    #[arg(long, allow_negative_numbers = true)]
    opening_angle: Option<f64>,
    /// Reuse the gravity field until a particle has moved this many
    /// smoothing lengths, in [0, 1] (default 0.2; 0: every evaluation).
    #[arg(long, allow_negative_numbers = true)]
    gravity_reuse: Option<f64>,
    /// Largest relative change of density or deviatoric stress per step
    /// (default 0.1).
    #[arg(long, allow_negative_numbers = true)]
    relative_change: Option<f64>,
    /// Morris & Monaghan's viscosity switch: the α each particle's
    /// viscosity decays to away from shocks, rising towards 1 where the
    /// flow converges, in [0, 1] (default 1: the constant α = 1, β = 2).
    #[arg(long, allow_negative_numbers = true)]
    viscosity_alpha_min: Option<f64>,
    /// Output folder (default: the scene file's `output.dir`, else output/collide).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Write a checkpoint every N steps to OUTPUT/checkpoint.sped.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
    /// Write a checkpoint every M minutes of wall time (default 10; 0: only
    /// where the run is interrupted). Without --checkpoint-every or this
    /// flag, a run that finishes removes its checkpoint.
    #[arg(long, value_name = "M", value_parser = minutes, conflicts_with = "checkpoint_every")]
    checkpoint_minutes: Option<f64>,
    /// What colours the remnant's picture: the body each particle came
    /// from (target, impactor), or its damage.
    #[arg(long, default_value = "body", value_parser = ["body", "damage"])]
    colour_by: String,
    /// Write the collision scene file these flags describe to FILE and
    /// stop (nothing runs); `sped run FILE` runs it.
    #[arg(long, value_name = "FILE")]
    write_scene: Option<PathBuf>,
    #[command(flatten)]
    existing: ExistingFlags,
}

/// The flags a collision scene file replaces.
const SCENE_FLAGS: [&str; 30] = [
    "v",
    "theta",
    "impact_parameter",
    "particles",
    "impactor_particles",
    "spacing",
    "target_radius",
    "impactor_radius",
    "target_material",
    "impactor_material",
    "target_integrity",
    "impactor_integrity",
    "target_spin_period",
    "target_spin_axis",
    "impactor_spin_period",
    "impactor_spin_axis",
    "settle",
    "landing_limit",
    "run_to_end",
    "snapshot_every",
    "snapshot_interval",
    "snapshot_format",
    "remnant_every",
    "courant",
    "signal_speed",
    "opening_angle",
    "gravity_reuse",
    "relative_change",
    "viscosity_alpha_min",
    "write_scene",
];

/// The rock presets.
const ROCKS: [&str; 4] = ["basalt", "granite", "ice", "iron"];
const INTEGRITIES: [&str; 3] = ["intact", "shattered", "strengthless"];

/// A direction `x,y,z`.
type Axis = [f64; 3];

fn axis(s: &str) -> Result<Axis, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}` is not a direction x,y,z"))?;
    match v[..] {
        [x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) && (x, y, z) != (0.0, 0.0, 0.0) => Ok([x, y, z]),
        _ => Err(format!("`{s}` is not a direction x,y,z (three finite numbers, not all zero)")),
    }
}

fn impact_parameter(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(b) if b.is_finite() && (0.0..1.0).contains(&b) => Ok(b),
        _ => Err(format!("`{s}` is not an impact parameter over R1 + R2 in [0, 1)")),
    }
}

impl CollideArgs {
    /// The collision these flags (or their scene file) describe.
    fn file(&self) -> Result<CollisionFile, CliError> {
        let mut f = match &self.scene {
            Some(path) => {
                let text = read_text(path)?;
                CollisionFile::parse(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?
            }
            None => {
                let body = |radius: f64,
                            (material, integrity): (&str, &str),
                            particles: Option<usize>,
                            spin: Option<f64>,
                            axis: Axis| {
                    BodySection {
                        radius,
                        material: material.into(),
                        integrity: integrity.into(),
                        particles: if self.spacing.is_some() { None } else { particles },
                        spacing: self.spacing,
                        spin_period_h: spin,
                        spin_axis: axis,
                    }
                };
                let mut f = CollisionFile::seed_scene(self.v, self.theta, self.particles);
                let c = &mut f.collision;
                if let Some(b) = self.impact_parameter {
                    (c.angle, c.impact_parameter) = (None, Some(b));
                }
                c.settle = self.settle;
                c.landing_limit = self.landing_limit;
                c.stop_when_settled = !self.run_to_end;
                c.target = body(
                    self.target_radius,
                    (&self.target_material, &self.target_integrity),
                    Some(self.particles),
                    self.target_spin_period,
                    self.target_spin_axis,
                );
                c.impactor = body(
                    self.impactor_radius,
                    (&self.impactor_material, &self.impactor_integrity),
                    self.impactor_particles,
                    self.impactor_spin_period,
                    self.impactor_spin_axis,
                );
                let o = &mut f.output;
                (o.snapshot_every, o.snapshot_interval) = (self.snapshot_every, self.snapshot_interval);
                o.snapshot_formats = self.snapshot_format.clone();
                o.remnant_every = self.remnant_every;
                f.solver = SolverSection {
                    courant: self.courant,
                    signal_speed: self.signal_speed.clone(),
                    opening_angle: self.opening_angle,
                    gravity_reuse: self.gravity_reuse,
                    relative_change: self.relative_change,
                    viscosity_alpha_min: self.viscosity_alpha_min,
                };
                // (The same checks as a file's, naming the flags.)
                let scene = f.collision_builder().map_err(as_flags)?;
                f.snapshots(Path::new(".")).map_err(as_flags)?;
                let mut p = CollisionParams::for_scene(scene);
                f.apply_run_length(&mut p).map_err(as_flags)?;
                f.solver.apply(&mut p).map_err(as_flags)?;
                f
            }
        };
        if let Some(n) = self.checkpoint_every {
            (f.output.checkpoint_every, f.output.checkpoint_minutes) = (Some(n), None);
        }
        if let Some(m) = self.checkpoint_minutes {
            (f.output.checkpoint_every, f.output.checkpoint_minutes) = (None, Some(m));
        }
        if let Some(dir) = &self.output {
            f.output.dir = Some(dir.display().to_string());
        }
        Ok(f)
    }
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

/// The files of an earlier collision in `output` that this one would
/// write: the remnant picture, the energy history and the final snapshot
/// of its case, and the checkpoint when it writes one.
fn collision_files(p: &CollisionParams, output: &Path) -> Vec<PathBuf> {
    let (v, theta) = (p.scene.speed, p.scene.angle_deg);
    let case = |what: &str, ext: &str| output.join(format!("{what}_v{v}_theta{theta}.{ext}"));
    let mut files = Vec::new();
    for what in ["remnant", "energy", "remnant_history"] {
        files.extend(["png", "svg", "csv"].map(|ext| case(what, ext)));
    }
    files.extend([case("final", "csv"), case("final", "json")]);
    if p.checkpoint.is_some() {
        files.push(output.join("checkpoint.sped"));
    }
    files.retain(|f| f.exists());
    // (Snapshot series and checkpoints, as a scene run's.)
    for f in run_files(output) {
        if !files.contains(&f) {
            files.push(f);
        }
    }
    files
}

/// What set the bodies' resolution, as the user wrote it: the spacing, or
/// the particle counts (`nt` and `ni` particles).
fn resolution_flags(file: &CollisionFile, nt: usize, ni: usize) -> String {
    match file.collision.target.spacing {
        Some(dx) => format!("--spacing {dx} ({nt} and {ni} particles)"),
        None => format!("--particles {nt} and --impactor-particles {ni}"),
    }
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
    file: &CollisionFile,
) -> Result<(PathBuf, bool), CliError> {
    let (nt, ni) = (p.scene.target.particles, p.scene.impactor.particles);
    check_memory(3, (nt + ni) as f64, true, &resolution_flags(file, nt, ni))?;
    // (A resumed collision goes on writing its own files.)
    let policy = if resuming { Existing::Replace } else { existing };
    let dir = output_folder(output, policy, "--output", |d| collision_files(p, d))?;
    writable_dir(&dir, "--output", true)?;
    if existing == Existing::Replace && !resuming {
        // `--force`: no stale frame of the earlier series stays beside the new one.
        for f in run_files(&dir).into_iter().filter(|f| !f.ends_with("checkpoint.sped")) {
            std::fs::remove_file(&f).map_err(|e| CliError::Io(format!("--force: removing {}: {e}", f.display())))?;
        }
    }
    if let Some(o) = &mut p.snapshots {
        o.dir = dir.clone();
    }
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

/// Run the collision `p` into `output` (continued from `checkpoint`),
/// print its result line, write its histories and pictures, and say which
/// files it wrote; its picture coloured by `colour_by` (`body` or
/// `damage`), if `draw`. `keep_checkpoint`: the checkpoint was asked for (or the
/// run resumed from it); otherwise a finished run removes it.
fn collide(
    p: &CollisionParams,
    output: &Path,
    (draw, colour_by): (bool, &str),
    checkpoint: Option<&Checkpoint>,
    keep_checkpoint: bool,
) -> Result<(), CliError> {
    let (v, theta) = (p.scene.speed, p.scene.angle_deg);
    let setup = p.scene.summary();
    eprintln!("{}", describe_setup(&setup, v));
    let r = collision::run_from(p, checkpoint)?;
    for w in &r.warnings {
        eprintln!("sped: warning: {w}");
    }
    if !keep_checkpoint && let Some((path, _, _)) = &p.checkpoint {
        sped_cli::runner::remove_unasked_checkpoint(path)?;
    }
    // The result first; the picture last, its failure a warning.
    eprintln!("{}", r.describe(v, theta));
    let mut line = r.headline(v, theta, p.scene.target.particles).to_json();
    line["output"] = output.display().to_string().into();
    let (t, i) = (&p.scene.target, &p.scene.impactor);
    let placed = |b: &collision::PlacedBody| {
        serde_json::json!({"particles": b.particles, "particles_requested": b.particles_requested,
            "mass_kg": b.mass, "radius_of_mass_m": b.radius_of_mass, "spacing_m": b.spacing})
    };
    let body = |b: &collision::CollisionBody, s: &collision::PlacedBody| {
        let mut j = serde_json::json!({"radius_m": b.radius, "material": b.material.name(),
            "integrity": b.integrity.name(), "spin_rad_s": b.spin.to_array()});
        j.as_object_mut().into_iter().for_each(|o| o.extend(placed(s).as_object().cloned().unwrap_or_default()));
        j
    };
    line["bodies"] = serde_json::json!({"target": body(t, &setup.target), "impactor": body(i, &setup.impactor)});
    let [small, strengthless] = setup.catastrophic_threshold;
    line["setup"] = serde_json::json!({"mass_ratio": setup.mass_ratio, "q_r_J_kg": setup.specific_energy,
        "escape_speed_m_s": setup.escape_speed,
        "q_star_rd_J_kg": {"c_star_1_9": small, "c_star_5": strengthless},
        "q_r_over_q_star_rd": {"c_star_1_9": setup.specific_energy / small,
            "c_star_5": setup.specific_energy / strengthless}});
    // The settings of the solver that ran (the `[solver]` table's keys).
    line["solver"] = serde_json::json!({"courant": p.courant, "signal_speed": p.signal_speed.name(),
        "opening_angle": p.opening_angle, "gravity_reuse": p.gravity_reuse(), "relative_change": p.relative_change,
        "viscosity_alpha_min": p.viscosity.alpha_min, "viscosity_alpha_max": p.viscosity.alpha_max});
    emit(&line)?;
    if let Err(e) = r.write_energy(output, &format!("energy_v{v}_theta{theta}")) {
        eprintln!("sped: warning: the energy history was not written: {e}");
    }
    if let Err(e) = r.write_remnant_history(output, &format!("remnant_history_v{v}_theta{theta}")) {
        eprintln!("sped: warning: the remnant's time series was not written: {e}");
    }
    let by = sped::plot::ColourBy::from_name(colour_by).unwrap_or_default();
    if draw && let Err(e) = r.picture(&output.join(format!("remnant_v{v}_theta{theta}.svg")), v, theta, by) {
        eprintln!("sped: warning: the remnant picture was not drawn: {e}");
    }
    say_written(output, &collision_files(p, output));
    Ok(())
}

/// The physical set-up in a few lines: each body as placed, the mass
/// ratio, `Q_R` against Leinhardt & Stewart's threshold, the escape speed.
fn describe_setup(s: &collision::CollisionSummary, v: f64) -> String {
    let body = |name: &str, b: &collision::PlacedBody| {
        format!(
            "{name}: {} particles ({} asked for), {:.4e} kg, radius of its mass {:.4} km, spacing {:.4} km",
            b.particles,
            b.particles_requested,
            b.mass,
            b.radius_of_mass / 1e3,
            b.spacing / 1e3
        )
    };
    let [small, strengthless] = s.catastrophic_threshold;
    format!(
        "{}\n{}\nmass ratio {:.4}; at {v} m/s Q_R = {:.4e} J/kg = {:.3} Q*_RD (Leinhardt & Stewart 2012, c* = 1.9: \
         {:.4e} J/kg) or {:.3} Q*_RD (c* = 5, strengthless: {:.4e} J/kg), head-on estimates; mutual escape speed \
         {:.2} m/s",
        body("target", &s.target),
        body("impactor", &s.impactor),
        s.mass_ratio,
        s.specific_energy,
        s.specific_energy / small,
        small,
        s.specific_energy / strengthless,
        strengthless,
        s.escape_speed
    )
}

/// Say what may be a mistake in a collision (a radius in km?) before it
/// runs, naming the flag when the flags made it.
fn warn_about(file: &CollisionFile, from_flags: bool) {
    for w in file.warnings() {
        let w = if from_flags { as_flags(CliError::Usage(w)).to_string() } else { w };
        eprintln!("sped: warning: {w}");
    }
}

/// Tell the user which files a run wrote into `dir` (a snapshot series as
/// its index and frame count).
fn say_written(dir: &Path, files: &[PathBuf]) {
    let name = |f: &PathBuf| f.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let frames = files.iter().filter(|f| name(f).starts_with("snapshot_")).count();
    let mut names: Vec<String> = files.iter().map(name).filter(|n| !n.starts_with("snapshot_")).collect();
    if frames > 0 {
        names.push(format!("{frames} snapshot frames"));
    }
    if !names.is_empty() {
        eprintln!("sped: wrote into {}: {}", dir.display(), names.join(", "));
    }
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

fn read_text(path: &Path) -> Result<String, CliError> {
    std::fs::read_to_string(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::InvalidData {
            CliError::Usage(format!("{}: not a text file (a scene file is UTF-8 TOML)", path.display()))
        } else {
            CliError::Io(format!("{}: {e}", path.display()))
        }
    })
}

/// True for a collision scene file (a top-level `[collision]` table).
fn is_collision_file(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| t.contains_key("collision"))
}

/// Run the collision `file` into `output` (or the file's `output.dir`).
fn collide_file(
    file: &CollisionFile,
    output: Option<&Path>,
    existing: Existing,
    quiet: bool,
    check: bool,
    interrupt: &Interrupt,
    colour_by: &str,
) -> Result<(), CliError> {
    let output = output
        .map(Path::to_path_buf)
        .or_else(|| file.output.dir.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("output/collide"));
    let mut p = file.params(quiet, &output)?;
    if check {
        let (n, t) = (p.scene.target.particles, p.scene.impactor.particles);
        check_memory(3, (n + t) as f64, true, &resolution_flags(file, n, t))?;
        eprintln!("valid: a collision of {n} + {t} particles; output into {}", output.display());
        return Ok(());
    }
    let (dir, draw) = collide_preflight(&mut p, &output, existing, false, file)?;
    if dir != output {
        eprintln!("sped: writing into {}", dir.display());
        p = file.params(quiet, &dir)?;
        if let Some(o) = &mut p.snapshots {
            o.dir = dir.clone();
        }
    }
    p.interrupt = Some(interrupt.flag.clone());
    collide(&p, &dir, (draw, colour_by), None, file.asks_for_checkpoints())
}

fn main_inner(cli: Cli, interrupt: &Interrupt) -> Result<(), CliError> {
    match cli.command {
        Command::Run { scene, output, checkpoint_every, checkpoint_minutes, check, existing } => {
            let text = read_text(&scene)?;
            if is_collision_file(&text) {
                let mut file =
                    CollisionFile::parse(&text).map_err(|e| CliError::Usage(format!("{}: {e}", scene.display())))?;
                if checkpoint_every.is_some() {
                    (file.output.checkpoint_every, file.output.checkpoint_minutes) = (checkpoint_every, None);
                }
                if checkpoint_minutes.is_some() {
                    (file.output.checkpoint_every, file.output.checkpoint_minutes) = (None, checkpoint_minutes);
                }
                warn_about(&file, false);
                return collide_file(&file, output.as_deref(), existing.policy(), cli.quiet, check, interrupt, "body");
            }
            let s = Scene::parse(&text).map_err(|e| CliError::Usage(format!("{}: {e}", scene.display())))?;
            let opts = RunOptions {
                quiet: cli.quiet,
                output_dir: output,
                checkpoint_every_steps: checkpoint_every,
                checkpoint_minutes,
                interrupt: Some(interrupt.flag.clone()),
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
            say_written(&r.output_dir, &run_files(&r.output_dir));
        }
        Command::Collide(args) => {
            let file = args.file()?;
            if let Some(path) = &args.write_scene {
                if path.exists() && !args.existing.force {
                    return Err(CliError::Io(format!(
                        "--write-scene {}: exists; nothing was changed (--force replaces it)",
                        path.display()
                    )));
                }
                let mut text =
                    String::from("# A collision scene for `sped run` (written by `sped collide --write-scene`).\n");
                text.push_str(&file.to_toml());
                sped::plot::write_text(path, &text)
                    .map_err(|e| CliError::Io(format!("--write-scene {}: {e}", path.display())))?;
                eprintln!("sped: wrote {}; `sped run {}` runs it", path.display(), path.display());
                return Ok(());
            }
            warn_about(&file, args.scene.is_none());
            collide_file(&file, None, args.existing.policy(), cli.quiet, false, interrupt, &args.colour_by)?;
        }
        Command::Sweep { grid, speeds, angles, particles, scene, index, csv, report } => {
            if report {
                let start = std::time::Instant::now();
                sped::plot::sweep_report(&csv).map_err(|e| CliError::Other(format!("--csv {}: {e}", csv.display())))?;
                // The maps it drew, beside the CSV.
                let folder = csv.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
                let mut maps: Vec<String> = std::fs::read_dir(folder)
                    .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
                    .unwrap_or_default();
                maps.retain(|n| {
                    (n.starts_with("mass_fraction") || n.starts_with("shape_class"))
                        && (n.ends_with(".svg") || n.ends_with(".png"))
                });
                maps.sort();
                let cases = sweep::done(&csv).len();
                emit(&serde_json::json!({"case": "sweep_report", "resolution": null, "measured": cases,
                    "reference": null, "rel_err": null, "quantity": "cases drawn",
                    "wall_s": start.elapsed().as_secs_f64(), "steps": 0, "csv": csv.display().to_string(),
                    "maps": maps}))?;
                eprintln!("sped: wrote into {}: {}", folder.display(), maps.join(", "));
                return Ok(());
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
            // The bodies and settings of every case; each case checked
            // (its orbit reaches contact) before the first one runs.
            let (file, flag) = match &scene {
                Some(path) => {
                    let text = read_text(path)?;
                    let f =
                        CollisionFile::parse(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
                    (f, format!("--scene {}", path.display()))
                }
                None => (CollisionFile::seed_scene(200.0, 15.0, particles), format!("--particles {particles}")),
            };
            let params = |v: f64, theta: f64| -> Result<CollisionParams, CliError> {
                let mut f = file.clone();
                (f.collision.speed, f.collision.angle, f.collision.impact_parameter) = (v, Some(theta), None);
                // (Of its outputs only the remnant's sampling, which the
                // settle test reads, changes the outcome.)
                f.output = CollisionOutput { remnant_every: file.output.remnant_every, ..Default::default() };
                let mut p = f.params(cli.quiet, Path::new(".")).map_err(|e| match e {
                    CliError::Usage(m) => CliError::Usage(format!("{flag}, v = {v}, θ = {theta}: {m}")),
                    e => e,
                })?;
                // (A case writes its CSV line only; an interrupted case
                // runs again from its start when the sweep is run again.)
                (p.final_snapshot, p.checkpoint, p.history_files) = (None, None, None);
                p.interrupt = Some(interrupt.flag.clone());
                Ok(p)
            };
            let mut key = None;
            for i in 0..g.len() {
                let Some((v, theta)) = g.case(i) else { continue };
                if index.is_none_or(|o| o == i) {
                    key = Some(sweep::CaseKey::of(&params(v, theta)?));
                }
            }
            let Some(key) = key else { return Err(CliError::Usage("the grid has no case".into())) };
            let (nt, ni) = (file.collision_builder()?.target.particles, file.collision_builder()?.impactor.particles);
            check_memory(3, (nt + ni) as f64, true, &format!("{flag} ({nt} and {ni} particles)"))?;
            // The results file's folder before the first case (its header
            // is checked by `sweep::run`, also before the first case).
            if csv.is_dir() {
                return Err(CliError::Io(format!("--csv {}: is a folder, not a file", csv.display())));
            }
            let folder = csv.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            writable_dir(folder, "--csv", true)?;
            let start = std::time::Instant::now();
            let n = sweep::run(&csv, &g, &key, index, |v, th| -> Result<String, CliError> {
                let r = collision::run(&params(v, th)?)?;
                eprintln!(
                    "v = {v}, θ = {th}: M_lr/M_target {:.3}, {}, {:.0} s",
                    r.mass_fraction,
                    r.class.name(),
                    r.wall_s
                );
                Ok(sweep::line(v, th, &key, &r))
            })?;
            emit(&serde_json::json!({"case": "sweep", "resolution": {"particles_per_body": key.particles_per_body,
                    "cases": g.len()}, "bodies": {"target": key.target, "impactor": key.impactor, "scene": key.scene},
                    "measured": n, "reference": g.len(), "rel_err": null, "quantity": "cases run this sitting",
                    "wall_s": start.elapsed().as_secs_f64(), "steps": 0, "csv": csv.display().to_string()}))?;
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
            // (A collision's checkpoint carries its remnant's series after
            // the run description.)
            let described = collision::split_checkpoint_data(ck.user_data())
                .map_err(|e| {
                    CliError::Simulation(SpedError::Checkpoint {
                        path: checkpoint.display().to_string(),
                        message: format!("its collision's remnant time series: {e}"),
                    })
                })?
                .0;
            let user: serde_json::Value = serde_json::from_slice(described).map_err(|e| {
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
                        checkpoint_minutes: None,
                        interrupt: Some(interrupt.flag.clone()),
                        existing: if redirected { existing.policy() } else { Existing::Replace },
                        check_only: false,
                    };
                    let r = run_scene(&s, &opts, Some(&ck))?;
                    emit(&r.json("run"))?;
                    say_written(&r.output_dir, &run_files(&r.output_dir));
                }
                Some("collide") => {
                    let bad = |message: String| {
                        CliError::Simulation(SpedError::Checkpoint { path: checkpoint.display().to_string(), message })
                    };
                    let file = if user.get("scene").is_some() {
                        CollisionFile::parse(&text("scene"))
                            .map_err(|e| bad(format!("the collision scene stored in it is not valid: {e}")))?
                    } else {
                        // (Written before collision scene files: the seed's
                        // bodies, described by their flags.)
                        let stored = [
                            ("v", impact_speed(&num("v").to_string()).is_ok()),
                            ("theta", impact_angle(&num("theta").to_string()).is_ok()),
                            ("particles", num("particles") >= 50.0 && num("particles").fract() == 0.0),
                            ("settle", positive(&num("settle").to_string()).is_ok()),
                        ];
                        if let Some((key, _)) = stored.iter().find(|(_, ok)| !ok) {
                            return Err(bad(format!(
                                "its collision description has no valid `{key}` ({}): not written by `sped collide`",
                                user.get(*key).map_or("missing".to_string(), |v| v.to_string())
                            )));
                        }
                        let mut f = CollisionFile::seed_scene(num("v"), num("theta"), num("particles") as usize);
                        f.collision.settle = Some(num("settle"));
                        f.output.checkpoint_every = user.get("checkpoint_every").and_then(|v| v.as_u64());
                        f
                    };
                    let mut p = file.params(cli.quiet, &output)?;
                    let (dir, draw) = collide_preflight(&mut p, &output, existing.policy(), !redirected, &file)?;
                    p.interrupt = Some(interrupt.flag.clone());
                    collide(&p, &dir, (draw, "body"), Some(&ck), true)?;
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
    let interrupt = Interrupt::install().unwrap_or_else(|e| {
        eprintln!("sped: warning: no handler for Ctrl-C and SIGTERM ({e}): a signal ends the run without a checkpoint");
        Interrupt::none()
    });
    match main_inner(cli, &interrupt) {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(CliError::Simulation(SpedError::Interrupted { step, time, checkpoint })) => {
            let (signal, code) = interrupt.received();
            match checkpoint {
                Some(ck) => eprintln!(
                    "sped: {signal}: stopped at the end of step {step} (t = {time:e} s); its state is in {ck}, \
                     the histories up to it beside it. Continue with: sped resume {ck}"
                ),
                None => eprintln!(
                    "sped: {signal}: stopped at the end of step {step} (t = {time:e} s); the sweep's finished cases \
                     are in its CSV: run the same command again to go on with the rest"
                ),
            }
            ExitCode::from(code)
        }
        Err(e) => {
            eprintln!("sped: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
