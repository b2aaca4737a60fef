//! Barnes–Hut tree gravity with a grouped walk.
//!
//! Barnes & Hut 1986 (Nature 324, 446) with quadrupole moments
//! (Hernquist 1987, ApJS 64, 715) and the grouped walk of Barnes 1990
//! (J. Comput. Phys. 87, 161): the tree is walked once per *group* (a node
//! of at most `group_size` particles), producing one interaction list of
//! accepted nodes and of particle ranges to sum directly, which every
//! particle of the group then evaluates.
//!
//! # Opening criterion
//! A node of radius `b` about its centre of mass (every particle inside
//! lies within `b`) is accepted as a multipole for a group when the
//! distance `d` from the node's centre of mass to the group's bounding box
//! satisfies `d > b/θ` (the geometric criterion of Barnes & Hut, measured
//! from the nearest point of the group, so it holds for every particle in
//! it) **and** `d > b + κ h_max`, so no accepted node holds a particle
//! within the kernel support of a group particle: softening only ever
//! applies to directly summed pairs.
//!
//! # Less frequent updates
//! The elastic time step is ~1e-4 of the free-fall time, and gravity changes
//! on the dynamical time. With [`UpdatePolicy::Displacement`] the field of
//! the last full evaluation is reused as long as no particle has moved more
//! than `fraction · h_min` since then (and at most `max_reuse` times in a
//! row). A field held constant errs by the field's change over that
//! displacement, `|δa| ≲ |∇a| δx`, and it errs systematically for a body
//! that turns: `Σ m (x − x_ref) × a_ref` is a torque along the spin. So
//! once two full fields exist the reused one is their linear extrapolation
//! in time (with evaluations standing in for time), which turns with the
//! body to first order and leaves an error of second order in the reuse
//! time.

use crate::direct::ordered_sum;
use crate::octree::{Node, Octree};
use crate::softening::KernelSoftening;
use crate::{GRAVITATIONAL_CONSTANT, Gravity, Sources};
use rayon::prelude::*;
use sped_kernels::Kernel;
use sped_math::bytes::{DecodeError, Decoder, Encoder};
use sped_math::{DVec3, ParameterError};

/// Multipole order of accepted nodes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Multipole {
    /// Mass at the centre of mass.
    Monopole,
    /// Monopole plus the traceless quadrupole.
    Quadrupole,
}

/// When the tree gravity is recomputed.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum UpdatePolicy {
    /// On every evaluation of the derivatives.
    Always,
    /// Reuse the last field while every particle has moved less than
    /// `fraction` of the smallest smoothing length since it was computed,
    /// and at most `max_reuse` evaluations in a row; once two full fields
    /// exist, the reused field is their linear extrapolation in time.
    Displacement {
        /// Allowed displacement over the smallest smoothing length.
        fraction: f64,
        /// Longest run of reused evaluations.
        max_reuse: u32,
    },
}

/// Counters of full and reused evaluations.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct GravityStats {
    /// Evaluations that walked the tree.
    pub full: u64,
    /// Evaluations that reused the previous field.
    pub reused: u64,
    /// Multipole interactions per particle in the last full evaluation.
    pub nodes_per_particle: f64,
    /// Directly summed pairs per particle in the last full evaluation.
    pub pairs_per_particle: f64,
}

#[derive(Clone, Debug, Default)]
struct InteractionList {
    group: u32,
    nodes: Vec<u32>,
    ranges: Vec<(u32, u32)>,
    stack: Vec<u32>,
    /// Accepted nodes packed for the far-field loop, in f32, relative to
    /// the group's centre: x, y, z, mass, Qxx, Qyy, Qzz, Qxy, Qxz, Qyz, each
    /// padded to a multiple of [`LANES`] with massless entries.
    packed: [Vec<f32>; 10],
    centre: DVec3,
}

/// Width of the far-field loop's blocks (the compiler vectorises them).
const LANES: usize = 8;

