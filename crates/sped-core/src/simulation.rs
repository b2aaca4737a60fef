//! The simulation driver: builder, step loop, observers and stop conditions.

use crate::config::SphConfig;
use crate::diagnostics::{Conserved, HASH_SEED};
use crate::error::SpedError;
use crate::material::Material;
use crate::neighbours::{CellList, NeighbourSearch};
use crate::observer::{Observation, Observer, Schedule, StepInfo};
use crate::particles::{Particles, material_morton_order};
use crate::scheme::{MaterialStateOf, Models, Scheme, StateOf, TermStateOf};
use crate::terms::{PairTerm, StandardTerms};
use sped_eos::EquationOfState;
use sped_gravity::{Gravity, NoGravity};
use sped_integrators::{Criterion, Integrator, Leapfrog, StepLimits, System, TimeStepControl};
use sped_kernels::Kernel;
use sped_math::{DVec3, Dimension};
use sped_rheology::{Rheology, RheologyState};
use sped_sph::SphSystem;
use std::marker::PhantomData;
use std::time::Instant;

/// What [`SimulationBuilder::build`] and [`SimulationBuilder::resume`] return.
pub type Built<D, K, E, R, G, I, N, T = StandardTerms> = Result<Simulation<Models<D, K, E, R, G, I, N, T>>, SpedError>;

/// Builds a [`Simulation`]; every model is a type parameter, so the step
/// loop is compiled for exactly the physics of the scene.
///
/// ```
/// use sped_core::{Checkpoint, Material, Particles, SimulationBuilder, scene::Body};
/// use sped_eos::LinearElastic;
/// use sped_kernels::CubicSpline;
/// use sped_math::{D2, DVec3};
/// use sped_rheology::HookeElastic;
///
/// // A 2D elastic square, set spinning.
/// let scene = |with_particles: bool| -> Result<_, sped_core::SpedError> {
///     let dx = 0.1;
///     let mut particles = Particles::new();
///     if with_particles {
///         Body::block(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0)).spacing(dx).density(1000.0).add_with::<D2, _>(
///             &mut particles,
///             |p| p.velocity = DVec3::new(-(p.position.y - 0.5), p.position.x - 0.5, 0.0),
///         )?;
///     }
///     let materials = vec![Material::new("rubber", LinearElastic::new(1000.0, 1e6)?, HookeElastic::new(5e5)?)];
///     Ok(SimulationBuilder::new(D2, CubicSpline, materials, particles))
/// };
/// let mut straight = scene(true)?.build()?;
/// straight.run_steps(40)?;
///
/// // The same run, checkpointed after 20 steps and resumed: bit for bit equal.
/// let mut first = scene(true)?.build()?;
/// first.run_steps(20)?;
/// let checkpoint = Checkpoint::from_bytes(&first.checkpoint_bytes(b"square"))?;
/// let mut resumed = scene(false)?.resume(&checkpoint)?;
/// resumed.run_steps(20)?;
/// assert_eq!(resumed.state_digest(), straight.state_digest());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct SimulationBuilder<
    D,
    K,
    E: EquationOfState,
    R: Rheology,
    G = NoGravity,
    I = Leapfrog,
    N = CellList,
    T = StandardTerms,
> {
    particles: Particles<MaterialStateOf<E, R>>,
    materials: Vec<Material<E, R>>,
    config: SphConfig,
    gravity: G,
    integrator: I,
    control: TimeStepControl,
    energy_guard: Option<f64>,
    terms: TermsChoice<T>,
    _marker: PhantomData<(D, K, N)>,
}

/// Where the builder's terms come from.
#[derive(Debug)]
enum TermsChoice<T> {
    /// The standard terms, as the configuration switches them.
    Standard(fn(&SphConfig) -> T),
    /// The caller's ([`SimulationBuilder::terms`]).
    Given(T),
}

impl<D: Dimension, K: Kernel, E: EquationOfState, R: Rheology> SimulationBuilder<D, K, E, R> {
    /// A scene in dimension `D` with kernel `K`: materials and particles
    /// (particle `material` fields index `materials`).
    pub fn new(
        _dimension: D,
        _kernel: K,
        materials: Vec<Material<E, R>>,
        particles: Particles<MaterialStateOf<E, R>>,
    ) -> Self {
        Self {
            particles,
            materials,
            config: SphConfig::default(),
            gravity: NoGravity,
            integrator: Leapfrog,
            control: TimeStepControl::default(),
            energy_guard: None,
            terms: TermsChoice::Standard(crate::terms::standard_terms),
            _marker: PhantomData,
        }
    }
}

