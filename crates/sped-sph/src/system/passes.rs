//! The two gather passes over each particle's neighbours.
//!
//! Pass 1, per particle: its interacting pairs and their kernel values
//! ([`Cloud::interacting_pairs`]), the velocity gradient and moment matrix
//! ([`Cloud::gradient_sums`]), the quadratic fit or the kernel-gradient
//! correction, `dρ/dt`, the EOS and the rheology, its own part of the
//! stress divergence ([`own_stress`]) and the record its neighbours read
//! (with each term's).
//!
//! Pass 2, per particle ([`PairScene`]): the sums over its pairs
//! ([`PairScene::gather`]; per pair, [`PairScene::pair`]: the stress
//! divergence's pair stress ([`pair_stress_x2`]) and each term's, the force
//! `t · ∇W` and each term's, its work on `du/dt`), then the particle's own
//! share and what each term finishes ([`PairScene::finish`]: signal speed,
//! drift).
//!
//! The pair loops take a particle's neighbours two at a time, one per
//! `f64x2` lane ([`sped_math::lanes`]); each lane computes the scalar pair
//! term bit for bit, so only the order of the sum over neighbours differs
//! from a one-at-a-time loop. The per-pair steps are `#[inline(always)]`
//! methods on a struct of accumulators (pass 2) or local macros (pass 1's
//! sums), not closures: closures holding the lane accumulators were not
//! inlined, which sent every accumulation through memory.

use super::stress_divergence::{OwnInput, correct_gradient, own_stress, pair_stress_x2, stiffness};
use super::{IDENTITY3, MIN_LEN, Neighbour, OwnTerms, Pairs, SphSystem, keeps_correction};
use crate::config::{DensityMode, KernelCorrection, Periodicity, SignalSpeed};
use crate::material::Material;
use crate::neighbours::NeighbourSearch;
use crate::particles::ParticleKind;
use crate::quadratic::Fit;
use crate::ragged::par_ragged_chunks_mut;
use crate::scheme::StateOf;
use crate::scheme::{EosStateOf, Scheme};
use crate::terms::{Finish, Own, OwnX2, PairTerm, PairX2, Particle};
use rayon::prelude::*;
use sped_eos::{EosState, EosValues, EquationOfState};
use sped_kernels::Kernel;
use sped_math::lanes::{CmpLt, SymTensorx2, Tensor3x2, Vec3x2, f64x2, pack};
use sped_math::{DVec3, Dimension, SymTensor, Tensor3};
use sped_rheology::{Rheology, StressInput};

