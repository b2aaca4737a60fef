//! Scene files: a whole simulation described in TOML.
//!
//! ```toml
//! dimension = 3                    # 2 (plane strain) or 3
//! kernel = "cubic_spline"          # cubic_spline | wendland_c2 | wendland_c4 | gaussian
//! integrator = "leapfrog"          # leapfrog | midpoint_rk2
//!
//! [run]
//! end_time = 2.0e-3                # s
//! max_steps = 100000               # optional
//! energy_guard = 0.5               # optional (default 1): stop if E moves by more than this × its scale
//!
//! [sph]                            # all optional
//! density = "continuity"           # continuity | summation
//! viscosity = { alpha = 1.0, beta = 2.0 }
//! artificial_stress = { epsilon = 0.3, exponent = 4 }
//!
//! [gravity]                        # optional; model = none | uniform | direct | tree
//! model = "tree"                   # uniform: acceleration = [x, y, z]
//! theta = 0.5                      # direct, tree: constant (G, SI by default); tree: theta,
//!                                  # reuse_fraction, max_reuse
//!
//! [[materials]]
//! name = "basalt"
//! # eos: model = linear (density, bulk_modulus or sound_speed)
//! #            | tillotson (preset = basalt | granite | ice | iron, any parameter replaced:
//! #                         reference_density, a_modulus, b_modulus, e0, e_iv, e_cv, a, b,
//! #                         alpha, beta, sound_speed_floor; or all ten without a preset)
//! #            | ideal_gas (gamma, density)
//! eos = { model = "tillotson", preset = "basalt" }
//! rheology = "solid"               # solid (default) | fluid (no shear_modulus, strength, fracture)
//! shear_modulus = 22.7e9           # Pa, a solid's
//! # strength: model = none | von_mises (yield_stress or uniaxial_yield_stress, melt_energy)
//! #         | collins (preset = sugiura_basalt, or cohesion, intact_friction, limit,
//! #                    damaged_friction; melt_energy) | friction (coefficient)
//! strength = { model = "collins", preset = "sugiura_basalt" }
//! # fracture: model = none | benz_asphaug | crack_volume, with weibull_k, weibull_m, seed
//! fracture = { model = "benz_asphaug", weibull_k = 4e35, weibull_m = 9.0, seed = 1 }
//!
//! [[bodies]]
//! material = "basalt"
//! shape = { sphere = { centre = [0.0, 0.0, 0.0], radius = 1.0 } }
//! spacing = 0.1
//! velocity = [1.0, 0.0, 0.0]
//!
//! [output]                         # optional
//! dir = "output/my_scene"
//! every = 1.0e-4                   # s of simulated time between snapshots
//! formats = ["vtu", "csv"]
//! checkpoint_every_steps = 1000
//! ```
//! Every table rejects keys it does not know, and every value is checked:
//! the error names the key, the value and what was expected.
//!
//! The models' tables are their crates' parameter sets (`AnyEosParams`,
//! `AnyYieldParams`, `FractureParams`, `AnyGravityParams`, feature `serde`
//! of `sped`), converted by the models' constructors: a model added there
//! is reachable here. The rheology type a scene runs with follows from its
//! materials ([`RheologyFamily`]): no per-particle state without fracture,
//! Benz & Asphaug's or the crack-volume state when a material fractures
//! (one of the two per scene), and [`Fluid`] when every material is a
//! fluid.

use crate::family::{
    FamilyEos, FamilyRheology, Flaws, MaterialFracture, MaterialRheology, RheologyFamily, SceneMaterial,
};
use serde::Deserialize;
use sped::eos::{AnyEosParams, PorosityParams};
use sped::gravity::AnyGravityParams;
use sped::math::{ParameterError, ParamsError};
use sped::prelude::*;
use sped::rheology::{AnyYieldParams, CrackState, CrackVolume, FractureParams};
use std::fmt;

/// A scene file could not be read or holds a bad value.
#[derive(Debug)]
#[non_exhaustive]
pub enum SceneError {
    /// TOML syntax, an unknown key, a missing key or a value of the wrong
    /// type (the parser's message names the line and the key).
    Parse(String),
    /// A value of the right type but out of range.
    Value {
        /// The key, e.g. `materials[0].shear_modulus`.
        key: String,
        /// The value found.
        value: String,
        /// What was expected.
        expected: String,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Parse(m) => write!(f, "{m}"),
            SceneError::Value { key, value, expected } => write!(f, "`{key}` = {value}: expected {expected}"),
        }
    }
}

impl std::error::Error for SceneError {}

fn bad(key: impl Into<String>, value: impl fmt::Display, expected: impl Into<String>) -> SceneError {
    SceneError::Value { key: key.into(), value: value.to_string(), expected: expected.into() }
}

/// A model constructor's error, attached to the key it came from.
fn param(key: &str, e: ParameterError) -> SceneError {
    SceneError::Value {
        key: format!("{key}.{}", e.name),
        value: e.value.to_string(),
        expected: format!("{} ({})", e.expected, e.model),
    }
}

