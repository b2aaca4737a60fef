//! Collision scene files: a `[collision]` table (the impact and its two
//! bodies) and an optional `[output]` table, the same description the
//! flags of `sped collide` make (`--write-scene` writes it), so that a
//! collision is a file that reproduces it. `sped run FILE` and
//! `sped collide --scene FILE` run it.
//!
//! ```toml
//! [collision]
//! speed = 200.0            # m/s, at contact
//! angle = 15.0             # degrees, 0 head-on (or impact_parameter = b/(R1+R2))
//!
//! [collision.target]
//! radius = 50e3            # m
//! material = "basalt"      # basalt, granite, ice, iron
//! particles = 2000         # or spacing = 3000.0 (m)
//!
//! [collision.impactor]
//! radius = 25e3            # particles omitted: the target's spacing
//! material = "ice"
//! spin_period_h = 6.0
//! spin_axis = [0.0, 0.0, 1.0]
//!
//! [solver]                 # optional; omitted keys keep the collision's defaults
//! courant = 0.5            # Courant factor of the time step
//! signal_speed = "longitudinal"  # or "bulk" (the seed code's c)
//! opening_angle = 0.4      # Barnes–Hut θ
//! gravity_reuse = 0.2      # reuse gravity until a particle moved this × h (0: never)
//! relative_change = 0.1    # largest relative change of ρ or S per step
//! viscosity_alpha_min = 1.0  # below 1: Morris & Monaghan's switch, α between this and 1
//! ```

use crate::error::CliError;
use serde::{Deserialize, Serialize};
use sped::collision::{
    CollisionBody, CollisionBuilder, CollisionParams, CollisionSnapshots, HistoryFiles, Integrity,
    MIN_PARTICLES_PER_BODY, RockPreset,
};
use sped::core::Formats;
use sped::prelude::*;
use std::path::Path;

/// A collision scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionFile {
    /// The impact and its bodies.
    pub collision: CollisionSection,
    /// What is written, and where.
    #[serde(default)]
    pub output: CollisionOutput,
    /// The time step and gravity settings (omitted: the collision's defaults).
    #[serde(default, skip_serializing_if = "SolverSection::is_default")]
    pub solver: SolverSection,
}

/// The `[solver]` table: the settings the collision's work–precision study
/// varies (docs/verification.md). Each key omitted keeps its default,
/// [`CollisionParams::new`]'s (`sped::collision::COLLISION_COURANT`, `COLLISION_GRAVITY_UPDATE`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Courant factor of the time step, in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub courant: Option<f64>,
    /// The wave speed at the head of the Courant limit: `longitudinal`
    /// (`c_L`, the default) or `bulk` (the seed code's `c`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signal_speed: Option<String>,
    /// Barnes–Hut opening angle, in (0, 1.2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening_angle: Option<f64>,
    /// Gravity is reused while every particle moved less than this many
    /// smoothing lengths (at most 20 evaluations in a row), in [0, 1]; 0
    /// computes it at every evaluation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_reuse: Option<f64>,
    /// Largest relative change of density or deviatoric stress per step, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_change: Option<f64>,
    /// Morris & Monaghan's viscosity switch: the α each particle's
    /// coefficient decays to away from shocks (rising towards 1 where the
    /// flow converges), in [0, 1]; 1 (the default) is the constant α = 1,
    /// β = 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_alpha_min: Option<f64>,
}

