//! A Morton-ordered octree with monopole and quadrupole moments.
//!
//! Built from scratch on every call into buffers that keep their capacity,
//! so after the first build no memory is allocated. Particles are sorted by
//! their 63-bit Morton key (21 bits per axis in the bounding cube; rayon's
//! parallel sort), which makes every node a contiguous range of the sorted
//! arrays; the topology follows from the sorted keys by binary search, the
//! leaf moments are computed in parallel, the inner ones bottom-up.
//!
//! The tree is public so that other parts (neighbour search, clump finding)
//! can reuse it: [`Octree::for_each_within`] visits every particle within a
//! radius of a point.

use rayon::prelude::*;
use sped_math::{DVec3, SymTensor};

/// Levels below the root: 21 bits per axis fit a `u64` key.
const MAX_DEPTH: u32 = 21;

/// One node: a contiguous range of the sorted particles.
#[derive(Copy, Clone, Debug, Default)]
pub struct Node {
    /// Centre of mass.
    pub centre_of_mass: DVec3,
    /// Total mass.
    pub mass: f64,
    /// Traceless quadrupole `Σ m (3 d dᵀ − |d|² I)` about the centre of mass.
    pub quadrupole: SymTensor,
    /// Radius about the centre of mass that encloses every particle.
    pub radius: f64,
    /// Largest smoothing length inside.
    pub max_smoothing_length: f64,
    /// Tight bounding box, lower corner.
    pub lo: DVec3,
    /// Tight bounding box, upper corner.
    pub hi: DVec3,
    /// First particle (index into the sorted order).
    pub first: u32,
    /// Number of particles.
    pub count: u32,
    /// Index of the first child (children are contiguous); 0 for a leaf.
    pub first_child: u32,
    /// Number of children.
    pub children: u32,
    level: u32,
}

impl Node {
    /// True for a leaf.
    pub fn is_leaf(&self) -> bool {
        self.children == 0
    }

    /// Particle range in the sorted order.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.first as usize..(self.first + self.count) as usize
    }

    /// Distance from `x` to the node's bounding box (0 inside).
    #[inline(always)]
    pub fn box_distance_squared(&self, x: DVec3) -> f64 {
        let d = (self.lo - x).max(DVec3::ZERO).max(x - self.hi);
        d.length_squared()
    }
}

/// The octree and the particle data in tree order.
#[derive(Clone, Debug, Default)]
pub struct Octree {
    nodes: Vec<Node>,
    keys: Vec<(u64, u32)>,
    /// `order[k]` = original index of the k-th sorted particle.
    order: Vec<u32>,
    /// `rank[i]` = sorted position of original particle i.
    rank: Vec<u32>,
    position: Vec<DVec3>,
    mass: Vec<f64>,
    smoothing_length: Vec<f64>,
    stack: Vec<u32>,
    leaf_size: usize,
}

/// Spread the low 21 bits of `v` to every third bit.
#[inline(always)]
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

impl Octree {
    /// An empty tree whose leaves hold at most `leaf_size` particles.
    pub fn new(leaf_size: usize) -> Self {
        Self { leaf_size: leaf_size.max(1), ..Default::default() }
    }

    /// Nodes; index 0 is the root (absent for no particles).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Positions in tree order.
    pub fn positions(&self) -> &[DVec3] {
        &self.position
    }
    /// Masses in tree order.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
    /// Smoothing lengths in tree order.
    pub fn smoothing_lengths(&self) -> &[f64] {
        &self.smoothing_length
    }
    /// Original index of each particle in tree order.
    pub fn order(&self) -> &[u32] {
        &self.order
    }
    /// Tree-order position of each original particle.
    pub fn rank(&self) -> &[u32] {
        &self.rank
    }

