//! Neighbour search behind one trait, with a cell list and a kd-tree.
//!
//! Each particle has its own search radius `r_i` ([`SearchRadii`]), and
//! both searches fill the same [`NeighbourLists`]: for every particle `i`,
//! the indices `j ≠ i` with `|x_i − x_j| < (r_i + r_j)/2` (minimum image on
//! periodic axes), in ascending index order. The criterion is symmetric, as
//! the passes need: a pair interacts within `κ h̄_ij` with the mean
//! `h̄_ij = (h_i + h_j)/2`, so radii `r_i = (κ + skin) h_i` list every
//! interacting pair with a skin of `skin · h̄_ij`, and a particle with a
//! large `h` lists only the pairs that reach it, not every particle within
//! its own radius of every other. The order is canonical: it depends
//! neither on the number of threads nor on when the lists were built, so
//! the interacting pairs of an evaluation, and the order in which their
//! contributions are summed, are the same for any list that covers them (a
//! run resumed from a checkpoint rebuilds its lists at once and still
//! matches bit for bit).
//!
//! Radii that differ are searched by octave: particles whose
//! radii lie within a factor of two of each other share a grid (or a tree)
//! sized for them, and particle `i` looks into each octave's grid only as
//! far as `(r_i + R_L)/2` with `R_L` that octave's largest radius. Memory
//! and time then follow each particle's own neighbour count: one particle
//! with five times the others' `h` costs its own long list, not a list that
//! long for every particle.

mod cell_list;
mod kdtree;

pub use cell_list::CellList;
pub use kdtree::KdTree;

use crate::config::Periodicity;
use crate::error::SpedError;
use crate::ragged::par_ragged_chunks_mut;
use rayon::prelude::*;
use sped_math::{DVec3, Dimension};
use std::fmt::Debug;

/// The search radius of each particle: pairs `i, j` closer than
/// `(r_i + r_j)/2` are listed.
#[derive(Copy, Clone, Debug)]
pub enum SearchRadii<'a> {
    /// One radius for every particle.
    Uniform(f64),
    /// `r_i` of each particle, one per position.
    PerParticle(&'a [f64]),
}

impl SearchRadii<'_> {
    /// `r_i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> f64 {
        match self {
            SearchRadii::Uniform(r) => *r,
            SearchRadii::PerParticle(r) => r[i],
        }
    }

    /// The largest radius of `n` particles (0 for none).
    pub fn max(&self, n: usize) -> f64 {
        match self {
            SearchRadii::Uniform(r) if n > 0 => *r,
            SearchRadii::Uniform(_) => 0.0,
            SearchRadii::PerParticle(r) => r.par_iter().with_min_len(4096).cloned().reduce(|| 0.0, f64::max),
        }
    }

    /// Reject radii that are not finite and positive, or not one per particle.
    pub(crate) fn check(&self, n: usize) -> Result<(), SpedError> {
        match self {
            SearchRadii::Uniform(r) => check_radius(*r),
            SearchRadii::PerParticle(r) => {
                if r.len() != n {
                    return Err(SpedError::Neighbours(format!("{} search radii for {n} particles", r.len())));
                }
                // The first bad one, for the message (serial scan order).
                match r.iter().position(|&x| !(x.is_finite() && x > 0.0)) {
                    Some(i) => Err(SpedError::Neighbours(format!(
                        "search radius {} of particle {i} must be finite and > 0",
                        r[i]
                    ))),
                    None => Ok(()),
                }
            }
        }
    }
}

/// Per-particle neighbour lists in variable slots: particle `i` owns
/// `indices[start[i] .. start[i + 1]]` and fills `counts[i]` of them, so a
/// parallel build writes disjoint memory, each slot is sized by its own
/// particle's count (with headroom), and a rebuild reuses the buffers (no
/// allocation unless a particle has more neighbours than its slot holds).
#[derive(Clone, Debug)]
pub struct NeighbourLists {
    start: Vec<usize>,
    counts: Vec<u32>,
    indices: Vec<u32>,
    /// Changes whenever the slots move (a new layout): the pair arrays laid
    /// out like the lists follow it.
    layout: u64,
}