impl SolverSection {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// These settings applied to `p`, each checked and named by its key.
    pub fn apply(&self, p: &mut CollisionParams) -> Result<(), CliError> {
        if let Some(c) = self.courant {
            if !(c.is_finite() && c > 0.0 && c <= 1.0) {
                return Err(usage("solver.courant", format!("{c} is not a Courant factor in (0, 1]")));
            }
            p.courant = c;
        }
        if let Some(s) = &self.signal_speed {
            p.signal_speed = SignalSpeed::from_name(s)
                .ok_or_else(|| usage("solver.signal_speed", format!("unknown `{s}` (longitudinal or bulk)")))?;
        }
        if let Some(t) = self.opening_angle {
            if !(t.is_finite() && t > 0.0 && t <= 1.2) {
                return Err(usage("solver.opening_angle", format!("{t} is not an opening angle in (0, 1.2]")));
            }
            p.opening_angle = t;
        }
        if let Some(r) = self.gravity_reuse {
            if !(r.is_finite() && (0.0..=1.0).contains(&r)) {
                return Err(usage(
                    "solver.gravity_reuse",
                    format!("{r} is not a displacement in smoothing lengths in [0, 1]"),
                ));
            }
            p.set_gravity_reuse(r);
        }
        if let Some(r) = self.relative_change {
            if !(r.is_finite() && r > 0.0) {
                return Err(usage("solver.relative_change", format!("{r} is not a positive fraction")));
            }
            p.relative_change = r;
        }
        if let Some(a) = self.viscosity_alpha_min {
            if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
                return Err(usage("solver.viscosity_alpha_min", format!("{a} is not a coefficient in [0, 1]")));
            }
            p.viscosity.alpha_min = a;
        }
        Ok(())
    }
}

/// The `[collision]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionSection {
    /// Impact speed at contact (m/s).
    pub speed: f64,
    /// Impact angle (degrees, 0 head-on); or `impact_parameter`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    /// Impact parameter at contact over `R1 + R2` (`sin θ`, in [0, 1)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_parameter: Option<f64>,
    /// Run after contact (s); default eight free-fall times (longer while
    /// a satellite is still to land, up to `landing_limit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<f64>,
    /// Longest run after contact while a satellite is still to land or
    /// has just landed (s, not below `settle`); default twice `settle`
    /// (sixteen free-fall times).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing_limit: Option<f64>,
    /// Stop where the remnant's mass, axes, spin and class have settled
    /// (default); `false` runs to the end time.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub stop_when_settled: bool,
    /// Seed of the flaws (the impactor's is `seed + 1`).
    #[serde(default = "one")]
    pub seed: u64,
    /// The target (material 0).
    pub target: BodySection,
    /// The impactor (material 1).
    pub impactor: BodySection,
}

fn one() -> u64 {
    1
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

/// One body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySection {
    /// Radius (m).
    pub radius: f64,
    /// Rock preset (basalt, granite, ice, iron).
    #[serde(default = "basalt")]
    pub material: String,
    /// At the start: intact (with its flaws), shattered or strengthless.
    #[serde(default = "intact", skip_serializing_if = "is_intact")]
    pub integrity: String,
    /// Particles (or `spacing`; the impactor without either takes the
    /// target's spacing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particles: Option<usize>,
    /// Particle spacing (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// Spin period (hours; omitted: no spin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spin_period_h: Option<f64>,
    /// Spin axis (any length but zero).
    #[serde(default = "z_axis")]
    pub spin_axis: [f64; 3],
}

fn basalt() -> String {
    "basalt".into()
}

fn intact() -> String {
    Integrity::Intact.name().into()
}

fn is_intact(s: &str) -> bool {
    s == Integrity::Intact.name()
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

impl BodySection {
    /// A 50 km basalt body of `particles`, at rest (the seed's).
    pub fn seed_body(particles: Option<usize>) -> Self {
        Self {
            radius: 50e3,
            material: basalt(),
            integrity: intact(),
            particles,
            spacing: None,
            spin_period_h: None,
            spin_axis: z_axis(),
        }
    }
}

/// The `[output]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionOutput {
    /// Output folder (default `output/collide`; `--output` overrides it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
    /// A checkpoint every this many steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<u64>,
    /// A checkpoint every this many minutes of wall time (without
    /// `checkpoint_every`; default [`DEFAULT_CHECKPOINT_MINUTES`]; 0: none
    /// on a schedule, one only where the run is interrupted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_minutes: Option<f64>,
    /// A particle snapshot every this many steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snapshot_every: Option<u64>,
    /// A particle snapshot every this much simulated time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snapshot_interval: Option<f64>,
    /// Snapshot formats: `vtu` (with a `.pvd` index), `csv`, `hdf5`.
    #[serde(default = "vtu")]
    pub snapshot_formats: Vec<String>,
    /// Measure the largest remnant every this many steps (its time series).
    #[serde(default = "five_hundred")]
    pub remnant_every: u64,
}

