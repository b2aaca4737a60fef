//! The SPH system: particle store, models, and the right-hand side.
//!
//! One evaluation, in order (each stage a gather loop: particle `i` writes
//! only its own outputs, so parallel results equal serial ones):
//! 1. smoothing lengths (if they follow density) and neighbour lists
//!    (rebuilt only when the Verlet skin is used up);
//! 2. density by summation (if chosen);
//! 3. pass 1, per material range: velocity gradient and `dρ/dt`, then the
//!    EOS (`P`, `c`) and the rheology (`dS/dt`, effective stress), then
//!    `σ/ρ²` and the artificial stress of the particle;
//! 4. pass 2: acceleration, `du/dt`, viscosity, artificial stress, XSPH;
//! 5. gravity;
//! 6. checks (finite state) and time-step limits.
//!
//! Passes 1 and 2 are in `passes.rs`, the checkpoint codec in `state_codec.rs`.

use crate::config::{DensityMode, KernelCorrection, SmoothingMode, SphConfig};
use crate::diagnostics::{Conserved, ordered_sum_index, ordered_sum_vec};
use crate::error::SpedError;
use crate::material::Material;
use crate::neighbours::NeighbourSearch;
use crate::particles::{ParticleKind, Particles};
use crate::scheme::{EosStateOf, Scheme, StateOf, TermStateOf};
use crate::terms::PairTerm;
use rayon::prelude::*;
use sped_eos::{EosState, EquationOfState};
use sped_gravity::{Gravity, Sources};
use sped_integrators::{StepLimit, StepLimits, System};
use sped_kernels::Kernel;
use sped_math::{DVec3, Dimension, SymTensor, Tensor3};
use sped_rheology::{Rheology, RheologyState};
use std::ops::Range;

mod passes;
#[cfg(test)]
mod reference;
mod state_codec;
mod stress_divergence;
pub(crate) use stress_divergence::PairStress;

/// Minimum particles per rayon task: below this, splitting costs more than
/// it saves.
const MIN_LEN: usize = 64;

/// Minimum particles per rayon task for the per-particle loops that do tens
/// of nanoseconds of work each (the finite-state check and time-step
/// limits; the kick's fields with the EOS and the plastic return): these
/// split even at 2 × 1 000 particles (a material range of 1 000 per body),
/// where the streaming loops (`v += a dt`, a few nanoseconds per particle)
/// stay whole below 4 096.
const FIELD_MIN_LEN: usize = 256;

const IDENTITY3: Tensor3 = Tensor3 { m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };

/// What pass 2 reads of each neighbour (written by pass 1): the stress
/// divergence's share, the scalars every pair reads, and the terms' records
/// (nothing for a scene without terms).
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct Neighbour<T> {
    /// The particle's stress as its neighbours' pair terms read it.
    pub stress: PairStress,
    /// EOS sound speed.
    pub sound_speed: f64,
    /// Density.
    pub density: f64,
    /// Mass.
    pub mass: f64,
    /// Smoothing length.
    pub smoothing_length: f64,
    /// The terms' records ([`PairTerm::Record`]).
    pub terms: T,
}

/// The interacting pairs of the current evaluation (inside the support, not
/// merely inside the Verlet list), with the kernel values pass 1 computed, so
/// pass 2 spends no square root, division or kernel evaluation on them.
/// Laid out like the neighbour lists (a pair is a listed neighbour): particle
/// `i` owns slots `start[i] .. start[i] + count[i]` of the lists' offsets
/// ([`NeighbourLists::slots`](crate::NeighbourLists::slots)).
#[derive(Clone, Debug, Default)]
struct Pairs {
    /// The lists' layout the slots follow.
    layout: u64,
    count: Vec<u32>,
    index: Vec<u32>,
    /// `(1/r) ∂W/∂r` at `h̄_ij`.
    gradient: Vec<f64>,
    /// `W(r, h̄_ij)`.
    kernel: Vec<f64>,
}

impl Pairs {
    /// Follow the lists' slots: `slots` the lists' offsets (`n + 1`).
    fn follow(&mut self, slots: &[usize], layout: u64) {
        let n = slots.len() - 1;
        let len = slots[n];
        if self.layout != layout || self.count.len() != n || self.index.len() < len {
            self.layout = layout;
            self.count.resize(n, 0);
            if self.index.len() < len {
                // Exactly the lists' slots (see `NeighbourLists`).
                let more = len - self.index.len();
                self.index.reserve_exact(more);
                self.gradient.reserve_exact(more);
                self.kernel.reserve_exact(more);
                self.index.resize(len, 0);
                self.gradient.resize(len, 0.0);
                self.kernel.resize(len, 0.0);
            }
        }
    }
}

/// Per-particle results of pass 1 used by the particle itself.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct Pass1 {
    /// `dS/dt`.
    pub stress_rate: SymTensor,
    /// `dρ/dt`.
    pub density_rate: f64,
    /// Longitudinal elastic wave speed `c_L` (the scale of the stress-change
    /// limit of the step).
    pub longitudinal_speed: f64,
}

/// What pass 1 finds of a particle that only pass 2 of the same particle
/// reads (apart from [`Pass1`], which the kicks and the step limits stream
/// through and which stays in one cache line).
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct OwnTerms {
    /// The wave speed at the head of the Courant limit's signal speed:
    /// `c_L`, or `c` where the rheology carries no shear
    /// ([`Material::signal_speed`]); `c` with [`crate::SignalSpeed::Bulk`].
    pub signal_longitudinal_speed: f64,
    /// `σ : ∇v / ρ`, the stress power per mass of the corrected velocity
    /// gradient ([`KernelCorrection::Consistent`]; zero otherwise).
    pub stress_power: f64,
    /// The particle's own share of the consistent momentum equation,
    /// `σ_i L_i Σ_j V_j ∇_i W_ij / ρ_i` (its neighbours' share is pass 2's;
    /// zero without [`KernelCorrection::Consistent`]).
    pub self_force: DVec3,
    /// `S : ∇v / ρ`, the deviatoric stress's power per mass (the energy
    /// budget's elastic–plastic channel; zero without deviatoric stress).
    pub deviatoric_power: f64,
}