/// Self-gravity by a Barnes–Hut octree (see the module documentation).
///
/// ```
/// use sped_gravity::{BarnesHut, DirectSum, Sources, UpdatePolicy};
/// use sped_kernels::CubicSpline;
/// use sped_math::DVec3;
/// // 1000 unit masses on a jittered lattice: the tree matches direct
/// // summation to under 1 % of the mean field at θ = 0.5 with quadrupoles
/// // (relative to each particle's own field the error is larger near the
/// // centre, where the field vanishes).
/// let x: Vec<DVec3> = (0..1000)
///     .map(|k| DVec3::new((k % 10) as f64, (k / 10 % 10) as f64, (k / 100) as f64) + DVec3::splat(0.01 * (k % 7) as f64))
///     .collect();
/// let (m, h) = (vec![1.0; 1000], vec![0.6; 1000]);
/// let s = Sources { positions: &x, masses: &m, smoothing_lengths: &h };
/// let mut tree = BarnesHut::new::<CubicSpline>(0.5)?
///     .with_constant(1.0)?
///     .with_update(UpdatePolicy::Displacement { fraction: 0.05, max_reuse: 20 })?;
/// let (mut at, mut pt) = (vec![DVec3::ZERO; 1000], vec![0.0; 1000]);
/// tree.field(s, &mut at, &mut pt);
/// let (mut ad, mut pd) = (vec![DVec3::ZERO; 1000], vec![0.0; 1000]);
/// DirectSum::new::<CubicSpline>().with_constant(1.0)?.field(s, &mut ad, &mut pd);
/// let mean = ad.iter().map(|a| a.length()).sum::<f64>() / 1000.0;
/// let worst = at.iter().zip(&ad).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max) / mean;
/// assert!(worst < 1e-2, "{worst}");
/// # Ok::<(), sped_math::ParameterError>(())
/// ```
#[derive(Clone, Debug)]
pub struct BarnesHut {
    constant: f64,
    theta: f64,
    multipole: Multipole,
    softening: KernelSoftening,
    group_size: usize,
    policy: UpdatePolicy,
    tree: Octree,
    lists: Vec<InteractionList>,
    groups: usize,
    group_of: Vec<u32>,
    field: Vec<(DVec3, f64)>,
    /// `Σ_j ∂φ_ij/∂h_i` of the last full softened evaluation, tree order.
    dphi: Vec<f64>,
    /// The same in the particles' order, reused with the field.
    cached_dphi: Vec<f64>,
    reference_positions: Vec<DVec3>,
    cached: Vec<DVec3>,
    /// The field of the full evaluation before the last (empty when there
    /// is none to extrapolate from) and the evaluations between the two.
    previous: Vec<DVec3>,
    span: u32,
    reuse_run: u32,
    last_potential_energy: Option<f64>,
    stats: GravityStats,
}

impl BarnesHut {
    /// A tree with opening angle `theta` (0 < θ ≤ 1.2), quadrupole moments,
    /// the SI gravitational constant and the softening of kernel `K`.
    pub fn new<K: Kernel>(theta: f64) -> Result<Self, ParameterError> {
        sped_math::error::require_positive("BarnesHut", "theta", theta)?;
        if theta > 1.2 {
            return Err(ParameterError::new("BarnesHut", "theta", theta, "at most 1.2"));
        }
        Ok(Self {
            constant: GRAVITATIONAL_CONSTANT,
            theta,
            multipole: Multipole::Quadrupole,
            softening: KernelSoftening::new::<K>(),
            group_size: 32,
            policy: UpdatePolicy::Always,
            tree: Octree::new(8),
            lists: Vec::new(),
            groups: 0,
            group_of: Vec::new(),
            field: Vec::new(),
            dphi: Vec::new(),
            cached_dphi: Vec::new(),
            reference_positions: Vec::new(),
            cached: Vec::new(),
            previous: Vec::new(),
            span: 0,
            reuse_run: 0,
            last_potential_energy: None,
            stats: GravityStats::default(),
        })
    }

    /// Use another gravitational constant (e.g. 1 in code units).
    pub fn with_constant(mut self, g: f64) -> Result<Self, ParameterError> {
        sped_math::error::require_positive("BarnesHut", "gravitational_constant", g)?;
        self.constant = g;
        Ok(self)
    }

    /// Multipole order (default quadrupole).
    pub fn with_multipole(mut self, m: Multipole) -> Self {
        self.multipole = m;
        self
    }

    /// Leaf size of the tree (default 8) and particles per walk group
    /// (default 32).
    pub fn with_sizes(mut self, leaf_size: usize, group_size: usize) -> Result<Self, ParameterError> {
        if leaf_size == 0 || group_size < leaf_size {
            return Err(ParameterError::new("BarnesHut", "group_size", group_size as f64, "at least leaf_size ≥ 1"));
        }
        self.tree = Octree::new(leaf_size);
        self.group_size = group_size;
        Ok(self)
    }

    /// Update policy (default [`UpdatePolicy::Always`]).
    pub fn with_update(mut self, policy: UpdatePolicy) -> Result<Self, ParameterError> {
        if let UpdatePolicy::Displacement { fraction, .. } = policy {
            sped_math::error::require_positive("BarnesHut", "fraction", fraction)?;
        }
        self.policy = policy;
        Ok(self)
    }