fn vtu() -> Vec<String> {
    vec!["vtu".into()]
}

fn five_hundred() -> u64 {
    500
}

impl Default for CollisionOutput {
    fn default() -> Self {
        Self {
            dir: None,
            checkpoint_every: None,
            checkpoint_minutes: None,
            snapshot_every: None,
            snapshot_interval: None,
            snapshot_formats: vtu(),
            remnant_every: five_hundred(),
        }
    }
}

fn usage(key: &str, message: impl std::fmt::Display) -> CliError {
    CliError::Usage(format!("{key}: {message}"))
}

fn check_positive(key: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(usage(key, format!("{v} is not a positive number"))) }
}

/// A scene file's key as the flag of `sped collide` that sets it.
const FLAGS: [(&str, &str); 28] = [
    ("collision.speed", "--v"),
    ("collision.angle", "--theta"),
    ("collision.impact_parameter", "--impact-parameter"),
    ("collision.settle", "--settle"),
    ("collision.landing_limit", "--landing-limit"),
    ("collision.stop_when_settled", "--run-to-end"),
    ("collision.target.radius", "--target-radius"),
    ("collision.target.material", "--target-material"),
    ("collision.target.particles", "--particles"),
    ("collision.target.spacing", "--spacing"),
    ("collision.target.spin_period_h", "--target-spin-period"),
    ("collision.target.spin_axis", "--target-spin-axis"),
    ("collision.impactor.radius", "--impactor-radius"),
    ("collision.impactor.material", "--impactor-material"),
    ("collision.impactor.particles", "--impactor-particles"),
    ("collision.impactor.spacing", "--spacing"),
    ("collision.impactor.spin_period_h", "--impactor-spin-period"),
    ("collision.impactor.spin_axis", "--impactor-spin-axis"),
    ("output.snapshot_every", "--snapshot-every"),
    ("output.snapshot_interval", "--snapshot-interval"),
    ("output.snapshot_formats", "--snapshot-format"),
    ("output.remnant_every", "--remnant-every"),
    ("solver.courant", "--courant"),
    ("solver.signal_speed", "--signal-speed"),
    ("solver.opening_angle", "--opening-angle"),
    ("solver.gravity_reuse", "--gravity-reuse"),
    ("solver.relative_change", "--relative-change"),
    ("solver.viscosity_alpha_min", "--viscosity-alpha-min"),
];

/// An error about a scene file's key, reworded for the flags that made
/// the scene (the user wrote flags, not keys).
pub fn as_flags(e: CliError) -> CliError {
    match e {
        CliError::Usage(m) => {
            let m = FLAGS
                .iter()
                .find(|(k, _)| m.starts_with(&format!("{k}:")))
                .map_or(m.clone(), |(k, flag)| format!("{flag}{}", &m[k.len()..]));
            CliError::Usage(m)
        }
        other => other,
    }
}

impl CollisionFile {
    /// The seed's scene: two 50 km basalt bodies of `particles` each.
    pub fn seed_scene(speed: f64, angle: f64, particles: usize) -> Self {
        Self {
            collision: CollisionSection {
                speed,
                angle: Some(angle),
                impact_parameter: None,
                settle: None,
                landing_limit: None,
                stop_when_settled: true,
                seed: 1,
                target: BodySection::seed_body(Some(particles)),
                impactor: BodySection::seed_body(None),
            },
            output: CollisionOutput::default(),
            solver: SolverSection::default(),
        }
    }

    /// Parse a collision scene file; errors name the key.
    pub fn parse(text: &str) -> Result<Self, CliError> {
        let file: Self = toml::from_str(text).map_err(|e| CliError::Usage(e.to_string()))?;
        file.collision_builder()?;
        file.snapshots(Path::new("."))?;
        file.solver.apply(&mut CollisionParams::for_scene(file.collision_builder()?))?;
        Ok(file)
    }