/// Per-particle results of pass 2 besides the acceleration.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct Pass2 {
    /// `du/dt`.
    pub energy_rate: f64,
    /// Signal speed of the Courant limit.
    pub signal_speed: f64,
    /// Correction of the drift velocity (XSPH).
    pub drift: DVec3,
    /// The metered terms' share of `du/dt` ([`crate::terms::Metered`]).
    pub dissipation: f64,
}

/// The largest and second largest of the values two pairs `(largest,
/// second)` of disjoint sets stand for: the same pair whatever the order
/// of the reduction (parallel equals serial).
fn largest_two(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    if a.0 >= b.0 { (a.0, a.1.max(b.0)) } else { (b.0, b.1.max(a.0)) }
}

/// Neighbour-list bookkeeping for the Verlet skin.
#[derive(Clone, Debug, Default)]
struct ListState {
    built_position: Vec<DVec3>,
    /// Every particle's `h` at the build (empty where they were all
    /// `built_hmax`: the uniform case keeps no copy).
    built_h: Vec<f64>,
    built_hmax: f64,
    /// The search radius of the uniform case.
    radius: f64,
    /// Each particle's search radius `(κ + skin) h_i` where the smoothing
    /// lengths differ (empty otherwise).
    radii: Vec<f64>,
    valid: bool,
    rebuilds: u64,
}

/// The SPH system a `sped_core::Simulation` integrates.
#[derive(Debug)]
pub struct SphSystem<S: Scheme> {
    particles: Particles<StateOf<S>>,
    materials: Vec<Material<S::Eos, S::Rheology>>,
    ranges: Vec<Range<usize>>,
    config: SphConfig,
    gravity: S::Gravity,
    search: S::Search,
    acceleration: Vec<DVec3>,
    pass1: Vec<Pass1>,
    own: Vec<OwnTerms>,
    /// Kernel-gradient correction `L_i = M_i⁻ᵀ` of each particle with
    /// [`KernelCorrection::Full`], empty otherwise (72 B per particle that
    /// other scenes neither store nor stream).
    correction: Vec<Tensor3>,
    /// The terms of the right-hand side beside the stress divergence.
    terms: S::Terms,
    neighbour: Vec<Neighbour<<S::Terms as PairTerm>::Record>>,
    pairs: Pairs,
    pass2: Vec<Pass2>,
    state_rate: Vec<StateOf<S>>,
    /// The terms' state of each particle ([`PairTerm::State`]: empty of
    /// memory for terms without one), its rate from the last evaluation,
    /// and its value at the integrator's `save`.
    term_state: Vec<TermStateOf<S>>,
    term_rate: Vec<TermStateOf<S>>,
    saved_term_state: Vec<TermStateOf<S>>,
    stage_times: crate::diagnostics::StageTimes,
    /// `Σ m x × g` of the last evaluation's gravity (zero without gravity):
    /// exact pairwise gravity exerts none, so this is the approximation's
    /// (the tree's) share of the angular momentum error.
    gravity_torque: DVec3,
    /// `∫ Σ m x × g dt` as the kicks applied it: the gravity approximation's
    /// share of the change in angular momentum since the start.
    gravity_angular_impulse: DVec3,
    /// Its value at the integrator's `save` (a kick from the saved state
    /// replaces the predictor kicks since).
    saved_impulse: DVec3,
    /// `Σ m_i q_i` of the last evaluation, `q_i` the metered terms' heating
    /// ([`crate::terms::Metered`]; zero without one).
    dissipation_power: f64,
    /// `∫ Σ m q dt` as the kicks applied it (the energy the metered terms
    /// have turned into heat since the start), and its value at `save`.
    dissipated: f64,
    saved_dissipated: f64,
    /// `Σ m_i S_i : ∇v_i / ρ_i` of the last evaluation (zero without
    /// deviatoric stress), its integral as the kicks applied it (the work
    /// of the deviatoric stress since the start: elastic energy stored, or
    /// dissipated where the yield return takes it back), and its value at
    /// `save`.
    deviatoric_power: f64,
    deviatoric_work: f64,
    saved_deviatoric_work: f64,
    /// The chunk sums of the two powers' reproducible reductions (kept, so
    /// that a step allocates nothing).
    power_chunks: Vec<f64>,
    /// Self-gravity softened with smoothing lengths that follow the density:
    /// the field is computed before the passes, with `∂φ_i/∂h_i`, whose
    /// work enters the momentum equation as the isotropic stress
    /// `gravity_stress` (empty otherwise).
    softening_term: bool,
    gravity_field: Vec<DVec3>,
    dphi_dh: Vec<f64>,
    gravity_stress: Vec<f64>,
    volume: Vec<f64>,
    /// The state the integrators restart a step from (the drifted and
    /// kicked fields only: [`Particles::save_into`]).
    saved: Particles<StateOf<S>>,
    lists: ListState,
    limits: StepLimits,
    /// The time of the state last evaluated (a predicted state's within a
    /// step), for the errors that name it; the clock is the simulation's.
    evaluation_time: f64,
    evaluations: u64,
}

