//! Running a scene file: the types chosen at run time are dispatched once,
//! here, to a simulation compiled for them.

use crate::error::CliError;
use crate::family::{FamilyEos, FamilyRheology, RheologyFamily};
use crate::scene_file::{IntegratorName, KernelName, Scene};
use serde_json::json;
use sped::prelude::*;
use sped::rheology::CrackVolume;
use std::path::{Path, PathBuf};

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// No progress bar.
    pub quiet: bool,
    /// Output folder (overrides the scene's `output.dir`).
    pub output_dir: Option<PathBuf>,
    /// Steps between checkpoints (overrides the scene's).
    pub checkpoint_every_steps: Option<u64>,
    /// Minutes of wall time between checkpoints (overrides the scene's
    /// `checkpoint_every_seconds`; 0: only where the run stops).
    pub checkpoint_minutes: Option<f64>,
    /// Stop at the end of the step during which this flag is raised,
    /// writing the checkpoint: the run returns
    /// [`SpedError::Interrupted`] naming it.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// What to do when the output folder holds another run's output.
    pub existing: Existing,
    /// Check everything (scene, memory, outputs) and build the scene's
    /// first state, then stop before the first step (`sped run --check`).
    pub check_only: bool,
}

/// What to do when the output folder already holds another run's output
/// (snapshots, their index, a checkpoint): a run never overwrites one
/// silently.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Existing {
    /// Refuse before the first step (exit 3, naming the folder).
    #[default]
    Refuse,
    /// Remove the earlier run's files first (`--force`): no stale frame
    /// stays beside the new series. Other files in the folder are kept.
    Replace,
    /// Write into a fresh numbered folder beside it (`--output-new`:
    /// `DIR-2`, `DIR-3`, …).
    NewFolder,
}

/// The files of an earlier run in `dir`: what `sped run` writes there
/// (`snapshot_NNNNN.{vtu,csv,json,h5}`, `snapshot.pvd`, `snapshot.xmf`,
/// `checkpoint.sped`) and `sped collide` (`checkpoint.sped`, its pictures
/// are checked by name). Empty when the folder does not exist.
pub fn run_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            let frame = name.strip_prefix("snapshot_").and_then(|r| r.split_once('.')).is_some_and(|(n, ext)| {
                n.len() == 5 && n.bytes().all(|b| b.is_ascii_digit()) && ["vtu", "csv", "json", "h5"].contains(&ext)
            });
            frame || ["snapshot.pvd", "snapshot.xmf", "checkpoint.sped"].contains(&name)
        })
        .collect();
    out.sort();
    out
}

/// Where a run into `dir` writes, given `existing`: `dir` itself, or with
/// [`Existing::NewFolder`] and an earlier run there, the first of `DIR-2`,
/// `DIR-3`, … that holds none. With [`Existing::Refuse`] a folder with an
/// earlier run is an error (exit 3) naming it and its files. `taken` lists
/// the files of an earlier run in a folder ([`run_files`] for a scene run).
pub fn output_folder(
    dir: &Path,
    existing: Existing,
    flag: &str,
    taken: impl Fn(&Path) -> Vec<PathBuf>,
) -> Result<PathBuf, CliError> {
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::Io(format!("{flag} {}: is a file, not a folder", dir.display())));
    }
    let files = taken(dir);
    if files.is_empty() {
        return Ok(dir.to_path_buf());
    }
    match existing {
        Existing::Refuse => {
            let names: Vec<String> = files
                .iter()
                .take(3)
                .map(|p| p.file_name().unwrap_or_default().to_string_lossy().into_owned())
                .collect();
            let more = if files.len() > 3 { format!(" and {} more", files.len() - 3) } else { String::new() };
            Err(CliError::Io(format!(
                "{flag} {}: holds another run's output ({}{more}); nothing was changed. Use --force to replace \
                 it, --output-new for a fresh folder beside it, or another --output",
                dir.display(),
                names.join(", ")
            )))
        }
        Existing::Replace => Ok(dir.to_path_buf()),
        Existing::NewFolder => {
            let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into());
            (2..10_000)
                .map(|k| dir.with_file_name(format!("{name}-{k}")))
                .find(|d| !d.exists() || (d.is_dir() && taken(d).is_empty()))
                .ok_or_else(|| CliError::Io(format!("{flag} {}: no free numbered folder beside it", dir.display())))
        }
    }
}