/// A model's parameter set rejected, under the key it was read from
/// (`materials[0].eos`): the set's key, the value and what was expected.
fn params(key: &str, e: ParamsError) -> SceneError {
    match e {
        ParamsError::Value(e) => param(key, e),
        ParamsError::Choice { model, key: name, found, expected } => SceneError::Value {
            key: name.map_or_else(|| key.to_string(), |n| format!("{key}.{n}")),
            value: found,
            expected: format!("{expected} ({model})"),
        },
        other => SceneError::Value { key: key.to_string(), value: other.to_string(), expected: "a valid model".into() },
    }
}

/// Kernels a scene can name.
#[derive(Deserialize, Copy, Clone, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum KernelName {
    /// [`CubicSpline`].
    #[default]
    CubicSpline,
    /// [`WendlandC2`].
    WendlandC2,
    /// [`WendlandC4`].
    WendlandC4,
    /// [`Gaussian`].
    Gaussian,
}

/// Integrators a scene can name.
#[derive(Deserialize, Copy, Clone, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    /// [`Leapfrog`].
    #[default]
    Leapfrog,
    /// [`MidpointRk2`].
    MidpointRk2,
}

/// The whole scene.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// 2 (plane strain) or 3.
    #[serde(default = "three")]
    pub dimension: u32,
    /// The kernel.
    #[serde(default)]
    pub kernel: KernelName,
    /// The integrator.
    #[serde(default)]
    pub integrator: IntegratorName,
    /// When to stop.
    pub run: RunSection,
    /// SPH options.
    #[serde(default)]
    pub sph: SphSection,
    /// Time-step control.
    #[serde(default)]
    pub time_step: TimeStepSection,
    /// Gravity: `model = "none" | "uniform" | "direct" | "tree"` and the
    /// model's keys ([`AnyGravityParams`]).
    #[serde(default)]
    pub gravity: AnyGravityParams,
    /// Materials, referred to by name from the bodies.
    pub materials: Vec<MaterialSection>,
    /// Bodies.
    pub bodies: Vec<BodySection>,
    /// Snapshots and checkpoints.
    #[serde(default)]
    pub output: OutputSection,
}

fn three() -> u32 {
    3
}

/// `[run]`.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Simulated end time (s).
    pub end_time: f64,
    /// Step budget.
    pub max_steps: Option<u64>,
    /// Energy guard (see [`SimulationBuilder::energy_guard`]).
    pub energy_guard: Option<f64>,
}

/// `[sph]`.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct SphSection {
    /// `continuity` or `summation`.
    #[serde(default)]
    pub density: DensityName,
    /// If set, `h = η (m/ρ)^(1/d)` follows the density.
    pub smoothing_eta: Option<f64>,
    /// Monaghan viscosity (α = β = 0 turns it off).
    #[serde(default)]
    pub viscosity: ViscositySection,
    /// Monaghan–Gray artificial stress (off when absent).
    pub artificial_stress: Option<ArtificialStressSection>,
    /// XSPH factor (off when absent).
    pub xsph: Option<f64>,
    /// Kernel-gradient correction.
    #[serde(default)]
    pub kernel_correction: CorrectionName,
    /// Neighbour skin over h.
    pub neighbour_skin: Option<f64>,
    /// Steps between Z-order renumberings of the particles (none when absent).
    pub reorder_every: Option<u64>,
    /// Lowest density of the continuity equation (none when absent).
    pub density_floor: Option<f64>,
    /// The wave speed of the Courant limit.
    #[serde(default)]
    pub signal_speed: SignalSpeedName,
}

/// Signal speeds of the Courant limit.
#[derive(Deserialize, Copy, Clone, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SignalSpeedName {
    /// The longitudinal elastic speed `c_L`.
    #[default]
    Longitudinal,
    /// The bulk sound speed `c`.
    Bulk,
}

impl Default for SphSection {
    fn default() -> Self {
        Self {
            density: DensityName::Continuity,
            smoothing_eta: None,
            viscosity: ViscositySection::default(),
            artificial_stress: None,
            xsph: None,
            kernel_correction: CorrectionName::Auto,
            neighbour_skin: None,
            reorder_every: None,
            density_floor: None,
            signal_speed: SignalSpeedName::Longitudinal,
        }
    }
}

/// Density modes.
#[derive(Deserialize, Copy, Clone, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DensityName {
    /// Continuity equation.
    #[default]
    Continuity,
    /// Summation.
    Summation,
}

/// Kernel corrections.
#[derive(Deserialize, Copy, Clone, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CorrectionName {
    /// Consistent for solids, none for fluids.
    #[default]
    Auto,
    /// None (rigid rotation then makes strain near free surfaces).
    None,
    /// Velocity gradient only, with the fallback in sparse neighbourhoods.
    VelocityGradient,
    /// Full.
    Full,
    /// Bonet & Lok's consistent form: corrected gradient in the velocity
    /// gradient, momentum and energy (angular momentum to round-off).
    Consistent,
    /// Velocity gradient from a quadratic least-squares fit.
    Quadratic,
}

