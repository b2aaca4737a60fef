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
//! The pair loops of passes 1 and 2 take a particle's neighbours two at a
//! time, one per `f64x2` lane ([`sped_math::lanes`]); each lane computes
//! the scalar pair term bit for bit, so only the order of the sum over
//! neighbours differs from a one-at-a-time loop. Their bodies are local
//! macros rather than closures: closures holding the lane accumulators were
//! not inlined, which sent every accumulation through memory.

use crate::config::{DensityMode, KernelCorrection, SmoothingMode, SphConfig};
use crate::diagnostics::{Conserved, ordered_sum_index, ordered_sum_vec};
use crate::error::SpedError;
use crate::material::Material;
use crate::neighbours::NeighbourSearch;
use crate::particles::{ParticleKind, Particles};
use crate::quadratic::Fit;
use rayon::prelude::*;
use sped_eos::EquationOfState;
use sped_gravity::{Gravity, Sources};
use sped_integrators::{StepLimit, StepLimits, System};
use sped_kernels::Kernel;
use sped_math::lanes::{self, CmpLt, SymTensorx2, Tensor3x2, Vec3x2, f64x2, pack};
use sped_math::{DVec3, Dimension, SymTensor, Tensor3};
use sped_rheology::{Rheology, RheologyState, StressInput};
use std::marker::PhantomData;
use std::ops::Range;

mod state_codec;

/// Minimum particles per rayon task: below this, splitting costs more than
/// it saves.
const MIN_LEN: usize = 64;

const IDENTITY3: Tensor3 = Tensor3 { m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };

/// What pass 2 reads of each neighbour, packed into two cache lines so
/// that a neighbour costs few memory transfers (written by pass 1).
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct Neighbour {
    /// Total effective stress over density squared, `σ/ρ²`, `σ = −P δ + S`.
    pub stress_rho2: SymTensor,
    /// Artificial stress `R` (zero when off).
    pub artificial_stress: SymTensor,
    /// EOS sound speed.
    pub sound_speed: f64,
    /// Density.
    pub density: f64,
    /// Mass.
    pub mass: f64,
    /// Smoothing length.
    pub smoothing_length: f64,
}

/// The interacting pairs of the current evaluation (inside the support, not
/// merely inside the Verlet list), with the kernel values pass 1 computed, so
/// pass 2 spends no square root, division or kernel evaluation on them.
/// Particle `i` owns slots `i·stride .. i·stride + count[i]`.
#[derive(Clone, Debug, Default)]
struct Pairs {
    stride: usize,
    count: Vec<u32>,
    index: Vec<u32>,
    /// `(1/r) ∂W/∂r` at `h̄_ij`.
    gradient: Vec<f64>,
    /// `W(r, h̄_ij)`.
    kernel: Vec<f64>,
}