impl<S: Scheme> SphSystem<S> {
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn new(
        particles: Particles<StateOf<S>>,
        materials: Vec<Material<S::Eos, S::Rheology>>,
        ranges: Vec<Range<usize>>,
        config: SphConfig,
        gravity: S::Gravity,
        search: S::Search,
        terms: S::Terms,
    ) -> Self {
        let n = particles.len();
        let term_state = vec![terms.initial_state(); n];
        let softening_term =
            gravity.is_self_gravity() && matches!(config.smoothing, SmoothingMode::FollowDensity { .. });
        Self {
            particles,
            materials,
            ranges,
            config,
            gravity,
            search,
            acceleration: vec![DVec3::ZERO; n],
            pass1: vec![Pass1::default(); n],
            own: vec![OwnTerms::default(); n],
            correction: if keeps_correction(&config) { vec![IDENTITY3; n] } else { Vec::new() },
            terms,
            neighbour: vec![Neighbour::default(); n],
            pairs: Pairs::default(),
            pass2: vec![Pass2::default(); n],
            state_rate: vec![StateOf::<S>::default(); n],
            term_state,
            term_rate: vec![TermStateOf::<S>::default(); n],
            saved_term_state: Vec::new(),
            stage_times: Default::default(),
            gravity_torque: DVec3::ZERO,
            gravity_angular_impulse: DVec3::ZERO,
            dissipation_power: 0.0,
            dissipated: 0.0,
            saved_dissipated: 0.0,
            deviatoric_power: 0.0,
            deviatoric_work: 0.0,
            saved_deviatoric_work: 0.0,
            power_chunks: Vec::new(),
            saved_impulse: DVec3::ZERO,
            softening_term,
            gravity_field: Vec::new(),
            dphi_dh: Vec::new(),
            gravity_stress: Vec::new(),
            volume: vec![0.0; n],
            saved: Particles::new(),
            lists: ListState::default(),
            limits: StepLimits::default(),
            evaluation_time: 0.0,
            evaluations: 0,
        }
    }

    /// The particles (in the store's current order).
    pub fn particles(&self) -> &Particles<StateOf<S>> {
        &self.particles
    }

    /// The particles, to change between evaluations (the caller then
    /// invalidates what depends on them: `sped_core::Simulation::particles_mut`).
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn particles_mut(&mut self) -> &mut Particles<StateOf<S>> {
        &mut self.particles
    }

    /// `dv/dt` of the last evaluation.
    pub fn accelerations(&self) -> &[DVec3] {
        &self.acceleration
    }

    /// `du/dt` of the last evaluation.
    pub fn energy_rates(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.pass2.iter().map(|p| p.energy_rate)
    }

    /// The materials.
    pub fn materials(&self) -> &[Material<S::Eos, S::Rheology>] {
        &self.materials
    }

    /// The SPH options.
    pub fn config(&self) -> &SphConfig {
        &self.config
    }

    /// The pair terms.
    pub fn terms(&self) -> &S::Terms {
        &self.terms
    }

    /// The gravity model.
    pub fn gravity(&self) -> &S::Gravity {
        &self.gravity
    }

    /// The neighbour search.
    pub fn search(&self) -> &S::Search {
        &self.search
    }

    /// Seconds spent in each stage so far.
    pub fn stage_times(&self) -> crate::diagnostics::StageTimes {
        self.stage_times
    }

    /// `Σ m x × g` of the last evaluation's gravity.
    pub fn gravity_torque(&self) -> DVec3 {
        self.gravity_torque
    }

    /// `∫ Σ m x × g dt` as the kicks applied it.
    pub fn gravity_angular_impulse(&self) -> DVec3 {
        self.gravity_angular_impulse
    }

    /// The rate at which the metered terms ([`crate::terms::Metered`]: the
    /// artificial viscosity in a collision) heat the particles at the last
    /// evaluation, `Σ m_i q_i` (W; zero without a metered term).
    pub fn dissipation_power(&self) -> f64 {
        self.dissipation_power
    }

    /// The time integral of [`SphSystem::dissipation_power`] as the kicks
    /// applied the energy rates (J): the internal energy the metered terms
    /// have made since the start.
    pub fn dissipated_energy(&self) -> f64 {
        self.dissipated
    }

    /// The rate of work of the deviatoric stress at the last evaluation,
    /// `Σ m_i S_i : ∇v_i / ρ_i` (W; zero without deviatoric stress).
    pub fn deviatoric_power(&self) -> f64 {
        self.deviatoric_power
    }

    /// The time integral of [`SphSystem::deviatoric_power`] as the kicks
    /// applied the energy rates (J): the work the deviatoric stress has
    /// done on the internal energy since the start, the elastic energy it
    /// holds plus what yielding has dissipated (the rest of the internal
    /// energy's change, beside the metered terms' heat, is the pressure's).
    pub fn deviatoric_work(&self) -> f64 {
        self.deviatoric_work
    }

    /// The terms' state of each particle, in the store's order
    /// ([`PairTerm::State`]; `()` for terms without one).
    pub fn term_state(&self) -> &[TermStateOf<S>] {
        &self.term_state
    }

    /// Derivative evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// After a resume: the material ranges of the restored (sorted) store
    /// and the stage times of the earlier sittings.
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn restored(&mut self, ranges: Vec<Range<usize>>, stage_times: crate::diagnostics::StageTimes) {
        self.ranges = ranges;
        self.stage_times = stage_times;
    }

    /// Largest smoothing length.
    fn max_smoothing_length(&self) -> f64 {
        self.particles.smoothing_length.par_iter().with_min_len(4096).cloned().reduce(|| 0.0, f64::max)
    }