/// `viscosity = { … }`.
#[derive(Deserialize, Copy, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct ViscositySection {
    /// α.
    #[serde(default = "one")]
    pub alpha: f64,
    /// β.
    #[serde(default = "two")]
    pub beta: f64,
    /// ε.
    #[serde(default = "hundredth")]
    pub epsilon: f64,
}

impl Default for ViscositySection {
    fn default() -> Self {
        Self { alpha: 1.0, beta: 2.0, epsilon: 0.01 }
    }
}

fn one() -> f64 {
    1.0
}
fn two() -> f64 {
    2.0
}
fn hundredth() -> f64 {
    0.01
}

/// `artificial_stress = { … }`.
#[derive(Deserialize, Copy, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct ArtificialStressSection {
    /// ε (0.3).
    #[serde(default = "point_three")]
    pub epsilon: f64,
    /// n (4).
    #[serde(default = "four")]
    pub exponent: i32,
    /// Δp/h of the bodies (default 1/η of the first body).
    pub spacing_over_h: Option<f64>,
}

fn point_three() -> f64 {
    0.3
}
fn four() -> i32 {
    4
}

/// `[time_step]`: any of the controller's factors (defaults as in
/// [`TimeStepControl`]).
#[derive(Deserialize, Clone, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct TimeStepSection {
    /// Courant factor.
    pub courant: Option<f64>,
    /// Force factor.
    pub force: Option<f64>,
    /// Relative change per step.
    pub relative_change: Option<f64>,
    /// Growth per step.
    pub growth: Option<f64>,
    /// Largest step (s).
    pub max_dt: Option<f64>,
    /// Floor (s).
    pub min_dt: Option<f64>,
    /// A fixed step (s).
    pub fixed_dt: Option<f64>,
}

/// `[[materials]]`: the models are read as their crates' parameter sets
/// (`AnyEosParams`, `AnyYieldParams`, `FractureParams`) and built by their
/// constructors when the scene is parsed.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    /// Name the bodies refer to.
    pub name: String,
    /// Equation of state: `model = "linear" | "tillotson" | "ideal_gas"`
    /// and the model's keys ([`AnyEosParams`]).
    pub eos: AnyEosParams,
    /// `solid` (default) or `fluid`.
    #[serde(default)]
    pub rheology: RheologyName,
    /// Shear modulus μ (Pa) of a solid (0 for a solid without shear
    /// stiffness); a fluid has none.
    pub shear_modulus: Option<f64>,
    /// Yield criterion of a solid (none when absent): `model = "none" |
    /// "von_mises" | "collins" | "friction"` ([`AnyYieldParams`]).
    #[serde(default)]
    pub strength: AnyYieldParams,
    /// Fracture of a solid (none when absent): `model = "none" |
    /// "benz_asphaug" | "crack_volume"` with the flaws ([`FractureParams`]).
    #[serde(default)]
    pub fracture: FractureParams,
    /// Pores of a solid (none when absent): the P–α model over the matrix
    /// `eos` (`initial_distention`, `elastic_pressure`, `solid_pressure`;
    /// [`PorosityParams`]).
    pub porosity: Option<PorosityParams>,
}

/// `rheology = …` of a material.
#[derive(Deserialize, Copy, Clone, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RheologyName {
    /// Hooke's law with the material's yield criterion and fracture model
    /// ([`Solid`]).
    #[default]
    Solid,
    /// No deviatoric stress ([`Fluid`]): a scene whose materials are all
    /// fluids skips the stress integration.
    Fluid,
}
/// `[[bodies]]`.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct BodySection {
    /// Material name.
    pub material: String,
    /// Shape.
    pub shape: ShapeSection,
    /// Particle spacing (m).
    pub spacing: f64,
    /// h over the spacing (1.3).
    #[serde(default = "one_point_three")]
    pub smoothing_factor: f64,
    /// Density (default: the EOS reference density).
    pub density: Option<f64>,
    /// Specific internal energy (J/kg).
    #[serde(default)]
    pub energy: f64,
    /// Velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Angular velocity about the body's centre (rad/s).
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// A sphere in hydrostatic equilibrium under its own gravity (needs
    /// self-gravity; sphere only).
    #[serde(default)]
    pub hydrostatic: bool,
    /// Boundary particles (move with their velocity, transmit stress).
    #[serde(default)]
    pub boundary: bool,
}

fn one_point_three() -> f64 {
    1.3
}

/// `shape = { sphere = { … } }` or `shape = { box = { … } }`.
#[derive(Deserialize, Clone, Debug)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSection {
    /// A ball (hexagonal close packing in 3D, square lattice in 2D).
    Sphere {
        /// Centre (m).
        centre: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// An axis-aligned box, filled by a lattice.
    Box {
        /// Lower corner (m).
        min: [f64; 3],
        /// Upper corner (m).
        max: [f64; 3],
    },
}