impl<D, K, E, R, G, I, N, T> SimulationBuilder<D, K, E, R, G, I, N, T>
where
    D: Dimension,
    K: Kernel,
    E: EquationOfState,
    R: Rheology,
    G: Gravity,
    I: Integrator,
    N: NeighbourSearch,
    T: PairTerm,
{
    /// SPH options.
    pub fn config(mut self, config: SphConfig) -> Self {
        self.config = config;
        self
    }

    /// Time-step control.
    pub fn time_step(mut self, control: TimeStepControl) -> Self {
        self.control = control;
        self
    }

    /// Stop with [`SpedError::EnergyBlowUp`] when the total energy moves by
    /// more than `limit` times the initial energy scale
    /// `Σ m(½v² + |u|) + |E_pot|`.
    pub fn energy_guard(mut self, limit: f64) -> Self {
        self.energy_guard = Some(limit);
        self
    }

    /// Gravity model.
    pub fn gravity<G2: Gravity>(self, gravity: G2) -> SimulationBuilder<D, K, E, R, G2, I, N, T> {
        SimulationBuilder {
            particles: self.particles,
            materials: self.materials,
            config: self.config,
            gravity,
            integrator: self.integrator,
            control: self.control,
            energy_guard: self.energy_guard,
            terms: self.terms,
            _marker: PhantomData,
        }
    }

    /// Integrator.
    pub fn integrator<I2: Integrator>(self, integrator: I2) -> SimulationBuilder<D, K, E, R, G, I2, N, T> {
        SimulationBuilder {
            particles: self.particles,
            materials: self.materials,
            config: self.config,
            gravity: self.gravity,
            integrator,
            control: self.control,
            energy_guard: self.energy_guard,
            terms: self.terms,
            _marker: PhantomData,
        }
    }

    /// Neighbour search (default [`CellList`]).
    pub fn search<N2: NeighbourSearch>(self) -> SimulationBuilder<D, K, E, R, G, I, N2, T> {
        SimulationBuilder {
            particles: self.particles,
            materials: self.materials,
            config: self.config,
            gravity: self.gravity,
            integrator: self.integrator,
            control: self.control,
            energy_guard: self.energy_guard,
            terms: self.terms,
            _marker: PhantomData,
        }
    }

    /// The terms of the right-hand side beside the stress divergence
    /// ([`crate::terms`]), chosen at compile time: `()` for none, a term, a
    /// tuple of terms, `Option<T>` for one switched at run time. Without
    /// this call the builder uses [`StandardTerms`], switched by
    /// [`SphConfig`]'s `viscosity`, `artificial_stress` and `xsph`; with it
    /// those three are set to `None` in the simulation's configuration (the
    /// given terms are what runs).
    ///
    /// ```
    /// use sped_core::{Material, Particles, SimulationBuilder, scene::Body};
    /// use sped_core::terms::{ArtificialViscosity, Balsara};
    /// use sped_eos::LinearElastic;
    /// use sped_kernels::CubicSpline;
    /// use sped_math::{D2, DVec3};
    /// use sped_rheology::HookeElastic;
    ///
    /// let mut particles = Particles::new();
    /// Body::block(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0)).spacing(0.1).density(1000.0).add::<D2, ()>(&mut particles)?;
    /// let materials = vec![Material::new("rubber", LinearElastic::new(1000.0, 1e6)?, HookeElastic::new(5e5)?)];
    /// // Viscosity behind Balsara's switch, and nothing else.
    /// let mut sim = SimulationBuilder::new(D2, CubicSpline, materials, particles)
    ///     .terms(Balsara(ArtificialViscosity::default()))
    ///     .build()?;
    /// sim.run_steps(5)?;
    /// assert!(sim.config().artificial_stress.is_none() && sim.config().viscosity.is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn terms<T2: PairTerm>(self, terms: T2) -> SimulationBuilder<D, K, E, R, G, I, N, T2> {
        SimulationBuilder {
            particles: self.particles,
            materials: self.materials,
            config: self.config,
            gravity: self.gravity,
            integrator: self.integrator,
            control: self.control,
            energy_guard: self.energy_guard,
            terms: TermsChoice::Given(terms),
            _marker: PhantomData,
        }
    }

    /// The terms to run (and, for the checkpoint's fingerprint, their
    /// parameters where the configuration does not hold them), with the
    /// configuration made to say what runs.
    fn take_terms(choice: TermsChoice<T>, config: &mut SphConfig) -> Result<(T, String), SpedError> {
        let (terms, fingerprint) = match choice {
            TermsChoice::Standard(from_config) => (from_config(config), String::new()),
            TermsChoice::Given(terms) => {
                (config.viscosity, config.artificial_stress, config.xsph) = (None, None, None);
                let fingerprint = format!("{terms:?}");
                (terms, fingerprint)
            }
        };
        terms.validate()?;
        Ok((terms, fingerprint))
    }

    /// The time-step control and the energy guard's limit.
    fn validate_run_options(&self) -> Result<(), SpedError> {
        self.control.validate()?;
        if let Some(limit) = self.energy_guard {
            sped_math::error::require_positive("SimulationBuilder", "energy_guard", limit)?;
        }
        Ok(())
    }

    /// Validate, sort the particles by material and Z-order, and evaluate
    /// the initial derivatives.
    pub fn build(mut self) -> Built<D, K, E, R, G, I, N, T> {
        self.config = self.config.resolved(R::HAS_DEVIATORIC_STRESS);
        self.validate_run_options()?;
        let (terms, terms_fingerprint) = Self::take_terms(self.terms, &mut self.config)?;
        self.config.validate()?;
        let mut particles = self.particles;
        if particles.is_empty() {
            return Err(SpedError::Configuration(
                "the scene holds no particles: add a body (a shape larger than its particle spacing)".into(),
            ));
        }
        particles.validate()?;
        if self.materials.is_empty() {
            return Err(SpedError::Configuration("a scene needs at least one material".into()));
        }
        for (i, &m) in particles.material.iter().enumerate() {
            if m as usize >= self.materials.len() {
                return Err(SpedError::InvalidParticle {
                    particle: i,
                    field: "material",
                    value: m as f64,
                    expected: "an index into the materials",
                });
            }
        }
        check_coincident(&particles)?;
        check_unique_ids(&particles.id)?;
        let order = material_morton_order(&particles);
        particles.permute(&order);
        let mut ranges = Vec::with_capacity(self.materials.len());
        let mut start = 0;
        for m in 0..self.materials.len() as u32 {
            let end = start + particles.material[start..].iter().take_while(|&&k| k == m).count();
            ranges.push(start..end);
            start = end;
        }
        let names = self.materials.iter().map(|m| m.name.clone()).collect();
        let mut system =
            SphSystem::new(particles, self.materials, ranges, self.config, self.gravity, N::default(), terms);
        // (The first evaluation counts in the wall time, as its stage times
        // count in the stage times.)
        let start = Instant::now();
        system.derivatives(0.0)?;
        let first_evaluation = start.elapsed().as_secs_f64();
        let initial = system.conserved();
        Ok(Simulation {
            system,
            integrator: self.integrator,
            control: self.control,
            observers: Vec::new(),
            material_names: names,
            initial,
            last_dt: 0.0,
            last_criterion: Criterion::Fixed,
            energy_guard: self.energy_guard,
            wall_seconds: first_evaluation,
            dirty: false,
            checkpointing: None,
            interrupt: None,
            time: 0.0,
            step: 0,
            terms_fingerprint,
        })
    }
}

