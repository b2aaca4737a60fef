//! One collision run: two bodies from the scene, run until the largest
//! remnant settles or an end time after contact, then analysed.

use super::history::{ENERGY_CSV_HEADER, EnergyHistory, EnergyRecorder, EnergySample};
use super::remnant::{RemnantSample, measure_remnant};
use super::scene::{CollisionBuilder, Rock};
use crate::analysis::{Axes, ShapeClass};
use crate::core::terms::{Metered, MorrisMonaghan};
use crate::prelude::*;
use crate::summary::Headline;

/// Parameters of one collision run.
#[derive(Clone, Debug)]
pub struct CollisionParams {
    /// The scene.
    pub scene: CollisionBuilder,
    /// Time after contact to stop at (s), unless the settle rule stops the
    /// run earlier or a satellite still to land keeps it going (up to
    /// [`CollisionParams::landing_limit`]).
    pub settle_time: f64,
    /// Time after contact up to which a run goes on past `settle_time`
    /// while a satellite is still to land or has just landed (s; see
    /// [`SettleRule::stop`](super::SettleRule::stop)); `None`: twice
    /// `settle_time` ([`CollisionParams::landing_time`]). At or below
    /// `settle_time`, and without a settle rule, the run ends at
    /// `settle_time`.
    pub landing_limit: Option<f64>,
    /// Stop earlier when the remnant's outcome (mass, axes, spin, class)
    /// has stopped changing ([`SettleRule`](super::SettleRule), read on the
    /// samples of [`CollisionParams::remnant_every`]); `None` runs to the
    /// end time.
    pub settle: Option<super::SettleRule>,
    /// Friends-of-friends linking length over the mean smoothing length.
    pub linking: f64,
    /// Show a progress bar.
    pub progress: bool,
    /// Write checkpoints to this path on this schedule, with this user
    /// data (what `sped resume` needs to rebuild the scene).
    pub checkpoint: Option<(std::path::PathBuf, CheckpointEvery, Vec<u8>)>,
    /// Kernel-gradient correction (default: Bonet & Lok's consistent form,
    /// under which a spinning remnant keeps its angular momentum).
    pub kernel_correction: KernelCorrection,
    /// Time integrator.
    pub integrator: CollisionIntegrator,
    /// Record the energies every this many steps (and at the start and end).
    pub energy_every: u64,
    /// When the gravity field is recomputed.
    pub gravity_update: UpdatePolicy,
    /// Barnes–Hut opening angle.
    pub opening_angle: f64,
    /// Lowest density of the continuity equation (kg/m³; see
    /// [`SphConfig::density_floor`]): OpenSPH's default 10 kg/m³, 1/270 of
    /// basalt's, reached only by sparse debris.
    pub density_floor: f64,
    /// Courant factor of the time step.
    pub courant: f64,
    /// Largest relative change of density or deviatoric stress per step
    /// ([`TimeStepControl::relative_change`]).
    pub relative_change: f64,
    /// The wave speed the Courant limit reads (the longitudinal `c_L`, or
    /// the seed code's bulk sound speed `c`).
    pub signal_speed: SignalSpeed,
    /// Write the final state of all particles to this CSV snapshot (written
    /// before the analysis, so a failing analysis does not lose the run).
    pub final_snapshot: Option<std::path::PathBuf>,
    /// Measure the largest remnant every this many steps (and at the end)
    /// for [`CollisionResult::remnant_history`], whose samples the settle
    /// rule reads (it needs four in a free-fall time: 500 steps is about a
    /// twelfth of one at 1000 particles per body, a sixth at 125).
    pub remnant_every: u64,
    /// Particle snapshots during the run.
    pub snapshots: Option<CollisionSnapshots>,
    /// The artificial viscosity: Monaghan's ([`COLLISION_VISCOSITY`] by
    /// default) with its coefficients at `α = 1`, scaled by each pair's
    /// mean `α` of Morris & Monaghan's switch (constant at 1 by default:
    /// [`MorrisMonaghan::constant`]); its heating metered for the energy
    /// budget ([`EnergySample::viscous`]).
    pub viscosity: MorrisMonaghan<ArtificialViscosity>,
    /// Append the remnant's time series and the energy history to these
    /// files as the run goes (see [`HistoryFiles`](super::HistoryFiles)).
    pub history_files: Option<super::HistoryFiles>,
    /// Stop at the end of the step during which this flag is raised (a
    /// signal handler's), writing the checkpoint of
    /// [`CollisionParams::checkpoint`]: the run returns
    /// [`SpedError::Interrupted`] naming it.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// Particle snapshots of a collision while it runs: `snapshot_NNNNN.*` in
/// a folder, with the `.pvd` index ParaView opens as one animation (VTU)
/// and, with the cargo feature `hdf5`, `snapshot.h5` with its `.xmf`.
#[derive(Clone, Debug)]
pub struct CollisionSnapshots {
    /// The folder.
    pub dir: std::path::PathBuf,
    /// When.
    pub every: Schedule,
    /// CSV and VTU.
    pub formats: Formats,
    /// HDF5 (needs the cargo feature `hdf5`; an error without it).
    pub hdf5: bool,
}

/// The time integrator of a collision run.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum CollisionIntegrator {
    /// Kick–drift–kick leapfrog (one evaluation per step).
    #[default]
    Leapfrog,
    /// Midpoint Runge–Kutta (two evaluations per step).
    MidpointRk2,
}