impl<S: Scheme> SphSystem<S> {
    /// Pass 1 over all material ranges.
    pub(super) fn pass1(&mut self) {
        let per = self.config.periodic;
        let lengths = per.lengths();
        let any = per.any();
        let continuity = self.config.density == DensityMode::Continuity;
        let correct = matches!(
            self.config.kernel_correction,
            KernelCorrection::VelocityGradient | KernelCorrection::Full | KernelCorrection::Consistent
        );
        let consistent = self.config.kernel_correction == KernelCorrection::Consistent;
        // A tensor per particle is kept for pass 2 beside the records: `L_i`
        // of the full correction.
        let keep = keeps_correction(&self.config);
        let quadratic = self.config.kernel_correction == KernelCorrection::Quadratic;
        let bulk_signal = self.config.signal_speed == SignalSpeed::Bulk;
        let deviatoric_stress = S::Rheology::HAS_DEVIATORIC_STRESS;
        // Kernel values are kept only for what reads them (terms such as
        // the artificial stress and XSPH, the quadratic fit); without them
        // the pair loop evaluates the gradient factor alone.
        let terms = &self.terms;
        let setup = terms.setup::<S::Dim, S::Kernel>();
        let keep_w = terms.needs_kernel_values() || quadratic;
        let p = &mut self.particles;
        let (pos, vel, h, rho, u, mass) =
            (&p.position, &p.velocity, &p.smoothing_length, &p.density, &p.energy, &p.mass);
        let volume = &self.volume;
        let gravity_stress = &self.gravity_stress[..];
        let lists = self.search.lists();
        let slots = lists.slots();
        let pairs = &mut self.pairs;
        if keep && self.correction.len() != p.len() {
            self.correction.resize(p.len(), IDENTITY3);
        }
        let correction = &mut self.correction;
        let uniform_h = h.iter().all(|&x| x == h[0]);
        let cloud = Cloud { pos, vel, h, volume, mass, per, lengths, any, uniform_h };
        for (m, range) in self.ranges.iter().enumerate() {
            let mat = &self.materials[m];
            let a = range.start;
            let b = range.end;
            // Each particle's correction slot when it is kept, `None` otherwise.
            let corrections = if keep {
                rayon::iter::Either::Left(correction[a..b].par_iter_mut().map(Some))
            } else {
                rayon::iter::Either::Right((a..b).into_par_iter().map(|_| None))
            };
            self.pass1[a..b]
                .par_iter_mut()
                .zip(self.own[a..b].par_iter_mut())
                .zip(pairs.count[a..b].par_iter_mut())
                .zip(par_ragged_chunks_mut(&mut pairs.index[slots[a]..], &slots[a..=b]))
                .zip(par_ragged_chunks_mut(&mut pairs.gradient[slots[a]..], &slots[a..=b]))
                .zip(par_ragged_chunks_mut(&mut pairs.kernel[slots[a]..], &slots[a..=b]))
                .zip(self.neighbour[a..b].par_iter_mut())
                .zip(p.deviatoric_stress[a..b].par_iter_mut())
                .zip(p.rheology_state[a..b].par_iter_mut())
                .zip(self.state_rate[a..b].par_iter_mut())
                .zip(self.term_state[a..b].par_iter().zip(self.term_rate[a..b].par_iter_mut()))
                .zip(p.pressure[a..b].par_iter_mut().zip(p.sound_speed[a..b].par_iter_mut()))
                .zip(corrections)
                .enumerate()
                .with_min_len(MIN_LEN)
                .for_each(
                    |(
                        k,
                        (
                            (
                                (
                                    (((((((((out, own), count), pj), pg), pw), nb), stress), state), rate),
                                    (term_state, term_rate),
                                ),
                                (pressure, sound),
                            ),
                            slot,
                        ),
                    )| {
                        let i = a + k;
                        // The interacting pairs and their kernel values, the
                        // velocity gradient and the moment matrix, the fit or
                        // the correction.
                        let slots = PairSlots { index: &mut *pj, gradient: &mut *pg, kernel: &mut *pw };
                        let c = cloud.interacting_pairs::<S::Kernel, S::Dim>(i, lists.of(i), *count, keep_w, slots);
                        *count = c as u32;
                        let sums = cloud.gradient_sums(i, &pj[..c], &pg[..c], correct, consistent);
                        // (The fit is a second loop, so other scenes pay nothing.)
                        let grad = if quadratic {
                            cloud.quadratic_fit::<S::Dim>(i, &pj[..c], &pw[..c])
                        } else {
                            sums.gradient
                        };
                        let stiffness = stiffness(&sums.moment, sums.weight_sum, h[i]);
                        let corrected = correct_gradient::<S::Dim>(grad, &sums.moment, stiffness, correct, consistent);
                        let grad = corrected.gradient;
                        let (rho_i, u_i, hi) = (rho[i], u[i], h[i]);
                        out.density_rate = if continuity { -rho_i * grad.trace() } else { 0.0 };
                        // The EOS and the rheology, then the stress the
                        // momentum equation reads.
                        let r = respond::<S>(mat, rho_i, u_i, hi, &grad, stress, state, rate);
                        (*pressure, *sound) = (r.eos.pressure, r.eos.sound_speed);
                        out.stress_rate = r.stress_rate;
                        let gs = if gravity_stress.is_empty() { 0.0 } else { gravity_stress[i] };
                        let input = OwnInput {
                            sigma: r.sigma,
                            pressure: r.pressure,
                            gravity_stress: gs,
                            volume: volume[i],
                            density: rho_i,
                        };
                        let own_part = own_stress(consistent, &input, &corrected, &sums.volume_gradient);
                        (own.self_force, own.stress_power) = (own_part.self_force, own_part.stress_power);
                        own.deviatoric_power =
                            if deviatoric_stress { r.sigma.deviatoric().double_dot_full(&grad) / rho_i } else { 0.0 };
                        if let Some(slot) = slot {
                            *slot = corrected.correction.transposed();
                        }
                        (out.longitudinal_speed, own.signal_longitudinal_speed) =
                            mat.speeds(r.eos.sound_speed, rho_i, r.eos.pressure, u_i, EosStateOf::<S>::rheology(state));
                        if bulk_signal {
                            own.signal_longitudinal_speed = r.eos.sound_speed;
                        }
                        // What the neighbours read in pass 2.
                        let particle = Particle {
                            density: rho_i,
                            pressure: r.pressure,
                            sound_speed: r.eos.sound_speed,
                            smoothing_length: hi,
                            stress: r.sigma,
                            velocity_gradient: grad,
                        };
                        *nb = Neighbour {
                            stress: own_part.record,
                            sound_speed: r.eos.sound_speed,
                            density: rho_i,
                            mass: mass[i],
                            smoothing_length: hi,
                            terms: terms.record(&setup, term_state, &particle),
                        };
                        *term_rate = terms.state_rate(&setup, term_state, &particle);
                    },
                );
        }
    }

