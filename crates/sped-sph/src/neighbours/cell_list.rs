//! A uniform grid of cells at least one search radius wide.

use super::{Levels, NeighbourLists, NeighbourSearch, SearchRadii};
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
/// use sped_sph::{CellList, KdTree, NeighbourSearch, Periodicity, SearchRadii};
/// use sped_math::{D3, DVec3};
/// let x: Vec<DVec3> = (0..27).map(|k| DVec3::new((k % 3) as f64, (k / 3 % 3) as f64, (k / 9) as f64)).collect();
/// let (mut cells, mut tree) = (CellList::default(), KdTree::default());
/// cells.build::<D3>(&x, SearchRadii::Uniform(1.1), &Periodicity::NONE)?;
/// tree.build::<D3>(&x, SearchRadii::Uniform(1.1), &Periodicity::NONE)?;
/// // The centre of the 3×3×3 lattice has its 6 face neighbours, in ascending order.
/// assert_eq!(cells.lists().of(13), &[4, 10, 12, 14, 16, 22]);
/// assert_eq!(cells.lists().of(13), tree.lists().of(13));
/// # Ok::<(), sped_sph::SpedError>(())
/// ```
#[derive(Debug, Default, Clone)]
pub struct CellList {
    levels: Levels,
    boxes: Vec<(DVec3, DVec3)>,
    grids: Vec<Grid>,
    /// The first bucket number of each level.
    base: Vec<usize>,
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
}

impl Grid {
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

    /// The grid of one level: cells of side ≥ `side` over the box
    /// `lo..hi` of its `n` particles (the period on periodic axes), hashed
    /// where a dense grid would hold more than about four cells per
    /// particle.
    fn new<D: Dimension>(mut lo: DVec3, mut hi: DVec3, side: f64, n: usize, periodic: &Periodicity) -> (Self, usize) {
        let mut cells = [1usize; 3];
        let mut per = [false; 3];
        for k in 0..D::DIM {
            if let Some((a, b)) = periodic.axes[k] {
                lo[k] = a;
                hi[k] = b;
                per[k] = true;
                cells[k] = ((b - a) / side).floor().max(1.0) as usize;
            } else {
                cells[k] = ((hi[k] - lo[k]) / side).floor().max(1.0) as usize;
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
        (grid, hashed.map_or(cells_total, |mask| mask + 1))
    }

    /// The cells along axis `k` that a particle at `x` reaches within
    /// `reach`: the first and the last as unwrapped indices (a periodic
    /// axis wraps them; a bounded one clamps them to the grid, empty when
    /// the reach misses it) and the particle's position in cell units.
    #[inline(always)]
    fn span(&self, k: usize, x: f64, reach: f64) -> (i128, i128, f64) {
        let t = (x - self.lo[k]) * self.inv_size[k];
        let q = reach * self.inv_size[k];
        // (In i128: a vast grid's counts reach `usize::MAX`; `as` saturates
        // the infinite and the NaN of a blown-up state.)
        let first = (t - q - PRUNE_SLACK).floor() as i128;
        let last = (t + q + PRUNE_SLACK).floor() as i128;
        let n = self.n[k] as i128;
        if self.periodic[k] {
            // At most one period: every cell once.
            (first, last.min(first + n - 1), t)
        } else if n < 1 << 30 && (last < 0 || first >= n) {
            // The reach misses the grid.
            (1, 0, t)
        } else {
            // Clamped to the grid (on a saturated grid of a vast extent, a
            // particle at its upper face rounds to a cell index past it).
            (first.clamp(0, n - 1), last.clamp(0, n - 1), t)
        }
    }
}

/// Particle `i`'s reach towards particle `j`, squared: `((r_i + r_j)/2)²`,
/// a constant where every radius is the same.
trait Reach: Sync {
    fn squared(&self, j: usize) -> f64;
}

struct UniformReach(f64);

impl Reach for UniformReach {
    #[inline(always)]
    fn squared(&self, _: usize) -> f64 {
        self.0
    }
}

struct PairReach<'a> {
    ri: f64,
    radii: &'a [f64],
}

impl Reach for PairReach<'_> {
    #[inline(always)]
    fn squared(&self, j: usize) -> f64 {
        let r = 0.5 * (self.ri + self.radii[j]);
        r * r
    }
}