impl Default for NeighbourLists {
    fn default() -> Self {
        Self { start: vec![0], counts: Vec::new(), indices: Vec::new(), layout: 0 }
    }
}

/// The slot of a particle whose count is not known yet (the first build).
const FIRST_SLOT: usize = 32;

/// A slot for `count` neighbours, with room for them to grow by a quarter
/// (so that slowly increasing counts do not refill the lists every build).
#[inline(always)]
fn slot_for(count: usize) -> usize {
    count + count / 4 + 4
}

impl NeighbourLists {
    /// Neighbours of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let start = self.start[i];
        &self.indices[start..start + self.counts[i] as usize]
    }

    /// Number of particles covered.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// True when no particle is covered.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// Total number of (directed) pairs.
    pub fn pairs(&self) -> usize {
        self.counts.iter().map(|&c| c as usize).sum()
    }

    /// Largest neighbour count.
    pub fn max_count(&self) -> usize {
        self.counts.iter().copied().max().unwrap_or(0) as usize
    }

    /// The slot offsets: particle `i`'s slot is `slots()[i] .. slots()[i + 1]`
    /// (at least as long as its list). Arrays laid out like the lists (the
    /// interacting pairs) use the same offsets.
    pub fn slots(&self) -> &[usize] {
        &self.start
    }

    /// A number that changes whenever [`slots`](Self::slots) change.
    pub fn layout(&self) -> u64 {
        self.layout
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.indices.capacity() * 4 + self.counts.capacity() * 4 + self.start.capacity() * 8
    }

    /// Lay the slots out for `capacity(i)` neighbours of particle `i`.
    fn lay_out(&mut self, n: usize, capacity: impl Fn(usize) -> usize) {
        self.start.resize(n + 1, 0);
        let mut at = 0;
        for i in 0..n {
            self.start[i] = at;
            at += capacity(i);
        }
        self.start[n] = at;
        if self.indices.len() < at {
            // Exactly what the slots need (a doubling `resize` would hold up
            // to twice the lists' memory after a small growth).
            self.indices.reserve_exact(at - self.indices.len());
            self.indices.resize(at, 0);
        }
        self.layout += 1;
    }

    /// Fill the lists of `n` particles: `find(i, out)` writes the neighbours
    /// of `i` into `out` (as many as fit) and returns how many it found. A
    /// particle that found more than its slot holds gets a larger one and
    /// the pass repeats; slots far larger than their lists (a neighbourhood
    /// that thinned out) are shrunk in place after a pass.
    pub fn fill<F>(&mut self, n: usize, find: F)
    where
        F: Fn(usize, &mut [u32]) -> usize + Sync,
    {
        if self.counts.len() != n || self.start.len() != n + 1 {
            self.counts.clear();
            self.counts.resize(n, 0);
            self.lay_out(n, |_| FIRST_SLOT);
        }
        loop {
            // `counts` holds what each particle found, which may exceed its
            // slot until the slots are laid out anew.
            let start = &self.start;
            let overflow = par_ragged_chunks_mut(&mut self.indices, start)
                .zip(self.counts.par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .map(|(i, (slot, count))| {
                    let found = find(i, slot);
                    *count = found.min(u32::MAX as usize) as u32;
                    found > slot.len()
                })
                .reduce(|| false, |a, b| a || b);
            if !overflow {
                break;
            }
            let (old, counts) = (self.start.clone(), std::mem::take(&mut self.counts));
            self.lay_out(n, |i| {
                let (cap, found) = (old[i + 1] - old[i], counts[i] as usize);
                if found > cap { slot_for(found) } else { cap }
            });
            self.counts = counts;
        }
        self.shrink_if_sparse();
    }

    /// Where the slots hold more than twice the room their lists and
    /// headroom need, move the lists into slots of `slot_for(count)` (never
    /// larger than the old ones, so every list moves towards the front and
    /// the move is done in place, in index order).
    fn shrink_if_sparse(&mut self) {
        let n = self.counts.len();
        let held = self.start[n];
        let needed: usize = self.counts.iter().map(|&c| slot_for(c as usize)).sum();
        if held <= 2 * needed {
            return;
        }
        let mut at = 0;
        for i in 0..n {
            let (from, count) = (self.start[i], self.counts[i] as usize);
            let cap = (self.start[i + 1] - from).min(slot_for(count));
            self.indices.copy_within(from..from + count, at);
            self.start[i] = at;
            at += cap;
        }
        self.start[n] = at;
        self.layout += 1;
    }
}