    /// Opening angle θ.
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// How many evaluations walked the tree and how many reused the field.
    pub fn stats(&self) -> GravityStats {
        self.stats
    }

    /// The tree of the last full evaluation (for reuse by other parts). Its
    /// particle indices are the numbering of that evaluation: a
    /// renumbering ([`Gravity::permute`]) leaves them as they were until
    /// the next full evaluation.
    pub fn tree(&self) -> &Octree {
        &self.tree
    }

    /// Build the tree and evaluate acceleration and potential of every
    /// particle, in tree order into `self.field`.
    fn evaluate(&mut self, s: Sources<'_>) {
        self.evaluate_with::<false>(s);
    }

    /// A full evaluation; with `DH` also `Σ_j ∂φ_ij/∂h_i` into `dphi`
    /// (tree order).
    fn evaluate_with<const DH: bool>(&mut self, s: Sources<'_>) {
        let n = s.positions.len();
        self.tree.build(s.positions, s.masses, s.smoothing_lengths);
        self.field.resize(n, (DVec3::ZERO, 0.0));
        if n == 0 {
            return;
        }
        // Groups: the highest nodes with at most `group_size` particles,
        // in depth-first order, so their ranges partition 0..n in order.
        let nodes = self.tree.nodes();
        self.groups = 0;
        let mut stack = std::mem::take(&mut self.group_of);
        stack.clear();
        stack.push(0);
        while let Some(id) = stack.pop() {
            let node = &nodes[id as usize];
            if node.count as usize <= self.group_size || node.is_leaf() {
                if self.lists.len() <= self.groups {
                    self.lists.push(InteractionList::default());
                }
                self.lists[self.groups].group = id;
                self.groups += 1;
            } else {
                // Reverse so that the first child is popped first.
                for c in (node.first_child..node.first_child + node.children).rev() {
                    stack.push(c);
                }
            }
        }
        self.group_of = stack;
        let theta = self.theta;
        let kappa = self.softening.support();
        self.lists[..self.groups].par_iter_mut().for_each(|list| walk(nodes, list, theta, kappa));
        self.group_of.resize(n, 0);
        let (mut node_terms, mut pair_terms) = (0usize, 0usize);
        for (g, list) in self.lists[..self.groups].iter().enumerate() {
            let members = nodes[list.group as usize].count as usize;
            node_terms += members * list.nodes.len();
            pair_terms += members * list.ranges.iter().map(|r| r.1 as usize).sum::<usize>();
            for k in nodes[list.group as usize].range() {
                self.group_of[k] = g as u32;
            }
        }
        self.stats.nodes_per_particle = node_terms as f64 / n as f64;
        self.stats.pairs_per_particle = pair_terms as f64 / n as f64;
        let tree = &self.tree;
        let lists = &self.lists;
        let group_of = &self.group_of;
        let soft = &self.softening;
        let quad = self.multipole == Multipole::Quadrupole;
        let g = self.constant;
        if DH {
            self.dphi.resize(n, 0.0);
            self.field.par_iter_mut().zip(self.dphi.par_iter_mut()).enumerate().with_min_len(64).for_each(
                |(k, (out, dh))| {
                    let list = &lists[group_of[k] as usize];
                    let (a, p, d) = if quad {
                        interact::<true, true>(tree, list, soft, k)
                    } else {
                        interact::<false, true>(tree, list, soft, k)
                    };
                    *out = (a * g, p * g);
                    *dh = d * g;
                },
            );
        } else {
            self.field.par_iter_mut().enumerate().with_min_len(64).for_each(|(k, out)| {
                let list = &lists[group_of[k] as usize];
                let (a, p, _) = if quad {
                    interact::<true, false>(tree, list, soft, k)
                } else {
                    interact::<false, false>(tree, list, soft, k)
                };
                *out = (a * g, p * g);
            });
        }
        let field = &self.field;
        self.last_potential_energy = Some(0.5 * ordered_sum(n, |k| tree.masses()[k] * field[k].1));
    }

    /// Acceleration and potential (per unit mass) of every particle, in the
    /// original order, overwriting the outputs; always a full evaluation.
    pub fn field(&mut self, s: Sources<'_>, acc: &mut [DVec3], potential: &mut [f64]) {
        self.evaluate(s);
        let rank = self.tree.rank();
        let field = &self.field;
        acc.par_iter_mut().zip(potential.par_iter_mut()).enumerate().for_each(|(i, (a, p))| {
            (*a, *p) = field[rank[i] as usize];
        });
    }