    /// The file as TOML.
    pub fn to_toml(&self) -> String {
        // (Plain data with string keys: serialising it cannot fail.)
        toml::to_string(self).unwrap_or_default()
    }

    /// The impact angle (degrees).
    pub fn angle(&self) -> Result<f64, CliError> {
        let c = &self.collision;
        match (c.angle, c.impact_parameter) {
            (Some(a), None) if a.is_finite() && (0.0..90.0).contains(&a) => Ok(a),
            (Some(a), None) => Err(usage("collision.angle", format!("{a} is not an angle in degrees in [0, 90)"))),
            (None, Some(b)) if b.is_finite() && (0.0..1.0).contains(&b) => {
                Ok(CollisionBuilder::angle_of_impact_parameter(b))
            }
            (None, Some(b)) => Err(usage(
                "collision.impact_parameter",
                format!("{b} is not an impact parameter over R1 + R2 in [0, 1)"),
            )),
            (Some(_), Some(_)) => {
                Err(usage("collision", "give `angle` or `impact_parameter`, not both (one sets the other)"))
            }
            (None, None) => Err(usage("collision", "missing `angle` (degrees) or `impact_parameter`")),
        }
    }

    fn body(&self, which: &str, b: &BodySection, target_spacing: Option<f64>) -> Result<CollisionBody, CliError> {
        let key = |k: &str| format!("collision.{which}.{k}");
        let radius = check_positive(&key("radius"), b.radius)?;
        let material = RockPreset::from_name(&b.material).ok_or_else(|| {
            let names: Vec<&str> = RockPreset::ALL.iter().map(|m| m.name()).collect();
            usage(&key("material"), format!("unknown rock `{}` (one of {})", b.material, names.join(", ")))
        })?;
        let integrity = Integrity::from_name(&b.integrity).ok_or_else(|| {
            let names: Vec<&str> = Integrity::ALL.iter().map(|m| m.name()).collect();
            usage(&key("integrity"), format!("unknown integrity `{}` (one of {})", b.integrity, names.join(", ")))
        })?;
        let particles = match (b.particles, b.spacing, target_spacing) {
            (Some(_), Some(_), _) => {
                return Err(usage(&format!("collision.{which}"), "give `particles` or `spacing`, not both"));
            }
            (Some(n), None, _) => n,
            (None, Some(dx), _) => CollisionBody::particles_at_spacing(radius, check_positive(&key("spacing"), dx)?),
            (None, None, Some(dx)) => CollisionBody::particles_at_spacing(radius, dx),
            (None, None, None) => return Err(usage(&format!("collision.{which}"), "missing `particles` or `spacing`")),
        };
        if particles < MIN_PARTICLES_PER_BODY {
            let (k, at) = match (b.particles, b.spacing) {
                (Some(_), _) => ("particles", ""),
                (None, Some(_)) => ("spacing", " at this spacing"),
                (None, None) => ("particles", " at the target's spacing (give the count)"),
            };
            return Err(usage(
                &key(k),
                format!(
                    "{particles} particles{at}: at least {MIN_PARTICLES_PER_BODY} per body (fewer cannot resolve a \
                     body's shape)"
                ),
            ));
        }
        let mut body = CollisionBody::new(radius, material, particles).with_integrity(integrity);
        if let Some(period) = b.spin_period_h {
            let period = check_positive(&key("spin_period_h"), period)?;
            let axis = DVec3::from_array(b.spin_axis);
            if !axis.is_finite() || axis.length() == 0.0 {
                return Err(usage(&key("spin_axis"), format!("{axis} is not a direction")));
            }
            body = body.with_spin_period(period * 3600.0, axis);
        }
        Ok(body)
    }