    /// Rebuild the neighbour lists if the skin may be used up.
    ///
    /// Each particle searches `r_i = κ h_i + skin · h_i` (capped at half a
    /// period), and a pair is listed within `(r_i + r_j)/2`, so a pair's
    /// skin is `skin · h̄_ij` of its own mean smoothing length (where every
    /// `h` is the same: one radius, `κ h + skin · h`).
    fn update_neighbours(&mut self) -> Result<(), SpedError> {
        let p = &self.particles;
        let hmax = self.max_smoothing_length();
        let support = S::Kernel::SUPPORT * hmax;
        let per = self.config.periodic;
        let lengths = per.lengths();
        for k in 0..3 {
            if lengths[k] > 0.0 && lengths[k] < 2.0 * support {
                return Err(SpedError::Configuration(format!(
                    "periodic axis {k} has length {:e}, less than twice the kernel support {:e}: \
                     minimum-image pairs would be ambiguous",
                    lengths[k], support
                )));
            }
        }
        let kappa = S::Kernel::SUPPORT;
        let need = if !self.lists.valid || self.lists.built_position.len() != p.len() {
            true
        } else if self.lists.built_h.is_empty() {
            // Uniform `h` at the build. A pair not listed was at least
            // `radius` apart; it comes within the support only once it has
            // closed by the skin less the support's growth, which takes the
            // two particles' displacements together: at most the two
            // largest (of two different particles). One debris particle
            // flying fast no longer rebuilds the lists twice as often as
            // the rest need.
            let skin = self.lists.radius - kappa * self.lists.built_hmax;
            let (first, second) = self.largest_two_moves(|_, d2| d2);
            first.sqrt() + second.max(0.0).sqrt() + kappa * (hmax - self.lists.built_hmax).max(0.0) >= skin
        } else {
            // Per pair: unlisted, `i, j` were at least `(r_i + r_j)/2`
            // apart, and interact once closer than `κ (h_i + h_j)/2`, so no
            // pair can have come within reach while
            // `e_i + e_j < 0` for every two particles, with
            // `e_i = d_i + κ max(h_i − h_i⁰, 0)/2 − (r_i − κ h_i⁰)/2`:
            // the two largest `e` decide.
            let (h, h0, radii) = (&p.smoothing_length, &self.lists.built_h, &self.lists.radii);
            let (first, second) = self.largest_two_moves(|i, d2| {
                d2.sqrt() + 0.5 * kappa * (h[i] - h0[i]).max(0.0) - 0.5 * (radii[i] - kappa * h0[i])
            });
            first + second >= 0.0
        };
        if need {
            let skin = self.config.neighbour_skin;
            // Half a period caps the radius (the minimum image).
            let cap = (0..3).filter(|&k| lengths[k] > 0.0).map(|k| 0.5 * lengths[k]).fold(f64::INFINITY, f64::min);
            let h = &p.smoothing_length;
            let uniform = h.par_iter().with_min_len(4096).all(|&x| x == hmax);
            self.lists.built_position.clear();
            self.lists.built_position.extend_from_slice(&p.position);
            self.lists.built_hmax = hmax;
            let radii = if uniform {
                self.lists.built_h.clear();
                self.lists.radii.clear();
                self.lists.radius = (support + skin * hmax).min(cap);
                crate::neighbours::SearchRadii::Uniform(self.lists.radius)
            } else {
                self.lists.built_h.clear();
                self.lists.built_h.extend_from_slice(h);
                self.lists.radii.resize(h.len(), 0.0);
                self.lists
                    .radii
                    .par_iter_mut()
                    .zip(h.par_iter())
                    .with_min_len(4096)
                    .for_each(|(r, &hi)| *r = (kappa * hi + skin * hi).min(cap));
                crate::neighbours::SearchRadii::PerParticle(&self.lists.radii)
            };
            self.search.build::<S::Dim>(&p.position, radii, &per)?;
            self.lists.valid = true;
            self.lists.rebuilds += 1;
            let lists = self.search.lists();
            self.pairs.follow(lists.slots(), lists.layout());
        }
        Ok(())
    }

    /// The two largest of `e(i, d_i²)` over the particles, `d_i` each one's
    /// displacement since the lists were built (minimum image; infinite for
    /// a non-finite position, which rebuilds, and the state check reports).
    fn largest_two_moves(&self, e: impl Fn(usize, f64) -> f64 + Sync) -> (f64, f64) {
        let per = self.config.periodic;
        let lengths = per.lengths();
        let any = per.any();
        self.particles
            .position
            .par_iter()
            .zip(self.lists.built_position.par_iter())
            .enumerate()
            .with_min_len(4096)
            .map(|(i, (x, x0))| {
                let d = *x - *x0;
                let d2 = if any { per.minimum_image(d, lengths).length_squared() } else { d.length_squared() };
                (e(i, if d2.is_nan() { f64::INFINITY } else { d2 }), f64::NEG_INFINITY)
            })
            .reduce(|| (f64::NEG_INFINITY, f64::NEG_INFINITY), largest_two)
    }