/// `[output]`.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Folder.
    #[serde(default = "default_dir")]
    pub dir: String,
    /// Simulated seconds between snapshots (none when absent).
    pub every: Option<f64>,
    /// `vtu` and/or `csv`.
    #[serde(default = "default_formats")]
    pub formats: Vec<String>,
    /// Fields written (all when absent), see [`FieldSet::only`].
    pub fields: Option<Vec<String>>,
    /// Steps between checkpoints (`DIR/checkpoint.sped`).
    pub checkpoint_every_steps: Option<u64>,
    /// Wall seconds between checkpoints.
    pub checkpoint_every_seconds: Option<f64>,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            dir: default_dir(),
            every: None,
            formats: default_formats(),
            fields: None,
            checkpoint_every_steps: None,
            checkpoint_every_seconds: None,
        }
    }
}

fn default_dir() -> String {
    "output/scene".into()
}
fn default_formats() -> Vec<String> {
    vec!["vtu".into()]
}

/// A validated scene, ready to build.
#[derive(Clone, Debug)]
pub struct Scene {
    /// What the file said.
    pub file: SceneFile,
    /// The file's text (stored in checkpoints, so `sped resume` can
    /// rebuild the scene).
    pub text: String,
    /// Materials in file order, their models built.
    pub materials: Vec<SceneMaterial>,
    /// The rheology type the scene runs with (chosen from its materials).
    pub family: RheologyFamily,
    /// Whether some material is porous: the EOS type is then
    /// `PAlpha<AnyEos>` for all ([`crate::family::FamilyEos`]).
    pub porous: bool,
    /// SPH options.
    pub config: SphConfig,
    /// Time-step control.
    pub control: TimeStepControl,
}

impl Scene {
    /// Parse and validate a scene file's text.
    pub fn parse(text: &str) -> Result<Self, SceneError> {
        let file: SceneFile = toml::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
        if !(file.dimension == 2 || file.dimension == 3) {
            return Err(bad("dimension", file.dimension, "2 (plane strain) or 3"));
        }
        if !(file.run.end_time.is_finite() && file.run.end_time > 0.0) {
            return Err(bad("run.end_time", file.run.end_time, "a finite time > 0 s"));
        }
        if let Some(g) = file.run.energy_guard
            && !(g.is_finite() && g > 0.0)
        {
            return Err(bad("run.energy_guard", g, "> 0"));
        }
        if file.materials.is_empty() {
            return Err(bad("materials", "[]", "at least one [[materials]] table"));
        }
        if file.bodies.is_empty() {
            return Err(bad("bodies", "[]", "at least one [[bodies]] table"));
        }
        let mut materials = Vec::new();
        for (k, m) in file.materials.iter().enumerate() {
            if file.materials[..k].iter().any(|o| o.name == m.name) {
                return Err(bad(format!("materials[{k}].name"), format!("{:?}", m.name), "a name not used before"));
            }
            materials.push(material(k, m)?);
        }
        let family = family(&materials)?;
        let porous = porous(&materials, family)?;
        // The gravity model's values (its kernel, fixed when it is built,
        // checks nothing of them).
        file.gravity.build::<CubicSpline>().map_err(|e| params("gravity", e))?;
        for (k, b) in file.bodies.iter().enumerate() {
            check_body(k, b, &file)?;
        }
        let config = config(&file)?;
        let control = control(&file.time_step)?;
        check_output(&file.output, family, porous)?;
        Ok(Self { text: text.to_string(), file, materials, family, porous, config, control })
    }

    /// The energy guard's limit: the scene's `run.energy_guard`, else
    /// [`DEFAULT_ENERGY_GUARD`].
    pub fn energy_guard(&self) -> f64 {
        self.file.run.energy_guard.unwrap_or(DEFAULT_ENERGY_GUARD)
    }

    /// The particles each body will have, counted from its shape and spacing
    /// without placing them (before anything is allocated): a box's lattice
    /// count exactly, a ball's volume over `spacing^D` (its packing places one
    /// particle per `spacing^D`). Floats, so that a spacing far too fine for
    /// its body still gives a number to report.
    pub fn particle_counts(&self) -> Vec<f64> {
        (0..self.file.bodies.len())
            .map(|k| {
                let body = self.body(k);
                if self.file.dimension == 3 { body.estimated_count::<D3>() } else { body.estimated_count::<D2>() }
            })
            .collect()
    }