    /// A full or reused evaluation; with `DH` also the softening
    /// derivative (reused along with the field).
    fn accelerate_with<const DH: bool>(&mut self, s: Sources<'_>, acc: &mut [DVec3], dphi_dh: &mut [f64]) {
        let (reuse, continuous) = self.may_reuse(&s);
        if reuse && (!DH || self.cached_dphi.len() == acc.len()) {
            if DH {
                dphi_dh.copy_from_slice(&self.cached_dphi);
            }
            self.reuse_run += 1;
            self.stats.reused += 1;
            if self.span > 0 && self.previous.len() == self.cached.len() {
                // Extrapolated linearly in time from the last two full
                // fields (evaluations stand in for time: the step changes
                // little over a reuse run). A constant field at moving
                // positions would exert a systematic torque on a spinning
                // body, `Σ m (x − x_ref) × g`, whose share of its angular
                // momentum grows as the reuse time times G ρ; the
                // extrapolated field turns with the body to first order.
                let w = self.reuse_run as f64 / self.span as f64;
                acc.par_iter_mut()
                    .zip(self.cached.par_iter().zip(&self.previous))
                    .for_each(|(a, (g, g0))| *a += *g + (*g - *g0) * w);
            } else {
                acc.par_iter_mut().zip(&self.cached).for_each(|(a, g)| *a += *g);
            }
            return;
        }
        self.evaluate_with::<DH>(s);
        self.stats.full += 1;
        let rank = self.tree.rank();
        let field = &self.field;
        if matches!(self.policy, UpdatePolicy::Displacement { .. }) {
            if continuous {
                std::mem::swap(&mut self.previous, &mut self.cached);
                self.span = self.reuse_run + 1;
            } else {
                self.previous.clear();
                self.span = 0;
            }
            self.cached.resize(acc.len(), DVec3::ZERO);
            self.cached.par_iter_mut().enumerate().for_each(|(i, c)| *c = field[rank[i] as usize].0);
            self.reference_positions.clear();
            self.reference_positions.extend_from_slice(s.positions);
            self.cached_dphi.clear();
            if DH {
                let dphi = &self.dphi;
                self.cached_dphi.extend(rank.iter().map(|&r| dphi[r as usize]));
            }
        }
        if DH {
            let dphi = &self.dphi;
            dphi_dh.par_iter_mut().zip(rank.par_iter()).for_each(|(d, &r)| *d = dphi[r as usize]);
        }
        self.reuse_run = 0;
        acc.par_iter_mut().enumerate().for_each(|(i, a)| *a += field[rank[i] as usize].0);
    }

    /// Whether the cached field may be used again, and whether the
    /// particles moved continuously since it was computed (every one by at
    /// most a few times the allowed displacement), so that a new field can
    /// be differenced against it.
    fn may_reuse(&self, s: &Sources<'_>) -> (bool, bool) {
        let UpdatePolicy::Displacement { fraction, max_reuse } = self.policy else {
            return (false, false);
        };
        let n = s.positions.len();
        if self.reference_positions.len() != n || n == 0 {
            return (false, false);
        }
        let moved = s
            .positions
            .par_iter()
            .zip(&self.reference_positions)
            .map(|(x, x0)| (*x - *x0).length_squared())
            .reduce(|| 0.0, f64::max);
        let hmin = s.smoothing_lengths.par_iter().copied().reduce(|| f64::INFINITY, f64::min);
        let allowed = (fraction * hmin).powi(2);
        (self.reuse_run < max_reuse && moved <= allowed, moved <= 16.0 * allowed)
    }
}

/// Build the interaction list of one group.
fn walk(nodes: &[Node], list: &mut InteractionList, theta: f64, kappa: f64) {
    let group = nodes[list.group as usize];
    list.nodes.clear();
    list.ranges.clear();
    list.stack.clear();
    list.stack.push(0);
    let inv_theta = 1.0 / theta;
    while let Some(id) = list.stack.pop() {
        let node = &nodes[id as usize];
        let d2 = group.box_distance_squared(node.centre_of_mass);
        let h = group.max_smoothing_length.max(node.max_smoothing_length);
        let need = (node.radius * inv_theta).max(node.radius + kappa * h);
        if d2 > need * need && node.mass > 0.0 {
            list.nodes.push(id);
        } else if node.is_leaf() {
            match list.ranges.last_mut() {
                Some(last) if last.0 + last.1 == node.first => last.1 += node.count,
                _ => list.ranges.push((node.first, node.count)),
            }
        } else {
            for c in (node.first_child..node.first_child + node.children).rev() {
                list.stack.push(c);
            }
        }
    }
    // Pack the far field. f32 keeps 7 digits, far below the 1e-3 error of
    // the multipole approximation at θ ≤ 1; positions are taken relative to
    // the group's centre so that the differences lose nothing.
    list.centre = group.centre_of_mass;
    let padded = list.nodes.len().div_ceil(LANES) * LANES;
    for f in &mut list.packed {
        f.clear();
        f.reserve(padded);
    }
    for &id in &list.nodes {
        let n = &nodes[id as usize];
        let d = n.centre_of_mass - list.centre;
        let q = &n.quadrupole;
        let v = [d.x, d.y, d.z, n.mass, q.xx, q.yy, q.zz, q.xy, q.xz, q.yz];
        for (f, x) in list.packed.iter_mut().zip(v) {
            f.push(x as f32);
        }
    }
    // Massless padding far away: contributes exactly zero.
    for _ in list.nodes.len()..padded {
        for (k, f) in list.packed.iter_mut().enumerate() {
            f.push(if k == 0 { 1e15 } else { 0.0 });
        }
    }
}