/// What a query reads of one level: its grid, the offset of its bucket
/// numbers, how many buckets and particles it has.
struct LevelView<'a> {
    grid: &'a Grid,
    base: usize,
    buckets: usize,
    particles: usize,
}

/// The cell list's state that every query reads.
struct Query<'a> {
    positions: &'a [DVec3],
    cell_start: &'a [u32],
    sorted: &'a [u32],
    periodic: &'a Periodicity,
    lengths: DVec3,
    any_periodic: bool,
}

impl Query<'_> {
    /// List `j` for `i` if it is within their reach (and not `i` itself).
    #[inline(always)]
    fn test<R: Reach>(&self, i: usize, j: usize, pair: &R, out: &mut [u32], found: usize) -> usize {
        if j == i {
            return found;
        }
        let mut d = self.positions[i] - self.positions[j];
        if self.any_periodic {
            d = self.periodic.minimum_image(d, self.lengths);
        }
        if d.length_squared() < pair.squared(j) {
            if found < out.len() {
                out[found] = j as u32;
            }
            found + 1
        } else {
            found
        }
    }

    /// Append to `out` the particles within `radius` of particle `i` when
    /// every particle has that radius: one level whose cells are at least
    /// `radius` wide, so the 3^d cells around the particle's own hold every
    /// neighbour. (The general `Query::scan` finds the same list; this
    /// one does per axis once what that one does per cell, which is the
    /// cost of the build with uniform radii.)
    #[inline(always)]
    fn scan_uniform(&self, i: usize, grid: &Grid, radius: f64, out: &mut [u32]) -> usize {
        let r2 = radius * radius;
        let xi = self.positions[i];
        let c = grid.coord(xi);
        let (ax, nx) = grid.around(0, c[0]);
        let (ay, ny) = grid.around(1, c[1]);
        let (az, nz) = grid.around(2, c[2]);
        // Cells out of reach are skipped only on a grid whose cell indices
        // and in-cell fractions are exact to well within `PRUNE_SLACK`
        // (not through periods, nor on the saturated grid of a vast
        // extent).
        let prune = !self.any_periodic && grid.n.iter().all(|&m| m < 1 << 30);
        // Per axis, the squared distance from the particle to each of the
        // cells around it (zero for its own; cell sides infinite on an axis
        // of zero extent, which has one cell).
        let gaps = |k: usize, around: &[usize; 3], m: usize| -> [f64; 3] {
            let mut g = [0.0; 3];
            if prune {
                let side = if grid.inv_size[k] > 0.0 { 1.0 / grid.inv_size[k] } else { f64::INFINITY };
                let frac = (xi[k] - grid.lo[k]) * grid.inv_size[k] - c[k] as f64;
                for (g, &ck) in g.iter_mut().zip(&around[..m]) {
                    let cells = match ck.cmp(&c[k]) {
                        std::cmp::Ordering::Less => frac,
                        std::cmp::Ordering::Greater => 1.0 - frac,
                        std::cmp::Ordering::Equal => continue,
                    };
                    let gap = (cells - PRUNE_SLACK).max(0.0) * side;
                    *g = gap * gap;
                }
            }
            g
        };
        let (gx, gy, gz) = (gaps(0, &ax, nx), gaps(1, &ay, ny), gaps(2, &az, nz));
        let reach = UniformReach(r2);
        let mut found = 0;
        // The buckets scanned so far (hashed cells only: two cells around a
        // particle may share one).
        let mut seen = [usize::MAX; 27];
        let mut nseen = 0;
        for (&cz, &gz) in az[..nz].iter().zip(&gz) {
            for (&cy, &gy) in ay[..ny].iter().zip(&gy) {
                for (&cx, &gx) in ax[..nx].iter().zip(&gx) {
                    if gx + gy + gz >= r2 {
                        continue;
                    }
                    let bucket = grid.bucket([cx, cy, cz]);
                    if grid.hashed.is_some() {
                        if seen[..nseen].contains(&bucket) {
                            continue;
                        }
                        seen[nseen] = bucket;
                        nseen += 1;
                    }
                    for &j in &self.sorted[self.cell_start[bucket] as usize..self.cell_start[bucket + 1] as usize] {
                        found = self.test(i, j as usize, &reach, out, found);
                    }
                }
            }
        }
        found
    }

    /// Append to `out` (as far as it holds) the particles of `level` within
    /// reach of particle `i` (`reach` the largest reach into the level,
    /// `pair` the exact one of each candidate); returns the new count.
    #[inline(always)]
    fn scan<R: Reach>(
        &self,
        i: usize,
        level: &LevelView<'_>,
        reach: f64,
        pair: &R,
        out: &mut [u32],
        mut found: usize,
    ) -> usize {
        let grid = level.grid;
        let xi = self.positions[i];
        let r2 = reach * reach;
        let (x0, x1, tx) = grid.span(0, xi.x, reach);
        let (y0, y1, ty) = grid.span(1, xi.y, reach);
        let (z0, z1, tz) = grid.span(2, xi.z, reach);
        if x0 > x1 || y0 > y1 || z0 > z1 {
            return found;
        }
        let cells = (x1 - x0 + 1).saturating_mul(y1 - y0 + 1).saturating_mul(z1 - z0 + 1);
        if cells > level.particles as i128 {
            // A reach of more cells than the level has particles (a
            // particle far larger than the level's, over hashed cells that
            // are mostly empty): each of the level's particles once, which
            // bounds the work by the level's size.
            let (a, b) = (self.cell_start[level.base] as usize, self.cell_start[level.base + level.buckets] as usize);
            for &j in &self.sorted[a..b] {
                found = self.test(i, j as usize, pair, out, found);
            }
            return found;
        }
        // Cells out of reach are skipped only on a grid whose cell indices
        // and in-cell fractions are exact to well within `PRUNE_SLACK`
        // (not through periods, nor on the saturated grid of a vast
        // extent).
        let prune = !self.any_periodic && grid.n.iter().all(|&m| m < 1 << 30);
        // Cell sides (infinite on an axis of zero extent, which has one cell).
        let side = grid.inv_size.to_array().map(|v| if v > 0.0 { 1.0 / v } else { f64::INFINITY });
        // The squared distance, along axis `k`, from the particle (at `t`
        // in cell units) to cell `c`: zero for its own cell.
        let gap = |k: usize, t: f64, c: i128| -> f64 {
            if !prune {
                return 0.0;
            }
            let own = t.floor();
            let c = c as f64;
            let cells = if c < own {
                t - (c + 1.0)
            } else if c > own {
                c - t
            } else {
                return 0.0;
            };
            let g = (cells - PRUNE_SLACK).max(0.0) * side[k];
            g * g
        };
        let wrap = |k: usize, c: i128| -> usize {
            if grid.periodic[k] { c.rem_euclid(grid.n[k] as i128) as usize } else { c as usize }
        };
        // Hashed cells may share a bucket: a bucket is scanned once, where
        // the cells scanned are few (the 27 around a particle of the
        // level's own size); beyond that, each particle found is checked to
        // lie in the cell being scanned.
        let hashed = grid.hashed.is_some();
        let few = cells <= 27;
        let mut seen = [usize::MAX; 27];
        let mut nseen = 0;
        for cz in z0..=z1 {
            let gz = gap(2, tz, cz);
            if gz >= r2 {
                continue;
            }
            for cy in y0..=y1 {
                let gy = gap(1, ty, cy);
                if gz + gy >= r2 {
                    continue;
                }
                for cx in x0..=x1 {
                    if gz + gy + gap(0, tx, cx) >= r2 {
                        continue;
                    }
                    let c = [wrap(0, cx), wrap(1, cy), wrap(2, cz)];
                    let bucket = grid.bucket(c);
                    if hashed && few {
                        if seen[..nseen].contains(&bucket) {
                            continue;
                        }
                        seen[nseen] = bucket;
                        nseen += 1;
                    }
                    let cell = level.base + bucket;
                    for &j in &self.sorted[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize] {
                        let j = j as usize;
                        if hashed && !few && grid.coord(self.positions[j]) != c {
                            continue;
                        }
                        found = self.test(i, j, pair, out, found);
                    }
                }
            }
        }
        found
    }
}