    /// `bodies[k]` as a [`Body`] (its density is set where it is placed:
    /// a hydrostatic body takes its own).
    fn body(&self, k: usize) -> Body {
        let b = &self.file.bodies[k];
        let m = self.file.materials.iter().position(|m| m.name == b.material).unwrap_or(0);
        let shape = match b.shape {
            ShapeSection::Sphere { centre, radius } => Body::sphere(DVec3::from_array(centre), radius),
            ShapeSection::Box { min, max } => Body::block(DVec3::from_array(min), DVec3::from_array(max)),
        };
        shape
            .spacing(b.spacing)
            .smoothing_factor(b.smoothing_factor)
            .material(m as u32)
            .kind(if b.boundary { ParticleKind::Boundary } else { ParticleKind::Free })
            .energy(b.energy)
            .velocity(DVec3::from_array(b.velocity))
            .spin(DVec3::from_array(b.angular_velocity))
    }

    /// Whether the scene's gravity is a Barnes–Hut tree (it holds memory
    /// per particle, see [`sped::core::memory::bytes_per_particle`]).
    pub fn tree_gravity(&self) -> bool {
        matches!(self.file.gravity, AnyGravityParams::Tree { .. })
    }

    /// Snapshot formats named in `output.formats`.
    pub fn formats(&self) -> (Formats, bool) {
        let f = &self.file.output.formats;
        let has = |n: &str| f.iter().any(|x| x == n);
        (Formats { csv: has("csv"), vtu: has("vtu") }, has("hdf5"))
    }

    /// The gravity model, softened with kernel `K`.
    pub fn gravity<K: Kernel>(&self) -> Result<AnyGravity, SceneError> {
        self.file.gravity.build::<K>().map_err(|e| params("gravity", e))
    }

    /// The materials as EOS type `E` and rheology type `R` of the scene's
    /// families.
    pub fn materials<E: FamilyEos, R: FamilyRheology>(&self) -> Result<Vec<Material<E, R>>, SceneError> {
        self.materials
            .iter()
            .enumerate()
            .map(|(k, m)| match (E::of(m), R::of(&m.rheology)) {
                (Some(e), Some(r)) => Ok(Material::new(m.name.clone(), e, r)),
                _ => Err(bad(
                    format!("materials[{k}]"),
                    format!("{:?}", m.name),
                    format!("a material of the scene's rheology family ({:?})", R::FAMILY),
                )),
            })
            .collect()
    }

    /// The particles of every body of materials `materials` (those of
    /// [`Scene::materials`], whose EOS places a hydrostatic body), flaws
    /// dealt per body when its material fractures.
    pub fn particles<D: Dimension, E: EquationOfState, R: FamilyRheology>(
        &self,
        materials: &[Material<E, R>],
    ) -> Result<Particles<MaterialStateOf<E, R>>, SceneError> {
        let mut particles = Particles::new();
        let g = self.file.gravity.constant().unwrap_or(0.0);
        for (k, b) in self.file.bodies.iter().enumerate() {
            let key = format!("bodies[{k}]");
            let m = self.file.materials.iter().position(|m| m.name == b.material).unwrap_or(0);
            let eos = &materials[m].eos;
            let rho = b.density.unwrap_or_else(|| eos.reference_density());
            let dx = b.spacing;
            let body = self.body(k);
            // The model's names are the file's, but for the spin.
            let named = |e: sped::math::ParameterError| match e.name {
                "spin" => bad(format!("{key}.angular_velocity"), format!("{:?}", b.angular_velocity), e.expected),
                _ => param(&key, e),
            };
            let count = body.positions::<D>().map_err(named)?.len();
            let flaws = match self.materials[m].rheology.fracture().flaws() {
                None => None,
                Some(Flaws { weibull, seed }) => {
                    let volume = count as f64 * D::pow(dx);
                    Some(
                        deal_flaws(weibull, volume, count, seed.wrapping_add(k as u64))
                            .map_err(|e| param(&format!("{key}.fracture"), e))?,
                    )
                }
            };
            let mut n = 0;
            let init = |p: &mut ParticleInit<MaterialStateOf<E, R>>| {
                if let Some(f) = &flaws {
                    // Pores as made (the EOS state's default) beside the flaws.
                    p.rheology_state = E::State::default().join(R::flawed(f[n]));
                }
                n += 1;
            };
            if b.hydrostatic {
                body.add_hydrostatic(&mut particles, eos, g, init).map_err(named)?;
            } else {
                body.density(rho).add_with::<D, _>(&mut particles, init).map_err(named)?;
            }
        }
        Ok(particles)
    }
}

/// The energy guard of a scene file that sets none: the run stops when the
/// total energy has moved by more than its own scale (`E_kin + |E_int| +
/// |E_grav|` at the start). A closed system conserves it to 1e-4 or better
/// (docs/verification.md); boundary particles that push do work, and a
/// scene whose drive feeds in more than that sets `run.energy_guard`
/// itself.
pub const DEFAULT_ENERGY_GUARD: f64 = 1.0;