/// The octaves of the search radii: particle `i` is in level
/// `⌊log₂(r_i / r_min)⌋` (at most [`MAX_LEVELS`] − 1), and each level
/// records its largest radius `R_L` and its particles. Uniform radii make
/// one level.
#[derive(Clone, Debug, Default)]
pub(crate) struct Levels {
    /// The level of each particle (empty with uniform radii: all level 0).
    pub level_of: Vec<u8>,
    /// `R_L`, the largest radius of each level (0 for an empty level).
    pub largest: Vec<f64>,
    /// The number of particles of each level.
    pub count: Vec<usize>,
}

/// Levels above this share the top one (a spread of radii beyond 2⁴⁸).
pub(crate) const MAX_LEVELS: usize = 48;

impl Levels {
    /// Sort `n` particles with `radii` into levels (checked radii).
    pub fn assign(&mut self, n: usize, radii: &SearchRadii<'_>) {
        self.largest.clear();
        self.count.clear();
        match radii {
            SearchRadii::Uniform(r) => {
                self.level_of.clear();
                self.largest.push(*r);
                self.count.push(n);
            }
            SearchRadii::PerParticle(r) => {
                let smallest = r.par_iter().with_min_len(4096).cloned().reduce(|| f64::INFINITY, f64::min);
                let largest = r.par_iter().with_min_len(4096).cloned().reduce(|| 0.0, f64::max);
                if n == 0 || largest < 2.0 * smallest {
                    self.level_of.clear();
                    self.largest.push(if n == 0 { 0.0 } else { largest });
                    self.count.push(n);
                    return;
                }
                self.level_of.resize(n, 0);
                self.level_of.par_iter_mut().zip(r.par_iter()).with_min_len(4096).for_each(|(l, &ri)| {
                    let octave = (ri / smallest).log2().floor();
                    *l = if octave >= (MAX_LEVELS - 1) as f64 { (MAX_LEVELS - 1) as u8 } else { octave.max(0.0) as u8 };
                });
                for (&l, &ri) in self.level_of.iter().zip(r.iter()) {
                    let l = l as usize;
                    if self.largest.len() <= l {
                        self.largest.resize(l + 1, 0.0);
                        self.count.resize(l + 1, 0);
                    }
                    self.largest[l] = self.largest[l].max(ri);
                    self.count[l] += 1;
                }
            }
        }
    }

    /// The level of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> usize {
        if self.level_of.is_empty() { 0 } else { self.level_of[i] as usize }
    }

    /// Number of levels (empty ones included).
    pub fn len(&self) -> usize {
        self.largest.len()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.level_of.capacity() + 16 * self.largest.capacity()
    }
}

/// A neighbour search.
pub trait NeighbourSearch: Debug + Default + Send + Sync + 'static {
    /// Name for reports.
    const NAME: &'static str;
    /// Rebuild the lists for `positions`: pairs closer than the mean of
    /// their two search radii.
    fn build<D: Dimension>(
        &mut self,
        positions: &[DVec3],
        radii: SearchRadii<'_>,
        periodic: &Periodicity,
    ) -> Result<(), SpedError>;
    /// The lists of the last build.
    fn lists(&self) -> &NeighbourLists;
    /// Bytes held by the search structure and its lists.
    fn bytes(&self) -> usize;
}