impl<D, K, E, R, G, I, N, T> SimulationBuilder<D, K, E, R, G, I, N, T>
where
    D: Dimension,
    K: Kernel,
    E: EquationOfState,
    R: Rheology,
    G: Gravity,
    I: Integrator,
    N: NeighbourSearch,
    T: PairTerm,
{
    /// Continue the run that wrote `checkpoint`, bit for bit, instead of
    /// starting from the builder's particles (pass `Particles::new()`).
    ///
    /// The builder must describe the same scene: dimension, kernel,
    /// materials, SPH options, gravity model, integrator and neighbour
    /// search are checked against the checkpoint, and a mismatch is a
    /// [`SpedError::Checkpoint`] naming it. The time-step controller, with
    /// its memory of the last step, comes from the checkpoint (it is part
    /// of the state); the energy guard and the observers are the caller's.
    /// No derivative is evaluated: the stored ones are those the next step
    /// starts from.
    pub fn resume(mut self, checkpoint: &crate::checkpoint::Checkpoint) -> Built<D, K, E, R, G, I, N, T> {
        self.config = self.config.resolved(R::HAS_DEVIATORIC_STRESS);
        use crate::checkpoint::decode_conserved;
        let (terms, terms_fingerprint) = Self::take_terms(self.terms, &mut self.config)?;
        self.config.validate()?;
        if let Some(limit) = self.energy_guard {
            sped_math::error::require_positive("SimulationBuilder", "energy_guard", limit)?;
        }
        let expected = crate::checkpoint::header_of::<Models<D, K, E, R, G, I, N, T>>(
            &self.materials,
            &self.config,
            &terms_fingerprint,
            &self.gravity,
            &self.integrator,
            (checkpoint.header.particles, checkpoint.header.time, checkpoint.header.step),
        );
        let h = &checkpoint.header;
        let mismatch = |what: &str, got: String, want: String| {
            Err(SpedError::Checkpoint {
                path: checkpoint.source().to_string(),
                message: format!("the checkpoint was written with {what} {got}; this simulation has {want}"),
            })
        };
        if h.dimension != expected.dimension {
            return mismatch("dimension", h.dimension.to_string(), expected.dimension.to_string());
        }
        for (what, got, want) in [
            ("kernel", &h.kernel, &expected.kernel),
            ("equation of state", &h.eos, &expected.eos),
            ("rheology", &h.rheology, &expected.rheology),
            ("gravity", &h.gravity, &expected.gravity),
            ("integrator", &h.integrator, &expected.integrator),
            ("neighbour search", &h.search, &expected.search),
        ] {
            if got != want {
                return mismatch(what, got.clone(), want.clone());
            }
        }
        if h.materials != expected.materials {
            return mismatch("material count", h.materials.to_string(), expected.materials.to_string());
        }
        if h.fingerprint != expected.fingerprint {
            return mismatch(
                "materials and SPH options of fingerprint",
                format!("{:016x}", h.fingerprint),
                format!("{:016x} (a parameter differs)", expected.fingerprint),
            );
        }
        let n = h.particles;
        let n_materials = self.materials.len();
        let names = self.materials.iter().map(|m| m.name.clone()).collect();
        let mut system = SphSystem::new(
            Particles::new(),
            self.materials,
            Vec::new(),
            self.config,
            self.gravity,
            N::default(),
            terms,
        );
        let bad = |e: sped_math::bytes::DecodeError| SpedError::Checkpoint {
            path: checkpoint.source().to_string(),
            message: e.to_string(),
        };
        let mut d = sped_math::bytes::Decoder::new(&checkpoint.state);
        let (time, step) = (d.f64().map_err(bad)?, d.u64().map_err(bad)?);
        system.restore_state(&mut d, n).map_err(bad)?;
        let initial = decode_conserved(&mut d).map_err(bad)?;
        let control = TimeStepControl::decode(&mut d).map_err(bad)?;
        let last_dt = d.f64().map_err(bad)?;
        let code = d.u8().map_err(bad)?;
        let last_criterion =
            Criterion::from_code(code).ok_or_else(|| bad(d.error(format!("criterion code {code}"))))?;
        let dirty = d.u8().map_err(bad)? != 0;
        let mut integrator = self.integrator;
        let blob = d.blob().map_err(bad)?;
        let mut id = sped_math::bytes::Decoder::new(blob);
        integrator.restore_state(&mut id).map_err(bad)?;
        if d.remaining() != 0 {
            return Err(bad(d.error("trailing bytes in the state block")));
        }
        // The store was sorted by material when the run was built.
        let material = &system.particles().material;
        let mut ranges = Vec::with_capacity(n_materials);
        let mut start = 0;
        for m in 0..n_materials as u32 {
            let end = start + material[start..].iter().take_while(|&&k| k == m).count();
            ranges.push(start..end);
            start = end;
        }
        if start != n {
            return Err(SpedError::Checkpoint {
                path: checkpoint.source().to_string(),
                message: format!("particle {start} has material {} out of order or out of range", material[start]),
            });
        }
        system.restored(ranges, checkpoint.stage_times);
        system.set_neighbour_rebuilds(checkpoint.neighbour_rebuilds);
        Ok(Simulation {
            system,
            integrator,
            control,
            observers: Vec::new(),
            material_names: names,
            initial,
            last_dt,
            last_criterion,
            energy_guard: self.energy_guard,
            wall_seconds: checkpoint.wall_seconds,
            dirty,
            checkpointing: None,
            interrupt: None,
            time,
            step,
            terms_fingerprint,
        })
    }
}