/// `[output]`: every value checked at parse time, so `--check` sees it.
fn check_output(out: &OutputSection, family: RheologyFamily, porous: bool) -> Result<(), SceneError> {
    if let Some(every) = out.every
        && !(every.is_finite() && every > 0.0)
    {
        return Err(bad("output.every", every, "a finite time > 0 s"));
    }
    if let Some(f) = out.formats.iter().find(|f| !["csv", "vtu", "hdf5"].contains(&f.as_str())) {
        return Err(bad("output.formats", format!("{f:?}"), "any of \"vtu\", \"csv\", \"hdf5\""));
    }
    if out.formats.iter().any(|f| f == "hdf5") && !cfg!(feature = "hdf5") {
        return Err(bad("output.formats", "\"hdf5\"", "a format this build writes (rebuild with `--features hdf5`)"));
    }
    if let Some(fields) = &out.fields {
        let names: Vec<&str> = fields.iter().map(String::as_str).collect();
        let checked = match (family, porous) {
            (RheologyFamily::BenzAsphaug, false) => FieldSet::only::<DamageState>(&names),
            (RheologyFamily::BenzAsphaug, true) => FieldSet::only::<StatePair<Compaction, DamageState>>(&names),
            (RheologyFamily::CrackVolume, _) => FieldSet::only::<CrackState>(&names),
            (_, false) => FieldSet::only::<()>(&names),
            (_, true) => FieldSet::only::<Compaction>(&names),
        };
        checked.map_err(|e| {
            let (fracture_fields, own) = (RheologyFamily::BenzAsphaug.state_fields(), family.state_fields());
            let fracture = names.iter().any(|n| fracture_fields.contains(n) && !own.contains(n));
            let why = if fracture {
                " (damage, active_flaws and flaws need a material with fracture)"
            } else if !porous && names.contains(&"compaction") {
                " (compaction needs a material with porosity)"
            } else {
                ""
            };
            bad("output.fields", format!("{fields:?}"), format!("{e}{why}"))
        })?;
    }
    if let Some(s) = out.checkpoint_every_seconds
        && !(s.is_finite() && s > 0.0)
    {
        return Err(bad("output.checkpoint_every_seconds", s, "a finite time > 0 s"));
    }
    if out.checkpoint_every_steps == Some(0) {
        return Err(bad("output.checkpoint_every_steps", 0, "at least 1"));
    }
    if out.dir.trim().is_empty() {
        return Err(bad("output.dir", "\"\"", "a folder name"));
    }
    Ok(())
}

fn finite_positive(key: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(bad(key, v, "finite and > 0")) }
}

fn material(k: usize, m: &MaterialSection) -> Result<SceneMaterial, SceneError> {
    let key = format!("materials[{k}]");
    let eos = AnyEos::try_from(m.eos.clone()).map_err(|e| params(&format!("{key}.eos"), e))?;
    let rheology = match m.rheology {
        RheologyName::Fluid => {
            // A fluid has no shear stress: a key of a solid is a mistake.
            if let Some(mu) = m.shear_modulus {
                return Err(bad(format!("{key}.shear_modulus"), mu, "no shear modulus for rheology = \"fluid\""));
            }
            if m.strength != AnyYieldParams::None {
                return Err(bad(format!("{key}.strength"), "a yield criterion", "none for rheology = \"fluid\""));
            }
            if m.fracture != FractureParams::None {
                return Err(bad(
                    format!("{key}.fracture"),
                    format!("{:?}", m.fracture.model()),
                    "none for rheology = \"fluid\"",
                ));
            }
            MaterialRheology::Fluid
        }
        RheologyName::Solid => {
            let Some(mu) = m.shear_modulus else {
                return Err(bad(
                    format!("{key}.shear_modulus"),
                    "missing",
                    "the shear modulus μ ≥ 0 (Pa) of a solid, or rheology = \"fluid\"",
                ));
            };
            let hooke = HookeElastic::new(mu).map_err(|e| param(&key, e))?;
            let strength = AnyYield::try_from(m.strength.clone()).map_err(|e| params(&format!("{key}.strength"), e))?;
            let fkey = format!("{key}.fracture");
            let fracture = match m.fracture.flaws() {
                None => MaterialFracture::None,
                Some(f) => {
                    let weibull = f.weibull().map_err(|e| params(&fkey, e))?;
                    // The crack growth speed and the strain of a flaw need
                    // both moduli: name the keys the user wrote, not the
                    // model's inputs.
                    if !(eos.bulk_modulus() > 0.0) {
                        return Err(bad(
                            &fkey,
                            format!("{:?}", m.fracture.model()),
                            "an equation of state with a bulk modulus (linear or tillotson; an ideal gas has none)",
                        ));
                    }
                    if !(mu > 0.0) {
                        return Err(bad(format!("{key}.shear_modulus"), mu, "> 0 for a material that fractures"));
                    }
                    let (bulk, density) = (eos.bulk_modulus(), eos.reference_density());
                    let flaws = Flaws { weibull, seed: f.seed };
                    let named = |e: ParameterError| params(&fkey, ParamsError::from(e).renamed(weibull_key));
                    match m.fracture {
                        FractureParams::BenzAsphaug(_) => MaterialFracture::BenzAsphaug(
                            BenzAsphaug::new(bulk, mu, density, weibull.m).map_err(named)?,
                            flaws,
                        ),
                        FractureParams::CrackVolume(_) => MaterialFracture::CrackVolume(
                            CrackVolume::new(bulk, mu, density, weibull.m).map_err(named)?,
                            flaws,
                        ),
                        // A model of a newer sped-rheology that this file
                        // format does not build yet.
                        _ => {
                            return Err(bad(
                                format!("{fkey}.model"),
                                format!("{:?}", m.fracture.model()),
                                "none, benz_asphaug or crack_volume",
                            ));
                        }
                    }
                }
            };
            MaterialRheology::Solid { hooke, strength, fracture }
        }
    };
    let porous = match (&m.porosity, &rheology) {
        (None, _) => None,
        (Some(_), MaterialRheology::Fluid) => {
            return Err(bad(format!("{key}.porosity"), "pores", "none for rheology = \"fluid\" (pores need a solid)"));
        }
        (Some(p), _) => Some(p.build(eos.clone()).map_err(|e| params(&format!("{key}.porosity"), e))?),
    };
    Ok(SceneMaterial { name: m.name.clone(), eos, porous, rheology })
}

