//! The two gather passes over each particle's neighbours.
//!
//! Pass 1, per particle: its interacting pairs and their kernel values
//! ([`Cloud::interacting_pairs`]), the velocity gradient and moment matrix
//! ([`Cloud::gradient_sums`]), the quadratic fit or the kernel-gradient
//! correction, `dρ/dt`, the EOS and the rheology, its own part of the
//! stress divergence ([`own_stress`]) and the record its neighbours read
//! (with each term's).
//!
//! Pass 2, per pair: the stress divergence's pair stress
//! ([`pair_stress_x2`]) and each term's, the force `t · ∇W` and each term's,
//! then `dv/dt` and `du/dt`; each term finishes the particle (signal speed,
//! drift).
//!
//! The pair loops take a particle's neighbours two at a time, one per
//! `f64x2` lane ([`sped_math::lanes`]); each lane computes the scalar pair
//! term bit for bit, so only the order of the sum over neighbours differs
//! from a one-at-a-time loop. Their bodies are local macros rather than
//! closures: closures holding the lane accumulators were not inlined, which
//! sent every accumulation through memory.

use super::stress_divergence::{OwnInput, correct_gradient, own_stress, pair_stress_x2};
use super::{IDENTITY3, MIN_LEN, Neighbour, SphSystem, keeps_correction};
use crate::config::{DensityMode, KernelCorrection, Periodicity};
use crate::neighbours::NeighbourSearch;
use crate::particles::ParticleKind;
use crate::quadratic::Fit;
use crate::scheme::{EosStateOf, Scheme};
use crate::terms::{Finish, Own, OwnX2, PairTerm, PairX2, Particle};
use rayon::prelude::*;
use sped_eos::{EosState, EquationOfState};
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
        let stride = self.pairs.stride;
        let pairs = &mut self.pairs;
        if keep && self.correction.len() != p.len() {
            self.correction.resize(p.len(), IDENTITY3);
        }
        let corrections = &mut self.correction;
        let uniform_h = h.iter().all(|&x| x == h[0]);
        let cloud = Cloud { pos, vel, h, volume, per, lengths, any, uniform_h };
        for (m, range) in self.ranges.iter().enumerate() {
            let mat = &self.materials[m];
            let a = range.start;
            let b = range.end;
            // Each particle's correction slot when it is kept, `None` otherwise.
            let slots = if keep {
                rayon::iter::Either::Left(corrections[a..b].par_iter_mut().map(Some))
            } else {
                rayon::iter::Either::Right((a..b).into_par_iter().map(|_| None))
            };
            self.pass1[a..b]
                .par_iter_mut()
                .zip(self.own[a..b].par_iter_mut())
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
                        (
                            (((((((((((out, own), count), pj), pg), pw), nb), stress), state), rate), pressure), sound),
                            slot,
                        ),
                    )| {
                        let i = a + k;
                        let (xi, vi, hi) = (pos[i], vel[i], h[i]);
                        // The interacting pairs and their kernel values,
                        // then the velocity gradient and the moment matrix.
                        let slots = PairSlots { index: &mut *pj, gradient: &mut *pg, kernel: &mut *pw };
                        let c = cloud.interacting_pairs::<S::Kernel, S::Dim>(i, lists.of(i), *count, keep_w, slots);
                        let sums = cloud.gradient_sums(i, &pj[..c], &pg[..c], correct, consistent);
                        let (mut grad, moment, volume_gradient) = (sums.gradient, sums.moment, sums.volume_gradient);
                        *count = c as u32;
                        if quadratic {
                            // The fit over the interacting pairs just found
                            // (a second loop, so other scenes pay nothing).
                            let mut fit = Fit::new(S::Dim::DIM, 1.0 / hi);
                            for (&j, &w) in pj[..c].iter().zip(&pw[..c]) {
                                let j = j as usize;
                                fit.add(-cloud.separation(xi, j), mass[j] * w, vel[j] - vi);
                            }
                            grad = fit.solve();
                        }
                        // The corrected gradient is `∇v L_i` (`L_i` symmetric).
                        let corrected = correct_gradient::<S::Dim>(grad, &moment, correct, consistent);
                        let grad = corrected.gradient;
                        let rho_i = rho[i];
                        out.density_rate = if continuity { -rho_i * grad.trace() } else { 0.0 };
                        // The EOS updates its part of the state (a history),
                        // the rheology its own part and that part's rate.
                        let mut history = EosStateOf::<S>::of(state);
                        let eos = mat.eos.evaluate_with(rho_i, u[i], &mut history);
                        EosStateOf::<S>::set(state, history);
                        let state = EosStateOf::<S>::rheology_mut(state);
                        let rate = EosStateOf::<S>::rheology_mut(rate);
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
                        let sigma = if S::Rheology::HAS_DEVIATORIC_STRESS {
                            resp.deviatoric_stress - SymTensor::diagonal(resp.pressure)
                        } else {
                            SymTensor::diagonal(-resp.pressure)
                        };
                        let gs = if gravity_stress.is_empty() { 0.0 } else { gravity_stress[i] };
                        let input = OwnInput {
                            sigma,
                            pressure: resp.pressure,
                            gravity_stress: gs,
                            volume: volume[i],
                            density: rho_i,
                        };
                        let own_part = own_stress(consistent, &input, &corrected, &volume_gradient);
                        own.self_force = own_part.self_force;
                        own.stress_power = own_part.stress_power;
                        if let Some(slot) = slot {
                            *slot = corrected.correction.transposed();
                        }
                        out.stress_rate =
                            if S::Rheology::HAS_DEVIATORIC_STRESS { resp.stress_rate } else { SymTensor::ZERO };
                        (out.longitudinal_speed, own.signal_longitudinal_speed) =
                            mat.speeds(eos.sound_speed, rho_i, eos.pressure, u[i], state);
                        let particle = Particle {
                            density: rho_i,
                            pressure: resp.pressure,
                            sound_speed: eos.sound_speed,
                            smoothing_length: hi,
                            stress: sigma,
                            velocity_gradient: grad,
                        };
                        *nb = Neighbour {
                            stress: own_part.record,
                            sound_speed: eos.sound_speed,
                            density: rho_i,
                            mass: mass[i],
                            smoothing_length: hi,
                            terms: terms.record(&setup, &particle),
                        };
                    },
                );
        }
    }

    /// Pass 2: accelerations, energy rates, signal speeds, drift
    /// corrections: the stress divergence and the terms, pair by pair.
    pub(super) fn pass2(&mut self) {
        let per = self.config.periodic;
        let lengths = per.lengths();
        let any = per.any();
        let terms = &self.terms;
        let setup = terms.setup::<S::Dim, S::Kernel>();
        let p = &self.particles;
        let nbs = &self.neighbour[..];
        // Slices of one length: once `nbs[j]` is checked, `pos[j]` and
        // `vel[j]` need no bounds check of their own.
        let n = nbs.len();
        let (pos, vel, kind) = (&p.position[..n], &p.velocity[..n], &p.kind);
        let own = &self.own;
        let pairs = &self.pairs;
        let stride = pairs.stride;
        let full = self.config.kernel_correction == KernelCorrection::Full;
        let consistent = self.config.kernel_correction == KernelCorrection::Consistent;
        // The pair stress `t` times the gradient: the plain forms' stress,
        // and the terms' pair stress (none in the consistent form without
        // such a term: skip the product).
        let pair_stress = !consistent || terms.adds_pair_stress(&setup);
        let corr = &self.correction;
        // The softening term of self-gravity in the pair form that pairs with
        // the density equation, `Σ_j m_j (s_i + s_j)/(ρ_i ρ_j) ∇_i W_ij` for
        // the continuity equation's `ρ_i Σ_j V_j v_ij·∇_i W_ij`
        // (in the consistent form it is part of `σ L`).
        let gravity_stress = &self.gravity_stress[..];
        let softened = !gravity_stress.is_empty() && !consistent;
        // With summation density `dρ_i/dt = Σ_j m_j v_ij·∇_i W_ij`, whose
        // partner is the `s/ρ²` form.
        let summation = self.config.density == DensityMode::Summation;
        self.acceleration.par_iter_mut().zip(self.pass2.par_iter_mut()).enumerate().with_min_len(MIN_LEN).for_each(
            |(i, (acc, out))| {
                let xi = pos[i];
                let vi = vel[i];
                let me = &nbs[i];
                let own_i =
                    Own { density: me.density, sound_speed: me.sound_speed, smoothing_length: me.smoothing_length };
                let own2 = OwnX2::splat(&own_i);
                let ti = me.stress.stress_rho2();
                // Two neighbours per iteration, one per f64x2 lane (each
                // lane is the scalar pair term bit for bit; see `lanes`).
                let mut a = Vec3x2::ZERO;
                let mut du = f64x2::ZERO;
                let mut sums = [<S::Terms as PairTerm>::Sum::default(); 2];
                // Consistent form: Σ_j V_j σ_j L_j ∇W_ij.
                let mut sg = Vec3x2::ZERO;
                let mut soft = Vec3x2::ZERO;
                let gs_i = if softened { gravity_stress[i] } else { 0.0 };
                let gs_i2 = f64x2::splat(gs_i);
                let (ti2, xi2, vi2) = (SymTensorx2::splat(&ti), Vec3x2::splat(xi), Vec3x2::splat(vi));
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
                        let mut gw = d * f;
                        if full {
                            let [g0, g1] = gw.lanes();
                            gw =
                                Vec3x2::new(corr[i].add(&corr[j0]).dot(g0) * 0.5, corr[i].add(&corr[j1]).dot(g1) * 0.5);
                        }
                        let pair = PairX2 {
                            separation: d,
                            distance_squared: d.length_squared(),
                            gradient: gw,
                            kernel: w_ij,
                            smoothing_length: (own2.smoothing_length + pack(n0.smoothing_length, n1.smoothing_length))
                                * f64x2::splat(0.5),
                            velocity: vi2 - Vec3x2::new(vel[j0], vel[j1]),
                            mass: pack(n0.mass, n1.mass),
                            density: pack(n0.density, n1.density),
                            sound_speed: pack(n0.sound_speed, n1.sound_speed),
                        };
                        // The stress divergence, then the terms' pair stress.
                        let mut t = pair_stress_x2(consistent, &ti2, [&n0.stress, &n1.stress], gw, &mut sg);
                        let records = [&n0.terms, &n1.terms];
                        terms.pair_stress_x2::<S::Dim>(&setup, &me.terms, records, &pair, &mut t);
                        let mut force = if pair_stress { t.dot(gw) } else { Vec3x2::ZERO };
                        terms.pair_x2::<S::Dim>(&setup, &me.terms, records, &own2, &pair, &mut force, &mut sums);
                        a += force * pair.mass;
                        du -= f64x2::splat(0.5) * pair.mass * pair.velocity.dot(force);
                        if softened {
                            let (mj, rho_j) = (pair.mass, pair.density);
                            let gs_j = pack(gravity_stress[j0], gravity_stress[j1]);
                            soft += gw
                                * if summation {
                                    (gs_i2 / (own2.density * own2.density) + gs_j / (rho_j * rho_j)) * mj
                                } else {
                                    (gs_i2 + gs_j) * mj / (own2.density * rho_j)
                                };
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
                let (mut a, mut du) = (a.sum(), du.reduce_add());
                if softened {
                    a += soft.sum();
                }
                if consistent {
                    // dv_i/dt += (σ_i L_i Σ_j V_j ∇W_ij + Σ_j V_j σ_j L_j ∇W_ij)/ρ_i,
                    // the first sum from pass 1.
                    a += sg.sum() * (1.0 / me.density) + own[i].self_force;
                    du += own[i].stress_power;
                }
                let mut finish =
                    Finish { signal_speed: own[i].signal_longitudinal_speed, drift: DVec3::ZERO, energy_rate: du };
                terms.finish(&setup, &own_i, sums, &mut finish);
                let free = kind[i] == ParticleKind::Free;
                *acc = if free { a } else { DVec3::ZERO };
                out.energy_rate = finish.energy_rate;
                out.signal_speed = finish.signal_speed;
                out.drift = if free { finish.drift } else { DVec3::ZERO };
            },
        );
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
        // A macro, not a closure: see the module documentation.
        macro_rules! add {
            ($j0:expr, $j1:expr, $f:expr) => {{
                let (j0, j1, f): (usize, usize, f64x2) = ($j0, $j1, $f);
                let d = self.separation_x2(xi, j0, j1);
                // V_j ∇W_ij once, for all three sums.
                let vgw = d * (pack(volume[j0], volume[j1]) * f);
                grad.add_outer(Vec3x2::new(vel[j0], vel[j1]) - vi2, vgw);
                if correct {
                    moment.add_outer_upper(vgw, d);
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
        GradientSums { gradient: grad.sum(), moment: moment.sum() * -1.0, volume_gradient }
    }
}