impl Pairs {
    fn resize(&mut self, n: usize, stride: usize) {
        if stride > self.stride || self.count.len() != n {
            self.stride = self.stride.max(stride);
            let len = n * self.stride;
            self.count.resize(n, 0);
            self.index.resize(len, 0);
            self.gradient.resize(len, 0.0);
            self.kernel.resize(len, 0.0);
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
    /// Longitudinal signal speed `c_L`.
    pub longitudinal_speed: f64,
}

/// Per-particle results of pass 2 besides the acceleration.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct Pass2 {
    /// `du/dt`.
    pub energy_rate: f64,
    /// Signal speed of the Courant limit.
    pub signal_speed: f64,
    /// XSPH velocity correction.
    pub xsph: DVec3,
}

/// Copies of the evolved state for the integrators' `save`.
#[derive(Clone, Debug, Default)]
struct Saved<S> {
    position: Vec<DVec3>,
    velocity: Vec<DVec3>,
    density: Vec<f64>,
    energy: Vec<f64>,
    stress: Vec<SymTensor>,
    state: Vec<S>,
}

/// Neighbour-list bookkeeping for the Verlet skin.
#[derive(Clone, Debug, Default)]
struct ListState {
    built_position: Vec<DVec3>,
    built_hmax: f64,
    radius: f64,
    valid: bool,
    rebuilds: u64,
}

/// The SPH system a [`crate::Simulation`] integrates.
#[derive(Debug)]
pub struct SphSystem<D, K, E, R: Rheology, G, N> {
    pub(crate) particles: Particles<R::State>,
    pub(crate) materials: Vec<Material<E, R>>,
    pub(crate) ranges: Vec<Range<usize>>,
    pub(crate) config: SphConfig,
    pub(crate) gravity: G,
    pub(crate) search: N,
    pub(crate) acceleration: Vec<DVec3>,
    pub(crate) pass1: Vec<Pass1>,
    /// Kernel-gradient correction `L_i = M_i⁻ᵀ` of each particle, kept only
    /// with [`KernelCorrection::Full`] (empty otherwise: 72 B per particle
    /// that other scenes neither store nor stream through the kicks).
    correction: Vec<Tensor3>,
    neighbour: Vec<Neighbour>,
    pairs: Pairs,
    pub(crate) pass2: Vec<Pass2>,
    pub(crate) state_rate: Vec<R::State>,
    pub(crate) stage_times: crate::diagnostics::StageTimes,
    volume: Vec<f64>,
    saved: Saved<R::State>,
    lists: ListState,
    limits: StepLimits,
    pub(crate) time: f64,
    pub(crate) step: u64,
    pub(crate) evaluations: u64,
    _marker: PhantomData<(D, K)>,
}

impl<D, K, E, R, G, N> SphSystem<D, K, E, R, G, N>
where
    D: Dimension,
    K: Kernel,
    E: EquationOfState,
    R: Rheology,
    G: Gravity,
    N: NeighbourSearch,
{
    pub(crate) fn new(
        particles: Particles<R::State>,
        materials: Vec<Material<E, R>>,
        ranges: Vec<Range<usize>>,
        config: SphConfig,
        gravity: G,
        search: N,
    ) -> Self {
        let n = particles.len();
        Self {
            particles,
            materials,
            ranges,
            config,
            gravity,
            search,
            acceleration: vec![DVec3::ZERO; n],
            pass1: vec![Pass1::default(); n],
            correction: if config.kernel_correction == KernelCorrection::Full {
                vec![IDENTITY3; n]
            } else {
                Vec::new()
            },
            neighbour: vec![Neighbour::default(); n],
            pairs: Pairs::default(),
            pass2: vec![Pass2::default(); n],
            state_rate: vec![R::State::default(); n],
            stage_times: Default::default(),
            volume: vec![0.0; n],
            saved: Saved::default(),
            lists: ListState::default(),
            limits: StepLimits::default(),
            time: 0.0,
            step: 0,
            evaluations: 0,
            _marker: PhantomData,
        }
    }

    /// Largest smoothing length.
    fn max_smoothing_length(&self) -> f64 {
        self.particles.smoothing_length.par_iter().with_min_len(4096).cloned().reduce(|| 0.0, f64::max)
    }

    /// Rebuild the neighbour lists if the skin may be used up.
    fn update_neighbours(&mut self) -> Result<(), SpedError> {
        let p = &self.particles;
        let hmax = self.max_smoothing_length();
        let support = K::SUPPORT * hmax;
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
        let need = if !self.lists.valid || self.lists.built_position.len() != p.len() {
            true
        } else {
            let skin = self.lists.radius - K::SUPPORT * self.lists.built_hmax;
            let any = per.any();
            let max_disp2 = p
                .position
                .par_iter()
                .zip(self.lists.built_position.par_iter())
                .with_min_len(4096)
                .map(|(x, x0)| {
                    let d = *x - *x0;
                    if any { per.minimum_image(d, lengths).length_squared() } else { d.length_squared() }
                })
                .reduce(|| 0.0, f64::max);
            2.0 * max_disp2.sqrt() + K::SUPPORT * (hmax - self.lists.built_hmax).max(0.0) >= skin
        };
        if need {
            let mut radius = support + self.config.neighbour_skin * hmax;
            for k in 0..3 {
                if lengths[k] > 0.0 {
                    radius = radius.min(0.5 * lengths[k]);
                }
            }
            self.search.build::<D>(&p.position, radius, &per)?;
            self.lists.built_position.clear();
            self.lists.built_position.extend_from_slice(&p.position);
            self.lists.built_hmax = hmax;
            self.lists.radius = radius;
            self.lists.valid = true;
            self.lists.rebuilds += 1;
            let stride = self.search.lists().max_count().max(1);
            self.pairs.resize(p.len(), stride);
        }
        Ok(())
    }

    /// Bytes held by the store, the work arrays and the neighbour search.
    pub(crate) fn bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let p = &self.particles;
        let store = b(&p.position)
            + b(&p.velocity)
            + b(&p.mass)
            + b(&p.density)
            + b(&p.energy)
            + b(&p.deviatoric_stress)
            + b(&p.smoothing_length)
            + b(&p.material)
            + b(&p.kind)
            + b(&p.id)
            + b(&p.rheology_state)
            + b(&p.pressure)
            + b(&p.sound_speed);
        let s = &self.saved;
        let saved = b(&s.position) + b(&s.velocity) + b(&s.density) + b(&s.energy) + b(&s.stress) + b(&s.state);
        let work = b(&self.acceleration)
            + b(&self.pass1)
            + b(&self.correction)
            + b(&self.neighbour)
            + b(&self.pairs.index)
            + b(&self.pairs.gradient)
            + b(&self.pairs.kernel)
            + b(&self.pairs.count)
            + b(&self.pass2)
            + b(&self.state_rate)
            + b(&self.volume)
            + b(&self.lists.built_position);
        store + saved + work + self.search.bytes()
    }