    /// Pass 2: accelerations, energy rates, signal speeds, drift
    /// corrections: the stress divergence and the terms, pair by pair.
    pub(super) fn pass2(&mut self) {
        // The outputs are set aside while the scene reads the rest of the
        // system (moving a `Vec` allocates nothing).
        let (mut acceleration, mut pass2) = (std::mem::take(&mut self.acceleration), std::mem::take(&mut self.pass2));
        let scene = PairScene::<S>::of(self);
        acceleration.par_iter_mut().zip(pass2.par_iter_mut()).enumerate().with_min_len(MIN_LEN).for_each(
            |(i, (acc, out))| {
                // The sums over the pairs, then the particle's own share and
                // what the terms make of their sums.
                let sums = scene.gather(i);
                let (a, finish) = scene.finish(i, sums);
                let free = scene.kind[i] == ParticleKind::Free;
                *acc = if free { a } else { DVec3::ZERO };
                out.energy_rate = finish.energy_rate;
                out.signal_speed = finish.signal_speed;
                out.drift = if free { finish.drift } else { DVec3::ZERO };
                out.dissipation = finish.dissipation;
            },
        );
        (self.acceleration, self.pass2) = (acceleration, pass2);
    }
}

/// What pass 2 reads of every particle, and the configuration's choices.
struct PairScene<'a, S: Scheme> {
    /// The records of pass 1; the slices below have their length, so once
    /// `nbs[j]` is checked, `pos[j]` and `vel[j]` need no check of their own.
    nbs: &'a [Neighbour<<S::Terms as PairTerm>::Record>],
    pos: &'a [DVec3],
    vel: &'a [DVec3],
    kind: &'a [ParticleKind],
    own: &'a [OwnTerms],
    pairs: &'a Pairs,
    /// The pairs' slot offsets (the neighbour lists').
    slots: &'a [usize],
    /// `L_i` of the full correction (empty otherwise).
    corr: &'a [Tensor3],
    gravity_stress: &'a [f64],
    terms: &'a S::Terms,
    setup: <S::Terms as PairTerm>::Setup,
    per: Periodicity,
    lengths: DVec3,
    any: bool,
    full: bool,
    consistent: bool,
    /// The pair stress `t` times the gradient: the plain forms' stress, and
    /// the terms' pair stress (none in the consistent form without such a
    /// term: the product is skipped).
    pair_stress: bool,
    /// The softening term of self-gravity in the pair form that pairs with
    /// the density equation (in the consistent form it is part of `σ L`).
    softened: bool,
    /// Summation density, whose partner is the `s/ρ²` form.
    summation: bool,
}