impl CollisionParams {
    /// Equal basalt bodies of `particles` each ([`CollisionParams::for_scene`]
    /// of the seed's scene).
    pub fn new(particles: usize, speed: f64, angle_deg: f64) -> Self {
        Self::for_scene(CollisionBuilder::equal_basalt(particles, speed, angle_deg))
    }

    /// Time after contact at which the run ends at the latest (s): the
    /// landing limit (by default twice `settle_time`) with a settle rule,
    /// else `settle_time`.
    pub fn landing_time(&self) -> f64 {
        match self.settle {
            Some(_) => self.landing_limit.unwrap_or(2.0 * self.settle_time).max(self.settle_time),
            None => self.settle_time,
        }
    }

    /// The run of `scene`: until the remnant's outcome has settled
    /// ([`SettleRule::with_free_fall_time`](super::SettleRule::with_free_fall_time)),
    /// or to 8 free-fall times after contact
    /// ([`CollisionBuilder::free_fall_time`], 2356 s for basalt), or past
    /// that while a satellite is still to land, up to 16 (200 m/s at 15°,
    /// 2 × 1000 particles: a satellite of 0.4 of a body lands at 11.2).
    pub fn for_scene(scene: CollisionBuilder) -> Self {
        let t_ff = scene.free_fall_time();
        Self {
            scene,
            settle_time: 8.0 * t_ff,
            landing_limit: None,
            settle: Some(super::SettleRule::with_free_fall_time(t_ff)),
            linking: 1.5,
            progress: true,
            checkpoint: None,
            kernel_correction: KernelCorrection::Consistent,
            integrator: CollisionIntegrator::Leapfrog,
            energy_every: 100,
            gravity_update: COLLISION_GRAVITY_UPDATE,
            opening_angle: 0.4,
            density_floor: 10.0,
            courant: COLLISION_COURANT,
            relative_change: TimeStepControl::default().relative_change,
            signal_speed: SignalSpeed::Longitudinal,
            final_snapshot: None,
            remnant_every: 500,
            snapshots: None,
            viscosity: MorrisMonaghan::constant(COLLISION_VISCOSITY),
            history_files: None,
            interrupt: None,
        }
    }
}