/// Reject a search radius that is not finite and positive.
pub(crate) fn check_radius(radius: f64) -> Result<(), SpedError> {
    if radius.is_finite() && radius > 0.0 {
        Ok(())
    } else {
        Err(SpedError::Neighbours(format!("search radius {radius} must be finite and > 0")))
    }
}

/// The lists by brute force (O(N²)), for testing the searches.
pub fn brute_force(positions: &[DVec3], radii: SearchRadii<'_>, periodic: &Periodicity) -> Vec<Vec<u32>> {
    let l = periodic.lengths();
    (0..positions.len())
        .map(|i| {
            (0..positions.len())
                .filter(|&j| {
                    let reach = 0.5 * (radii.of(i) + radii.of(j));
                    j != i && periodic.minimum_image(positions[i] - positions[j], l).length_squared() < reach * reach
                })
                .map(|j| j as u32)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::{D2, D3};

    fn lattice(n: usize, dx: f64, jitter: f64) -> Vec<DVec3> {
        let mut v = Vec::new();
        let mut s: u64 = 12345;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    v.push(DVec3::new(
                        (i as f64 + jitter * rnd()) * dx,
                        (j as f64 + jitter * rnd()) * dx,
                        (k as f64 + jitter * rnd()) * dx,
                    ));
                }
            }
        }
        v
    }

    fn check<S: NeighbourSearch>(pos: &[DVec3], r: f64, per: &Periodicity) {
        let mut s = S::default();
        s.build::<D3>(pos, SearchRadii::Uniform(r), per).unwrap();
        let want = brute_force(pos, SearchRadii::Uniform(r), per);
        for i in 0..pos.len() {
            let mut got = s.lists().of(i).to_vec();
            got.sort_unstable();
            assert_eq!(got, want[i], "{} particle {i}", S::NAME);
        }
    }

    #[test]
    fn searches_match_brute_force_on_lattice_and_jitter() {
        // An exact lattice (many equal coordinates) and a jittered one; radius
        // exactly on a lattice distance tests the strict `<`.
        for jitter in [0.0, 0.3] {
            let pos = lattice(7, 1.0, jitter);
            for r in [1.0, 1.5, 2.4] {
                check::<CellList>(&pos, r, &Periodicity::NONE);
                check::<KdTree>(&pos, r, &Periodicity::NONE);
                let per = Periodicity::NONE.with_axis(0, -0.5, 6.5).with_axis(2, -0.5, 6.5);
                check::<CellList>(&pos, r, &per);
                check::<KdTree>(&pos, r, &per);
            }
        }
    }

    /// A cloud spread over a vast extent (a state blown up by a stiff
    /// material and a fixed step, found by the scene-file fuzz test: the
    /// cell counts per axis saturate and their product overflowed) is
    /// searched correctly.
    #[test]
    fn vast_extents_do_not_overflow_the_grid() {
        let mut pos = lattice(3, 1.0, 0.2);
        pos.extend([DVec3::splat(1e300), DVec3::new(-1e300, 1e299, 0.0), DVec3::new(1e300 + 0.5e284, 1e300, 1e300)]);
        check::<CellList>(&pos, 1.5, &Periodicity::NONE);
        check::<KdTree>(&pos, 1.5, &Periodicity::NONE);
    }

    /// A compact body with debris flung far from it (a late collision: a
    /// bounding box thousands of times the search radius): the grid is
    /// hashed, and the lists are brute force's, for the body, for debris
    /// near each other far out, and for a cloud so small that cells around
    /// one particle share buckets.
    #[test]
    fn a_body_with_far_debris_is_searched_by_hashed_cells() {
        let mut pos = lattice(7, 1.0, 0.3);
        let far = [1e4, -3e3, 7.5e3];
        for (k, &x) in far.iter().enumerate() {
            // A pair of debris particles within the radius of each other,
            // and a lone one.
            pos.push(DVec3::new(x, 0.5 * x, -0.25 * x));
            pos.push(DVec3::new(x + 0.7, 0.5 * x - 0.4, -0.25 * x + 0.3));
            pos.push(DVec3::new(-x, 2e3 * k as f64, x));
        }
        for r in [1.0, 1.5, 2.4] {
            check::<CellList>(&pos, r, &Periodicity::NONE);
            let per = Periodicity::NONE.with_axis(0, -2e4, 2e4);
            check::<CellList>(&pos, r, &per);
        }
        // 11 particles: 64 buckets for the 27 cells around each one.
        let mut small: Vec<DVec3> =
            (0..8).map(|k| DVec3::new((k % 2) as f64, (k / 2 % 2) as f64, (k / 4) as f64)).collect();
        small.extend([DVec3::splat(5e3), DVec3::new(-4e3, 1e3, 2.0), DVec3::new(-4e3 + 0.9, 1e3, 2.0)]);
        for r in [0.9, 1.2, 1.8] {
            check::<CellList>(&small, r, &Periodicity::NONE);
        }
    }

    /// Cells out of a particle's reach are skipped (corners and edges it
    /// sits far from): a particle just short of the radius from a cell's
    /// corner, edge or face, with a partner just across it (the pruning
    /// bound within a few parts in 10⁶ of the distance), and pairs at the
    /// radius a part in 10¹² inside and outside it in random places, on the
    /// dense grid and on hashed cells (a vast cloud), are listed as brute
    /// force lists them.
    #[test]
    fn pairs_at_the_radius_across_cell_corners_are_kept() {
        let r = 1.0;
        for far in [None, Some(3e5)] {
            // A lattice two radii apart over [0, 8]³ sets the grid: cells
            // of side exactly 1 with corners on the integers (with the far
            // point, 3·10⁵ cells per axis: hashed).
            let mut pos = lattice(5, 2.0, 0.0);
            pos.extend(far.map(DVec3::splat));
            for (k, axes) in [DVec3::ONE, DVec3::new(1.0, 1.0, 0.0), DVec3::Z].into_iter().enumerate() {
                let corner = DVec3::splat(3.0 + k as f64);
                let n = axes.length_squared();
                // 3 parts in 10⁹ short of the radius to the corner along
                // the diagonal of the axes involved, the partner 10⁻⁹ past it.
                let a = (1.0 - 3e-9) / n.sqrt();
                let centre = DVec3::splat(0.5) * (DVec3::ONE - axes);
                pos.push(corner - axes * a + centre);
                pos.push(corner + axes * 1e-9 + centre);
            }
            let mut s: u64 = 7;
            let mut rnd = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            for k in 0..60 {
                let base = DVec3::new(1.0 + 6.0 * rnd(), 1.0 + 6.0 * rnd(), 1.0 + 6.0 * rnd());
                let dir = [DVec3::ONE, DVec3::new(1.0, -1.0, 0.0), DVec3::Z][k % 3].normalize();
                let d = if k % 2 == 0 { r * (1.0 - 1e-12) } else { r * (1.0 + 1e-12) };
                pos.push(base);
                pos.push(base + dir * d);
            }
            check::<CellList>(&pos, r, &Periodicity::NONE);
        }
    }

    proptest::proptest! {
        /// Clouds of any spread, compact to a few dense clumps scattered
        /// over a vast extent (the dense grid and the hashed one), give
        /// brute force's lists.
        #[test]
        fn cell_lists_match_brute_force_on_scattered_clumps(
            clumps in proptest::collection::vec(
                (proptest::array::uniform3(-1e4f64..1e4), 1usize..30, 0.3f64..3.0),
                1..6,
            ),
            seed in 0u64..1000,
            r in 0.5f64..2.5,
        ) {
            let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
            let mut rnd = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            };
            let mut pos = Vec::new();
            for (centre, count, size) in clumps {
                let c = DVec3::from_array(centre);
                for _ in 0..count {
                    pos.push(c + DVec3::new(rnd(), rnd(), rnd()) * size);
                }
            }
            let mut cells = CellList::default();
            cells.build::<D3>(&pos, SearchRadii::Uniform(r), &Periodicity::NONE).unwrap();
            let want = brute_force(&pos, SearchRadii::Uniform(r), &Periodicity::NONE);
            for (i, w) in want.iter().enumerate() {
                proptest::prop_assert_eq!(cells.lists().of(i), &w[..], "particle {}", i);
            }
        }
    }

    #[test]
    fn two_dimensional_lattice() {
        let pos: Vec<DVec3> = (0..400).map(|k| DVec3::new((k % 20) as f64 * 0.1, (k / 20) as f64 * 0.1, 0.0)).collect();
        let mut c = CellList::default();
        c.build::<D2>(&pos, SearchRadii::Uniform(0.25), &Periodicity::NONE).unwrap();
        let want = brute_force(&pos, SearchRadii::Uniform(0.25), &Periodicity::NONE);
        for i in 0..pos.len() {
            let mut got = c.lists().of(i).to_vec();
            got.sort_unstable();
            assert_eq!(got, want[i]);
        }
    }

    /// Each particle's own radius: pairs within the mean of their radii,
    /// both searches against brute force, with radii over several octaves
    /// (a density profile), through periodic axes, and one particle far
    /// larger than the rest.
    fn check_radii<S: NeighbourSearch>(pos: &[DVec3], radii: &[f64], per: &Periodicity) {
        let mut s = S::default();
        s.build::<D3>(pos, SearchRadii::PerParticle(radii), per).unwrap();
        let want = brute_force(pos, SearchRadii::PerParticle(radii), per);
        for i in 0..pos.len() {
            assert_eq!(s.lists().of(i), &want[i][..], "{} particle {i}", S::NAME);
        }
    }

    #[test]
    fn per_particle_radii_match_brute_force() {
        let pos = lattice(8, 1.0, 0.3);
        // A profile over a factor of 8 in radius (three octaves), and the
        // same with one particle at 5× and one at 40× the largest.
        let profile: Vec<f64> = pos.iter().map(|x| 1.0 + 7.0 * (x.x / 7.0).clamp(0.0, 1.0).powi(2)).collect();
        let mut spiked = vec![1.2; pos.len()];
        spiked[0] = 6.0;
        spiked[300] = 48.0;
        for radii in [profile, spiked] {
            check_radii::<CellList>(&pos, &radii, &Periodicity::NONE);
            check_radii::<KdTree>(&pos, &radii, &Periodicity::NONE);
        }
        // Through periods (radii within half the period).
        let per = Periodicity::NONE.with_axis(0, -0.5, 7.5).with_axis(1, -0.5, 7.5);
        let radii: Vec<f64> = pos.iter().map(|x| 0.8 + 2.4 * (x.y / 7.0).clamp(0.0, 1.0)).collect();
        check_radii::<CellList>(&pos, &radii, &per);
        check_radii::<KdTree>(&pos, &radii, &per);
        // Far debris (hashed cells) with a large particle among them, whose
        // reach spans more cells than the small ones' level has particles.
        let mut far = pos.clone();
        far.extend([DVec3::splat(4e3), DVec3::new(4e3 + 3.0, 4e3, 4e3), DVec3::new(-7e3, 2e3, 1.0)]);
        let mut radii = vec![1.1; far.len()];
        let k = far.len() - 2;
        radii[k] = 20.0;
        radii[0] = 300.0;
        check_radii::<CellList>(&far, &radii, &Periodicity::NONE);
        check_radii::<KdTree>(&far, &radii, &Periodicity::NONE);
    }

    /// Slots follow each particle's own count: one particle with a long
    /// list costs its own slot, not a slot that long for everyone, and a
    /// neighbourhood that thins out gives its room back.
    #[test]
    fn slots_follow_each_particles_count() {
        let pos = lattice(10, 1.0, 0.0);
        let mut radii = vec![2.0; pos.len()];
        let mut cells = CellList::default();
        cells.build::<D3>(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE).unwrap();
        let uniform = cells.lists().slots()[pos.len()];
        radii[555] = 20.0;
        cells.build::<D3>(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE).unwrap();
        let spiked = cells.lists().slots()[pos.len()];
        let long = cells.lists().of(555).len();
        // The large particle reaches (2 + 20)/2 = 11: every other particle.
        assert_eq!(long, pos.len() - 1);
        // Its slot and one more entry for each of the others, with the
        // quarter's headroom: at most 1.3 × the extra entries.
        let extra = (spiked - uniform) as f64;
        assert!(extra < 1.3 * (2 * long) as f64 + 100.0, "{spiked} slots against {uniform}");
        assert!(cells.lists().max_count() == long);
        // Thinned out to the (at most six) face neighbours each: the slots
        // shrink to their counts with headroom (6 + 1 + 4 = 11 inside, from
        // 32), the room given back.
        let radii = vec![1.01; pos.len()];
        cells.build::<D3>(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE).unwrap();
        let total = cells.lists().slots()[pos.len()];
        let want: usize = (0..pos.len()).map(|i| slot_for(cells.lists().of(i).len())).sum();
        assert_eq!(total, want, "{total} slots after shrinking, {uniform} before");
        assert!(total <= 11 * pos.len());
        let want = brute_force(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE);
        for i in 0..pos.len() {
            assert_eq!(cells.lists().of(i), &want[i][..]);
        }
    }

    proptest::proptest! {
        /// Radii of any spread over clumps of any spread: the cell list and
        /// the tree give brute force's lists.
        #[test]
        fn per_particle_radii_on_scattered_clumps(
            clumps in proptest::collection::vec(
                (proptest::array::uniform3(-1e3f64..1e3), 1usize..25, 0.3f64..4.0),
                1..5,
            ),
            seed in 0u64..1000,
            octaves in 0.0f64..6.0,
        ) {
            let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
            let mut rnd = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            let mut pos = Vec::new();
            let mut radii = Vec::new();
            for (centre, count, size) in clumps {
                let c = DVec3::from_array(centre);
                for _ in 0..count {
                    pos.push(c + DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * size);
                    radii.push(0.5 * (octaves * rnd()).exp2());
                }
            }
            let want = brute_force(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE);
            let mut cells = CellList::default();
            cells.build::<D3>(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE).unwrap();
            let mut tree = KdTree::default();
            tree.build::<D3>(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE).unwrap();
            for (i, w) in want.iter().enumerate() {
                proptest::prop_assert_eq!(cells.lists().of(i), &w[..], "cells, particle {}", i);
                proptest::prop_assert_eq!(tree.lists().of(i), &w[..], "tree, particle {}", i);
            }
        }
    }

    #[test]
    fn bad_radii_are_refused_with_the_particle() {
        let pos = lattice(2, 1.0, 0.0);
        let mut radii = vec![1.0; pos.len()];
        radii[3] = f64::NAN;
        let e = CellList::default().build::<D3>(&pos, SearchRadii::PerParticle(&radii), &Periodicity::NONE);
        assert!(e.unwrap_err().to_string().contains("particle 3"));
        let e = KdTree::default().build::<D3>(&pos, SearchRadii::PerParticle(&radii[..3]), &Periodicity::NONE);
        assert!(e.unwrap_err().to_string().contains("3 search radii for 8 particles"));
    }
}