    /// Rebuild for the given particles (all slices of equal length).
    /// Positions must be finite (the core checks the state before gravity).
    pub fn build(&mut self, positions: &[DVec3], masses: &[f64], smoothing_lengths: &[f64]) {
        let n = positions.len();
        self.nodes.clear();
        if n == 0 {
            self.keys.clear();
            self.order.clear();
            self.rank.clear();
            self.position.clear();
            self.mass.clear();
            self.smoothing_length.clear();
            return;
        }
        let (lo, hi) = positions
            .par_iter()
            .with_min_len(4096)
            .fold(|| (DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)))
            .reduce(|| (DVec3::INFINITY, DVec3::NEG_INFINITY), |(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)));
        let size = (hi - lo).max_element().max(f64::MIN_POSITIVE) * (1.0 + 1e-12);
        let scale = (1u64 << MAX_DEPTH) as f64 / size;
        let top = (1u64 << MAX_DEPTH) - 1;
        self.keys.resize(n, (0, 0));
        self.keys.par_iter_mut().with_min_len(4096).enumerate().for_each(|(i, k)| {
            let c = (positions[i] - lo) * scale;
            let q = |v: f64| (v.max(0.0) as u64).min(top);
            *k = (spread(q(c.x)) | spread(q(c.y)) << 1 | spread(q(c.z)) << 2, i as u32);
        });
        // Ties (equal keys) are ordered by index: the order is deterministic.
        self.keys.par_sort_unstable();
        self.order.resize(n, 0);
        self.rank.resize(n, 0);
        self.position.resize(n, DVec3::ZERO);
        self.mass.resize(n, 0.0);
        self.smoothing_length.resize(n, 0.0);
        self.order.par_iter_mut().zip(&self.keys).for_each(|(o, k)| *o = k.1);
        let order = &self.order;
        self.position.par_iter_mut().enumerate().for_each(|(k, x)| *x = positions[order[k] as usize]);
        self.mass.par_iter_mut().enumerate().for_each(|(k, m)| *m = masses[order[k] as usize]);
        self.smoothing_length.par_iter_mut().enumerate().for_each(|(k, h)| *h = smoothing_lengths[order[k] as usize]);
        for (k, &i) in order.iter().enumerate() {
            self.rank[i as usize] = k as u32;
        }
        self.build_topology();
        self.compute_moments();
    }

    fn build_topology(&mut self) {
        let n = self.keys.len();
        self.nodes.push(Node { first: 0, count: n as u32, ..Default::default() });
        self.stack.clear();
        self.stack.push(0);
        while let Some(id) = self.stack.pop() {
            let node = self.nodes[id as usize];
            if node.count as usize <= self.leaf_size || node.level >= MAX_DEPTH {
                continue;
            }
            let shift = 3 * (MAX_DEPTH - 1 - node.level);
            let keys = &self.keys[node.range()];
            let first_child = self.nodes.len() as u32;
            let mut start = 0usize;
            for octant in 0..8u64 {
                let end = keys.partition_point(|k| (k.0 >> shift) & 7 <= octant);
                if end > start {
                    self.nodes.push(Node {
                        first: node.first + start as u32,
                        count: (end - start) as u32,
                        level: node.level + 1,
                        ..Default::default()
                    });
                }
                start = end;
            }
            let children = self.nodes.len() as u32 - first_child;
            let parent = &mut self.nodes[id as usize];
            parent.first_child = first_child;
            parent.children = children;
            for c in first_child..first_child + children {
                self.stack.push(c);
            }
        }
    }

    fn compute_moments(&mut self) {
        let (pos, mass, h) = (&self.position, &self.mass, &self.smoothing_length);
        self.nodes.par_iter_mut().with_min_len(64).filter(|n| n.is_leaf()).for_each(|node| {
            let r = node.range();
            let mut m = 0.0;
            let mut mx = DVec3::ZERO;
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let mut hmax: f64 = 0.0;
            for k in r.clone() {
                m += mass[k];
                mx += pos[k] * mass[k];
                lo = lo.min(pos[k]);
                hi = hi.max(pos[k]);
                hmax = hmax.max(h[k]);
            }
            let com = if m > 0.0 { mx / m } else { 0.5 * (lo + hi) };
            let mut q = SymTensor::ZERO;
            let mut radius: f64 = 0.0;
            for k in r {
                let d = pos[k] - com;
                q += quadrupole_of(d, mass[k]);
                radius = radius.max(d.length());
            }
            node.centre_of_mass = com;
            node.mass = m;
            node.quadrupole = q;
            node.radius = radius;
            node.max_smoothing_length = hmax;
            node.lo = lo;
            node.hi = hi;
        });
        // Children have larger indices than their parent.
        for id in (0..self.nodes.len()).rev() {
            let node = self.nodes[id];
            if node.is_leaf() {
                continue;
            }
            let children = node.first_child as usize..(node.first_child + node.children) as usize;
            let mut m = 0.0;
            let mut mx = DVec3::ZERO;
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let mut hmax: f64 = 0.0;
            for c in &self.nodes[children.clone()] {
                m += c.mass;
                mx += c.centre_of_mass * c.mass;
                lo = lo.min(c.lo);
                hi = hi.max(c.hi);
                hmax = hmax.max(c.max_smoothing_length);
            }
            let com = if m > 0.0 { mx / m } else { 0.5 * (lo + hi) };
            let mut q = SymTensor::ZERO;
            let mut radius: f64 = 0.0;
            for c in &self.nodes[children] {
                let s = c.centre_of_mass - com;
                q += c.quadrupole + quadrupole_of(s, c.mass);
                radius = radius.max(s.length() + c.radius);
            }
            // The box bounds the particles too; keep the tighter radius.
            let corner = (com - lo).abs().max((hi - com).abs()).length();
            let n = &mut self.nodes[id];
            n.centre_of_mass = com;
            n.mass = m;
            n.quadrupole = q;
            n.radius = radius.min(corner);
            n.max_smoothing_length = hmax;
            n.lo = lo;
            n.hi = hi;
        }
    }

    /// Call `f(original_index, squared_distance)` for every particle within
    /// `radius` of `x` (boundary inclusive), in tree order.
    pub fn for_each_within(&self, x: DVec3, radius: f64, mut f: impl FnMut(usize, f64)) {
        if self.nodes.is_empty() {
            return;
        }
        let r2 = radius * radius;
        let mut stack = [0u32; 8 * MAX_DEPTH as usize + 8];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.box_distance_squared(x) > r2 {
                continue;
            }
            if node.is_leaf() {
                for k in node.range() {
                    let d2 = (self.position[k] - x).length_squared();
                    if d2 <= r2 {
                        f(self.order[k] as usize, d2);
                    }
                }
            } else {
                for c in node.first_child..node.first_child + node.children {
                    stack[top] = c;
                    top += 1;
                }
            }
        }
    }
}