/// The outcome.
#[derive(Clone, Debug)]
pub struct CollisionResult {
    /// Particles in all.
    pub particles: usize,
    /// Largest remnant mass (with its bound clumps) over the target mass.
    pub mass_fraction: f64,
    /// Mass of the connected body alone over the target mass.
    pub body_fraction: f64,
    /// Mass of the second-largest remnant over the target mass.
    pub second_fraction: f64,
    /// The outcome regime (accretion, hit-and-run, erosion, disruption).
    pub outcome: crate::analysis::Outcome,
    /// Spin period of the largest remnant's rigid rotation `ω = I⁻¹ L` (s;
    /// infinite for a remnant at rest).
    pub spin_period: f64,
    /// Its unit spin axis.
    pub spin_axis: DVec3,
    /// Caliper axes of the largest remnant.
    pub calipers: Axes,
    /// Inertia-ellipsoid axes.
    pub inertia: Axes,
    /// Shape class.
    pub class: ShapeClass,
    /// Time at the end (s) and the time of contact.
    pub end_time: f64,
    /// Time of contact (s).
    pub contact_time: f64,
    /// Why the run stopped ([`Stop::Settled`](super::Stop::Settled): the
    /// settle rule held).
    pub stop: super::Stop,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Relative change of total momentum (over Σ m|v| at the start).
    pub momentum_error: f64,
    /// Relative change of total angular momentum (over its scale).
    pub angular_momentum_error: f64,
    /// `|L(end) − L(0)| / |L(0)|`, against the initial (orbital) angular
    /// momentum itself.
    pub orbital_angular_momentum_error: f64,
    /// The gravity tree's share of it: `|∫ Σ m x × g dt| / |L(0)|`.
    pub tree_angular_momentum_error: f64,
    /// The rest (SPH forces and time integration): `|ΔL − ∫ Σ m x × g dt| / |L(0)|`.
    pub sph_angular_momentum_error: f64,
    /// Energies over the run (a resumed run's with the samples before its
    /// checkpoint read back from its energy file, when
    /// [`CollisionParams::history_files`] names one).
    pub energy: Vec<EnergySample>,
    /// `max |E(t) − E(0)| / |E(0)|` over the recorded samples.
    pub energy_error: f64,
    /// The smallest step after contact over the smallest step before it
    /// (the intact bodies'): how far fragmentation drove the step down
    /// (NaN when this sitting took no step before contact: a run resumed
    /// after it).
    pub step_ratio: f64,
    /// The step this sitting started from: 0, or the checkpoint's step for
    /// a resumed run, whose step ratio, criteria counts and energy history
    /// cover the resumed part only.
    pub first_step: u64,
    /// Steps after contact limited by each criterion.
    pub criteria_after_contact: std::collections::BTreeMap<String, u64>,
    /// Mass change.
    pub mass_error: f64,
    /// Seconds per stage of the right-hand side.
    pub stage_times: crate::core::StageTimes,
    /// Gravity evaluations that walked the tree, and those that reused
    /// (extrapolated) the last field, over the whole run (a checkpoint
    /// carries the counts, so a resumed run's include the sittings before).
    pub gravity_evaluations: (u64, u64),
    /// Neighbour-list rebuilds over the whole run (a resumed run's count
    /// includes the sittings before, and the rebuild at the resume).
    pub neighbour_rebuilds: u64,
    /// Seconds in the remnant analysis (settle checks and the final one).
    pub analysis_s: f64,
    /// Of those, the final analysis after the run (outside `wall_s`).
    pub final_analysis_s: f64,
    /// The largest remnant over the run, every
    /// [`CollisionParams::remnant_every`] steps and at the end (a resumed
    /// run's with the samples its checkpoint carries).
    pub remnant_history: Vec<RemnantSample>,
    /// Positions of the remnant's particles relative to its centre of mass.
    pub remnant_positions: Vec<DVec3>,
    /// Their damage.
    pub remnant_damage: Vec<f64>,
    /// The body each came from (the material: 0 target, 1 impactor).
    pub remnant_origin: Vec<u32>,
    /// What went wrong without stopping the run (a history file that could
    /// not be appended to).
    pub warnings: Vec<String>,
}

/// The collision's terms beside the stress divergence: Monaghan's
/// viscosity alone, compiled in (no artificial stress or XSPH record in the
/// neighbour records), with Morris & Monaghan's per-particle `α` (constant
/// unless [`CollisionParams::viscosity`] lets it move), its heating metered
/// for the energy budget.
pub type CollisionTerms = Metered<MorrisMonaghan<ArtificialViscosity>>;

/// The collision's Courant factor: half the measured stability limit of
/// leapfrog on the intact rock's longitudinal wave (`dt ≈ 0.27 h/c_L`
/// against ≈ 0.5), the largest at which the three cases of the collision's
/// work–precision study keep their outcome to the digits that matter
/// (docs/verification.md, "Work–precision of the collision").
pub const COLLISION_COURANT: f64 = 0.5;

/// When the collision's gravity is recomputed: once a particle has moved
/// 0.2 h since the last full field (at most 20 evaluations apart), the
/// reused field extrapolated in time (the same study: the outcome as with
/// 0.05 h, 1.2–1.4× faster).
pub const COLLISION_GRAVITY_UPDATE: UpdatePolicy =
    UpdatePolicy::Displacement { fraction: 0.2, max_reuse: GRAVITY_MAX_REUSE };

/// Steps between the collision's renumberings of its particles along the
/// Z-order curve (`SphConfig::reorder_every`): the bodies mix and scatter,
/// and a renumbered store keeps each particle's neighbours near it in
/// memory (docs/performance.md). A renumbering costs about one
/// step's copies; at one per 1 000 steps, nothing measurable.
pub const COLLISION_REORDER_EVERY: u64 = 1000;

/// The longest run of reused gravity fields in a collision.
const GRAVITY_MAX_REUSE: u32 = 20;