/// Far field (without G) at offset `x` from the group's centre: blocks of
/// [`LANES`] packed nodes in f32, summed per lane and then in f64.
#[inline(always)]
fn far_field<const QUAD: bool>(list: &InteractionList, x: DVec3) -> (DVec3, f64) {
    let [px, py, pz, pm, qxx, qyy, qzz, qxy, qxz, qyz] = &list.packed;
    let (x0, y0, z0) = (x.x as f32, x.y as f32, x.z as f32);
    let mut ax = [0f32; LANES];
    let mut ay = [0f32; LANES];
    let mut az = [0f32; LANES];
    let mut ph = [0f32; LANES];
    let block = |v: &[f32], b: usize| -> [f32; LANES] {
        let mut out = [0f32; LANES];
        out.copy_from_slice(&v[b..b + LANES]);
        out
    };
    for b in (0..pm.len()).step_by(LANES) {
        let (px, py, pz, pm) = (block(px, b), block(py, b), block(pz, b), block(pm, b));
        let (qxx, qyy, qzz) = (block(qxx, b), block(qyy, b), block(qzz, b));
        let (qxy, qxz, qyz) = (block(qxy, b), block(qxz, b), block(qyz, b));
        for k in 0..LANES {
            let (dx, dy, dz) = (x0 - px[k], y0 - py[k], z0 - pz[k]);
            let r2 = dx * dx + dy * dy + dz * dz;
            let rinv = 1.0 / r2.sqrt();
            let rinv2 = rinv * rinv;
            // Work with the unit vector n = d/r: products like d·Q·d reach
            // M R² r² (1e39 for planetesimals a few hundred km apart), past
            // the f32 range; n·Q·n stays at M R².
            let (nx, ny, nz) = (dx * rinv, dy * rinv, dz * rinv);
            let mr2 = pm[k] * rinv2;
            let (mut fx, mut fy, mut fz) = (-nx * mr2, -ny * mr2, -nz * mr2);
            let mut p = -pm[k] * rinv;
            if QUAD {
                let qnx = qxx[k] * nx + qxy[k] * ny + qxz[k] * nz;
                let qny = qxy[k] * nx + qyy[k] * ny + qyz[k] * nz;
                let qnz = qxz[k] * nx + qyz[k] * ny + qzz[k] * nz;
                let nqn = nx * qnx + ny * qny + nz * qnz;
                let rinv4 = rinv2 * rinv2;
                let c = 2.5 * nqn;
                fx += (qnx - nx * c) * rinv4;
                fy += (qny - ny * c) * rinv4;
                fz += (qnz - nz * c) * rinv4;
                p -= 0.5 * nqn * rinv2 * rinv;
            }
            ax[k] += fx;
            ay[k] += fy;
            az[k] += fz;
            ph[k] += p;
        }
    }
    let sum = |v: [f32; LANES]| v.iter().map(|&x| x as f64).sum::<f64>();
    (DVec3::new(sum(ax), sum(ay), sum(az)), sum(ph))
}