/// One particle's sums over its pairs in pass 2, one per lane, and what
/// every pair reads of the particle itself (both lanes).
struct Gather<S: Scheme> {
    xi: Vec3x2,
    vi: Vec3x2,
    /// `σ_i/ρ_i²` (plain forms).
    ti: SymTensorx2,
    own: OwnX2,
    gravity_stress: f64x2,
    /// `Σ_j m_j f_ij`.
    acceleration: Vec3x2,
    /// `−½ Σ_j m_j v_ij · f_ij`.
    energy_rate: f64x2,
    terms: [<S::Terms as PairTerm>::Sum; 2],
    /// Consistent form: `Σ_j V_j σ_j L_j ∇W_ij`.
    stress_l: Vec3x2,
    /// The gravity softening's pair sum.
    softening: Vec3x2,
}

impl<'a, S: Scheme> PairScene<'a, S> {
    fn of(system: &'a SphSystem<S>) -> Self {
        let config = &system.config;
        let nbs = &system.neighbour[..];
        let n = nbs.len();
        let p = &system.particles;
        let consistent = config.kernel_correction == KernelCorrection::Consistent;
        let setup = system.terms.setup::<S::Dim, S::Kernel>();
        Self {
            nbs,
            pos: &p.position[..n],
            vel: &p.velocity[..n],
            kind: &p.kind,
            own: &system.own,
            pairs: &system.pairs,
            slots: system.search.lists().slots(),
            corr: &system.correction,
            gravity_stress: &system.gravity_stress,
            terms: &system.terms,
            per: config.periodic,
            lengths: config.periodic.lengths(),
            any: config.periodic.any(),
            full: config.kernel_correction == KernelCorrection::Full,
            consistent,
            pair_stress: !consistent || system.terms.adds_pair_stress(&setup),
            softened: !system.gravity_stress.is_empty() && !consistent,
            summation: config.density == DensityMode::Summation,
            setup,
        }
    }

    /// Particle `i`'s sums over its interacting pairs, two neighbours per
    /// iteration, one per `f64x2` lane (each lane is the scalar pair term
    /// bit for bit; see `lanes`).
    #[inline(always)]
    fn gather(&self, i: usize) -> Gather<S> {
        let me = &self.nbs[i];
        let own = Own { density: me.density, sound_speed: me.sound_speed, smoothing_length: me.smoothing_length };
        let gs_i = if self.softened { self.gravity_stress[i] } else { 0.0 };
        let mut g = Gather::<S> {
            xi: Vec3x2::splat(self.pos[i]),
            vi: Vec3x2::splat(self.vel[i]),
            ti: SymTensorx2::splat(&me.stress.stress_rho2()),
            own: OwnX2::splat(&own),
            gravity_stress: f64x2::splat(gs_i),
            acceleration: Vec3x2::ZERO,
            energy_rate: f64x2::ZERO,
            terms: Default::default(),
            stress_l: Vec3x2::ZERO,
            softening: Vec3x2::ZERO,
        };
        let pairs = self.pairs;
        let start = self.slots[i];
        let end = start + pairs.count[i] as usize;
        let (index, gradient, kernel) =
            (&pairs.index[start..end], &pairs.gradient[start..end], &pairs.kernel[start..end]);
        // Exact chunks: one bounds check per particle, not per pair.
        let mut chunks = index.chunks_exact(2).zip(gradient.chunks_exact(2)).zip(kernel.chunks_exact(2));
        for ((j, f), w) in chunks.by_ref() {
            self.pair(&mut g, i, j[0] as usize, j[1] as usize, pack(f[0], f[1]), pack(w[0], w[1]));
        }
        if let (Some(&j), Some(&f), Some(&w)) = (index.last(), gradient.last(), kernel.last())
            && index.len() % 2 == 1
        {
            // The odd last pair, beside the particle itself with zero
            // kernel values: that lane adds exactly zero.
            self.pair(&mut g, i, j as usize, i, pack(f, 0.0), pack(w, 0.0));
        }
        g
    }