impl CollisionParams {
    /// Reuse the gravity field until a particle has moved `fraction`
    /// smoothing lengths (at most 20 evaluations in a row, as
    /// [`COLLISION_GRAVITY_UPDATE`]); 0 recomputes it at every evaluation.
    pub fn set_gravity_reuse(&mut self, fraction: f64) {
        self.gravity_update = if fraction > 0.0 {
            UpdatePolicy::Displacement { fraction, max_reuse: GRAVITY_MAX_REUSE }
        } else {
            UpdatePolicy::Always
        };
    }

    /// The displacement (smoothing lengths) after which gravity is
    /// recomputed; 0 where it is recomputed at every evaluation.
    pub fn gravity_reuse(&self) -> f64 {
        match self.gravity_update {
            UpdatePolicy::Displacement { fraction, .. } => fraction,
            UpdatePolicy::Always => 0.0,
        }
    }
}

/// The collision's viscosity: α = 1, β = 2, ε = 0.01.
pub const COLLISION_VISCOSITY: ArtificialViscosity = ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 };

/// The builder of the collision scene ([`setup`]).
pub type CollisionSetup =
    SimulationBuilder<D3, CubicSpline, Tillotson, Rock, BarnesHut, Leapfrog, CellList, CollisionTerms>;

/// The models of the collision scene, with its integrator `I`.
pub type CollisionModels<I = Leapfrog> =
    Models<D3, CubicSpline, Tillotson, Rock, BarnesHut, I, CellList, CollisionTerms>;

/// The simulation type of the collision scene.
pub type CollisionSimulation = Simulation<CollisionModels>;

/// The collision scene's SPH options: artificial viscosity α = 1, β = 2,
/// no artificial stress, the run's kernel-gradient correction and density
/// floor (as standard terms; [`setup`] compiles the viscosity in instead).
pub fn sph_config(p: &CollisionParams) -> SphConfig {
    SphConfig {
        viscosity: Some(p.viscosity.viscosity),
        artificial_stress: None,
        kernel_correction: p.kernel_correction,
        density_floor: p.density_floor,
        signal_speed: p.signal_speed,
        reorder_every: COLLISION_REORDER_EVERY,
        ..Default::default()
    }
}

/// The collision scene's builder for `particles` (the scene's own, or
/// `Particles::new()` to resume from a checkpoint): the seed's rock in
/// both bodies, artificial viscosity α = 1, β = 2, Barnes–Hut gravity
/// (θ = 0.4, quadrupoles, reused while particles move < 0.2 h, the reused
/// field extrapolated in time).
pub fn setup(p: &CollisionParams, particles: Particles<DamageState>) -> Result<CollisionSetup, SpedError> {
    let (target_eos, target_rock) = p.scene.target.models()?;
    let (impactor_eos, impactor_rock) = p.scene.impactor.models()?;
    let materials: Vec<Material<Tillotson, Rock>> =
        vec![Material::new("target", target_eos, target_rock), Material::new("impactor", impactor_eos, impactor_rock)];
    let config = sph_config(p);
    let gravity = BarnesHut::new::<CubicSpline>(p.opening_angle)?
        .with_constant(p.scene.gravitational_constant)?
        .with_update(p.gravity_update)?;
    let mut control = TimeStepControl::default();
    control.courant = p.courant;
    control.relative_change = p.relative_change;
    Ok(SimulationBuilder::new(D3, CubicSpline, materials, particles)
        .config(config)
        .terms(Metered(p.viscosity))
        .gravity(gravity)
        .time_step(control))
}

/// Run one collision.
pub fn run(p: &CollisionParams) -> Result<CollisionResult, SpedError> {
    run_from(p, None)
}

/// Run one collision, or continue one from `checkpoint` (written by a run
/// with the same parameters, see [`CollisionParams::checkpoint`]).
pub fn run_from(p: &CollisionParams, checkpoint: Option<&Checkpoint>) -> Result<CollisionResult, SpedError> {
    // The whole run on a pool thread (see `Simulation::step`): the observers
    // and the settle test between steps then hand nothing to the pool either.
    rayon::scope(|_| run_on_worker(p, checkpoint))
}

/// [`run_from`]'s body.
fn run_on_worker(p: &CollisionParams, checkpoint: Option<&Checkpoint>) -> Result<CollisionResult, SpedError> {
    let (particles, placement) = p.scene.particles()?;
    let n = particles.len();
    let target_mass: f64 = (0..n).filter(|&i| particles.material[i] == 0).map(|i| particles.mass[i]).sum();
    let contact = placement.time_to_contact;
    let resume_parts = if checkpoint.is_some() { Particles::new() } else { particles };
    let builder = setup(p, resume_parts)?;
    match p.integrator {
        CollisionIntegrator::Leapfrog => {
            let sim = match checkpoint {
                None => builder.build()?,
                Some(ck) => builder.resume(ck)?,
            };
            drive(p, sim, n, target_mass, contact, checkpoint)
        }
        CollisionIntegrator::MidpointRk2 => {
            let builder = builder.integrator(MidpointRk2);
            let sim = match checkpoint {
                None => builder.build()?,
                Some(ck) => builder.resume(ck)?,
            };
            drive(p, sim, n, target_mass, contact, checkpoint)
        }
    }
}