    /// Bytes held by the store, the work arrays and the neighbour search.
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let (store, saved) = (self.particles.bytes(), self.saved.bytes());
        let work = b(&self.acceleration)
            + b(&self.pass1)
            + b(&self.own)
            + b(&self.correction)
            + b(&self.gravity_field)
            + b(&self.dphi_dh)
            + b(&self.gravity_stress)
            + b(&self.neighbour)
            + b(&self.pairs.index)
            + b(&self.pairs.gradient)
            + b(&self.pairs.kernel)
            + b(&self.pairs.count)
            + b(&self.pass2)
            + b(&self.state_rate)
            + b(&self.term_state)
            + b(&self.term_rate)
            + b(&self.saved_term_state)
            + b(&self.volume)
            + b(&self.lists.built_position)
            + b(&self.lists.built_h)
            + b(&self.lists.radii);
        store + saved + work + self.search.bytes()
    }

    /// `x = x_base + (v + δv_XSPH) dt`, with `x_base` the current or the
    /// saved positions; wrapped into periodic boxes.
    fn move_positions(&mut self, dt: f64, from_saved: bool) {
        let per = self.config.periodic;
        let any = per.any();
        let drift = self.terms.corrects_drift();
        let p = &mut self.particles;
        let p2 = &self.pass2;
        let (x0, v0) = (&self.saved.position, &self.saved.velocity);
        p.position.par_iter_mut().zip(p.velocity.par_iter()).enumerate().with_min_len(4096).for_each(|(i, (x, v))| {
            // From the saved state: the trapezoidal mean of the saved and
            // the current velocity (the midpoint corrector's, which keeps
            // angular momentum).
            let mut vd = if from_saved { 0.5 * (v0[i] + *v) } else { *v };
            if drift {
                vd += p2[i].drift;
            }
            let base = if from_saved { x0[i] } else { *x };
            *x = base + vd * dt;
            if any {
                *x = per.wrap(*x);
            }
        });
    }

    /// Number of neighbour-list rebuilds so far.
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.lists.rebuilds
    }

    /// Restore the rebuild counter (a diagnostic kept out of the state
    /// digest: a resumed run rebuilds its lists at once, which changes
    /// nothing else).
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn set_neighbour_rebuilds(&mut self, n: u64) {
        self.lists.rebuilds = n;
    }

    /// Force a neighbour rebuild at the next evaluation (after a permutation).
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn invalidate_neighbours(&mut self) {
        self.lists.valid = false;
    }

    /// Renumber the particles along the Z-order curve within each material
    /// (the order the simulation built them in), so that neighbours stay
    /// close in memory once the particles have moved far from where they
    /// started (a collision's mixed and scattered bodies). Everything a
    /// particle carries moves with it: the store, the last evaluation's
    /// rates the next kick reads, the gravity model's reused field. The
    /// step goes on as before but for the order of the sums over
    /// neighbours (round-off). Returns whether the order changed.
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn reorder(&mut self) -> bool {
        let order = crate::particles::material_morton_order(&self.particles);
        if order.iter().enumerate().all(|(k, &i)| k == i) {
            return false;
        }
        self.permute(&order);
        true
    }

    /// Renumber the particles: particle `k` becomes old particle `order[k]`.
    /// `order` must be a permutation that keeps every material's range
    /// (each material range maps onto itself).
    // Used by sped-core's Simulation and its tests.
    #[doc(hidden)]
    pub fn permute(&mut self, order: &[usize]) {
        let n = self.particles.len();
        assert_eq!(order.len(), n, "permutation length");
        debug_assert!(
            self.ranges.iter().all(|r| order[r.clone()].iter().all(|i| r.contains(i))),
            "a permutation across material ranges"
        );
        // (Arrays that the next evaluation sizes afresh may be empty.)
        use sped_math::order::permute as apply;
        self.particles.permute(order);
        if self.saved.len() == n {
            self.saved.permute(order);
        }
        // What the next kicks and step limits read of the last evaluation.
        apply(&mut self.acceleration, order);
        apply(&mut self.pass1, order);
        apply(&mut self.pass2, order);
        apply(&mut self.state_rate, order);
        apply(&mut self.term_state, order);
        apply(&mut self.term_rate, order);
        if self.saved_term_state.len() == n {
            apply(&mut self.saved_term_state, order);
        }
        apply(&mut self.correction, order);
        // What the next evaluation overwrites, moved all the same so that no
        // array is ever in another particle's order.
        apply(&mut self.own, order);
        apply(&mut self.neighbour, order);
        apply(&mut self.volume, order);
        apply(&mut self.gravity_field, order);
        apply(&mut self.dphi_dh, order);
        apply(&mut self.gravity_stress, order);
        // (The pair slots hold old numbers; pass 1 rewrites them, and reads
        // only a particle's previous count, as a hint.)
        apply(&mut self.pairs.count, order);
        // The last evaluation's step limits name their particles by index:
        // the next step's choice (and an error it raises) must name the
        // particle where it now sits.
        let mut place = vec![usize::MAX; n];
        for (new, &old) in order.iter().enumerate() {
            place[old] = new;
        }
        for limit in [&mut self.limits.courant, &mut self.limits.force, &mut self.limits.relative_change] {
            if limit.particle < n {
                limit.particle = place[limit.particle];
            }
        }
        self.gravity.permute(order);
        self.lists.valid = false;
    }

    fn density_summation(&mut self) {
        let p = &mut self.particles;
        let (pos, mass, h) = (&p.position, &p.mass, &p.smoothing_length);
        let lists = self.search.lists();
        let per = self.config.periodic;
        let lengths = per.lengths();
        let any = per.any();
        p.density.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, rho)| {
            let xi = pos[i];
            let hi = h[i];
            let mut sum = mass[i] * S::Kernel::w::<S::Dim>(0.0, hi);
            for &j in lists.of(i) {
                let j = j as usize;
                let mut d = xi - pos[j];
                if any {
                    d = per.minimum_image(d, lengths);
                }
                let hij = 0.5 * (hi + h[j]);
                let r2 = d.length_squared();
                let s = S::Kernel::SUPPORT * hij;
                if r2 < s * s {
                    sum += mass[j] * S::Kernel::w::<S::Dim>(r2.sqrt(), hij);
                }
            }
            *rho = sum;
        });
    }

    /// Self-gravity with its softening term, before the passes (see
    /// `softening_term`). With `h_i = η (m_i/ρ_i)^{1/3}` and the continuity
    /// equation, `dh_i/dt = (h_i/3) ∇·v_i`, so the potential energy's change
    /// at fixed positions is `Σ_i ½ m_i ∂φ_i/∂h_i (h_i/3) ∇·v_i`; an isotropic
    /// stress `s_i = ρ_i h_i (∂φ_i/∂h_i)/6` in the momentum equation does
    /// exactly the opposite work on the velocities (the same identity that
    /// balances pressure work and `p/ρ² dρ/dt`), so `K + U + W` is conserved
    /// (Price & Monaghan 2007 derive the summation-density analogue).
    fn softened_gravity(&mut self) {
        let n = self.particles.len();
        self.gravity_field.clear();
        self.gravity_field.resize(n, DVec3::ZERO);
        self.dphi_dh.resize(n, 0.0);
        self.gravity_stress.resize(n, 0.0);
        let p = &self.particles;
        let sources = Sources { positions: &p.position, masses: &p.mass, smoothing_lengths: &p.smoothing_length };
        self.gravity.accelerate_softened(sources, &mut self.gravity_field, &mut self.dphi_dh);
        for (g, k) in self.gravity_field.iter_mut().zip(&p.kind) {
            if *k != ParticleKind::Free {
                *g = DVec3::ZERO;
            }
        }
        let d = &self.dphi_dh;
        self.gravity_stress
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(i, s)| *s = p.density[i] * p.smoothing_length[i] * d[i] / 6.0);
    }

    fn add_gravity(&mut self) {
        if !S::Gravity::ACTIVE {
            return;
        }
        if self.softening_term {
            let p = &self.particles;
            self.gravity_torque =
                p.position.iter().zip(&self.gravity_field).zip(&p.mass).map(|((x, g), m)| x.cross(*g) * *m).sum();
            self.acceleration.par_iter_mut().zip(&self.gravity_field).for_each(|(a, g)| *a += *g);
            return;
        }
        let p = &self.particles;
        let torque = |acc: &[DVec3]| -> DVec3 {
            // In index order (no dependence on the thread count): O(N) against
            // the O(N log N) of the gravity it measures.
            p.position.iter().zip(acc).zip(&p.mass).map(|((x, a), m)| x.cross(*a) * *m).sum()
        };
        let before = torque(&self.acceleration);
        let sources = Sources { positions: &p.position, masses: &p.mass, smoothing_lengths: &p.smoothing_length };
        self.gravity.accelerate(sources, &mut self.acceleration);
        for (a, k) in self.acceleration.iter_mut().zip(&p.kind) {
            if *k != ParticleKind::Free {
                *a = DVec3::ZERO;
            }
        }
        self.gravity_torque = torque(&self.acceleration) - before;
    }

    /// True when every evolved and derived field of particle `i` is finite.
    #[inline(always)]
    fn is_finite_at(&self, i: usize) -> bool {
        self.particles.first_non_finite(i).is_none()
            && self.acceleration[i].is_finite()
            && self.pass1[i].density_rate.is_finite()
            && self.pass1[i].stress_rate.is_finite()
            && self.pass2[i].energy_rate.is_finite()
            && self.term_state[i].is_finite()
    }

    /// The error naming the first non-finite field of particle `i`: the
    /// store's in its table's order, then the rates.
    fn non_finite(&self, i: usize) -> SpedError {
        let v3 = |v: DVec3| v.to_array().into_iter().find(|c| !c.is_finite()).unwrap_or(f64::NAN);
        let (p1, p2) = (&self.pass1[i], &self.pass2[i]);
        let (field, value) = self.particles.first_non_finite(i).unwrap_or(if !self.acceleration[i].is_finite() {
            ("acceleration", v3(self.acceleration[i]))
        } else if !p1.density_rate.is_finite() {
            ("density_rate", p1.density_rate)
        } else if !p1.stress_rate.is_finite() {
            ("stress_rate", p1.stress_rate.max_abs())
        } else if !self.term_state[i].is_finite() {
            let s = &self.term_state[i];
            let k = (0..TermStateOf::<S>::FIELD_COUNT).find(|&k| !s.field(k).is_finite()).unwrap_or(0);
            (TermStateOf::<S>::field_name(k), s.field(k))
        } else {
            ("energy_rate", p2.energy_rate)
        });
        // (The step is the simulation's: it sets it on the way out.)
        SpedError::NonFinite {
            particle: i,
            id: self.particles.id[i],
            field,
            value,
            step: 0,
            time: self.evaluation_time,
        }
    }

    /// The time-step limits and the finite-state check in one pass.
    fn check_and_limit(&mut self) -> Result<(), SpedError> {
        let p = &self.particles;
        let continuity = self.config.density == DensityMode::Continuity;
        let floor = self.config.stress_change_floor;
        let rho_floor = self.config.density_floor;
        let has_stress = S::Rheology::HAS_DEVIATORIC_STRESS;
        // One pass for both: the limits, and the lowest index of a particle
        // with a non-finite field (the same particle a serial scan finds
        // first, whatever the thread count).
        let identity = || (StepLimits::default(), usize::MAX);
        let (limits, bad) = (0..p.len())
            .into_par_iter()
            .with_min_len(FIELD_MIN_LEN)
            .fold(identity, |(mut l, bad), i| {
                let bad = if bad == usize::MAX && !self.is_finite_at(i) { i } else { bad };
                let h = p.smoothing_length[i];
                let c = StepLimit { value: h / self.pass2[i].signal_speed, particle: i };
                l.courant = l.courant.min(c);
                if p.kind[i] == ParticleKind::Free {
                    let a = self.acceleration[i].length();
                    if a > 0.0 {
                        l.force = l.force.min(StepLimit { value: (h / a).sqrt(), particle: i });
                    }
                }
                let p1 = &self.pass1[i];
                if continuity && p1.density_rate != 0.0 {
                    // Falling towards the floor, the relative change is
                    // measured by the distance to it: a particle at the floor
                    // (which the kick clamps) limits nothing.
                    // (`ρ/|ρ̇|` scaled by `ρ/(ρ − floor)`, in one division.)
                    let rho = p.density[i];
                    let rate = p1.density_rate.abs();
                    let v = if rho_floor > 0.0 && p1.density_rate < 0.0 {
                        rho * rho / ((rho - rho_floor).max(0.0) * rate)
                    } else {
                        rho / rate
                    };
                    l.relative_change = l.relative_change.min(StepLimit { value: v, particle: i });
                }
                if has_stress {
                    let rate = p1.stress_rate.norm();
                    if rate > 0.0 {
                        let cl = p1.longitudinal_speed;
                        let scale = p.deviatoric_stress[i].norm() + floor * p.density[i] * cl * cl;
                        l.relative_change = l.relative_change.min(StepLimit { value: scale / rate, particle: i });
                    }
                }
                (l, bad)
            })
            .reduce(identity, |(a, i), (b, j)| (a.min(b), i.min(j)));
        self.limits = limits;
        if bad == usize::MAX { Ok(()) } else { Err(self.non_finite(bad)) }
    }

    /// `y = y_base + ẏ dt` for every field but the positions, with `y_base`
    /// the current state (a kick) or the saved one (`from_saved`), and with
    /// `plastic_return` the plastic return of the stored stress
    /// ([`Rheology::return_stress`] at the EOS pressure of the kicked density
    /// and energy, with the kicked rheology state): whatever the integrator,
    /// the stress a kept state holds is admissible, so a step never carries
    /// a trial stress outside the yield surface into the next. One pass per
    /// material: each particle's fields are loaded once. The return is
    /// compiled away for rheologies without a yield limit.
    fn advance_fields(&mut self, dt: f64, from_saved: bool, plastic_return: bool) {
        let continuity = self.config.density == DensityMode::Continuity;
        let floor = self.config.density_floor;
        let p = &mut self.particles;
        let s = &self.saved;
        let (acc, p1, p2, sr) = (&self.acceleration, &self.pass1, &self.pass2, &self.state_rate);
        if from_saved {
            p.velocity
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, v)| *v = s.velocity[i] + acc[i] * dt);
        } else {
            p.velocity.par_iter_mut().zip(acc.par_iter()).with_min_len(4096).for_each(|(v, a)| *v += *a * dt);
        }
        let stressed = S::Rheology::HAS_DEVIATORIC_STRESS;
        let stateful = std::mem::size_of::<StateOf<S>>() > 0;
        let ret = plastic_return && S::Rheology::HAS_DEVIATORIC_STRESS && S::Rheology::RETURNS_STRESS;
        for (m, range) in self.ranges.iter().enumerate() {
            let mat = &self.materials[m];
            let first = range.start;
            p.density[range.clone()]
                .par_iter_mut()
                .zip(p.energy[range.clone()].par_iter_mut())
                .zip(p.deviatoric_stress[range.clone()].par_iter_mut())
                .zip(p.rheology_state[range.clone()].par_iter_mut())
                .enumerate()
                .with_min_len(FIELD_MIN_LEN)
                .for_each(|(k, (((rho, u), stress), state))| {
                    let i = first + k;
                    if continuity {
                        let base = if from_saved { s.density[i] } else { *rho };
                        *rho = at_least(base + p1[i].density_rate * dt, floor);
                    }
                    *u = if from_saved { s.energy[i] } else { *u } + p2[i].energy_rate * dt;
                    if stressed {
                        *stress = if from_saved { s.deviatoric_stress[i] } else { *stress } + p1[i].stress_rate * dt;
                    }
                    if stateful {
                        if from_saved {
                            state.advance_from(&s.rheology_state[i], &sr[i], dt);
                        } else {
                            state.advance(&sr[i], dt);
                        }
                    }
                    if ret {
                        let pressure = mat.eos.pressure_with(*rho, *u, &EosStateOf::<S>::of(state));
                        mat.rheology.return_stress(pressure, *u, EosStateOf::<S>::rheology(state), stress);
                    }
                });
        }
        if std::mem::size_of::<TermStateOf<S>>() > 0 {
            let (rate, base) = (&self.term_rate, &self.saved_term_state);
            self.term_state.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, state)| {
                if from_saved {
                    state.advance_from(&base[i], &rate[i], dt);
                } else {
                    state.advance(&rate[i], dt);
                }
            });
        }
    }

    /// Totals of mass, momentum, angular momentum and energy (reproducible).
    pub fn conserved(&self) -> Conserved {
        self.totals()
    }

    /// The total energy for the energy guard, every step: kinetic and
    /// internal energy in one serial pass (no allocation, no pool
    /// dispatch), and the gravity's potential energy as its last evaluation
    /// left it. `None` when self-gravity has none cached (a step that
    /// reused the field): the guard then waits for the next step rather
    /// than pay for an evaluation of its own.
    // Used by sped-core's Simulation.
    #[doc(hidden)]
    pub fn guard_energy(&self) -> Option<f64> {
        let p = &self.particles;
        let potential = match self.gravity.last_potential_energy() {
            Some(e) => e,
            None if !S::Gravity::ACTIVE => 0.0,
            None if self.gravity.is_self_gravity() => return None,
            None => self.gravity.potential_energy(Sources {
                positions: &p.position,
                masses: &p.mass,
                smoothing_lengths: &p.smoothing_length,
            }),
        };
        let own: f64 = (0..p.len()).map(|i| p.mass[i] * (0.5 * p.velocity[i].length_squared() + p.energy[i])).sum();
        Some(own + potential)
    }

    /// Conserved totals, the potential energy evaluated afresh.
    fn totals(&self) -> Conserved {
        let p = &self.particles;
        let n = p.len();
        let mass = ordered_sum_index(n, |i| p.mass[i]);
        let momentum = ordered_sum_vec(n, |i| p.velocity[i] * p.mass[i]);
        let com = ordered_sum_vec(n, |i| p.position[i] * p.mass[i]) / mass.max(f64::MIN_POSITIVE);
        let angular_momentum = ordered_sum_vec(n, |i| p.position[i].cross(p.velocity[i]) * p.mass[i]);
        let kinetic_energy = ordered_sum_index(n, |i| 0.5 * p.mass[i] * p.velocity[i].length_squared());
        let internal_energy = ordered_sum_index(n, |i| p.mass[i] * p.energy[i]);
        let momentum_scale = ordered_sum_index(n, |i| p.mass[i] * p.velocity[i].length());
        let angular_momentum_scale =
            ordered_sum_index(n, |i| p.mass[i] * (p.position[i] - com).length() * p.velocity[i].length());
        let potential_energy = if S::Gravity::ACTIVE {
            self.gravity.potential_energy(Sources {
                positions: &p.position,
                masses: &p.mass,
                smoothing_lengths: &p.smoothing_length,
            })
        } else {
            0.0
        };
        Conserved {
            mass,
            momentum,
            angular_momentum,
            kinetic_energy,
            internal_energy,
            potential_energy,
            momentum_scale,
            angular_momentum_scale,
        }
    }
}

