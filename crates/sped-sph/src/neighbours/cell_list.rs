//! A uniform grid of cells at least one search radius wide.

use super::{NeighbourLists, NeighbourSearch};
use crate::config::Periodicity;
use crate::error::SpedError;
use rayon::prelude::*;
use sped_math::{DVec3, Dimension};

/// Cell list: particles binned into cells of side ≥ radius by a counting
/// sort, then each particle scans the 3^d cells around its own. Buffers are
/// reused, so a rebuild allocates nothing once the sizes have settled.
///
/// ```
/// use sped_sph::{CellList, KdTree, NeighbourSearch, Periodicity};
/// use sped_math::{D3, DVec3};
/// let x: Vec<DVec3> = (0..27).map(|k| DVec3::new((k % 3) as f64, (k / 3 % 3) as f64, (k / 9) as f64)).collect();
/// let (mut cells, mut tree) = (CellList::default(), KdTree::default());
/// cells.build::<D3>(&x, 1.1, &Periodicity::NONE)?;
/// tree.build::<D3>(&x, 1.1, &Periodicity::NONE)?;
/// // The centre of the 3×3×3 lattice has its 6 face neighbours, in ascending order.
/// assert_eq!(cells.lists().of(13), &[4, 10, 12, 14, 16, 22]);
/// assert_eq!(cells.lists().of(13), tree.lists().of(13));
/// # Ok::<(), sped_sph::SpedError>(())
/// ```
#[derive(Debug, Default, Clone)]
pub struct CellList {
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    cursor: Vec<u32>,
    lists: NeighbourLists,
}

#[derive(Copy, Clone, Debug)]
struct Grid {
    lo: DVec3,
    inv_size: DVec3,
    n: [usize; 3],
    periodic: [bool; 3],
}

impl Grid {
    #[inline(always)]
    fn coord(&self, x: DVec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let t = ((x[k] - self.lo[k]) * self.inv_size[k]).floor();
            c[k] = if t <= 0.0 { 0 } else { (t as usize).min(self.n[k] - 1) };
        }
        c
    }
    #[inline(always)]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }
    /// Distinct neighbour cells along one axis: at most 3, fewer when the
    /// axis has fewer cells (so no cell is visited twice through a period).
    #[inline(always)]
    fn around(&self, k: usize, c: usize) -> ([usize; 3], usize) {
        let n = self.n[k];
        let mut out = [0usize; 3];
        let mut m = 0;
        if self.periodic[k] {
            if n <= 3 {
                for v in 0..n {
                    out[m] = v;
                    m += 1;
                }
            } else {
                out = [(c + n - 1) % n, c, (c + 1) % n];
                m = 3;
            }
        } else {
            let a = c.saturating_sub(1);
            let b = (c + 1).min(n - 1);
            for v in a..=b {
                out[m] = v;
                m += 1;
            }
        }
        (out, m)
    }
}

impl NeighbourSearch for CellList {
    const NAME: &'static str = "cell_list";

    fn build<D: Dimension>(
        &mut self,
        positions: &[DVec3],
        radius: f64,
        periodic: &Periodicity,
    ) -> Result<(), SpedError> {
        let n = positions.len();
        super::check_radius(radius)?;
        if n == 0 {
            self.lists.fill(0, |_, _| 0);
            return Ok(());
        }
        let (mut lo, mut hi) = positions
            .par_iter()
            .with_min_len(4096)
            .fold(|| (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(l, h), x| (l.min(*x), h.max(*x)))
            .reduce(
                || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)),
            );
        let mut cells = [1usize; 3];
        let mut per = [false; 3];
        for k in 0..D::DIM {
            if let Some((a, b)) = periodic.axes[k] {
                lo[k] = a;
                hi[k] = b;
                per[k] = true;
                cells[k] = ((b - a) / radius).floor().max(1.0) as usize;
            } else {
                cells[k] = ((hi[k] - lo[k]) / radius).floor().max(1.0) as usize;
            }
        }
        // Keep the grid no larger than ~4 cells per particle (sparse clouds).
        // A cloud spread over a vast extent (a blown-up state, far
        // fragments) has per-axis counts near `usize::MAX`: their product is
        // taken saturating, never wrapping to a small number.
        let limit = 4 * n + 64;
        for c in cells.iter_mut() {
            *c = (*c).min(limit);
        }
        while cells.iter().fold(1usize, |a, &c| a.saturating_mul(c)) > limit {
            for c in cells.iter_mut().take(D::DIM) {
                *c = (*c / 2).max(1);
            }
        }
        let mut inv = DVec3::ZERO;
        for k in 0..3 {
            let ext = hi[k] - lo[k];
            inv[k] = if ext > 0.0 { cells[k] as f64 / ext } else { 0.0 };
        }
        let grid = Grid { lo, inv_size: inv, n: cells, periodic: per };
        let ncell = cells.iter().product::<usize>();

        // Counting sort of particles by cell (stable: by index within a cell).
        self.cell_of.resize(n, 0);
        self.cell_of
            .par_iter_mut()
            .zip(positions.par_iter())
            .with_min_len(4096)
            .for_each(|(c, x)| *c = grid.index(grid.coord(*x)) as u32);
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.cell_start[..ncell]);
        self.sorted.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cursor[c as usize];
            self.sorted[*slot as usize] = i as u32;
            *slot += 1;
        }

        let r2 = radius * radius;
        let lengths = periodic.lengths();
        let any_periodic = periodic.any();
        let (cell_start, sorted) = (&self.cell_start, &self.sorted);
        self.lists.fill(n, |i, out| {
            let xi = positions[i];
            let c = grid.coord(xi);
            let (ax, nx) = grid.around(0, c[0]);
            let (ay, ny) = grid.around(1, c[1]);
            let (az, nz) = grid.around(2, c[2]);
            let mut found = 0usize;
            for &cz in &az[..nz] {
                for &cy in &ay[..ny] {
                    for &cx in &ax[..nx] {
                        let cell = grid.index([cx, cy, cz]);
                        for &j in &sorted[cell_start[cell] as usize..cell_start[cell + 1] as usize] {
                            if j as usize == i {
                                continue;
                            }
                            let mut d = xi - positions[j as usize];
                            if any_periodic {
                                d = periodic.minimum_image(d, lengths);
                            }
                            if d.length_squared() < r2 {
                                if found < out.len() {
                                    out[found] = j;
                                }
                                found += 1;
                            }
                        }
                    }
                }
            }
            // Ascending index: a canonical order, so sums over neighbours do
            // not depend on when the lists were built (bit-identical restarts).
            if found <= out.len() {
                out[..found].sort_unstable();
            }
            found
        });
        Ok(())
    }

    fn lists(&self) -> &NeighbourLists {
        &self.lists
    }

    fn bytes(&self) -> usize {
        self.lists.bytes()
            + 4 * (self.cell_of.capacity()
                + self.cell_start.capacity()
                + self.sorted.capacity()
                + self.cursor.capacity())
    }
}