/// Ids are each particle's identity: snapshots write their rows in id
/// order and a renumbering tracks particles by them, so two particles may
/// not share one.
fn check_unique_ids(id: &[u64]) -> Result<(), SpedError> {
    let mut order: Vec<usize> = (0..id.len()).collect();
    order.sort_unstable_by_key(|&i| (id[i], i));
    for w in order.windows(2) {
        if id[w[0]] == id[w[1]] {
            return Err(SpedError::InvalidParticle {
                particle: w[1],
                field: "id",
                value: id[w[1]] as f64,
                expected: "unique (another particle has this id)",
            });
        }
    }
    Ok(())
}

/// Reject two particles at one position (the kernel gradient of a pair at
/// zero distance is undefined and the pair would never separate).
fn check_coincident<S: RheologyState>(p: &Particles<S>) -> Result<(), SpedError> {
    // Exactly equal positions, whatever the material and the sort order: a
    // hash of the coordinates' bits (−0 taken as +0; NaN was refused
    // before). Indices are the caller's (the check runs before the sort).
    let key = |x: DVec3| [x.x + 0.0, x.y + 0.0, x.z + 0.0].map(f64::to_bits);
    let mut seen = std::collections::HashMap::with_capacity(p.len());
    for (i, &x) in p.position.iter().enumerate() {
        if let Some(first) = seen.insert(key(x), i) {
            return Err(SpedError::CoincidentParticles { first, second: i, x: x.x, y: x.y, z: x.z });
        }
    }
    Ok(())
}

/// Why a run ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StopReason {
    /// The end time was reached.
    EndTime,
    /// The step budget was used.
    MaxSteps,
    /// The user's stop condition said so.
    Condition,
    /// The flag of [`Simulation::interrupt_on`] was raised (a signal, say):
    /// the run stopped at the end of the step it was raised in.
    Interrupted,
}

/// Summary of one run.
#[derive(Copy, Clone, Debug)]
pub struct RunSummary {
    /// Steps taken in this run.
    pub steps: u64,
    /// Simulated time at the end.
    pub time: f64,
    /// Wall-clock seconds of this run.
    pub wall_seconds: f64,
    /// Why it stopped.
    pub reason: StopReason,
}

struct Scheduled<S> {
    schedule: Schedule,
    observer: Box<dyn Observer<S>>,
}