/// True when a tensor per particle is kept beside the neighbour records:
/// `L_i` for the full correction.
fn keeps_correction(config: &SphConfig) -> bool {
    config.kernel_correction == KernelCorrection::Full
}

/// `x` raised to `floor`, NaN kept (for the finite-state check to report).
#[inline(always)]
fn at_least(x: f64, floor: f64) -> f64 {
    if x < floor { floor } else { x }
}

impl<S: Scheme> System for SphSystem<S> {
    type Error = SpedError;

    fn derivatives(&mut self, time: f64) -> Result<(), SpedError> {
        self.evaluation_time = time;
        self.evaluations += 1;
        if let SmoothingMode::FollowDensity { eta } = self.config.smoothing {
            let p = &mut self.particles;
            p.smoothing_length
                .par_iter_mut()
                .zip(p.mass.par_iter().zip(p.density.par_iter()))
                .with_min_len(4096)
                .for_each(|(h, (m, rho))| *h = eta * S::Dim::root(m / rho));
        }
        let t0 = std::time::Instant::now();
        self.update_neighbours()?;
        let t1 = std::time::Instant::now();
        if self.config.density == DensityMode::Summation {
            self.density_summation();
        }
        {
            let p = &self.particles;
            self.volume
                .par_iter_mut()
                .zip(p.mass.par_iter().zip(p.density.par_iter()))
                .with_min_len(4096)
                .for_each(|(v, (m, rho))| *v = m / rho);
        }
        let tg = std::time::Instant::now();
        if self.softening_term {
            self.softened_gravity();
        }
        let t_soft = tg.elapsed();
        self.pass1();
        if S::Rheology::HAS_DEVIATORIC_STRESS {
            let (m, own) = (&self.particles.mass, &self.own);
            self.deviatoric_power = crate::diagnostics::ordered_sum_index_in(m.len(), &mut self.power_chunks, |i| {
                m[i] * own[i].deviatoric_power
            });
        }
        let t2 = std::time::Instant::now();
        self.pass2();
        if self.terms.meters_heating() {
            let (m, p2) = (&self.particles.mass, &self.pass2);
            self.dissipation_power =
                crate::diagnostics::ordered_sum_index_in(m.len(), &mut self.power_chunks, |i| m[i] * p2[i].dissipation);
        }
        let t3 = std::time::Instant::now();
        self.add_gravity();
        let t4 = std::time::Instant::now();
        self.check_and_limit()?;
        let t5 = std::time::Instant::now();
        let st = &mut self.stage_times;
        st.neighbours += (t1 - t0).as_secs_f64();
        st.pass1 += (t2 - t1).as_secs_f64();
        st.pass2 += (t3 - t2).as_secs_f64();
        st.gravity += (t4 - t3 + t_soft).as_secs_f64();
        st.checks += (t5 - t4).as_secs_f64();
        Ok(())
    }