fn drive<I: Integrator>(
    p: &CollisionParams,
    mut sim: Simulation<CollisionModels<I>>,
    n: usize,
    target_mass: f64,
    contact: f64,
    checkpoint: Option<&Checkpoint>,
) -> Result<CollisionResult, SpedError> {
    let g = p.scene.gravitational_constant;
    // The remnant's series so far (a resumed run's, from its checkpoint).
    let mut history: Vec<RemnantSample> = match checkpoint {
        Some(ck) => super::settle::split_checkpoint_data(ck.user_data())
            .map_err(|e| SpedError::Configuration(format!("the checkpoint's remnant time series: {e}")))?
            .1
            .into_iter()
            .filter(|s| s.time <= sim.time())
            .collect(),
        None => Vec::new(),
    };
    let c0 = sim.initial_conserved();
    let end = contact + p.settle_time;
    // Past the end time only while a satellite is still to land, which
    // only the settle rule watches.
    let limit = contact + p.landing_time();
    if p.progress {
        let progress = Progress::new("collision", end);
        // (Past the end time only while a satellite is to land: say so.)
        let progress = if p.settle.is_some() { progress.past_end(limit, "a satellite to land") } else { progress };
        sim.observe(Schedule::Steps(100), progress);
    }
    // The histories' files, started again from the checkpoint when resumed.
    let mut earlier_energy = Vec::new();
    let (mut remnant_log, energy_log) = match &p.history_files {
        Some(files) => {
            if checkpoint.is_some() {
                earlier_energy = super::history::energy_before(&files.energy, sim.time());
            }
            let e0 = earlier_energy.first().map_or(f64::NAN, EnergySample::total);
            let mut energy_text = String::from(ENERGY_CSV_HEADER);
            earlier_energy.iter().for_each(|s| energy_text.push_str(&s.csv_line(e0)));
            (
                Some(super::history::CsvLog::create(&files.remnant, &super::remnant_csv(&history))?),
                Some(super::history::CsvLog::create(&files.energy, &energy_text)?),
            )
        }
        None => (None, None),
    };
    let energy = std::sync::Arc::new(std::sync::Mutex::new(EnergyHistory { samples: earlier_energy, log: energy_log }));
    let every_energy = p.energy_every.max(1);
    sim.observe(Schedule::Steps(every_energy), EnergyRecorder { history: energy.clone(), every: every_energy });
    if let Some(flag) = &p.interrupt {
        sim.interrupt_on(flag.clone());
    }
    if let Some((path, every, user)) = &p.checkpoint {
        sim.checkpoint_every(path.clone(), *every, super::settle::checkpoint_data(user, &history));
    }
    let user_data = sim.checkpoint_user_data();
    if let Some(o) = &p.snapshots {
        let resumed = sim.step_count() > 0;
        if o.formats.csv || o.formats.vtu {
            let mut snapshots = crate::core::Snapshots::new(&o.dir, "snapshot", o.formats);
            if resumed {
                snapshots = snapshots.continue_series(sim.time());
            }
            sim.observe(o.every, snapshots);
        }
        if o.hdf5 {
            #[cfg(feature = "hdf5")]
            {
                let mut h5 = crate::core::Hdf5Snapshots::new(&o.dir, "snapshot");
                if resumed {
                    h5 = h5.continue_series(sim.time());
                }
                sim.observe(o.every, h5);
            }
            #[cfg(not(feature = "hdf5"))]
            return Err(SpedError::Configuration(
                "HDF5 snapshots need sped built with the cargo feature `hdf5`".into(),
            ));
        }
    }
    // Why the run stops at the last sample (`None`: it goes on). A run
    // that had stopped when it was checkpointed goes no further.
    let decide = |history: &[RemnantSample]| p.settle.and_then(|rule| rule.stop(history, contact, end, limit));
    let mut stop = decide(&history);
    let first_step = sim.step_count();
    let mut analysis_s = 0.0;
    let linking = p.linking;
    let dx = p.scene.spacing();
    let every = p.remnant_every.max(1);
    let (mut dt_before, mut dt_after) = (f64::INFINITY, f64::INFINITY);
    let mut criteria = std::collections::BTreeMap::new();
    let steps = if stop.is_some() { Some(0) } else { None };
    // The first step at or past the end time is sampled, where the run
    // stops unless a satellite keeps it going.
    let mut past_end = sim.time() >= end;
    let outcome = sim.run(Some(limit), steps, |info, ps| {
        if info.time < contact {
            dt_before = dt_before.min(info.dt);
        } else if info.time < limit {
            // (The last step is cut to land on the limit.)
            dt_after = dt_after.min(info.dt);
            *criteria.entry(info.criterion.to_string()).or_insert(0u64) += 1;
        }
        // (And the last step, on the limit, where the stop is decided.)
        let at_end = !past_end && info.time >= end;
        past_end |= at_end;
        if info.step % every == 0 || at_end || info.time >= limit {
            let t = std::time::Instant::now();
            let (sample, _) = measure_remnant(ps, info.time, linking, g, target_mass, dx);
            analysis_s += t.elapsed().as_secs_f64();
            if let Some(log) = &mut remnant_log {
                log.append(&super::remnant_csv_line(&sample));
            }
            history.push(sample);
            // (This step's checkpoint, written after this, then carries it.)
            if let (Some(data), Some((_, _, user))) = (&user_data, &p.checkpoint) {
                data.set(super::settle::checkpoint_data(user, &history));
            }
            stop = decide(&history);
            return stop.is_some();
        }
        false
    });
    // (A run without a settle rule: the rule decides at every sample,
    // the last step on the limit included.)
    let stop = stop.unwrap_or(super::Stop::EndTime);
    let summary = match outcome {
        Ok(summary) => summary,
        Err(e) => {
            // Keep the state the run stopped in (the particle the error
            // names, by its id, is the row of that id) before reporting it.
            if let Some(path) = &p.final_snapshot {
                let _ = write_final(path, sim.particles(), sim.time());
            }
            return Err(e);
        }
    };
    if summary.reason == StopReason::Interrupted {
        // (The run's end wrote its checkpoint; the histories are on disk
        // up to this step.)
        return Err(SpedError::Interrupted {
            step: sim.step_count(),
            time: sim.time(),
            checkpoint: p.checkpoint.as_ref().map(|(path, _, _)| path.display().to_string()),
        });
    }
    let mut warnings: Vec<String> =
        remnant_log.as_ref().and_then(|l| l.error()).map(String::from).into_iter().collect();
    let c1 = sim.conserved();
    let l0 = c0.angular_momentum.length();
    let (energy, energy_log) = {
        let mut h =
            energy.lock().map_err(|e| SpedError::Observer { name: "energy history".into(), message: e.to_string() })?;
        (std::mem::take(&mut h.samples), h.log.take())
    };
    warnings.extend(energy_log.as_ref().and_then(|l| l.error()).map(String::from));
    let e0 = c0.total_energy();
    let energy_error = energy.iter().map(|s| (s.total() - e0).abs() / e0.abs()).fold(0.0, f64::max);
    let ps = sim.particles();
    if let Some(path) = &p.final_snapshot {
        write_final(path, ps, sim.time()).map_err(|e| SpedError::Io { path: path.display().to_string(), source: e })?;
    }
    let t_analysis = std::time::Instant::now();
    let (last, body) = measure_remnant(ps, sim.time(), p.linking, g, target_mass, dx);
    let final_analysis_s = t_analysis.elapsed().as_secs_f64();
    analysis_s += final_analysis_s;
    Ok(CollisionResult {
        particles: n,
        mass_fraction: last.mass_fraction,
        body_fraction: last.body_fraction,
        second_fraction: last.second_fraction,
        outcome: last.outcome,
        spin_period: last.spin_period,
        spin_axis: last.spin_axis,
        calipers: last.calipers,
        inertia: last.inertia,
        class: last.class,
        end_time: sim.time(),
        contact_time: contact,
        stop,
        steps: sim.step_count(),
        wall_s: sim.wall_seconds(),
        momentum_error: (c1.momentum - c0.momentum).length() / c0.momentum_scale,
        angular_momentum_error: (c1.angular_momentum - c0.angular_momentum).length() / c0.angular_momentum_scale,
        orbital_angular_momentum_error: (c1.angular_momentum - c0.angular_momentum).length() / l0,
        tree_angular_momentum_error: sim.gravity_angular_impulse().length() / l0,
        sph_angular_momentum_error: (c1.angular_momentum - c0.angular_momentum - sim.gravity_angular_impulse())
            .length()
            / l0,
        energy,
        energy_error,
        step_ratio: if dt_before.is_finite() { dt_after / dt_before } else { f64::NAN },
        first_step,
        criteria_after_contact: criteria,
        mass_error: (c1.mass - c0.mass).abs() / c0.mass,
        stage_times: sim.stage_times(),
        gravity_evaluations: {
            let g = sim.gravity().stats();
            (g.full, g.reused)
        },
        neighbour_rebuilds: sim.neighbour_rebuilds(),
        analysis_s,
        final_analysis_s,
        remnant_damage: body.members.iter().map(|&i| ps.rheology_state[i].damage()).collect(),
        remnant_origin: body.members.iter().map(|&i| ps.material[i]).collect(),
        remnant_positions: body.positions,
        warnings,
        remnant_history: {
            // The series ends with the result (a sample the settle rule
            // took at the last step gives way to it: the particles may have
            // been reordered since, which moves sums in the last digit).
            if history.last().is_some_and(|s| s.time >= last.time) {
                history.pop();
            }
            history.push(last);
            history
        },
    })
}