/// Field (without G) at tree-order particle `k` from its group's list.
#[inline(always)]
fn interact<const QUAD: bool, const DH: bool>(
    tree: &Octree,
    list: &InteractionList,
    soft: &KernelSoftening,
    k: usize,
) -> (DVec3, f64, f64) {
    let pos = tree.positions();
    let mass = tree.masses();
    let hs = tree.smoothing_lengths();
    let x = pos[k];
    let hi = hs[k];
    let kappa2 = soft.support() * soft.support();
    let (mut a, mut phi) = far_field::<QUAD>(list, x - list.centre);
    // Far nodes lie beyond every softening length: only direct pairs
    // depend on h.
    let mut dh = 0.0;
    for &(first, count) in &list.ranges {
        for j in first as usize..(first + count) as usize {
            let d = x - pos[j];
            let r2 = d.length_squared();
            let hj = hs[j];
            let hmax = hi.max(hj);
            if r2 < kappa2 * hmax * hmax {
                if j == k {
                    continue;
                }
                let r = r2.sqrt();
                if DH {
                    dh -= mass[j] * soft.potential_h_derivative(r, hi);
                }
                let (f, p) = soft.pair(r, hi, hj);
                a -= d * (mass[j] * f);
                phi -= mass[j] * p;
            } else {
                let rinv = 1.0 / r2.sqrt();
                a -= d * (mass[j] * rinv * rinv * rinv);
                phi -= mass[j] * rinv;
            }
        }
    }
    (a, phi, dh)
}

impl Gravity for BarnesHut {
    const SELF_GRAVITY: bool = true;

    fn accelerate(&mut self, s: Sources<'_>, acc: &mut [DVec3]) {
        self.accelerate_with::<false>(s, acc, &mut []);
    }

    fn accelerate_softened(&mut self, s: Sources<'_>, acc: &mut [DVec3], dphi_dh: &mut [f64]) {
        self.accelerate_with::<true>(s, acc, dphi_dh);
    }

    fn potential_energy(&self, s: Sources<'_>) -> f64 {
        let mut fresh = self.clone();
        fresh.policy = UpdatePolicy::Always;
        fresh.evaluate(s);
        fresh.last_potential_energy.unwrap_or(0.0)
    }

    fn last_potential_energy(&self) -> Option<f64> {
        self.last_potential_energy
    }