    fn drift(&mut self, dt: f64) {
        self.move_positions(dt, false);
    }

    fn kick(&mut self, dt: f64) {
        self.gravity_angular_impulse += self.gravity_torque * dt;
        self.dissipated += self.dissipation_power * dt;
        self.deviatoric_work += self.deviatoric_power * dt;
        self.advance_fields(dt, false, true);
    }

    /// The kick without the plastic return: the next evaluation returns the
    /// stress in place ([`Rheology::evaluate`]'s contract), with the same
    /// pressure, energy and state, so a return here would be done twice.
    fn predict(&mut self, dt: f64) {
        self.gravity_angular_impulse += self.gravity_torque * dt;
        self.dissipated += self.dissipation_power * dt;
        self.deviatoric_work += self.deviatoric_power * dt;
        self.advance_fields(dt, false, false);
    }

    fn save(&mut self) {
        self.saved_impulse = self.gravity_angular_impulse;
        self.saved_dissipated = self.dissipated;
        self.saved_deviatoric_work = self.deviatoric_work;
        self.particles.save_into(&mut self.saved, S::Rheology::HAS_DEVIATORIC_STRESS);
        self.saved_term_state.clone_from(&self.term_state);
    }

    fn drift_from_saved_mean(&mut self, dt: f64) {
        self.move_positions(dt, true);
    }