    /// The pairs `i, j0` and `i, j1`: `f` their gradient factors, `w_ij`
    /// their kernel values.
    #[inline(always)]
    fn pair(&self, g: &mut Gather<S>, i: usize, j0: usize, j1: usize, f: f64x2, w_ij: f64x2) {
        let (n0, n1) = (&self.nbs[j0], &self.nbs[j1]);
        let (pos, vel) = (self.pos, self.vel);
        let d = if self.any {
            let xi = pos[i];
            Vec3x2::new(
                self.per.minimum_image(xi - pos[j0], self.lengths),
                self.per.minimum_image(xi - pos[j1], self.lengths),
            )
        } else {
            g.xi - Vec3x2::new(pos[j0], pos[j1])
        };
        let mut gw = d * f;
        if self.full {
            let (corr, [g0, g1]) = (self.corr, gw.lanes());
            gw = Vec3x2::new(corr[i].add(&corr[j0]).dot(g0) * 0.5, corr[i].add(&corr[j1]).dot(g1) * 0.5);
        }
        let pair = PairX2 {
            separation: d,
            distance_squared: d.length_squared(),
            gradient: gw,
            kernel: w_ij,
            smoothing_length: (g.own.smoothing_length + pack(n0.smoothing_length, n1.smoothing_length))
                * f64x2::splat(0.5),
            velocity: g.vi - Vec3x2::new(vel[j0], vel[j1]),
            mass: pack(n0.mass, n1.mass),
            density: pack(n0.density, n1.density),
            sound_speed: pack(n0.sound_speed, n1.sound_speed),
        };
        // The stress divergence's pair stress, then the terms'; the force
        // `t · ∇W`, then the terms'; its work on the internal energy.
        let (me, records) = (&self.nbs[i].terms, [&n0.terms, &n1.terms]);
        let mut t = pair_stress_x2(self.consistent, &g.ti, [&n0.stress, &n1.stress], gw, &mut g.stress_l);
        self.terms.pair_stress_x2::<S::Dim>(&self.setup, me, records, &pair, &mut t);
        let mut force = if self.pair_stress { t.dot(gw) } else { Vec3x2::ZERO };
        self.terms.pair_x2::<S::Dim>(&self.setup, me, records, &g.own, &pair, &mut force, &mut g.terms);
        g.acceleration += force * pair.mass;
        g.energy_rate -= f64x2::splat(0.5) * pair.mass * pair.velocity.dot(force);
        if self.softened {
            // `Σ_j m_j (s_i + s_j)/(ρ_i ρ_j) ∇_i W_ij`, the partner of the
            // continuity equation's `ρ_i Σ_j V_j v_ij·∇_i W_ij`; with
            // summation density `Σ_j m_j (s_i/ρ_i² + s_j/ρ_j²) ∇_i W_ij`.
            let (mj, rho_i, rho_j) = (pair.mass, g.own.density, pair.density);
            let (gs_i, gs_j) = (g.gravity_stress, pack(self.gravity_stress[j0], self.gravity_stress[j1]));
            g.softening += gw
                * if self.summation {
                    (gs_i / (rho_i * rho_i) + gs_j / (rho_j * rho_j)) * mj
                } else {
                    (gs_i + gs_j) * mj / (rho_i * rho_j)
                };
        }
    }