/// Whether some material is porous, where the command has the families to
/// run it: porosity with the solid families without fracture or with
/// Benz & Asphaug's (`PAlpha<AnyEos>` is compiled for those two; a scene
/// composed in Rust combines `PAlpha` with any rheology).
fn porous(materials: &[SceneMaterial], family: RheologyFamily) -> Result<bool, SceneError> {
    let Some(k) = materials.iter().position(|m| m.porous.is_some()) else { return Ok(false) };
    match family {
        RheologyFamily::Solid | RheologyFamily::BenzAsphaug => Ok(true),
        _ => Err(bad(
            format!("materials[{k}].porosity"),
            "pores",
            "a scene whose fracturing materials use benz_asphaug (the command runs porosity without fracture or \
             with benz_asphaug, not with crack_volume)",
        )),
    }
}

/// The fracture models' name of the Weibull exponent as the file's key.
fn weibull_key(name: &'static str) -> &'static str {
    if name == "m" { "weibull_m" } else { name }
}

/// The rheology family of the materials: one kind of fracture state per
/// scene.
fn family(materials: &[SceneMaterial]) -> Result<RheologyFamily, SceneError> {
    RheologyFamily::of(materials).ok_or_else(|| {
        let model = |m: &SceneMaterial| match m.rheology.fracture() {
            MaterialFracture::BenzAsphaug(..) => Some("benz_asphaug"),
            MaterialFracture::CrackVolume(..) => Some("crack_volume"),
            _ => None,
        };
        // The first fracturing material, and the first that differs from it.
        let first = materials.iter().position(|m| model(m).is_some()).unwrap_or(0);
        let k =
            materials.iter().position(|m| model(m).is_some() && model(m) != model(&materials[first])).unwrap_or(first);
        bad(
            format!("materials[{k}].fracture.model"),
            format!("{:?}", model(&materials[k]).unwrap_or_default()),
            format!(
                "{:?} as materials[{first}] (the fracturing materials of a scene share one fracture model)",
                model(&materials[first]).unwrap_or_default()
            ),
        )
    })
}

fn check_body(k: usize, b: &BodySection, file: &SceneFile) -> Result<(), SceneError> {
    let key = format!("bodies[{k}]");
    if !file.materials.iter().any(|m| m.name == b.material) {
        let names: Vec<_> = file.materials.iter().map(|m| format!("{:?}", m.name)).collect();
        return Err(bad(
            format!("{key}.material"),
            format!("{:?}", b.material),
            format!("one of {}", names.join(", ")),
        ));
    }
    finite_positive(&format!("{key}.spacing"), b.spacing)?;
    finite_positive(&format!("{key}.smoothing_factor"), b.smoothing_factor)?;
    if let Some(rho) = b.density {
        finite_positive(&format!("{key}.density"), rho)?;
    }
    if !b.energy.is_finite() {
        return Err(bad(format!("{key}.energy"), b.energy, "finite"));
    }
    for (name, v) in [("velocity", b.velocity), ("angular_velocity", b.angular_velocity)] {
        if let Some(c) = v.iter().find(|c| !c.is_finite()) {
            return Err(bad(format!("{key}.{name}"), c, "finite components"));
        }
    }
    match b.shape {
        ShapeSection::Sphere { centre, radius } => {
            finite_positive(&format!("{key}.shape.sphere.radius"), radius)?;
            if centre.iter().any(|c| !c.is_finite()) {
                return Err(bad(format!("{key}.shape.sphere.centre"), format!("{centre:?}"), "finite components"));
            }
        }
        ShapeSection::Box { min, max } => {
            for a in 0..file.dimension as usize {
                if !(min[a].is_finite() && max[a].is_finite() && max[a] > min[a]) {
                    return Err(bad(
                        format!("{key}.shape.box"),
                        format!("min {min:?}, max {max:?}"),
                        "finite corners with max > min on every axis in use",
                    ));
                }
            }
        }
    }
    if b.hydrostatic {
        if !matches!(b.shape, ShapeSection::Sphere { .. }) || file.dimension != 3 {
            return Err(bad(format!("{key}.hydrostatic"), true, "a sphere in 3D"));
        }
        if !file.gravity.is_self_gravity() {
            return Err(bad(
                format!("{key}.hydrostatic"),
                true,
                "self-gravity (gravity.model = \"tree\" or \"direct\")",
            ));
        }
    }
    Ok(())
}

fn config(file: &SceneFile) -> Result<SphConfig, SceneError> {
    let s = &file.sph;
    let mut c = SphConfig {
        density: match s.density {
            DensityName::Continuity => DensityMode::Continuity,
            DensityName::Summation => DensityMode::Summation,
        },
        ..Default::default()
    };
    if let Some(eta) = s.smoothing_eta {
        c.smoothing = SmoothingMode::FollowDensity { eta: finite_positive("sph.smoothing_eta", eta)? };
    }
    let v = s.viscosity;
    for (k, x) in [("alpha", v.alpha), ("beta", v.beta), ("epsilon", v.epsilon)] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(bad(format!("sph.viscosity.{k}"), x, "finite and ≥ 0"));
        }
    }
    c.viscosity = (v.alpha > 0.0 || v.beta > 0.0).then_some(ArtificialViscosity {
        alpha: v.alpha,
        beta: v.beta,
        epsilon: v.epsilon,
    });
    c.artificial_stress = match s.artificial_stress {
        None => None,
        Some(a) => {
            let ratio = a.spacing_over_h.unwrap_or(1.0 / file.bodies[0].smoothing_factor);
            let mut st = ArtificialStress::gray(finite_positive("sph.artificial_stress.spacing_over_h", ratio)?);
            st.epsilon = finite_positive("sph.artificial_stress.epsilon", a.epsilon)?;
            if !(1..=8).contains(&a.exponent) {
                return Err(bad("sph.artificial_stress.exponent", a.exponent, "an integer in 1..=8"));
            }
            st.exponent = a.exponent;
            Some(st)
        }
    };
    if let Some(x) = s.xsph {
        if !(x.is_finite() && (0.0..=1.0).contains(&x)) {
            return Err(bad("sph.xsph", x, "in [0, 1]"));
        }
        c.xsph = Some(x);
    }
    c.kernel_correction = match s.kernel_correction {
        CorrectionName::Auto => KernelCorrection::Auto,
        CorrectionName::None => KernelCorrection::None,
        CorrectionName::VelocityGradient => KernelCorrection::VelocityGradient,
        CorrectionName::Full => KernelCorrection::Full,
        CorrectionName::Consistent => KernelCorrection::Consistent,
        CorrectionName::Quadratic => KernelCorrection::Quadratic,
    };
    if let Some(k) = s.neighbour_skin {
        c.neighbour_skin = k;
    }
    if let Some(k) = s.reorder_every {
        c.reorder_every = k;
    }
    c.signal_speed = match s.signal_speed {
        SignalSpeedName::Longitudinal => SignalSpeed::Longitudinal,
        SignalSpeedName::Bulk => SignalSpeed::Bulk,
    };
    if let Some(f) = s.density_floor {
        if !(f.is_finite() && f >= 0.0) {
            return Err(bad("sph.density_floor", f, "finite and >= 0"));
        }
        c.density_floor = f;
    }
    c.validate().map_err(|e| param("sph", e))?;
    Ok(c)
}