    fn kick_from_saved(&mut self, dt: f64) {
        self.gravity_angular_impulse = self.saved_impulse + self.gravity_torque * dt;
        self.dissipated = self.saved_dissipated + self.dissipation_power * dt;
        self.deviatoric_work = self.saved_deviatoric_work + self.deviatoric_power * dt;
        self.advance_fields(dt, true, true);
    }

    fn step_limits(&self) -> StepLimits {
        self.limits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The two largest values, whatever the split of the reduction:
        /// a serial fold and a parallel reduce agree with a sort.
        #[test]
        fn the_two_largest_do_not_depend_on_the_reduction_order(
            v in proptest::collection::vec(0.0f64..1e3, 2..300),
        ) {
            let mut sorted = v.clone();
            sorted.sort_by(|a, b| b.total_cmp(a));
            let serial = v.iter().map(|&x| (x, 0.0)).fold((0.0, 0.0), largest_two);
            let parallel = v.par_iter().with_max_len(3).map(|&x| (x, 0.0)).reduce(|| (0.0, 0.0), largest_two);
            proptest::prop_assert_eq!(serial, (sorted[0], sorted[1]));
            proptest::prop_assert_eq!(parallel, serial);
        }
    }

    #[test]
    fn pair_stress_returns_what_each_form_stored() {
        let a = SymTensor { xx: 1.0, yy: 2.0, zz: 3.0, xy: 4.0, xz: 5.0, yz: 6.0 };
        assert_eq!(PairStress::plain(&a).stress_rho2(), a);
        // V σ L is not symmetric: every component kept in its place.
        let t = Tensor3 { m: [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]] };
        assert_eq!(PairStress::consistent(&t).stress_l(), t);
    }

    #[test]
    fn a_scene_carries_only_the_records_of_its_terms() {
        use crate::terms::{ArtificialStress, ArtificialViscosity, Balsara, StandardTerms};
        // Stress (9) and four scalars: 104 B without terms or with terms
        // that keep nothing per particle.
        assert_eq!(std::mem::size_of::<Neighbour<()>>(), 104);
        assert_eq!(std::mem::size_of::<Neighbour<<ArtificialViscosity as PairTerm>::Record>>(), 104);
        // The artificial stress keeps R (six more); Balsara's switch one.
        assert_eq!(std::mem::size_of::<Neighbour<<ArtificialStress as PairTerm>::Record>>(), 152);
        assert_eq!(std::mem::size_of::<Neighbour<<Balsara<ArtificialViscosity> as PairTerm>::Record>>(), 112);
        // The standard set switches at run time, so it keeps room for R.
        assert_eq!(std::mem::size_of::<Neighbour<<StandardTerms as PairTerm>::Record>>(), 152);
    }
}