impl NeighbourSearch for CellList {
    const NAME: &'static str = "cell_list";

    fn build<D: Dimension>(
        &mut self,
        positions: &[DVec3],
        radii: SearchRadii<'_>,
        periodic: &Periodicity,
    ) -> Result<(), SpedError> {
        let n = positions.len();
        radii.check(n)?;
        if n == 0 {
            self.lists.fill(0, |_, _| 0);
            return Ok(());
        }
        self.levels.assign(n, &radii);
        let levels = &self.levels;
        let nlev = levels.len();
        // Each level's bounding box (one parallel pass for a single level).
        let empty = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        self.boxes.clear();
        if nlev == 1 {
            self.boxes.push(
                positions
                    .par_iter()
                    .with_min_len(4096)
                    .fold(|| empty, |(l, h), x| (l.min(*x), h.max(*x)))
                    .reduce(|| empty, |(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2))),
            );
        } else {
            self.boxes.resize(nlev, empty);
            for (i, x) in positions.iter().enumerate() {
                let b = &mut self.boxes[levels.of(i)];
                *b = (b.0.min(*x), b.1.max(*x));
            }
        }
        self.grids.clear();
        self.base.clear();
        let mut ncell = 0;
        for l in 0..nlev {
            let (lo, hi) = if levels.count[l] == 0 { (DVec3::ZERO, DVec3::ZERO) } else { self.boxes[l] };
            let side = if levels.count[l] == 0 { 1.0 } else { levels.largest[l] };
            let (grid, buckets) = Grid::new::<D>(lo, hi, side, levels.count[l], periodic);
            self.grids.push(grid);
            self.base.push(ncell);
            ncell += buckets;
        }