    fn name(&self) -> &'static str {
        "barnes_hut"
    }

    /// The reused field, the positions it was computed at, the reuse run
    /// and the counters; the tree itself is rebuilt at the next full
    /// evaluation.
    fn save_state(&self, out: &mut Encoder) {
        out.u64(self.reference_positions.len() as u64);
        for x in &self.reference_positions {
            out.vec3(*x);
        }
        out.u64(self.cached.len() as u64);
        for a in &self.cached {
            out.vec3(*a);
        }
        out.u64(self.previous.len() as u64);
        for a in &self.previous {
            out.vec3(*a);
        }
        out.u32(self.span);
        out.u64(self.cached_dphi.len() as u64);
        for d in &self.cached_dphi {
            out.f64(*d);
        }
        out.u32(self.reuse_run);
        out.option_f64(self.last_potential_energy);
        out.u64(self.stats.full);
        out.u64(self.stats.reused);
        out.f64(self.stats.nodes_per_particle);
        out.f64(self.stats.pairs_per_particle);
    }

    fn restore_state(&mut self, input: &mut Decoder<'_>) -> Result<(), DecodeError> {
        let n = input.len(input.remaining() / 24)?;
        self.reference_positions = (0..n).map(|_| input.vec3()).collect::<Result<_, _>>()?;
        let n = input.len(input.remaining() / 24)?;
        self.cached = (0..n).map(|_| input.vec3()).collect::<Result<_, _>>()?;
        let n = input.len(input.remaining() / 24)?;
        self.previous = (0..n).map(|_| input.vec3()).collect::<Result<_, _>>()?;
        self.span = input.u32()?;
        let n = input.len(input.remaining() / 8)?;
        self.cached_dphi = (0..n).map(|_| input.f64()).collect::<Result<_, _>>()?;
        self.reuse_run = input.u32()?;
        self.last_potential_energy = input.option_f64()?;
        self.stats.full = input.u64()?;
        self.stats.reused = input.u64()?;
        self.stats.nodes_per_particle = input.f64()?;
        self.stats.pairs_per_particle = input.f64()?;
        Ok(())
    }

    /// The reused field, the fields it is extrapolated from and the
    /// positions the reuse test measures from, each in the particles'
    /// order (the tree's own arrays are rebuilt before they are read).
    fn permute(&mut self, order: &[usize]) {
        use sped_math::order::permute as apply;
        apply(&mut self.reference_positions, order);
        apply(&mut self.cached, order);
        apply(&mut self.previous, order);
        apply(&mut self.cached_dphi, order);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DirectSum;
    use sped_kernels::CubicSpline;

    /// `n` equal masses uniform in the unit ball (a fixed LCG), total mass 1,
    /// h chosen for ~50 neighbours.
    pub(crate) fn ball(n: usize) -> (Vec<DVec3>, Vec<f64>, Vec<f64>) {
        let mut s = 987654321u64;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        };
        let mut p = Vec::with_capacity(n);
        while p.len() < n {
            let x = DVec3::new(r(), r(), r());
            if x.length_squared() < 1.0 {
                p.push(x);
            }
        }
        let h = 0.5 * (50.0 / n as f64).cbrt();
        (p, vec![1.0 / n as f64; n], vec![h; n])
    }

    fn errors(theta: f64, m: Multipole, n: usize) -> (Vec<f64>, DVec3, f64) {
        let (p, mass, h) = ball(n);
        let s = Sources { positions: &p, masses: &mass, smoothing_lengths: &h };
        let direct = DirectSum::new::<CubicSpline>().with_constant(1.0).unwrap();
        let mut ad = vec![DVec3::ZERO; n];
        let mut pd = vec![0.0; n];
        direct.field(s, &mut ad, &mut pd);
        let mut tree = BarnesHut::new::<CubicSpline>(theta).unwrap().with_constant(1.0).unwrap().with_multipole(m);
        let mut at = vec![DVec3::ZERO; n];
        let mut pt = vec![0.0; n];
        tree.field(s, &mut at, &mut pt);
        let mut e: Vec<f64> = at.iter().zip(&ad).map(|(a, b)| (*a - *b).length() / b.length()).collect();
        e.sort_by(f64::total_cmp);
        let net = at.iter().zip(&mass).map(|(a, m)| *a * *m).sum::<DVec3>();
        let scale = at.iter().zip(&mass).map(|(a, m)| a.length() * m).sum::<f64>();
        (e, net, scale)
    }

    #[test]
    fn quadrupole_tree_is_accurate_at_theta_half() {
        let (e, net, scale) = errors(0.5, Multipole::Quadrupole, 3000);
        let p99 = e[e.len() * 99 / 100];
        // The issue's bound for θ = 0.5 with quadrupoles.
        assert!(p99 < 1e-2, "99th percentile {p99}");
        // Barnes–Hut is not symmetric: the net force is small, not zero.
        assert!(net.length() < 1e-4 * scale, "net {net} of {scale}");
        // Smaller θ is more accurate; monopoles are worse than quadrupoles.
        let (e2, ..) = errors(0.3, Multipole::Quadrupole, 3000);
        let (e3, ..) = errors(0.5, Multipole::Monopole, 3000);
        assert!(e2[e2.len() / 2] < e[e.len() / 2]);
        assert!(e3[e3.len() / 2] > e[e.len() / 2]);
    }

    #[test]
    fn result_does_not_depend_on_thread_count() {
        let (p, m, h) = ball(2000);
        let s = Sources { positions: &p, masses: &m, smoothing_lengths: &h };
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut t = BarnesHut::new::<CubicSpline>(0.6).unwrap();
                let mut a = vec![DVec3::ZERO; p.len()];
                t.accelerate(s, &mut a);
                (a, t.last_potential_energy().unwrap())
            })
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn reuse_policy_reuses_until_particles_move() {
        let (mut p, m, h) = ball(500);
        let mut t = BarnesHut::new::<CubicSpline>(0.5)
            .unwrap()
            .with_update(UpdatePolicy::Displacement { fraction: 0.1, max_reuse: 3 })
            .unwrap();
        let mut a = vec![DVec3::ZERO; p.len()];
        let mut call = |p: &[DVec3], t: &mut BarnesHut| {
            a.iter_mut().for_each(|a| *a = DVec3::ZERO);
            t.accelerate(Sources { positions: p, masses: &m, smoothing_lengths: &h }, &mut a);
        };
        call(&p, &mut t);
        call(&p, &mut t);
        assert_eq!((t.stats().full, t.stats().reused), (1, 1));
        p[7].x += 0.2 * h[0];
        call(&p, &mut t);
        assert_eq!((t.stats().full, t.stats().reused), (2, 1));
        for _ in 0..4 {
            call(&p, &mut t);
        }
        // At most three reuses in a row.
        assert_eq!((t.stats().full, t.stats().reused), (3, 4));
    }

    #[test]
    fn reused_field_is_extrapolated_with_a_turning_body() {
        // A ball turning rigidly by δ per evaluation, one reuse between full
        // evaluations: at 3δ the reused field extrapolates those at 0 and 2δ.
        let (p0, m, h) = ball(1000);
        let turn = |k: f64| -> Vec<DVec3> {
            let (s, c) = (0.01 * k).sin_cos();
            p0.iter().map(|x| DVec3::new(c * x.x - s * x.y, s * x.x + c * x.y, x.z)).collect()
        };
        let mut t = BarnesHut::new::<CubicSpline>(0.5)
            .unwrap()
            .with_constant(1.0)
            .unwrap()
            .with_update(UpdatePolicy::Displacement { fraction: 10.0, max_reuse: 1 })
            .unwrap();
        let mut a = vec![DVec3::ZERO; p0.len()];
        let mut dphi = vec![0.0; p0.len()];
        let mut call = |k: f64, t: &mut BarnesHut, a: &mut Vec<DVec3>| {
            let p = turn(k);
            a.iter_mut().for_each(|a| *a = DVec3::ZERO);
            t.accelerate_softened(Sources { positions: &p, masses: &m, smoothing_lengths: &h }, a, &mut dphi);
        };
        call(0.0, &mut t, &mut a);
        call(1.0, &mut t, &mut a);
        call(2.0, &mut t, &mut a);
        let held = a.clone();
        call(3.0, &mut t, &mut a);
        assert_eq!((t.stats().full, t.stats().reused), (2, 2));
        let p3 = turn(3.0);
        let mut exact = vec![DVec3::ZERO; p0.len()];
        let mut pot = vec![0.0; p0.len()];
        DirectSum::new::<CubicSpline>().with_constant(1.0).unwrap().field(
            Sources { positions: &p3, masses: &m, smoothing_lengths: &h },
            &mut exact,
            &mut pot,
        );
        let err = |f: &[DVec3]| f.iter().zip(&exact).map(|(a, b)| (*a - *b).length()).sum::<f64>();
        let torque = |f: &[DVec3]| p3.iter().zip(f).zip(&m).map(|((x, a), m)| x.cross(*a) * *m).sum::<DVec3>().z;
        let scale = p3.iter().zip(&exact).zip(&m).map(|((x, a), m)| x.length() * a.length() * m).sum::<f64>();
        eprintln!(
            "field error: held {:.3e}, extrapolated {:.3e}; torque/scale: held {:.2e}, extrapolated {:.2e}",
            err(&held),
            err(&a),
            torque(&held) / scale,
            torque(&a) / scale
        );
        // Held for one turn step the field is off by δ = 1e-2 of itself and
        // exerts a torque of that order; extrapolated, both fall to the
        // tree's own error (< 1e-3 here).
        assert!(err(&a) < 0.2 * err(&held));
        assert!(torque(&a).abs() < 0.1 * torque(&held).abs());
        // The softening derivative is reused with the field.
        assert!(dphi.iter().all(|d| d.is_finite() && *d >= 0.0) && dphi.iter().any(|d| *d > 0.0));
    }

    #[test]
    fn softening_derivative_of_tree_equals_direct() {
        let (p, m, h) = ball(800);
        let s = Sources { positions: &p, masses: &m, smoothing_lengths: &h };
        let mut a = vec![DVec3::ZERO; p.len()];
        let (mut dt, mut dd) = (vec![0.0; p.len()], vec![0.0; p.len()]);
        BarnesHut::new::<CubicSpline>(0.5).unwrap().accelerate_softened(s, &mut a, &mut dt);
        DirectSum::new::<CubicSpline>().accelerate_softened(s, &mut a, &mut dd);
        // The same softened pairs in another order: round-off only (far
        // nodes hold no particle within a softening length).
        for (x, y) in dt.iter().zip(&dd) {
            assert!((x - y).abs() <= 1e-12 * y.abs(), "{x} vs {y}");
        }
    }

    #[test]
    fn far_particles_in_si_units_stay_finite_and_accurate() {
        // Two 50 km bodies of 1.4e18 kg and a fragment 500 km away: the
        // quadrupole terms must not overflow the f32 far field.
        let (mut p, _, _) = ball(2000);
        let n = p.len();
        for (k, x) in p.iter_mut().enumerate() {
            *x = *x * 5e4 + if k < n / 2 { DVec3::ZERO } else { DVec3::new(1.2e5, 3e4, 0.0) };
        }
        p.push(DVec3::new(-2.5e5, -3.2e5, 0.0));
        let n = p.len();
        let m = vec![2.8e18 / n as f64; n];
        let h = vec![4e3; n];
        let s = Sources { positions: &p, masses: &m, smoothing_lengths: &h };
        let mut t = BarnesHut::new::<CubicSpline>(0.5).unwrap();
        let mut a = vec![DVec3::ZERO; n];
        let mut phi = vec![0.0; n];
        t.field(s, &mut a, &mut phi);
        let d = DirectSum::new::<CubicSpline>();
        let (exact, _) = d.field_at(&s, n - 1);
        assert!(a.iter().all(|a| a.is_finite()) && phi.iter().all(|p| p.is_finite()));
        assert!((a[n - 1] - exact).length() < 1e-3 * exact.length(), "{:?} vs {exact:?}", a[n - 1]);
    }
}