    /// Particle `i`'s acceleration and what the terms finish, from its sums.
    #[inline(always)]
    fn finish(&self, i: usize, g: Gather<S>) -> (DVec3, Finish) {
        let (own, me) = (&self.own[i], &self.nbs[i]);
        let (mut a, mut du) = (g.acceleration.sum(), g.energy_rate.reduce_add());
        if self.softened {
            a += g.softening.sum();
        }
        if self.consistent {
            // dv_i/dt += (σ_i L_i Σ_j V_j ∇W_ij + Σ_j V_j σ_j L_j ∇W_ij)/ρ_i,
            // the first sum from pass 1.
            a += g.stress_l.sum() * (1.0 / me.density) + own.self_force;
            du += own.stress_power;
        }
        let mut finish = Finish {
            signal_speed: own.signal_longitudinal_speed,
            drift: DVec3::ZERO,
            energy_rate: du,
            dissipation: 0.0,
        };
        let own_i = Own { density: me.density, sound_speed: me.sound_speed, smoothing_length: me.smoothing_length };
        self.terms.finish(&self.setup, &own_i, g.terms, &mut finish);
        (a, finish)
    }
}

/// A particle's EOS and rheology in pass 1.
struct Response {
    eos: EosValues,
    /// The pressure of the rheology's response (damage-reduced).
    pressure: f64,
    /// The total stress the momentum equation reads, `σ = −P δ + S`.
    sigma: SymTensor,
    /// `dS/dt` (zero without deviatoric stress).
    stress_rate: SymTensor,
}

/// The EOS of material `mat` at density `rho` and energy `u` (updating its
/// part of `state`, a history), then the rheology at the corrected velocity
/// gradient `grad` (updating the deviatoric stress, its part of the state
/// and that part's rate).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn respond<S: Scheme>(
    mat: &Material<S::Eos, S::Rheology>,
    rho: f64,
    u: f64,
    h: f64,
    grad: &Tensor3,
    stress: &mut SymTensor,
    state: &mut StateOf<S>,
    rate: &mut StateOf<S>,
) -> Response {
    let mut history = EosStateOf::<S>::of(state);
    let eos = mat.eos.evaluate_with(rho, u, &mut history);
    EosStateOf::<S>::set(state, history);
    let input = StressInput {
        density: rho,
        energy: u,
        pressure: eos.pressure,
        sound_speed: eos.sound_speed,
        strain_rate: grad.symmetric(),
        rotation_rate: grad.antisymmetric(),
        smoothing_length: h,
    };
    let state = EosStateOf::<S>::rheology_mut(state);
    let rate = EosStateOf::<S>::rheology_mut(rate);
    let resp = mat.rheology.evaluate(&input, stress, state, rate);
    let deviatoric = S::Rheology::HAS_DEVIATORIC_STRESS;
    Response {
        eos,
        pressure: resp.pressure,
        sigma: if deviatoric {
            resp.deviatoric_stress - SymTensor::diagonal(resp.pressure)
        } else {
            SymTensor::diagonal(-resp.pressure)
        },
        stress_rate: if deviatoric { resp.stress_rate } else { SymTensor::ZERO },
    }
}

/// What pass 1 reads of every particle to find a particle's interacting
/// pairs and its velocity gradient.
struct Cloud<'a> {
    pos: &'a [DVec3],
    vel: &'a [DVec3],
    h: &'a [f64],
    /// `m/ρ`.
    volume: &'a [f64],
    mass: &'a [f64],
    per: Periodicity,
    lengths: DVec3,
    /// Whether any axis is periodic.
    any: bool,
    /// One smoothing length for all: `2/(h_i + h_j)` is `1/h_i` exactly
    /// (doubling is exact), so no division per pair.
    uniform_h: bool,
}

/// The pair slots of one particle: its interacting neighbours, the
/// gradient factors `(1/r) ∂W/∂r` at `h̄_ij` and the kernel values.
struct PairSlots<'a> {
    index: &'a mut [u32],
    gradient: &'a mut [f64],
    kernel: &'a mut [f64],
}