    /// The scene, validated (each body, the speed and angle, an orbit that
    /// reaches the starting separation).
    pub fn collision_builder(&self) -> Result<CollisionBuilder, CliError> {
        let c = &self.collision;
        let speed = c.speed;
        if !(speed.is_finite() && speed > 0.0 && speed <= 1e5) {
            return Err(usage("collision.speed", format!("{speed} is not an impact speed in m/s in (0, 1e5]")));
        }
        let angle = self.angle()?;
        let target = self.body("target", &c.target, None)?;
        let impactor = self.body("impactor", &c.impactor, Some(target.spacing()))?;
        // The result is measured against the target: it is the larger body.
        if impactor.nominal_mass() > target.nominal_mass() * (1.0 + 1e-12) {
            return Err(usage(
                "collision.impactor.radius",
                format!(
                    "{} m makes the impactor ({:.4e} kg) heavier than the target ({:.4e} kg, radius {} m): the \
                     target is the larger body, whose mass the result is measured against; swap the two bodies",
                    impactor.radius,
                    impactor.nominal_mass(),
                    target.nominal_mass(),
                    target.radius
                ),
            ));
        }
        let mut scene = CollisionBuilder::two_bodies(target, impactor, speed, angle);
        scene.seed = c.seed;
        scene.validate().map_err(|e| CliError::Usage(format!("collision: {e}")))?;
        Ok(scene)
    }

    /// What looks like a mistake in the file but may be meant, to say
    /// before the run: a body under 1 km across (a radius typed in km?).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (key, body) in [
            ("collision.target.radius", &self.collision.target),
            ("collision.impactor.radius", &self.collision.impactor),
        ] {
            if body.radius < 1e3 {
                out.push(format!(
                    "{key}: {} m, under 1 km: radii are in metres (a {} km body is {} m)",
                    body.radius,
                    body.radius,
                    body.radius * 1e3
                ));
            }
        }
        out
    }

    /// The snapshots the file asks for, into `dir`.
    pub fn snapshots(&self, dir: &Path) -> Result<Option<CollisionSnapshots>, CliError> {
        let o = &self.output;
        let every = match (o.snapshot_every, o.snapshot_interval) {
            (None, None) => return Ok(None),
            (Some(_), Some(_)) => {
                return Err(usage("output", "give `snapshot_every` (steps) or `snapshot_interval` (s), not both"));
            }
            (Some(0), None) => return Err(usage("output.snapshot_every", "0 steps: at least 1")),
            (Some(n), None) => Schedule::Steps(n),
            (None, Some(dt)) => Schedule::Time(check_positive("output.snapshot_interval", dt)?),
        };
        let mut formats = Formats { csv: false, vtu: false };
        let mut hdf5 = false;
        for f in &o.snapshot_formats {
            match f.as_str() {
                "csv" => formats.csv = true,
                "vtu" => formats.vtu = true,
                "hdf5" if cfg!(feature = "hdf5") => hdf5 = true,
                "hdf5" => {
                    return Err(usage(
                        "output.snapshot_formats",
                        "hdf5 needs sped built with `--features hdf5` (and the HDF5 C library)",
                    ));
                }
                other => {
                    return Err(usage("output.snapshot_formats", format!("unknown format `{other}` (csv, vtu, hdf5)")));
                }
            }
        }
        if !(formats.csv || formats.vtu || hdf5) {
            return Err(usage("output.snapshot_formats", "empty: name at least one of csv, vtu, hdf5"));
        }
        Ok(Some(CollisionSnapshots { dir: dir.to_path_buf(), every, formats, hdf5 }))
    }

    /// The run's length and stop (`collision.settle`,
    /// `collision.landing_limit`, `collision.stop_when_settled`) in `p`.
    pub fn apply_run_length(&self, p: &mut CollisionParams) -> Result<(), CliError> {
        if let Some(s) = self.collision.settle {
            p.settle_time = check_positive("collision.settle", s)?;
        }
        if let Some(l) = self.collision.landing_limit {
            check_positive("collision.landing_limit", l)?;
            if !self.collision.stop_when_settled {
                return Err(usage(
                    "collision.landing_limit",
                    "a run to the end time (collision.stop_when_settled = false) has no landing limit",
                ));
            }
            if l < p.settle_time {
                let whose = if self.collision.settle.is_some() { "" } else { " (the default, eight free-fall times)" };
                return Err(usage(
                    "collision.landing_limit",
                    format!(
                        "{l} s ends before the run's end time after contact, {} s{whose}: lower collision.settle or raise this",
                        p.settle_time
                    ),
                ));
            }
            p.landing_limit = Some(l);
        }
        if !self.collision.stop_when_settled {
            p.settle = None;
        }
        Ok(())
    }

    /// When the run writes its checkpoint: every `output.checkpoint_every`
    /// steps, else every `output.checkpoint_minutes` minutes of wall time
    /// (default [`DEFAULT_CHECKPOINT_MINUTES`]; 0: only at the end, where
    /// an interrupted run writes it).
    pub fn checkpoint_schedule(&self) -> Result<CheckpointEvery, CliError> {
        checkpoint_schedule(
            self.output.checkpoint_every,
            self.output.checkpoint_minutes,
            "output.checkpoint_every",
            "output.checkpoint_minutes",
        )
    }

    /// Whether the file asks for checkpoints (a run that did not ask
    /// removes the one of its default schedule when it finishes).
    pub fn asks_for_checkpoints(&self) -> bool {
        self.output.checkpoint_every.is_some() || self.output.checkpoint_minutes.is_some()
    }

    /// The run's parameters, writing into `output`.
    pub fn params(&self, quiet: bool, output: &Path) -> Result<CollisionParams, CliError> {
        let scene = self.collision_builder()?;
        let (v, theta) = (scene.speed, scene.angle_deg);
        let mut p = CollisionParams::for_scene(scene);
        self.apply_run_length(&mut p)?;
        self.solver.apply(&mut p)?;
        if self.output.remnant_every == 0 {
            return Err(usage("output.remnant_every", "0 steps: at least 1"));
        }
        p.remnant_every = self.output.remnant_every;
        p.snapshots = self.snapshots(output)?;
        // The last state, to analyse again or open in ParaView.
        p.final_snapshot = Some(output.join(format!("final_v{v}_theta{theta}.csv")));
        p.progress = !quiet;
        // Always a checkpoint: on its schedule, and where a signal stops the run.
        let every = self.checkpoint_schedule()?;
        let mut file = self.clone();
        file.output.dir = Some(output.display().to_string());
        let mut user = serde_json::json!({"command": "collide", "scene": file.to_toml(),
            "output": output.display().to_string()});
        if let Some(n) = self.output.checkpoint_every {
            user["checkpoint_every"] = n.into();
        }
        p.checkpoint = Some((output.join("checkpoint.sped"), every, user.to_string().into_bytes()));
        p.history_files = Some(HistoryFiles {
            remnant: output.join(format!("remnant_history_v{v}_theta{theta}.csv")),
            energy: output.join(format!("energy_v{v}_theta{theta}.csv")),
        });
        Ok(p)
    }
}