impl CollisionResult {
    /// One human-readable paragraph: mass, axes, class, stop, cost.
    pub fn describe(&self, v: f64, theta: f64) -> String {
        let r = self;
        let st = r.stage_times;
        // The run's wall time and the analysis after it: shares of all.
        let total = r.wall_s + r.final_analysis_s;
        let per = r.wall_s / (r.steps.max(1) as f64 * r.particles as f64) * 1e6;
        let threads = rayon::current_num_threads();
        format!(
            "v = {v} m/s, θ = {theta}°: M_lr/M_target {:.3} (connected body {:.3}), calipers a {:.1} b {:.1} c {:.1} km \
             (b/a {:.2}, c/a {:.2}), inertia b/a {:.2} c/a {:.2}, spin period {:.2} h, class {}, {} at t = {:.0} s, {} steps, \
             {:.0} s\n\
             {per:.2} µs per particle-step of wall time on {threads} threads ({:.2} per thread); shares of the run: \
             neighbours {:.0} %, pass 1 {:.0} %, pass 2 {:.0} %, gravity {:.0} %, checks {:.0} %, analysis {:.1} %\n\
             energy max |E − E0|/|E0| {:.2e}; |ΔL|/|L0| {:.2e} (tree's share {:.2e}, the rest {:.2e}); smallest step after contact {}",
            r.mass_fraction,
            r.body_fraction,
            r.calipers.a / 1e3,
            r.calipers.b / 1e3,
            r.calipers.c / 1e3,
            r.calipers.b_over_a(),
            r.calipers.c_over_a(),
            r.inertia.b_over_a(),
            r.inertia.c_over_a(),
            r.spin_period / 3600.0,
            r.class.name(),
            r.stop.name(),
            r.end_time,
            r.steps,
            r.wall_s,
            per * threads as f64,
            100.0 * st.neighbours / total,
            100.0 * st.pass1 / total,
            100.0 * st.pass2 / total,
            100.0 * st.gravity / total,
            100.0 * st.checks / total,
            100.0 * r.analysis_s / total,
            r.energy_error,
            r.orbital_angular_momentum_error,
            r.tree_angular_momentum_error,
            r.sph_angular_momentum_error,
            if r.step_ratio.is_finite() {
                format!("{:.2} of the intact bodies'", r.step_ratio)
            } else {
                "against the intact bodies': not seen (this sitting took no step before contact)".to_string()
            }
        )
    }