/// The sums of [`Cloud::gradient_sums`].
struct GradientSums {
    /// `∂v^α/∂x^β = Σ_j V_j (v_j − v_i)^α ∂_β W_ij`.
    gradient: Tensor3,
    /// `M = −Σ_j V_j f_ij x_ij ⊗ x_ij` (with a correction).
    moment: SymTensor,
    /// `Σ_j V_j ∇W_ij` (consistent form), on two lanes.
    volume_gradient: Vec3x2,
    /// `−Σ_j V_j f_ij` (with a correction): with `tr M`, the scale of the
    /// plain gradient's weights (`stress_divergence::stiffness`).
    weight_sum: f64,
}

impl Cloud<'_> {
    /// `x_i − x_j0`, `x_i − x_j1` (minimum images where periodic).
    #[inline(always)]
    fn separation_x2(&self, xi: DVec3, j0: usize, j1: usize) -> Vec3x2 {
        if self.any {
            Vec3x2::new(
                self.per.minimum_image(xi - self.pos[j0], self.lengths),
                self.per.minimum_image(xi - self.pos[j1], self.lengths),
            )
        } else {
            Vec3x2::splat(xi) - Vec3x2::new(self.pos[j0], self.pos[j1])
        }
    }

    /// `x_i − x_j` (the minimum image where periodic).
    #[inline(always)]
    fn separation(&self, xi: DVec3, j: usize) -> DVec3 {
        let d = xi - self.pos[j];
        if self.any { self.per.minimum_image(d, self.lengths) } else { d }
    }

    /// Find the pairs of particle `i` inside the support among its `listed`
    /// neighbours (`previous` of them interacted last time), writing their
    /// gradient factors (and kernel values where `keep_w`) to `slots`;
    /// returns their number.
    ///
    /// Two neighbours per iteration, one per f64x2 lane (each lane is the
    /// scalar pair term bit for bit). Every listed pair is evaluated, and
    /// the slot advances only for those inside the support (no branch on
    /// data in no predictable order: about a quarter of a lattice's listed
    /// pairs are outside, in no order).
    #[inline(always)]
    fn interacting_pairs<K: Kernel, D: Dimension>(
        &self,
        i: usize,
        listed: &[u32],
        previous: u32,
        keep_w: bool,
        slots: PairSlots<'_>,
    ) -> usize {
        let PairSlots { index: pj, gradient: pg, kernel: pw } = slots;
        let (xi, hi, h) = (self.pos[i], self.h[i], self.h);
        let hi2 = f64x2::splat(hi);
        let hinv_i = f64x2::splat(1.0 / hi);
        // Where most listed pairs fall outside the support (by the previous
        // evaluation's count: lists that cover a larger neighbour's reach,
        // as in a shock tube), a branch that skips two outside pairs at
        // once is predicted well and saves their kernel.
        let sparse = 2 * (previous as usize) < listed.len();
        let mut c = 0usize;
        let mut chunks = listed.chunks_exact(2);
        for j in chunks.by_ref() {
            let (j0, j1) = (j[0] as usize, j[1] as usize);
            let d = self.separation_x2(xi, j0, j1);
            let hsum = hi2 + pack(h[j0], h[j1]);
            let r2 = d.length_squared();
            let s = f64x2::splat(0.5 * K::SUPPORT) * hsum;
            let inside = r2.cmp_lt(s * s).move_mask() as usize;
            if sparse && inside == 0 {
                continue;
            }
            let hinv = if self.uniform_h { hinv_i } else { f64x2::splat(2.0) / hsum };
            if keep_w {
                let (w, f) = K::w_and_gradient_factor_hinv_x2::<D>(r2.sqrt(), hinv);
                let (w, f) = (w.to_array(), f.to_array());
                pj[c] = j0 as u32;
                pg[c] = f[0];
                pw[c] = w[0];
                c += inside & 1;
                pj[c] = j1 as u32;
                pg[c] = f[1];
                pw[c] = w[1];
                c += inside >> 1;
            } else {
                let f = K::gradient_factor_hinv_x2::<D>(r2.sqrt(), hinv).to_array();
                pj[c] = j0 as u32;
                pg[c] = f[0];
                c += inside & 1;
                pj[c] = j1 as u32;
                pg[c] = f[1];
                c += inside >> 1;
            }
        }
        if let [j] = *chunks.remainder() {
            // The odd last one, alone (the scalar form of the same terms).
            let j = j as usize;
            let d = self.separation(xi, j);
            let hsum = hi + h[j];
            let r2 = d.length_squared();
            let s = 0.5 * K::SUPPORT * hsum;
            let (w, f) = K::w_and_gradient_factor_hinv::<D>(r2.sqrt(), 2.0 / hsum);
            pj[c] = j as u32;
            pg[c] = f;
            pw[c] = w;
            c += usize::from(r2 < s * s);
        }
        c
    }

    /// The velocity gradient of particle `i` by the quadratic fit over its
    /// interacting pairs `pj` with kernel values `pw`.
    fn quadratic_fit<D: Dimension>(&self, i: usize, pj: &[u32], pw: &[f64]) -> Tensor3 {
        let (xi, vi) = (self.pos[i], self.vel[i]);
        let mut fit = Fit::new(D::DIM, 1.0 / self.h[i]);
        for (&j, &w) in pj.iter().zip(pw) {
            let j = j as usize;
            fit.add(-self.separation(xi, j), self.mass[j] * w, self.vel[j] - vi);
        }
        fit.solve()
    }

    /// The velocity gradient of particle `i` over its interacting pairs
    /// `pj` with gradient factors `pg`, with the moment matrix where
    /// `correct` and `Σ_j V_j ∇W_ij` where `consistent` (an odd last pair
    /// beside the particle itself with f = 0: that lane adds exactly zero).
    #[inline(always)]
    fn gradient_sums(&self, i: usize, pj: &[u32], pg: &[f64], correct: bool, consistent: bool) -> GradientSums {
        let (xi, vi) = (self.pos[i], self.vel[i]);
        let (vel, volume) = (self.vel, self.volume);
        let vi2 = Vec3x2::splat(vi);
        let mut grad = Tensor3x2::ZERO;
        // `M = −Σ V_j f_ij d ⊗ d` is symmetric: six sums.
        let mut moment = SymTensorx2::ZERO;
        let mut volume_gradient = Vec3x2::ZERO;
        let mut weight_sum = f64x2::ZERO;
        // A macro, not a closure: see the module documentation.
        macro_rules! add {
            ($j0:expr, $j1:expr, $f:expr) => {{
                let (j0, j1, f): (usize, usize, f64x2) = ($j0, $j1, $f);
                let d = self.separation_x2(xi, j0, j1);
                // V_j ∇W_ij once, for all three sums.
                let vf = pack(volume[j0], volume[j1]) * f;
                let vgw = d * vf;
                grad.add_outer(Vec3x2::new(vel[j0], vel[j1]) - vi2, vgw);
                if correct {
                    moment.add_outer_upper(vgw, d);
                    weight_sum += vf;
                }
                if consistent {
                    volume_gradient += vgw;
                }
            }};
        }
        let c = pj.len();
        let mut chunks = pj.chunks_exact(2).zip(pg.chunks_exact(2));
        for (j, f) in chunks.by_ref() {
            add!(j[0] as usize, j[1] as usize, pack(f[0], f[1]));
        }
        if c % 2 == 1 {
            add!(pj[c - 1] as usize, i, pack(pg[c - 1], 0.0));
        }
        // (Summed as `+Σ V_j f d ⊗ d`; negation is exact.)
        let weight_sum = -weight_sum.to_array().iter().sum::<f64>();
        GradientSums { gradient: grad.sum(), moment: moment.sum() * -1.0, volume_gradient, weight_sum }
    }
}