        // Counting sort of particles by level and cell (stable: by index
        // within a cell).
        self.cell_of.resize(n, 0);
        let (grids, base) = (&self.grids, &self.base);
        self.cell_of.par_iter_mut().zip(positions.par_iter()).enumerate().with_min_len(4096).for_each(|(i, (c, x))| {
            let l = levels.of(i);
            let g = &grids[l];
            *c = (base[l] + g.bucket(g.coord(*x))) as u32;
        });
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

        let query = Query {
            positions,
            cell_start: &self.cell_start,
            sorted: &self.sorted,
            periodic,
            lengths: periodic.lengths(),
            any_periodic: periodic.any(),
        };
        let (grids, base) = (&self.grids, &self.base);
        let view = |l: usize| LevelView {
            grid: &grids[l],
            base: base[l],
            buckets: base.get(l + 1).copied().unwrap_or(ncell) - base[l],
            particles: levels.count[l],
        };
        self.lists.fill(n, |i, out| {
            let found = match radii {
                SearchRadii::Uniform(r) => query.scan_uniform(i, &grids[0], r, out),
                SearchRadii::PerParticle(all) => {
                    let ri = all[i];
                    let pair = PairReach { ri, radii: all };
                    let mut found = 0;
                    for l in (0..nlev).filter(|&l| levels.count[l] > 0) {
                        found = query.scan(i, &view(l), 0.5 * (ri + levels.largest[l]), &pair, out, found);
                    }
                    found
                }
            };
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
            + self.levels.bytes()
            + 4 * (self.cell_of.capacity()
                + self.cell_start.capacity()
                + self.sorted.capacity()
                + self.cursor.capacity())
    }
}
