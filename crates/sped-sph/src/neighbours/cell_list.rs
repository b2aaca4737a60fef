//! A uniform grid of cells at least one search radius wide.

use super::{NeighbourLists, NeighbourSearch};
use crate::config::Periodicity;
use crate::error::SpedError;
use rayon::prelude::*;
use sped_math::{DVec3, Dimension};

/// Cell list: particles binned into cells of side ≥ radius by a counting
/// sort, then each particle scans the 3^d cells around its own, less those
/// whose nearest point is beyond the radius from it (on average about a
/// quarter of the 27 in 3D: the corners and edges it sits far from).
/// Buffers are reused, so a rebuild allocates nothing once the sizes have
/// settled.
///
/// Where the grid over the cloud's bounding box would hold more than about
/// four cells per particle (a collision's debris flung thousands of
/// kilometres from a remnant a few hundred across), the cells keep their
/// side and are hashed into a table of about two buckets per particle
/// instead: the cells stay one search radius wide wherever the particles
/// are, so the scan stays local, where coarser cells would put a whole
/// remnant into a few cells and make the search quadratic. Particles of
/// other cells that share a bucket are dropped by the distance test, and a
/// bucket two cells around a particle share is scanned once.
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

/// The slack, in cells, by which a cell must be out of reach to be
/// skipped: a particle's in-cell fraction is `(x − lo)/side − cell`, the
/// same rounded arithmetic as its binning, so a neighbour binned into the
/// next cell down is at least that fraction away in cell units up to the
/// rounding of `(x − lo)/side` for the two particles (a few units in the
/// last place of the cell index: at most about 5·10⁻⁷ of a cell on grids of
/// fewer than 2³⁰ cells per axis).
const PRUNE_SLACK: f64 = 1e-6;

#[derive(Copy, Clone, Debug)]
struct Grid {
    lo: DVec3,
    inv_size: DVec3,
    n: [usize; 3],
    periodic: [bool; 3],
    /// `None`: one bucket per cell (the dense grid); `Some(mask)`: cells
    /// hashed into `mask + 1` buckets (a power of two).
    hashed: Option<usize>,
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
    /// The bucket of cell `c`.
    #[inline(always)]
    fn bucket(&self, c: [usize; 3]) -> usize {
        match self.hashed {
            None => (c[2] * self.n[1] + c[1]) * self.n[0] + c[0],
            Some(mask) => {
                // Each coordinate by its own odd constant, then a
                // finalising mix (splitmix64's), so that cells in a row
                // or a plane spread over the table.
                let mut h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
                    ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
                h = (h ^ (h >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                h = (h ^ (h >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                (h ^ (h >> 31)) as usize & mask
            }
        }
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
        // A grid of more than ~4 cells per particle (a sparse cloud) is
        // hashed into ~2 buckets per particle instead (see the type's
        // documentation). A cloud spread over a vast extent (a blown-up
        // state, far fragments) has per-axis counts near `usize::MAX`:
        // their product is taken saturating, never wrapping to a small
        // number.
        let limit = 4 * n + 64;
        let cells_total = cells.iter().fold(1usize, |a, &c| a.saturating_mul(c));
        let hashed = (cells_total > limit).then(|| (2 * n).next_power_of_two().max(64) - 1);
        let mut inv = DVec3::ZERO;
        for k in 0..3 {
            let ext = hi[k] - lo[k];
            inv[k] = if ext > 0.0 { cells[k] as f64 / ext } else { 0.0 };
        }
        let grid = Grid { lo, inv_size: inv, n: cells, periodic: per, hashed };
        let ncell = hashed.map_or(cells_total, |mask| mask + 1);

        // Counting sort of particles by cell (stable: by index within a cell).
        self.cell_of.resize(n, 0);
        self.cell_of
            .par_iter_mut()
            .zip(positions.par_iter())
            .with_min_len(4096)
            .for_each(|(c, x)| *c = grid.bucket(grid.coord(*x)) as u32);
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
        // Cells out of reach are skipped only on a grid whose cell indices
        // and in-cell fractions are exact to well within `PRUNE_SLACK`
        // (not through periods, nor on the saturated grid of a vast
        // extent).
        let prune = !any_periodic && grid.n.iter().all(|&m| m < 1 << 30);
        // Cell sides (infinite on an axis of zero extent, which has one cell).
        let side = grid.inv_size.to_array().map(|v| if v > 0.0 { 1.0 / v } else { f64::INFINITY });
        let (cell_start, sorted) = (&self.cell_start, &self.sorted);
        self.lists.fill(n, |i, out| {
            let xi = positions[i];
            let c = grid.coord(xi);
            let (ax, nx) = grid.around(0, c[0]);
            let (ay, ny) = grid.around(1, c[1]);
            let (az, nz) = grid.around(2, c[2]);
            // Per axis, the squared distance from the particle to each of
            // the cells around it (zero for its own), so that cells out of
            // reach (about a quarter of the 27: corners and edges the
            // particle sits far from) are not scanned.
            let gaps = |k: usize, around: &[usize; 3], m: usize| -> [f64; 3] {
                let mut g = [0.0; 3];
                if prune {
                    let frac = (xi[k] - grid.lo[k]) * grid.inv_size[k] - c[k] as f64;
                    for (g, &ck) in g.iter_mut().zip(&around[..m]) {
                        let cells = match ck.cmp(&c[k]) {
                            std::cmp::Ordering::Less => frac,
                            std::cmp::Ordering::Greater => 1.0 - frac,
                            std::cmp::Ordering::Equal => continue,
                        };
                        let gap = (cells - PRUNE_SLACK).max(0.0) * side[k];
                        *g = gap * gap;
                    }
                }
                g
            };
            let (gx, gy, gz) = (gaps(0, &ax, nx), gaps(1, &ay, ny), gaps(2, &az, nz));
            let mut found = 0usize;
            // The buckets scanned so far (hashed cells only: two cells
            // around a particle may share one).
            let mut seen = [usize::MAX; 27];
            let mut nseen = 0;
            for (&cz, &gz) in az[..nz].iter().zip(&gz) {
                for (&cy, &gy) in ay[..ny].iter().zip(&gy) {
                    for (&cx, &gx) in ax[..nx].iter().zip(&gx) {
                        if gx + gy + gz >= r2 {
                            continue;
                        }
                        let cell = grid.bucket([cx, cy, cz]);
                        if grid.hashed.is_some() {
                            if seen[..nseen].contains(&cell) {
                                continue;
                            }
                            seen[nseen] = cell;
                            nseen += 1;
                        }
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