/// Check that `dir` can be written: create it (and write, then remove, a
/// probe file) or, with `create` false (`--check`), probe the nearest folder
/// that exists above it. Exit 3 naming `flag` and the folder.
pub fn writable_dir(dir: &Path, flag: &str, create: bool) -> Result<(), CliError> {
    let fail = |e: std::io::Error| CliError::Io(format!("{flag} {}: {e}", dir.display()));
    let target = if create {
        std::fs::create_dir_all(dir).map_err(fail)?;
        dir.to_path_buf()
    } else {
        let mut d = dir.to_path_buf();
        while !d.exists() {
            match d.parent() {
                Some(p) if !p.as_os_str().is_empty() => d = p.to_path_buf(),
                _ => {
                    d = PathBuf::from(".");
                    break;
                }
            }
        }
        if !d.is_dir() {
            return Err(CliError::Io(format!("{flag} {}: {} is a file, not a folder", dir.display(), d.display())));
        }
        d
    };
    let probe = target.join(format!(".sped-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

/// Compare the memory `particles` particles need in a `dimension`-D scene
/// ([`sped::core::memory::estimated_bytes`]) with what the machine has: a
/// scene that cannot fit is refused before anything is allocated (exit 2),
/// the message naming `what` set the count (a spacing, `--particles`).
pub fn check_memory(dimension: u32, particles: f64, tree_gravity: bool, what: &str) -> Result<(), CliError> {
    use sped::core::memory::{available_bytes, estimated_bytes, human_bytes};
    let need = estimated_bytes(dimension, particles, tree_gravity);
    if particles > u32::MAX as f64 {
        return Err(CliError::Usage(format!(
            "{what}: ≈ {particles:.3e} particles, more than one run can index ({}); ≈ {} of memory",
            u32::MAX,
            human_bytes(need)
        )));
    }
    if let Some(have) = available_bytes()
        && need > have as f64
    {
        return Err(CliError::Usage(format!(
            "{what}: ≈ {particles:.3e} particles need ≈ {} of memory; this machine has {} available",
            human_bytes(need),
            human_bytes(have as f64)
        )));
    }
    Ok(())
}

/// Everything checked before a scene is built: the memory its particles
/// need (from the count its shapes give, before any is placed), and the
/// output folder (writable; another run's output refused, replaced or
/// sidestepped as `options.existing` says). Returns the folder the run
/// writes into, `None` when it writes nothing. Changes nothing on disk.
pub fn preflight(
    scene: &Scene,
    options: &RunOptions,
    checkpoint: Option<&Checkpoint>,
) -> Result<Option<PathBuf>, CliError> {
    let counts = scene.particle_counts();
    let total: f64 = match checkpoint {
        Some(ck) => ck.header.particles as f64,
        None => counts.iter().sum(),
    };
    let biggest = (0..counts.len()).max_by(|&a, &b| counts[a].total_cmp(&counts[b])).unwrap_or(0);
    let what = match checkpoint {
        Some(ck) => format!("checkpoint {}", ck.source()),
        None => format!("bodies[{biggest}].spacing = {}", scene.file.bodies[biggest].spacing),
    };
    check_memory(scene.file.dimension, total, scene.tree_gravity(), &what)?;
    let out = &scene.file.output;
    let dir = options.output_dir.clone().unwrap_or_else(|| PathBuf::from(&out.dir));
    let flag = if options.output_dir.is_some() { "--output" } else { "output.dir" };
    let writes = out.every.is_some()
        || options.checkpoint_every_steps.is_some()
        || out.checkpoint_every_steps.is_some()
        || out.checkpoint_every_seconds.is_some();
    if !writes {
        return Ok(None);
    }
    let dir = output_folder(&dir, options.existing, flag, run_files)?;
    writable_dir(&dir, flag, false)?;
    Ok(Some(dir))
}

/// Make the output folder of a run that has been built (so a scene that
/// fails to build leaves no folder behind): create it, probe it, and for
/// `--force` remove the earlier run's files. A resumed run that goes on in
/// its own folder passes [`Existing::Replace`] and removes nothing: its
/// series is continued.
fn prepare_output(dir: &Path, options: &RunOptions, resuming: bool) -> Result<(), CliError> {
    let flag = if options.output_dir.is_some() { "--output" } else { "output.dir" };
    writable_dir(dir, flag, true)?;
    if !resuming && options.existing == Existing::Replace {
        for f in run_files(dir) {
            std::fs::remove_file(&f).map_err(|e| CliError::Io(format!("{flag}: removing {}: {e}", f.display())))?;
        }
    }
    Ok(())
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Particles.
    pub particles: usize,
    /// Steps taken in all (including those before a resume).
    pub steps: u64,
    /// Simulated time at the end.
    pub time: f64,
    /// Wall seconds in all.
    pub wall_s: f64,
    /// Why it stopped.
    pub reason: &'static str,
    /// Relative change of the total energy over its scale.
    pub energy_error: f64,
    /// Change of the total momentum over Σ m|v|.
    pub momentum_error: f64,
    /// The output folder.
    pub output_dir: PathBuf,
    /// The checkpoint file, when checkpoints were written.
    pub checkpoint: Option<PathBuf>,
    /// [`Simulation::state_digest`] at the end: equal digests, identical
    /// runs (e.g. an interrupted and resumed run against a straight one).
    pub state_digest: u64,
    /// Bytes the run holds per particle (store, work arrays, neighbour
    /// records), see [`Simulation::bytes_per_particle`].
    pub bytes_per_particle: f64,
}

impl RunReport {
    /// The JSON summary line.
    pub fn json(&self, case: &str) -> serde_json::Value {
        json!({
            "case": case, "resolution": {"particles": self.particles}, "measured": self.energy_error,
            "reference": 0.0, "rel_err": self.energy_error, "quantity": "relative energy error",
            "wall_s": self.wall_s, "steps": self.steps, "time": self.time, "stop": self.reason,
            "momentum_error": self.momentum_error, "output": self.output_dir.display().to_string(),
            "checkpoint": self.checkpoint.as_ref().map(|p| p.display().to_string()),
            "state_digest": format!("{:016x}", self.state_digest),
        })
    }
}

/// What a checkpoint of `sped run` stores beside the state: the scene
/// file's text and the output folder, so `sped resume` needs nothing else.
///
/// The folder is stored absolute for the record; `sped resume` writes into
/// the folder the checkpoint is in (where the run wrote it), or `--output`.
pub fn run_user_data(scene: &Scene, output_dir: &Path) -> Vec<u8> {
    let dir = std::path::absolute(output_dir).unwrap_or_else(|_| output_dir.to_path_buf());
    json!({"command": "run", "scene": scene.text, "output_dir": dir.display().to_string()}).to_string().into_bytes()
}

/// Run `scene`, or continue it from `checkpoint`.
pub fn run_scene(scene: &Scene, options: &RunOptions, checkpoint: Option<&Checkpoint>) -> Result<RunReport, CliError> {
    // One simulation per dimension and kernel (static dispatch in the pair
    // loops); the integrator is chosen per step ([`AnyIntegrator`]).
    let integrator = match scene.file.integrator {
        IntegratorName::Leapfrog => AnyIntegrator::from(Leapfrog),
        IntegratorName::MidpointRk2 => AnyIntegrator::from(MidpointRk2),
    };
    macro_rules! dispatch {
        ($(($d:literal, $dim:ty, $k:ident, $kernel:ty)),* $(,)?) => {
            match (scene.file.dimension, scene.file.kernel) {
                $(($d, KernelName::$k) => family::<$dim, $kernel>(scene, options, checkpoint, integrator),)*
                (d, _) => Err(CliError::Usage(format!("dimension {d} is not supported"))),
            }
        };
    }
    dispatch!(
        (2, D2, CubicSpline, CubicSpline),
        (2, D2, WendlandC2, WendlandC2),
        (2, D2, WendlandC4, WendlandC4),
        (2, D2, Gaussian, Gaussian),
        (3, D3, CubicSpline, CubicSpline),
        (3, D3, WendlandC2, WendlandC2),
        (3, D3, WendlandC4, WendlandC4),
        (3, D3, Gaussian, Gaussian),
    )
}

/// The rheology type of the scene's family ([`RheologyFamily`]), chosen
/// once: each family is one instantiation of [`go`] per dimension and
/// kernel. A scene without fracture carries no per-particle state.
/// [`go`] is generic over the EOS as well, so that a family with another
/// EOS type is one more line here.
fn family<D: Dimension, K: Kernel>(
    scene: &Scene,
    options: &RunOptions,
    checkpoint: Option<&Checkpoint>,
    integrator: AnyIntegrator,
) -> Result<RunReport, CliError> {
    let i = integrator;
    match (scene.family, scene.porous) {
        (RheologyFamily::Fluid, _) => go::<D, K, AnyEos, Fluid>(scene, options, checkpoint, i),
        (RheologyFamily::Solid, false) => {
            go::<D, K, AnyEos, Solid<AnyYield, NoFracture>>(scene, options, checkpoint, i)
        }
        (RheologyFamily::Solid, true) => {
            go::<D, K, PAlpha<AnyEos>, Solid<AnyYield, NoFracture>>(scene, options, checkpoint, i)
        }
        (RheologyFamily::BenzAsphaug, false) => {
            go::<D, K, AnyEos, Solid<AnyYield, Option<BenzAsphaug>>>(scene, options, checkpoint, i)
        }
        (RheologyFamily::BenzAsphaug, true) => {
            go::<D, K, PAlpha<AnyEos>, Solid<AnyYield, Option<BenzAsphaug>>>(scene, options, checkpoint, i)
        }
        (RheologyFamily::CrackVolume, _) => {
            go::<D, K, AnyEos, Solid<AnyYield, Option<CrackVolume>>>(scene, options, checkpoint, i)
        }
    }
}

fn go<D: Dimension, K: Kernel, E: FamilyEos, R: FamilyRheology>(
    scene: &Scene,
    options: &RunOptions,
    checkpoint: Option<&Checkpoint>,
    integrator: AnyIntegrator,
) -> Result<RunReport, CliError> {
    let materials = scene.materials::<E, R>()?;
    let file = &scene.file;
    let out = &file.output;
    let writes_into = preflight(scene, options, checkpoint)?;
    let gravity = scene.gravity::<K>()?;
    let particles = if checkpoint.is_some() { Particles::new() } else { scene.particles::<D, E, R>(&materials)? };
    let builder = SimulationBuilder::new(D::default(), K::default(), materials, particles)
        .config(scene.config)
        .time_step(scene.control)
        .gravity(gravity)
        .integrator(integrator)
        .energy_guard(scene.energy_guard());
    let mut sim = match checkpoint {
        None => builder.build()?,
        Some(ck) => builder.resume(ck)?,
    };
    let dir = match writes_into {
        Some(d) => {
            if !options.check_only {
                prepare_output(&d, options, checkpoint.is_some())?;
            }
            d
        }
        None => options.output_dir.clone().unwrap_or_else(|| PathBuf::from(&out.dir)),
    };
    // Always a checkpoint: on its schedule (by default every ten minutes
    // of wall time), and where a signal stops the run.
    let steps = options.checkpoint_every_steps.or(out.checkpoint_every_steps);
    let minutes = options.checkpoint_minutes.or(out.checkpoint_every_seconds.map(|s| s / 60.0));
    let asked = steps.is_some() || minutes.is_some();
    let every =
        crate::collision_file::checkpoint_schedule(steps, minutes, "--checkpoint-every", "--checkpoint-minutes")?;
    let ck_path = dir.join("checkpoint.sped");
    let report = |sim: &Simulation<Models<D, K, E, R, AnyGravity, AnyIntegrator>>,
                  reason,
                  energy_error,
                  momentum_error| RunReport {
        particles: sim.particles().len(),
        steps: sim.step_count(),
        time: sim.time(),
        wall_s: sim.wall_seconds(),
        reason,
        energy_error,
        momentum_error,
        output_dir: dir.clone(),
        checkpoint: Some(ck_path.clone()),
        state_digest: sim.state_digest(),
        bytes_per_particle: sim.bytes_per_particle(),
    };
    if options.check_only {
        return Ok(report(&sim, "checked", 0.0, 0.0));
    }
    let end = file.run.end_time;
    if !options.quiet {
        sim.observe(Schedule::Steps(50), Progress::new("sped run", end));
    }
    if let Some(every) = out.every {
        let (formats, _hdf5) = scene.formats();
        let fields = match &out.fields {
            Some(f) => {
                let names: Vec<&str> = f.iter().map(String::as_str).collect();
                // (Checked when the scene was parsed.)
                Some(FieldSet::only::<R::State>(&names).map_err(|e| CliError::Usage(e.to_string()))?)
            }
            None => None,
        };
        #[cfg(feature = "hdf5")]
        if _hdf5 {
            let mut h5 = sped::core::Hdf5Snapshots::new(&dir, "snapshot");
            if checkpoint.is_some() {
                h5 = h5.continue_series(sim.time());
            }
            if let Some(set) = fields.clone() {
                h5 = h5.with_fields(set);
            }
            sim.observe(Schedule::Time(every), h5);
        }
        if formats.csv || formats.vtu {
            let mut snapshots = Snapshots::new(&dir, "snapshot", formats);
            if let Some(set) = fields {
                snapshots = snapshots.with_fields(set);
            }
            if checkpoint.is_some() {
                snapshots = snapshots.continue_series(sim.time());
            }
            sim.observe(Schedule::Time(every), snapshots);
        }
    }
    sim.checkpoint_every(&ck_path, every, run_user_data(scene, &dir));
    if let Some(flag) = &options.interrupt {
        sim.interrupt_on(flag.clone());
    }
    let c0 = sim.initial_conserved();
    // The scene's step budget covers the whole run, resumed or not.
    let budget = file.run.max_steps.map(|m| m.saturating_sub(sim.step_count()));
    let summary = sim.run(Some(end), budget, |_, _| false)?;
    let c1 = sim.conserved();
    let scale = c0.kinetic_energy + c0.internal_energy.abs() + c0.potential_energy.abs();
    let reason = match summary.reason {
        StopReason::EndTime => "end_time",
        StopReason::MaxSteps => "max_steps",
        StopReason::Interrupted => {
            return Err(CliError::Simulation(SpedError::Interrupted {
                step: sim.step_count(),
                time: sim.time(),
                checkpoint: Some(ck_path.display().to_string()),
            }));
        }
        _ => "condition",
    };
    let mut report = report(
        &sim,
        reason,
        (c1.total_energy() - c0.total_energy()).abs() / scale.max(f64::MIN_POSITIVE),
        // Σ m|v| at the start, or at the end for a body that starts at rest.
        (c1.momentum - c0.momentum).length() / c0.momentum_scale.max(c1.momentum_scale).max(f64::MIN_POSITIVE),
    );
    // The checkpoint of the default schedule was for a run that might not
    // finish: a finished one keeps only what was asked for (and a resumed
    // one the checkpoint it was resumed from).
    if !asked && checkpoint.is_none() {
        remove_unasked_checkpoint(&ck_path)?;
        report.checkpoint = None;
    }
    Ok(report)
}

/// Remove the checkpoint a finished run wrote on the default schedule
/// (nobody asked for it; its run is complete).
pub fn remove_unasked_checkpoint(path: &Path) -> Result<(), CliError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(CliError::Io(format!("removing the finished run's checkpoint {}: {e}", path.display()))),
    }
}