    /// The JSON summary line's content.
    pub fn headline(&self, v: f64, theta: f64, per_body: usize) -> Headline {
        let r = self;
        let st = r.stage_times;
        // The run's wall time and the analysis after it: shares of all.
        let total = r.wall_s + r.final_analysis_s;
        let threads = rayon::current_num_threads();
        let per = r.wall_s / (r.steps.max(1) as f64 * r.particles as f64) * 1e6;
        let mut h = Headline {
            case: "planetesimal_collision".into(),
            resolution: serde_json::json!({"particles": r.particles, "per_body": per_body}),
            measured: r.mass_fraction,
            reference: f64::NAN,
            wall_s: r.wall_s,
            steps: r.steps,
            ..Default::default()
        };
        let e = &mut h.extra;
        e.insert("quantity".into(), "M_lr / M_target".into());
        e.insert("v".into(), v.into());
        e.insert("theta".into(), theta.into());
        e.insert("body_fraction".into(), r.body_fraction.into());
        e.insert(
            "spin_period_h".into(),
            if r.spin_period.is_finite() { (r.spin_period / 3600.0).into() } else { serde_json::Value::Null },
        );
        e.insert("a_caliper_m".into(), r.calipers.a.into());
        e.insert("b_caliper_m".into(), r.calipers.b.into());
        e.insert("c_caliper_m".into(), r.calipers.c.into());
        e.insert("a_inertia_m".into(), r.inertia.a.into());
        e.insert("b_inertia_m".into(), r.inertia.b.into());
        e.insert("c_inertia_m".into(), r.inertia.c.into());
        e.insert("class".into(), r.class.name().into());
        e.insert(
            "short_axis_offset".into(),
            r.remnant_history.last().map_or(serde_json::Value::Null, |s| s.short_axis_offset.into()),
        );
        e.insert("outcome".into(), r.outcome.name().into());
        e.insert("second_fraction".into(), r.second_fraction.into());
        e.insert("satellite_fraction".into(), r.remnant_history.last().map_or(0.0, |s| s.satellite_fraction).into());
        e.insert("end_time_s".into(), r.end_time.into());
        e.insert("stop".into(), r.stop.name().into());
        // Time after contact at which the outcome had settled (null: the
        // run stopped for another reason, `stop`).
        e.insert(
            "settle_time_s".into(),
            if r.stop == super::Stop::Settled { (r.end_time - r.contact_time).into() } else { serde_json::Value::Null },
        );
        e.insert("contact_time_s".into(), r.contact_time.into());
        e.insert("momentum_error".into(), r.momentum_error.into());
        e.insert("us_per_particle_step_per_thread".into(), (per * threads as f64).into());
        e.insert(
            "time_shares".into(),
            serde_json::json!({"neighbours": st.neighbours / total, "pass1": st.pass1 / total, "pass2": st.pass2 / total,
                "gravity": st.gravity / total, "checks": st.checks / total, "analysis": r.analysis_s / total}),
        );
        e.insert("angular_momentum_error".into(), r.angular_momentum_error.into());
        e.insert("orbital_angular_momentum_error".into(), r.orbital_angular_momentum_error.into());
        e.insert("tree_angular_momentum_error".into(), r.tree_angular_momentum_error.into());
        e.insert("sph_angular_momentum_error".into(), r.sph_angular_momentum_error.into());
        e.insert("energy_error".into(), r.energy_error.into());
        e.insert("step_ratio".into(), r.step_ratio.into());
        e.insert(
            "resumed_at_step".into(),
            if r.first_step > 0 { r.first_step.into() } else { serde_json::Value::Null },
        );
        e.insert("criteria_after_contact".into(), serde_json::json!(r.criteria_after_contact));
        e.insert(
            "gravity_evaluations".into(),
            serde_json::json!({"full": r.gravity_evaluations.0, "reused": r.gravity_evaluations.1}),
        );
        e.insert("neighbour_rebuilds".into(), r.neighbour_rebuilds.into());
        // Where the energy went, start to end: the internal energy's change
        // split into the artificial viscosity's heat, the deviatoric
        // stress's work and the pressure's (the rest).
        if let (Some(a), Some(b)) = (r.energy.first(), r.energy.last()) {
            let internal = b.internal - a.internal;
            e.insert(
                "energy_budget_J".into(),
                serde_json::json!({"kinetic_start": a.kinetic, "kinetic_end": b.kinetic,
                    "potential_change": b.potential - a.potential, "internal_change": internal,
                    "viscous": b.viscous - a.viscous, "deviatoric": b.deviatoric - a.deviatoric,
                    "pressure": internal - (b.viscous - a.viscous) - (b.deviatoric - a.deviatoric)}),
            );
        }
        h
    }

    /// The energy history as CSV (a header line, then one line per sample):
    /// time, kinetic, internal, gravitational and total energy, the
    /// total's change relative to the first sample, the internal energy the
    /// artificial viscosity has made since the start and the deviatoric
    /// stress's work (both part of the internal energy: the rest of its
    /// change is the pressure's work).
    pub fn energy_csv(&self) -> String {
        let e0 = self.energy.first().map_or(f64::NAN, |s| s.total());
        let mut csv = String::from(ENERGY_CSV_HEADER);
        for s in &self.energy {
            csv.push_str(&s.csv_line(e0));
        }
        csv
    }
}

/// The final state of all particles as a CSV snapshot.
fn write_final(path: &std::path::Path, p: &Particles<DamageState>, time: f64) -> std::io::Result<()> {
    use crate::core::snapshot::{Format, SnapshotOptions, write_snapshot};
    write_snapshot(path, Format::Csv, p, time, &SnapshotOptions::default())
}