/// `m (3 d dᵀ − |d|² I)`.
#[inline(always)]
pub(crate) fn quadrupole_of(d: DVec3, m: f64) -> SymTensor {
    let r2 = d.length_squared();
    SymTensor {
        xx: m * (3.0 * d.x * d.x - r2),
        yy: m * (3.0 * d.y * d.y - r2),
        zz: m * (3.0 * d.z * d.z - r2),
        xy: m * 3.0 * d.x * d.y,
        xz: m * 3.0 * d.x * d.z,
        yz: m * 3.0 * d.y * d.z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize) -> (Vec<DVec3>, Vec<f64>, Vec<f64>) {
        let mut s = 12345u64;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let p: Vec<DVec3> = (0..n).map(|_| DVec3::new(r(), r() * 2.0, r() * 0.5)).collect();
        let m: Vec<f64> = (0..n).map(|_| 1.0 + r()).collect();
        (p, m, vec![0.01; n])
    }

    #[test]
    fn moments_match_direct_sums() {
        let (p, m, h) = cloud(3000);
        let mut t = Octree::new(8);
        t.build(&p, &m, &h);
        let root = t.nodes()[0];
        let mt: f64 = m.iter().sum();
        let com = p.iter().zip(&m).map(|(x, m)| *x * *m).sum::<DVec3>() / mt;
        let q = p.iter().zip(&m).fold(SymTensor::ZERO, |q, (x, m)| q + quadrupole_of(*x - com, *m));
        assert!((root.mass - mt).abs() < 1e-10 * mt);
        assert!((root.centre_of_mass - com).length() < 1e-12);
        assert!((root.quadrupole - q).max_abs() < 1e-9 * q.max_abs());
        // Every particle lies within every enclosing node's radius.
        for node in t.nodes() {
            for k in node.range() {
                assert!((t.positions()[k] - node.centre_of_mass).length() <= node.radius * (1.0 + 1e-12));
            }
            if node.is_leaf() {
                assert!(node.count as usize <= 8);
            }
        }
        // order and rank are inverse permutations.
        for (i, &k) in t.rank().iter().enumerate() {
            assert_eq!(t.order()[k as usize] as usize, i);
        }
    }

    #[test]
    fn radius_query_equals_brute_force() {
        let (p, m, h) = cloud(2000);
        let mut t = Octree::new(16);
        t.build(&p, &m, &h);
        for q in [DVec3::new(0.5, 1.0, 0.25), DVec3::ZERO, DVec3::new(0.9, 0.1, 0.4)] {
            let mut found = Vec::new();
            t.for_each_within(q, 0.2, |i, _| found.push(i));
            found.sort();
            let brute: Vec<usize> = (0..p.len()).filter(|&i| (p[i] - q).length_squared() <= 0.04).collect();
            assert_eq!(found, brute);
        }
    }

    #[test]
    fn coincident_particles_make_a_leaf_at_max_depth() {
        let p = vec![DVec3::splat(1.0); 100];
        let mut t = Octree::new(4);
        t.build(&p, &[1.0; 100], &[0.1; 100]);
        assert_eq!(t.nodes().iter().map(|n| if n.is_leaf() { n.count } else { 0 }).sum::<u32>(), 100);
        assert!((t.nodes()[0].mass - 100.0).abs() < 1e-12);
    }
}