/// Minutes of wall time between a run's checkpoints when nothing else is
/// asked for: a job killed at its time limit loses at most this much.
pub const DEFAULT_CHECKPOINT_MINUTES: f64 = 10.0;

/// The checkpoint schedule of `steps` (named `steps_key`) or `minutes`
/// (named `minutes_key`, ≥ 0; 0: only at the end of the run), by default
/// every [`DEFAULT_CHECKPOINT_MINUTES`].
pub fn checkpoint_schedule(
    steps: Option<u64>,
    minutes: Option<f64>,
    steps_key: &str,
    minutes_key: &str,
) -> Result<CheckpointEvery, CliError> {
    match (steps, minutes) {
        (Some(0), _) => Err(usage(steps_key, "0 steps: at least 1")),
        (Some(n), _) => Ok(CheckpointEvery::Steps(n)),
        (None, Some(m)) if !(m.is_finite() && m >= 0.0) => {
            Err(usage(minutes_key, format!("{m}: minutes of wall time, at least 0 (0: only where the run stops)")))
        }
        (None, Some(0.0)) => Ok(CheckpointEvery::AtEnd),
        (None, Some(m)) => Ok(CheckpointEvery::WallSeconds(60.0 * m)),
        (None, None) => Ok(CheckpointEvery::WallSeconds(60.0 * DEFAULT_CHECKPOINT_MINUTES)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped::collision::COLLISION_GRAVITY_UPDATE;

    const SEED: &str = "[collision]\nspeed = 200.0\nangle = 15.0\n[collision.target]\nradius = 50e3\nparticles = 100\n\
                        [collision.impactor]\nradius = 50e3\n";

    /// The `[solver]` table sets what it names, keeps the defaults for the
    /// rest, survives the round trip through TOML, and refuses values
    /// outside its ranges naming the key.
    #[test]
    fn the_solver_table_sets_the_step_and_gravity() {
        let plain = CollisionFile::parse(SEED).unwrap();
        assert!(!plain.to_toml().contains("[solver]"), "a file without the table writes none");
        let p = plain.params(true, Path::new(".")).unwrap();
        assert_eq!(
            (p.courant, p.gravity_update, p.signal_speed),
            (0.5, COLLISION_GRAVITY_UPDATE, SignalSpeed::Longitudinal)
        );
        let text = format!(
            "{SEED}[solver]\ncourant = 0.3\nsignal_speed = \"bulk\"\ngravity_reuse = 0.0\nopening_angle = 0.6\n\
             viscosity_alpha_min = 0.1\n"
        );
        let file = CollisionFile::parse(&text).unwrap();
        assert_eq!(CollisionFile::parse(&file.to_toml()).unwrap(), file);
        let p = file.params(true, Path::new(".")).unwrap();
        assert_eq!((p.courant, p.signal_speed, p.opening_angle), (0.3, SignalSpeed::Bulk, 0.6));
        assert_eq!(p.gravity_update, UpdatePolicy::Always);
        assert_eq!((p.viscosity.alpha_min, p.viscosity.alpha_max), (0.1, 1.0));
        assert_eq!(CollisionFile::parse(SEED).unwrap().params(true, Path::new(".")).unwrap().viscosity.alpha_min, 1.0);
        assert_eq!(p.relative_change, CollisionParams::for_scene(file.collision_builder().unwrap()).relative_change);
        for (key, value) in [
            ("courant", "0.0"),
            ("courant", "1.01"),
            ("signal_speed", "\"shear\""),
            ("opening_angle", "1.5"),
            ("gravity_reuse", "-0.1"),
            ("gravity_reuse", "nan"),
            ("relative_change", "0.0"),
            ("viscosity_alpha_min", "1.5"),
            ("viscosity_alpha_min", "-0.1"),
        ] {
            let e = CollisionFile::parse(&format!("{SEED}[solver]\n{key} = {value}\n")).unwrap_err().to_string();
            assert!(e.contains(&format!("solver.{key}")), "{key} = {value}: {e}");
        }
        let e = CollisionFile::parse(&format!("{SEED}[solver]\ncourrant = 0.3\n")).unwrap_err().to_string();
        assert!(e.contains("courrant"), "{e}");
    }

    /// A body's integrity: intact unless named (and then not written), any
    /// of the three by name through the round trip, an unknown name refused
    /// naming the key and the choices.
    #[test]
    fn a_body_is_intact_unless_its_integrity_is_named() {
        let plain = CollisionFile::parse(SEED).unwrap();
        assert!(!plain.to_toml().contains("integrity"));
        assert_eq!(plain.collision_builder().unwrap().target.integrity, Integrity::Intact);
        let text = SEED.replace("particles = 100\n", "particles = 100\nintegrity = \"strengthless\"\n");
        let file = CollisionFile::parse(&text).unwrap();
        assert_eq!(CollisionFile::parse(&file.to_toml()).unwrap(), file);
        let scene = file.collision_builder().unwrap();
        assert_eq!((scene.target.integrity, scene.impactor.integrity), (Integrity::Strengthless, Integrity::Intact));
        let bad = SEED.replace("particles = 100\n", "particles = 100\nintegrity = \"rubble\"\n");
        let e = CollisionFile::parse(&bad).and_then(|f| f.collision_builder().map(|_| ())).unwrap_err().to_string();
        assert!(e.contains("collision.target.integrity") && e.contains("shattered"), "{e}");
    }
}