    /// `x = x_base + (v + δv_XSPH) dt`, with `x_base` the current or the
    /// saved positions; wrapped into periodic boxes.
    fn move_positions(&mut self, dt: f64, from_saved: bool) {
        let per = self.config.periodic;
        let any = per.any();
        let xsph = self.config.xsph.is_some();
        let p = &mut self.particles;
        let p2 = &self.pass2;
        let x0 = &self.saved.position;
        p.position.par_iter_mut().zip(p.velocity.par_iter()).enumerate().with_min_len(4096).for_each(|(i, (x, v))| {
            let mut vd = *v;
            if xsph {
                vd += p2[i].xsph;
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
    pub(crate) fn set_neighbour_rebuilds(&mut self, n: u64) {
        self.lists.rebuilds = n;
    }

    /// Force a neighbour rebuild at the next evaluation (after a permutation).
    pub(crate) fn invalidate_neighbours(&mut self) {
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
            let mut sum = mass[i] * K::w::<D>(0.0, hi);
            for &j in lists.of(i) {
                let j = j as usize;
                let mut d = xi - pos[j];
                if any {
                    d = per.minimum_image(d, lengths);
                }
                let hij = 0.5 * (hi + h[j]);
                let r2 = d.length_squared();
                let s = K::SUPPORT * hij;
                if r2 < s * s {
                    sum += mass[j] * K::w::<D>(r2.sqrt(), hij);
                }
            }
            *rho = sum;
        });
    }

    /// Pass 1 over all material ranges.
    fn pass1(&mut self) {
        let per = self.config.periodic;
        let lengths = per.lengths();
        let any = per.any();
        let continuity = self.config.density == DensityMode::Continuity;
        let art = self.config.artificial_stress;
        let correct =
            matches!(self.config.kernel_correction, KernelCorrection::VelocityGradient | KernelCorrection::Full);
        let full = self.config.kernel_correction == KernelCorrection::Full;
        let quadratic = self.config.kernel_correction == KernelCorrection::Quadratic;
        let p = &mut self.particles;
        let (pos, vel, h, rho, u, mass) =
            (&p.position, &p.velocity, &p.smoothing_length, &p.density, &p.energy, &p.mass);
        let volume = &self.volume;
        let lists = self.search.lists();
        let stride = self.pairs.stride;
        let pairs = &mut self.pairs;
        if full && self.correction.len() != p.len() {
            self.correction.resize(p.len(), IDENTITY3);
        }
        let corrections = &mut self.correction;
        let uniform_h = h.iter().all(|&x| x == h[0]);
        for (m, range) in self.ranges.iter().enumerate() {
            let mat = &self.materials[m];
            let a = range.start;
            let b = range.end;
            // Each particle's correction slot when it is kept, `None` otherwise.
            let slots = if full {
                rayon::iter::Either::Left(corrections[a..b].par_iter_mut().map(Some))
            } else {
                rayon::iter::Either::Right((a..b).into_par_iter().map(|_| None))
            };
            self.pass1[a..b]
                .par_iter_mut()
                .zip(pairs.count[a..b].par_iter_mut())
                .zip(pairs.index[a * stride..b * stride].par_chunks_mut(stride))
                .zip(pairs.gradient[a * stride..b * stride].par_chunks_mut(stride))
                .zip(pairs.kernel[a * stride..b * stride].par_chunks_mut(stride))
                .zip(self.neighbour[a..b].par_iter_mut())
                .zip(p.deviatoric_stress[a..b].par_iter_mut())
                .zip(p.rheology_state[a..b].par_iter_mut())
                .zip(self.state_rate[a..b].par_iter_mut())
                .zip(p.pressure[a..b].par_iter_mut())
                .zip(p.sound_speed[a..b].par_iter_mut())
                .zip(slots)
                .enumerate()
                .with_min_len(MIN_LEN)
                .for_each(
                    |(
                        k,
                        (((((((((((out, count), pj), pg), pw), nb), stress), state), rate), pressure), sound), slot),
                    )| {
                        let i = a + k;
                        let xi = pos[i];
                        let vi = vel[i];
                        let hi = h[i];
                        let (xi2, vi2, hi2) = (Vec3x2::splat(xi), Vec3x2::splat(vi), f64x2::splat(hi));
                        let hinv_i = f64x2::splat(1.0 / hi);
                        macro_rules! separation {
                            ($j0:expr, $j1:expr) => {{
                                let (j0, j1): (usize, usize) = ($j0, $j1);
                                if any {
                                    Vec3x2::new(
                                        per.minimum_image(xi - pos[j0], lengths),
                                        per.minimum_image(xi - pos[j1], lengths),
                                    )
                                } else {
                                    xi2 - Vec3x2::new(pos[j0], pos[j1])
                                }
                            }};
                        }
                        // Two neighbours per iteration, one per f64x2 lane
                        // (each lane is the scalar pair term bit for bit).
                        // First the interacting pairs and their kernel
                        // values: every listed pair is evaluated, and the
                        // pair slot advances only for those inside the
                        // support (no branch on data in no predictable order:
                        // about a quarter of a lattice's listed pairs are
                        // outside, in no order).
                        let listed = lists.of(i);
                        // Where most listed pairs fall outside the support
                        // (by the previous evaluation's count: lists that
                        // cover a larger neighbour's reach, as in a shock
                        // tube), a branch that skips two outside pairs at
                        // once is predicted well and saves their kernel.
                        let sparse = 2 * (*count as usize) < listed.len();
                        let mut c = 0usize;
                        let mut chunks = listed.chunks_exact(2);
                        for j in chunks.by_ref() {
                            let (j0, j1) = (j[0] as usize, j[1] as usize);
                            let d = separation!(j0, j1);
                            let hsum = hi2 + pack(h[j0], h[j1]);
                            let r2 = d.length_squared();
                            let s = f64x2::splat(0.5 * K::SUPPORT) * hsum;
                            let inside = r2.cmp_lt(s * s).move_mask() as usize;
                            if sparse && inside == 0 {
                                continue;
                            }
                            // With one smoothing length 2/(h_i + h_j) is 1/h_i
                            // exactly (doubling is exact): no division per pair.
                            let hinv = if uniform_h { hinv_i } else { f64x2::splat(2.0) / hsum };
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
                        }
                        if let [j] = *chunks.remainder() {
                            // The odd last one, alone (the scalar form of the same terms).
                            let j = j as usize;
                            let mut d = xi - pos[j];
                            if any {
                                d = per.minimum_image(d, lengths);
                            }
                            let hsum = hi + h[j];
                            let r2 = d.length_squared();
                            let s = 0.5 * K::SUPPORT * hsum;
                            let (w, f) = K::w_and_gradient_factor_hinv::<D>(r2.sqrt(), 2.0 / hsum);
                            pj[c] = j as u32;
                            pg[c] = f;
                            pw[c] = w;
                            c += usize::from(r2 < s * s);
                        }
                        // Then the sums over the interacting pairs (an odd
                        // last one beside the particle itself with f = 0:
                        // that lane adds exactly zero).
                        // ∂v^α/∂x^β = Σ_j V_j (v_j − v_i)^α ∂_β W_ij
                        let mut grad = Tensor3x2::ZERO;
                        // `M = −Σ V_j f_ij d ⊗ d` is symmetric: six sums.
                        let mut moment = SymTensorx2::ZERO;
                        macro_rules! sums {
                            ($j0:expr, $j1:expr, $f:expr) => {{
                                let (j0, j1, f): (usize, usize, f64x2) = ($j0, $j1, $f);
                                let d = separation!(j0, j1);
                                let volume_j = pack(volume[j0], volume[j1]);
                                grad.add_outer((Vec3x2::new(vel[j0], vel[j1]) - vi2) * volume_j, d * f);
                                if correct {
                                    moment.add_outer_upper(d * (-volume_j * f), d);
                                }
                            }};
                        }
                        let mut chunks = pj[..c].chunks_exact(2).zip(pg[..c].chunks_exact(2));
                        for (j, f) in chunks.by_ref() {
                            sums!(j[0] as usize, j[1] as usize, pack(f[0], f[1]));
                        }
                        if c % 2 == 1 {
                            sums!(pj[c - 1] as usize, i, pack(pg[c - 1], 0.0));
                        }
                        let mut grad = grad.sum();
                        let moment = moment.sum();
                        *count = c as u32;
                        if quadratic {
                            // The fit over the interacting pairs just found
                            // (a second loop, so other scenes pay nothing).
                            let mut fit = Fit::new(D::DIM, 1.0 / hi);
                            for (&j, &w) in pj[..c].iter().zip(&pw[..c]) {
                                let j = j as usize;
                                let mut d = xi - pos[j];
                                if any {
                                    d = per.minimum_image(d, lengths);
                                }
                                fit.add(-d, mass[j] * w, vel[j] - vi);
                            }
                            grad = fit.solve();
                        }
                        let mut correction = IDENTITY3;
                        if correct {
                            if let Some(inv) = moment.to_tensor3().inverse_block(D::DIM) {
                                grad = grad.matmul(&inv);
                                if full {
                                    correction = inv.transposed();
                                }
                            }
                        }
                        if let Some(slot) = slot {
                            *slot = correction;
                        }
                        let rho_i = rho[i];
                        out.density_rate = if continuity { -rho_i * grad.trace() } else { 0.0 };
                        let eos = mat.eos.evaluate(rho_i, u[i]);
                        *pressure = eos.pressure;
                        *sound = eos.sound_speed;
                        let input = StressInput {
                            density: rho_i,
                            energy: u[i],
                            pressure: eos.pressure,
                            sound_speed: eos.sound_speed,
                            strain_rate: grad.symmetric(),
                            rotation_rate: grad.antisymmetric(),
                            smoothing_length: hi,
                        };
                        let resp = mat.rheology.evaluate(&input, stress, state, rate);
                        let sigma = if R::HAS_DEVIATORIC_STRESS {
                            resp.deviatoric_stress - SymTensor::diagonal(resp.pressure)
                        } else {
                            SymTensor::diagonal(-resp.pressure)
                        };
                        let inv_rho2 = 1.0 / (rho_i * rho_i);
                        out.stress_rate = if R::HAS_DEVIATORIC_STRESS { resp.stress_rate } else { SymTensor::ZERO };
                        out.longitudinal_speed = mat.longitudinal_speed(eos.sound_speed, rho_i);
                        *nb = Neighbour {
                            stress_rho2: sigma * inv_rho2,
                            artificial_stress: match art {
                                Some(a) => artificial_stress(&sigma, a.epsilon * inv_rho2),
                                None => SymTensor::ZERO,
                            },
                            sound_speed: eos.sound_speed,
                            density: rho_i,
                            mass: mass[i],
                            smoothing_length: hi,
                        };
                    },
                );
        }
    }

    /// Pass 2: accelerations, energy rates, signal speeds, XSPH.
    fn pass2(&mut self) {
        let per = self.config.periodic;
        let lengths = per.lengths();
        let any = per.any();
        let visc = self.config.viscosity;
        let art = self.config.artificial_stress;
        let xsph = self.config.xsph;
        let p = &self.particles;
        let nbs = &self.neighbour[..];
        // Slices of one length: once `nbs[j]` is checked, `pos[j]` and
        // `vel[j]` need no bounds check of their own.
        let n = nbs.len();
        let (pos, vel, kind) = (&p.position[..n], &p.velocity[..n], &p.kind);
        let p1 = &self.pass1;
        let (alpha, beta, eps2) = visc.map_or((0.0, 0.0, 0.01), |v| (v.alpha, v.beta, v.epsilon));
        let use_visc = visc.is_some();
        let (art_n, art_shape_dp) = art.map_or((0, 1.0), |a| (a.exponent, K::shape(a.spacing_over_h, D::DIM)));
        let use_art = art.is_some() && art_shape_dp > 0.0;
        let inv_w_dp = 1.0 / (art_shape_dp * K::normalisation(D::DIM));
        let pairs = &self.pairs;
        let stride = pairs.stride;
        let full = self.config.kernel_correction == KernelCorrection::Full;
        let corr = &self.correction;
        self.acceleration.par_iter_mut().zip(self.pass2.par_iter_mut()).enumerate().with_min_len(MIN_LEN).for_each(
            |(i, (acc, out))| {
                let xi = pos[i];
                let vi = vel[i];
                let me = nbs[i];
                let (hi, rho_i, ci, ti, ri) =
                    (me.smoothing_length, me.density, me.sound_speed, me.stress_rho2, me.artificial_stress);
                // Two neighbours per iteration, one per f64x2 lane (each
                // lane is the scalar pair term bit for bit; see `lanes`).
                let mut a = Vec3x2::ZERO;
                let mut du = f64x2::ZERO;
                let mut mu_max = f64x2::ZERO;
                let mut dxs = Vec3x2::ZERO;
                let (hi2, rho_i2, ci2) = (f64x2::splat(hi), f64x2::splat(rho_i), f64x2::splat(ci));
                let (ti2, ri2, xi2, vi2) =
                    (SymTensorx2::splat(&ti), SymTensorx2::splat(&ri), Vec3x2::splat(xi), Vec3x2::splat(vi));
                macro_rules! pair {
                    ($j0:expr, $j1:expr, $f:expr, $w_ij:expr) => {{
                        let (j0, j1, f, w_ij): (usize, usize, f64x2, f64x2) = ($j0, $j1, $f, $w_ij);
                        let (n0, n1) = (&nbs[j0], &nbs[j1]);
                        let d = if any {
                            Vec3x2::new(
                                per.minimum_image(xi - pos[j0], lengths),
                                per.minimum_image(xi - pos[j1], lengths),
                            )
                        } else {
                            xi2 - Vec3x2::new(pos[j0], pos[j1])
                        };
                        let hij = (hi2 + pack(n0.smoothing_length, n1.smoothing_length)) * f64x2::splat(0.5);
                        let r2 = d.length_squared();
                        let mut gw = d * f;
                        if full {
                            let [g0, g1] = gw.lanes();
                            gw =
                                Vec3x2::new(corr[i].add(&corr[j0]).dot(g0) * 0.5, corr[i].add(&corr[j1]).dot(g1) * 0.5);
                        }
                        let mut t = ti2 + SymTensorx2::new(&n0.stress_rho2, &n1.stress_rho2);
                        if use_art {
                            // f_ij = W(r, h̄)/W(Δp, h̄) = W(r, h̄) h̄^d / (σ_d f(Δp/h)).
                            let fij = w_ij * lanes::pow_dim(hij, D::DIM) * f64x2::splat(inv_w_dp);
                            t += (ri2 + SymTensorx2::new(&n0.artificial_stress, &n1.artificial_stress))
                                * lanes::small_power(fij, art_n);
                        }
                        let vij = vi2 - Vec3x2::new(vel[j0], vel[j1]);
                        let mut force = t.dot(gw);
                        let rho_j = pack(n0.density, n1.density);
                        if use_visc {
                            // Branch-free: approaching and receding pairs come
                            // in no predictable order, and a mispredicted branch
                            // costs more than the arithmetic. One division for
                            // both quotients: μ = h̄ min(v·x, 0)/den, Π = …/ρ̄.
                            let vr = vij.dot(d).fast_min(f64x2::ZERO);
                            let den = r2 + f64x2::splat(eps2) * hij * hij;
                            let rho_sum = rho_i2 + rho_j;
                            let q = f64x2::ONE / (den * rho_sum);
                            let mu = hij * vr * rho_sum * q;
                            let c_sum = ci2 + pack(n0.sound_speed, n1.sound_speed);
                            let pi =
                                (f64x2::splat(-alpha) * c_sum * mu + f64x2::splat(2.0 * beta) * mu * mu) * (den * q);
                            force -= gw * pi;
                            mu_max = mu_max.fast_max(-mu);
                        }
                        let mj = pack(n0.mass, n1.mass);
                        a += force * mj;
                        du -= f64x2::splat(0.5) * mj * vij.dot(force);
                        if let Some(e) = xsph {
                            dxs -= vij * (f64x2::splat(2.0 * e) * mj * w_ij / (rho_i2 + rho_j));
                        }
                    }};
                }
                let start = i * stride;
                let end = start + pairs.count[i] as usize;
                let (index, gradient, kernel) =
                    (&pairs.index[start..end], &pairs.gradient[start..end], &pairs.kernel[start..end]);
                // Exact chunks: one bounds check per particle, not per pair.
                let mut chunks = index.chunks_exact(2).zip(gradient.chunks_exact(2)).zip(kernel.chunks_exact(2));
                for ((j, f), w) in chunks.by_ref() {
                    pair!(j[0] as usize, j[1] as usize, pack(f[0], f[1]), pack(w[0], w[1]));
                }
                if let (Some(&j), Some(&f), Some(&w)) = (index.last(), gradient.last(), kernel.last()) {
                    if index.len() % 2 == 1 {
                        // The odd last pair, beside the particle itself with
                        // zero kernel values: that lane adds exactly zero.
                        pair!(j as usize, i, pack(f, 0.0), pack(w, 0.0));
                    }
                }
                let (a, du, mu_max, dxs) = (a.sum(), du.reduce_add(), mu_max.to_array(), dxs.sum());
                let mu_max = mu_max[0].max(mu_max[1]);
                *acc = if kind[i] == ParticleKind::Free { a } else { DVec3::ZERO };
                out.energy_rate = du;
                out.signal_speed = p1[i].longitudinal_speed + 1.2 * (alpha * ci + beta * mu_max);
                out.xsph = if kind[i] == ParticleKind::Free { dxs } else { DVec3::ZERO };
            },
        );
    }

    fn add_gravity(&mut self) {
        if !G::ACTIVE {
            return;
        }
        let p = &self.particles;
        let sources = Sources { positions: &p.position, masses: &p.mass, smoothing_lengths: &p.smoothing_length };
        self.gravity.accelerate(sources, &mut self.acceleration);
        for (a, k) in self.acceleration.iter_mut().zip(&p.kind) {
            if *k != ParticleKind::Free {
                *a = DVec3::ZERO;
            }
        }
    }

    /// True when every evolved and derived field of particle `i` is finite.
    #[inline(always)]
    fn is_finite_at(&self, i: usize) -> bool {
        let p = &self.particles;
        p.position[i].is_finite()
            && p.velocity[i].is_finite()
            && p.density[i].is_finite()
            && p.energy[i].is_finite()
            && p.deviatoric_stress[i].is_finite()
            && p.smoothing_length[i].is_finite()
            && p.pressure[i].is_finite()
            && self.acceleration[i].is_finite()
            && self.pass1[i].density_rate.is_finite()
            && self.pass1[i].stress_rate.is_finite()
            && self.pass2[i].energy_rate.is_finite()
            && p.rheology_state[i].is_finite()
    }

    /// The error naming the first non-finite field of particle `i`.
    fn non_finite(&self, i: usize) -> SpedError {
        let p = &self.particles;
        let v3 = |v: DVec3| {
            if !v.x.is_finite() {
                v.x
            } else if !v.y.is_finite() {
                v.y
            } else {
                v.z
            }
        };
        let (field, value) = if !p.position[i].is_finite() {
            ("position", v3(p.position[i]))
        } else if !p.velocity[i].is_finite() {
            ("velocity", v3(p.velocity[i]))
        } else if !p.density[i].is_finite() {
            ("density", p.density[i])
        } else if !p.energy[i].is_finite() {
            ("energy", p.energy[i])
        } else if !p.deviatoric_stress[i].is_finite() {
            ("deviatoric_stress", p.deviatoric_stress[i].max_abs())
        } else if !p.smoothing_length[i].is_finite() {
            ("smoothing_length", p.smoothing_length[i])
        } else if !p.pressure[i].is_finite() {
            ("pressure", p.pressure[i])
        } else if !self.acceleration[i].is_finite() {
            ("acceleration", v3(self.acceleration[i]))
        } else if !self.pass1[i].density_rate.is_finite() {
            ("density_rate", self.pass1[i].density_rate)
        } else if !self.pass1[i].stress_rate.is_finite() {
            ("stress_rate", self.pass1[i].stress_rate.max_abs())
        } else if !self.pass2[i].energy_rate.is_finite() {
            ("energy_rate", self.pass2[i].energy_rate)
        } else {
            ("rheology_state", f64::NAN)
        };
        SpedError::NonFinite { particle: i, id: p.id[i], field, value, step: self.step, time: self.time }
    }

    /// The time-step limits and the finite-state check in one pass.
    fn check_and_limit(&mut self) -> Result<(), SpedError> {
        let p = &self.particles;
        let continuity = self.config.density == DensityMode::Continuity;
        let floor = self.config.stress_change_floor;
        let has_stress = R::HAS_DEVIATORIC_STRESS;
        // One pass for both: the limits, and the lowest index of a particle
        // with a non-finite field (the same particle a serial scan finds
        // first, whatever the thread count).
        let identity = || (StepLimits::default(), usize::MAX);
        let (limits, bad) = (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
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
                    let v = p.density[i] / p1.density_rate.abs();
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

    /// Totals of mass, momentum, angular momentum and energy (reproducible).
    pub fn conserved(&self) -> Conserved {
        self.conserved_with(false)
    }

    /// Conserved totals; with `cached_potential`, the potential energy is
    /// the one the gravity model found in its last evaluation (when it
    /// keeps one), which spares a second tree walk per step in the energy
    /// guard.
    pub fn conserved_with(&self, cached_potential: bool) -> Conserved {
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
        let cached = if cached_potential { self.gravity.last_potential_energy() } else { None };
        let potential_energy = if let Some(e) = cached {
            e
        } else if G::ACTIVE {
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

/// Artificial stress of one particle (Gray, Monaghan & Swift 2001, eq. 16):
/// in the principal frame of `σ`, `R^{a'a'} = −ε σ^{a'a'}/ρ²` where
/// `σ^{a'a'} > 0` (tension) and 0 otherwise, rotated back. `scale = ε/ρ²`.
#[inline]
fn artificial_stress(sigma: &SymTensor, scale: f64) -> SymTensor {
    // Fast exit: a state with no tensile principal stress (trace-free test is
    // not enough, so check the largest eigenvalue bound by Gershgorin).
    let g = [
        sigma.xx + sigma.xy.abs() + sigma.xz.abs(),
        sigma.yy + sigma.xy.abs() + sigma.yz.abs(),
        sigma.zz + sigma.xz.abs() + sigma.yz.abs(),
    ];
    if g[0] <= 0.0 && g[1] <= 0.0 && g[2] <= 0.0 {
        return SymTensor::ZERO;
    }
    sigma.positive_part() * (-scale)
}

impl<D, K, E, R, G, N> System for SphSystem<D, K, E, R, G, N>
where
    D: Dimension,
    K: Kernel,
    E: EquationOfState,
    R: Rheology,
    G: Gravity,
    N: NeighbourSearch,
{
    type Error = SpedError;

    fn derivatives(&mut self, time: f64) -> Result<(), SpedError> {
        self.time = time;
        self.evaluations += 1;
        if let SmoothingMode::FollowDensity { eta } = self.config.smoothing {
            let p = &mut self.particles;
            p.smoothing_length
                .par_iter_mut()
                .zip(p.mass.par_iter().zip(p.density.par_iter()))
                .with_min_len(4096)
                .for_each(|(h, (m, rho))| *h = eta * D::root(m / rho));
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
        self.pass1();
        let t2 = std::time::Instant::now();
        self.pass2();
        let t3 = std::time::Instant::now();
        self.add_gravity();
        let t4 = std::time::Instant::now();
        self.check_and_limit()?;
        let t5 = std::time::Instant::now();
        let st = &mut self.stage_times;
        st.neighbours += (t1 - t0).as_secs_f64();
        st.pass1 += (t2 - t1).as_secs_f64();
        st.pass2 += (t3 - t2).as_secs_f64();
        st.gravity += (t4 - t3).as_secs_f64();
        st.checks += (t5 - t4).as_secs_f64();
        Ok(())
    }

    fn drift(&mut self, dt: f64) {
        self.move_positions(dt, false);
    }

    fn kick(&mut self, dt: f64) {
        let continuity = self.config.density == DensityMode::Continuity;
        let p = &mut self.particles;
        let (acc, p1, p2, sr) = (&self.acceleration, &self.pass1, &self.pass2, &self.state_rate);
        p.velocity.par_iter_mut().zip(acc.par_iter()).with_min_len(4096).for_each(|(v, a)| *v += *a * dt);
        if continuity {
            p.density.par_iter_mut().zip(p1.par_iter()).with_min_len(4096).for_each(|(r, o)| *r += o.density_rate * dt);
        }
        p.energy.par_iter_mut().zip(p2.par_iter()).with_min_len(4096).for_each(|(u, o)| *u += o.energy_rate * dt);
        if R::HAS_DEVIATORIC_STRESS {
            p.deviatoric_stress
                .par_iter_mut()
                .zip(p1.par_iter())
                .with_min_len(4096)
                .for_each(|(s, o)| *s += o.stress_rate * dt);
        }
        if std::mem::size_of::<R::State>() > 0 {
            p.rheology_state.par_iter_mut().zip(sr.par_iter()).with_min_len(4096).for_each(|(s, r)| s.advance(r, dt));
        }
    }

    fn save(&mut self) {
        let p = &self.particles;
        let s = &mut self.saved;
        s.position.clone_from(&p.position);
        s.velocity.clone_from(&p.velocity);
        s.density.clone_from(&p.density);
        s.energy.clone_from(&p.energy);
        if R::HAS_DEVIATORIC_STRESS {
            s.stress.clone_from(&p.deviatoric_stress);
        }
        s.state.clone_from(&p.rheology_state);
    }

    fn drift_from_saved(&mut self, dt: f64) {
        self.move_positions(dt, true);
    }

    fn kick_from_saved(&mut self, dt: f64) {
        let continuity = self.config.density == DensityMode::Continuity;
        let p = &mut self.particles;
        let s = &self.saved;
        let (acc, p1, p2, sr) = (&self.acceleration, &self.pass1, &self.pass2, &self.state_rate);
        p.velocity.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, v)| *v = s.velocity[i] + acc[i] * dt);
        if continuity {
            p.density
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, r)| *r = s.density[i] + p1[i].density_rate * dt);
        }
        p.energy
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(i, u)| *u = s.energy[i] + p2[i].energy_rate * dt);
        if R::HAS_DEVIATORIC_STRESS {
            p.deviatoric_stress
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, st)| *st = s.stress[i] + p1[i].stress_rate * dt);
        }
        if std::mem::size_of::<R::State>() > 0 {
            p.rheology_state
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, st)| st.advance_from(&s.state[i], &sr[i], dt));
        }
    }

    fn step_limits(&self) -> StepLimits {
        self.limits
    }
}
