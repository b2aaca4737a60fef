//! Neighbour search behind one trait, with a cell list and a kd-tree.
//!
//! Both fill the same [`NeighbourLists`]: for every particle `i`, the indices
//! `j ≠ i` with `|x_i − x_j| < radius` (minimum image on periodic axes), in
//! ascending index order. The order is canonical: it depends neither on the
//! number of threads nor on when the lists were built, so the interacting
//! pairs of an evaluation, and the order in which their contributions are
//! summed, are the same for any list that covers them (a run resumed from a
//! checkpoint rebuilds its lists at once and still matches bit for bit).

mod cell_list;
mod kdtree;

pub use cell_list::CellList;
pub use kdtree::KdTree;

use crate::config::Periodicity;
use crate::error::SpedError;
use rayon::prelude::*;
use sped_math::{DVec3, Dimension};
use std::fmt::Debug;

/// Per-particle neighbour lists in fixed-stride slots: particle `i` owns
/// `indices[i·stride .. i·stride + counts[i]]`, so a parallel build writes
/// disjoint memory and a rebuild reuses the buffers (no allocation unless a
/// particle has more neighbours than ever before).
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    stride: usize,
    counts: Vec<u32>,
    indices: Vec<u32>,
}

impl NeighbourLists {
    /// Neighbours of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let start = i * self.stride;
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

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.indices.capacity() * 4 + self.counts.capacity() * 4
    }

    /// Fill the lists of `n` particles: `find(i, out)` writes the neighbours
    /// of `i` into `out` (as many as fit) and returns how many it found. If a
    /// particle found more than fit, the stride grows and the pass repeats.
    pub fn fill<F>(&mut self, n: usize, find: F)
    where
        F: Fn(usize, &mut [u32]) -> usize + Sync,
    {
        if self.stride == 0 {
            self.stride = 32;
        }
        self.counts.resize(n, 0);
        loop {
            let stride = self.stride;
            if self.indices.len() < n * stride {
                self.indices.resize(n * stride, 0);
            }
            let overflow = self
                .indices
                .par_chunks_mut(stride)
                .zip(self.counts.par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .map(|(i, (slot, count))| {
                    let found = find(i, slot);
                    *count = found.min(stride) as u32;
                    found
                })
                .max()
                .unwrap_or(0);
            if overflow <= stride {
                break;
            }
            // Grow with headroom so that slowly increasing counts do not
            // trigger a rebuild every step.
            self.stride = overflow + overflow / 4 + 4;
        }
    }
}

/// A neighbour search.
pub trait NeighbourSearch: Debug + Default + Send + Sync + 'static {
    /// Name for reports.
    const NAME: &'static str;
    /// Rebuild the lists for `positions` with search radius `radius`.
    fn build<D: Dimension>(
        &mut self,
        positions: &[DVec3],
        radius: f64,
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
pub fn brute_force(positions: &[DVec3], radius: f64, periodic: &Periodicity) -> Vec<Vec<u32>> {
    let l = periodic.lengths();
    let r2 = radius * radius;
    (0..positions.len())
        .map(|i| {
            (0..positions.len())
                .filter(|&j| j != i && periodic.minimum_image(positions[i] - positions[j], l).length_squared() < r2)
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
        s.build::<D3>(pos, r, per).unwrap();
        let want = brute_force(pos, r, per);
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
            cells.build::<D3>(&pos, r, &Periodicity::NONE).unwrap();
            let want = brute_force(&pos, r, &Periodicity::NONE);
            for (i, w) in want.iter().enumerate() {
                proptest::prop_assert_eq!(cells.lists().of(i), &w[..], "particle {}", i);
            }
        }
    }

    #[test]
    fn two_dimensional_lattice() {
        let pos: Vec<DVec3> = (0..400).map(|k| DVec3::new((k % 20) as f64 * 0.1, (k / 20) as f64 * 0.1, 0.0)).collect();
        let mut c = CellList::default();
        c.build::<D2>(&pos, 0.25, &Periodicity::NONE).unwrap();
        let want = brute_force(&pos, 0.25, &Periodicity::NONE);
        for i in 0..pos.len() {
            let mut got = c.lists().of(i).to_vec();
            got.sort_unstable();
            assert_eq!(got, want[i]);
        }
    }
}