/// A running simulation.
pub struct Simulation<S: Scheme> {
    system: SphSystem<S>,
    integrator: S::Integrator,
    control: TimeStepControl,
    observers: Vec<Scheduled<StateOf<S>>>,
    material_names: Vec<String>,
    initial: Conserved,
    last_dt: f64,
    last_criterion: Criterion,
    energy_guard: Option<f64>,
    wall_seconds: f64,
    dirty: bool,
    checkpointing: Option<crate::observer::Checkpointing>,
    /// Raised from outside (a signal handler) to stop the run at the end of
    /// the current step.
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// The clock: simulated time and steps taken (the simulation alone
    /// advances them).
    time: f64,
    step: u64,
    /// The given terms' parameters, for the checkpoint's fingerprint (empty
    /// for the standard terms: the configuration holds theirs).
    terms_fingerprint: String,
}

/// An error of an evaluation, with the step it happened in (the system
/// evaluates states; the steps are counted here).
fn in_step(e: SpedError, at: u64) -> SpedError {
    match e {
        SpedError::NonFinite { particle, id, field, value, time, .. } => {
            SpedError::NonFinite { particle, id, field, value, step: at, time }
        }
        other => other,
    }
}

impl<S: Scheme> std::fmt::Debug for Simulation<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.system.particles().len())
            .field("time", &self.time)
            .field("step", &self.step)
            .finish()
    }
}

impl<S: Scheme> Simulation<S> {
    /// The particles (in the store's current order; see [`Particles::id`]).
    pub fn particles(&self) -> &Particles<StateOf<S>> {
        self.system.particles()
    }

    /// The pair terms' state of each particle, in the store's order
    /// ([`PairTerm::State`]: a time-dependent viscosity's `α`).
    pub fn term_state(&self) -> &[TermStateOf<S>] {
        self.system.term_state()
    }

    /// Mutable access to the particles between steps (e.g. to prescribe a
    /// boundary velocity). Derivatives are re-evaluated before the next step.
    pub fn particles_mut(&mut self) -> &mut Particles<StateOf<S>> {
        self.dirty = true;
        self.system.particles_mut()
    }

    /// Accelerations of the last evaluation.
    pub fn accelerations(&self) -> &[DVec3] {
        self.system.accelerations()
    }

    /// `du/dt` of each particle in the last evaluation (in the store's order,
    /// as [`Simulation::accelerations`]).
    pub fn energy_rates(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.system.energy_rates()
    }

    /// The materials.
    pub fn materials(&self) -> &[Material<S::Eos, S::Rheology>] {
        self.system.materials()
    }

    /// The SPH options (with [`crate::KernelCorrection::Auto`] resolved).
    pub fn config(&self) -> &SphConfig {
        self.system.config()
    }

    /// The terms of the right-hand side beside the stress divergence.
    pub fn terms(&self) -> &S::Terms {
        self.system.terms()
    }

    /// Seconds spent in each stage of the right-hand side so far.
    pub fn stage_times(&self) -> crate::diagnostics::StageTimes {
        self.system.stage_times()
    }

    /// The torque `Σ m x × g` of the self-gravity in the last evaluation.
    /// Exact pairwise gravity exerts none; integrated over time this is the
    /// gravity approximation's (Barnes–Hut's) share of the change in angular
    /// momentum. Zero without gravity.
    pub fn gravity_torque(&self) -> DVec3 {
        self.system.gravity_torque()
    }

    /// The time integral of [`Simulation::gravity_torque`] as the kicks
    /// applied it since the start of the run (kept in checkpoints): the
    /// gravity approximation's share of `L(t) − L(0)`.
    pub fn gravity_angular_impulse(&self) -> DVec3 {
        self.system.gravity_angular_impulse()
    }

    /// The internal energy the metered terms (`sped_sph::terms::Metered`:
    /// the collision's artificial viscosity) have made since the start of
    /// the run (J; kept in checkpoints; zero without a metered term).
    pub fn dissipated_energy(&self) -> f64 {
        self.system.dissipated_energy()
    }

    /// The rate at which the metered terms heat the particles at the last
    /// evaluation, `Σ m_i q_i` (W; zero without a metered term).
    pub fn dissipation_power(&self) -> f64 {
        self.system.dissipation_power()
    }

    /// The work the deviatoric stress has done on the internal energy since
    /// the start of the run, `∫ Σ m S : ∇v / ρ dt` (J; kept in checkpoints;
    /// zero without deviatoric stress): the elastic energy it holds plus
    /// what yielding has dissipated.
    pub fn deviatoric_work(&self) -> f64 {
        self.system.deviatoric_work()
    }

    /// The gravity model.
    pub fn gravity(&self) -> &S::Gravity {
        self.system.gravity()
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Derivative evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.system.evaluations()
    }