fn control(t: &TimeStepSection) -> Result<TimeStepControl, SceneError> {
    let mut c = TimeStepControl::default();
    for (name, v, slot) in [
        ("courant", t.courant, &mut c.courant),
        ("force", t.force, &mut c.force),
        ("relative_change", t.relative_change, &mut c.relative_change),
        ("max_dt", t.max_dt, &mut c.max_dt),
        ("min_dt", t.min_dt, &mut c.min_dt),
    ] {
        if let Some(v) = v {
            *slot = finite_positive(&format!("time_step.{name}"), v)?;
        }
    }
    if let Some(g) = t.growth {
        if !(g.is_finite() && g >= 1.0) {
            return Err(bad("time_step.growth", g, "finite and ≥ 1"));
        }
        c.growth = g;
    }
    if let Some(dt) = t.fixed_dt {
        c.fixed_dt = Some(finite_positive("time_step.fixed_dt", dt)?);
    }
    if c.min_dt >= c.max_dt {
        return Err(bad(
            "time_step.min_dt",
            c.min_dt,
            format!("a floor below time_step.max_dt = {} (the steps must fit between them)", c.max_dt),
        ));
    }
    // (Whatever else the controller checks, under the file's keys.)
    c.validate().map_err(|e| param("time_step", e))?;
    Ok(c)
}