    /// Neighbour-list rebuilds so far.
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.system.neighbour_rebuilds()
    }

    /// The neighbour search (its lists hold the pairs of the last build, in
    /// the particles' numbering at that build: a renumbering, see
    /// [`Simulation::reorder`], leaves them stale until the next step
    /// rebuilds them).
    pub fn neighbour_search(&self) -> &S::Search {
        self.system.search()
    }

    /// The raw time-step limits of the last evaluation, from which the next
    /// step is chosen (each with the index of the particle that set it, in
    /// the present numbering).
    pub fn step_limits(&self) -> StepLimits {
        self.system.step_limits()
    }

    /// Length and limiting criterion of the last step.
    pub fn last_step(&self) -> (f64, Criterion) {
        (self.last_dt, self.last_criterion)
    }

    /// Conserved totals now.
    pub fn conserved(&self) -> Conserved {
        self.system.conserved()
    }

    /// Conserved totals at the start.
    pub fn initial_conserved(&self) -> Conserved {
        self.initial
    }

    /// Total wall-clock seconds spent evaluating and stepping (the first
    /// evaluation at build, every run since, observers and checkpoints
    /// included), over all sittings of a resumed run.
    pub fn wall_seconds(&self) -> f64 {
        self.wall_seconds
    }

    /// The time-step controller.
    pub fn time_step_control(&self) -> &TimeStepControl {
        &self.control
    }

    /// Write a checkpoint to `path` on `every` and at the end of each run
    /// (atomically; each replaces the last), with `user_data` stored in
    /// it. A failed write stops the run with [`SpedError::Io`].
    pub fn checkpoint_every(
        &mut self,
        path: impl Into<std::path::PathBuf>,
        every: crate::observer::CheckpointEvery,
        user_data: Vec<u8>,
    ) -> &mut Self {
        let user_data = crate::observer::CheckpointUserData::new(user_data);
        self.checkpointing =
            Some(crate::observer::Checkpointing { path: path.into(), every, user_data, last_wall: Instant::now() });
        self
    }

    /// The user data of the scheduled checkpoints, to change while the
    /// simulation runs; `None` without [`Simulation::checkpoint_every`].
    pub fn checkpoint_user_data(&self) -> Option<crate::observer::CheckpointUserData> {
        self.checkpointing.as_ref().map(|c| c.user_data.clone())
    }

    fn write_scheduled_checkpoint(&mut self) -> Result<(), SpedError> {
        if let Some(c) = &self.checkpointing {
            self.write_checkpoint(&c.path, &c.user_data.get())?;
        }
        if let Some(c) = &mut self.checkpointing {
            c.last_wall = Instant::now();
        }
        Ok(())
    }

    /// Stop each run at the end of the step during which `flag` is raised
    /// (from a signal handler or another thread), with
    /// [`StopReason::Interrupted`]: the observers' end and the end-of-run
    /// checkpoint of [`Simulation::checkpoint_every`] still run, so the run
    /// can be resumed from where it stopped. A flag raised before a run
    /// stops it before its first step; the simulation never lowers it.
    pub fn interrupt_on(&mut self, flag: std::sync::Arc<std::sync::atomic::AtomicBool>) -> &mut Self {
        self.interrupt = Some(flag);
        self
    }

    /// Run `observer` on `schedule` (and at the start and end of each run).
    pub fn observe(&mut self, schedule: Schedule, observer: impl Observer<StateOf<S>> + 'static) -> &mut Self {
        self.observers.push(Scheduled { schedule, observer: Box::new(observer) });
        self
    }

    /// Bytes held per particle by the store, the solver's work arrays and the
    /// neighbour search.
    pub fn bytes_per_particle(&self) -> f64 {
        self.system.bytes() as f64 / self.system.particles().len().max(1) as f64
    }

    /// Re-evaluate every derivative at the current state (neighbour lists,
    /// both SPH passes, gravity, checks, limits) without advancing; for
    /// benchmarks and for inspecting rates.
    pub fn evaluate(&mut self) -> Result<(), SpedError> {
        let t = self.time;
        self.system.derivatives(t).map_err(|e| in_step(e, self.step))
    }

    /// Force the neighbour lists to be rebuilt at the next evaluation.
    pub fn invalidate_neighbours(&mut self) {
        self.system.invalidate_neighbours();
    }

    /// Renumber the particles along the Z-order curve within each material
    /// now, as [`SphConfig::reorder_every`] does every so many steps: each
    /// particle's neighbours come close to it in memory again. The run goes
    /// on as it would have but for the order of the sums over neighbours
    /// (round-off). Returns whether the order changed; the ids
    /// ([`Particles::id`]) stay with the particles.
    pub fn reorder(&mut self) -> bool {
        self.system.reorder()
    }

    /// Renumber the particles in an order of the caller's: particle `k`
    /// becomes what particle `order[k]` is now. `order` must be a
    /// permutation of the particles that puts a particle of the same
    /// material at every place (the store keeps each material together).
    /// Everything the particles carry moves with them, as in
    /// [`Simulation::reorder`].
    pub fn renumber(&mut self, order: &[usize]) -> Result<(), SpedError> {
        let p = self.system.particles();
        let n = p.len();
        if order.len() != n {
            return Err(SpedError::Configuration(format!(
                "renumber: the order has {} entries for {n} particles",
                order.len()
            )));
        }
        let mut seen = vec![false; n];
        for (k, &i) in order.iter().enumerate() {
            if i >= n || seen[i] || p.material[i] != p.material[k] {
                return Err(SpedError::InvalidParticle {
                    particle: k,
                    field: "order",
                    value: i as f64,
                    expected: "a permutation of the particles that keeps each material's places",
                });
            }
            seen[i] = true;
        }
        self.system.permute(order);
        Ok(())
    }

    /// One step: choose `dt` (not beyond `end`), advance, check.
    pub fn step(&mut self) -> Result<(), SpedError> {
        self.step_until(f64::INFINITY)
    }

    fn step_until(&mut self, end: f64) -> Result<(), SpedError> {
        if self.dirty {
            self.system.invalidate_neighbours();
            let t = self.time;
            self.system.derivatives(t).map_err(|e| in_step(e, self.step))?;
            self.dirty = false;
        }
        let limits = self.system.step_limits();
        let t = self.time;
        let step = self.step;
        let ids = &self.system.particles().id;
        let (mut dt, mut crit, _) = self.control.next(&limits).map_err(|source| {
            let id = ids.get(source.particle).copied();
            SpedError::TimeStep { step, time: t, id, source }
        })?;
        if t + dt > end {
            dt = end - t;
            crit = Criterion::Maximum;
        } else if t + 1.5 * dt > end {
            // Split the remainder evenly rather than leave a sliver.
            dt = 0.5 * (end - t);
        }
        let mut integ = self.integrator.clone();
        // On a pool thread: the step's many loops over all particles then
        // run inline where they are too short to split, instead of each being
        // handed from this thread to the pool and waited for (which cost
        // ~7 % of a 1 000-particle collision's wall time). Inline already
        // when called from a pool thread.
        let system = &mut self.system;
        rayon::scope(|_| integ.step(system, t, dt)).map_err(|e| in_step(e, step))?;
        self.integrator = integ;
        self.time = if t + dt >= end { end } else { t + dt };
        self.step += 1;
        self.last_dt = dt;
        self.last_criterion = crit;
        // Between steps, so that nothing a step holds is in the old order
        // (and a checkpoint written now is in the new one).
        let every = self.system.config().reorder_every;
        if every > 0 && self.step.is_multiple_of(every) {
            self.system.reorder();
        }
        if let (Some(limit), Some(energy)) = (self.energy_guard, self.system.guard_energy()) {
            let i = &self.initial;
            let scale = i.kinetic_energy + i.internal_energy.abs() + i.potential_energy.abs();
            if (energy - i.total_energy()).abs() > limit * scale.max(f64::MIN_POSITIVE) {
                return Err(SpedError::EnergyBlowUp { energy, initial: i.total_energy(), limit, step: self.step });
            }
        }
        Ok(())
    }

    fn info(&self, end: Option<f64>) -> StepInfo {
        StepInfo {
            time: self.time,
            step: self.step,
            dt: self.last_dt,
            criterion: self.last_criterion,
            conserved: self.system.conserved(),
            initial: self.initial,
            end_time: end,
            dissipated: self.system.dissipated_energy(),
            deviatoric_work: self.system.deviatoric_work(),
        }
    }

    fn notify(&mut self, end: Option<f64>, filter: impl Fn(&Schedule) -> bool, finish: bool) -> Result<(), SpedError> {
        if self.observers.is_empty() || !self.observers.iter().any(|o| finish || filter(&o.schedule)) {
            return Ok(());
        }
        let info = self.info(end);
        let obs = Observation { info, particles: self.system.particles(), materials: &self.material_names };
        for o in &mut self.observers {
            let r = if finish {
                o.observer.observe(&obs).and_then(|_| o.observer.finish(&obs))
            } else if filter(&o.schedule) {
                o.observer.observe(&obs)
            } else {
                Ok(())
            };
            r.map_err(|message| SpedError::Observer { name: o.observer.name().to_string(), message })?;
        }
        Ok(())
    }

    /// Run until simulated time `end`.
    pub fn run_until(&mut self, end: f64) -> Result<RunSummary, SpedError> {
        self.run(Some(end), None, |_, _| false)
    }

    /// Run `n` steps.
    pub fn run_steps(&mut self, n: u64) -> Result<RunSummary, SpedError> {
        self.run(None, Some(n), |_, _| false)
    }

    /// Run until `end` (if given), `max_steps` (if given) or until `stop`
    /// returns true after a step, whichever comes first.
    ///
    /// `stop` runs after every step, so its [`StepInfo`] carries time, step,
    /// `dt` and criterion but not the conserved totals (`conserved` is zero:
    /// summing them every step would cost a pass over all particles); call
    /// [`Simulation::conserved`] or use an observer for those. Each step's
    /// order: the step, the observers due, `stop`, then the checkpoint due
    /// (which stores what `stop` set through
    /// [`Simulation::checkpoint_user_data`]).
    pub fn run(
        &mut self,
        end: Option<f64>,
        max_steps: Option<u64>,
        mut stop: impl FnMut(&StepInfo, &Particles<StateOf<S>>) -> bool,
    ) -> Result<RunSummary, SpedError> {
        if let Some(e) = end {
            // (A NaN end is never reached: the run would not stop.)
            if e.is_nan() || e == f64::INFINITY {
                return Err(sped_math::ParameterError::new(
                    "Simulation::run",
                    "end",
                    e,
                    "a finite time (None: no end)",
                )
                .into());
            }
        }
        let start = Instant::now();
        // Wall time so far, kept current each step: a checkpoint written
        // mid-run stores the time its stage times were measured in.
        let wall_before = self.wall_seconds;
        let first_step = self.step;
        self.notify(end, |_| true, false)?;
        let reason = loop {
            if self.interrupt.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                break StopReason::Interrupted;
            }
            if let Some(e) = end
                && self.time >= e
            {
                break StopReason::EndTime;
            }
            if let Some(m) = max_steps
                && self.step - first_step >= m
            {
                break StopReason::MaxSteps;
            }
            let t0 = self.time;
            self.step_until(end.unwrap_or(f64::INFINITY))?;
            self.wall_seconds = wall_before + start.elapsed().as_secs_f64();
            let (step, t1) = (self.step, self.time);
            self.notify(end, |s| s.due(step, t0, t1), false)?;
            let info = StepInfo {
                time: t1,
                step,
                dt: self.last_dt,
                criterion: self.last_criterion,
                conserved: Conserved::default(),
                initial: self.initial,
                end_time: end,
                dissipated: 0.0,
                deviatoric_work: 0.0,
            };
            if stop(&info, self.system.particles()) {
                break StopReason::Condition;
            }
            // (After the stop condition, which may have set the user data
            // this step's checkpoint stores.)
            if self.checkpointing.as_ref().is_some_and(|c| c.due(step, t0, t1)) {
                self.write_scheduled_checkpoint()?;
            }
        };
        self.notify(end, |_| false, true)?;
        let wall = start.elapsed().as_secs_f64();
        self.wall_seconds = wall_before + wall;
        self.write_scheduled_checkpoint()?;
        Ok(RunSummary { steps: self.step - first_step, time: self.time, wall_seconds: wall, reason })
    }

    /// The state block of a checkpoint: everything the next step depends on.
    fn encode_state(&self) -> Vec<u8> {
        use sped_math::bytes::Encoder;
        let mut e = Encoder::new();
        // The clock first, then the system (the layout of format 3).
        e.f64(self.time);
        e.u64(self.step);
        self.system.encode_state(&mut e);
        crate::checkpoint::encode_conserved(&mut e, &self.initial);
        self.control.encode(&mut e);
        e.f64(self.last_dt);
        e.u8(self.last_criterion.code());
        e.u8(self.dirty as u8);
        let mut i = Encoder::new();
        self.integrator.save_state(&mut i);
        e.blob(i.bytes());
        e.into_bytes()
    }

    /// A checkpoint of the whole state, with `user_data` stored beside it
    /// (e.g. the scene file the run came from); see [`crate::checkpoint`].
    pub fn checkpoint_bytes(&self, user_data: &[u8]) -> Vec<u8> {
        let p = &self.system;
        let header = crate::checkpoint::header_of::<S>(
            p.materials(),
            p.config(),
            &self.terms_fingerprint,
            p.gravity(),
            &self.integrator,
            (p.particles().len(), self.time, self.step),
        );
        crate::checkpoint::assemble(
            &header,
            &self.encode_state(),
            self.wall_seconds,
            &p.stage_times(),
            p.neighbour_rebuilds(),
            user_data,
        )
    }

    /// Write a checkpoint to `path` atomically (a temporary file, synced,
    /// then renamed over the old one: a crash leaves the old checkpoint or
    /// the new one, never a mix).
    pub fn write_checkpoint(&self, path: impl AsRef<std::path::Path>, user_data: &[u8]) -> Result<(), SpedError> {
        let path = path.as_ref();
        let bytes = self.checkpoint_bytes(user_data);
        crate::snapshot::write_atomic(path, |w| w.write_all(&bytes))
            .map_err(|source| SpedError::Io { path: path.display().to_string(), source })
    }

    /// The hash of the checkpoint's state block: every particle field, the
    /// derivatives, limits, controller, counters and model state. Equal
    /// digests mean the two runs will go on identically.
    pub fn state_digest(&self) -> u64 {
        sped_math::bytes::fnv1a(&self.encode_state())
    }

    /// A hash of the bit patterns of every evolved field (positions,
    /// velocities, masses, densities, energies, stresses, smoothing lengths,
    /// rheology state, the terms' state) in persistent-id order: equal hashes mean
    /// bit-identical states.
    pub fn state_hash(&self) -> u64 {
        let p = self.system.particles();
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_unstable_by_key(|&i| p.id[i]);
        let mut h = HASH_SEED;
        let terms = self.system.term_state();
        for &i in &order {
            p.hash_particle(i, &mut h);
            let s = &terms[i];
            crate::diagnostics::hash_f64(&mut h, (0..TermStateOf::<S>::FIELD_COUNT).map(|k| s.field(k)));
        }
        h
    }
}
