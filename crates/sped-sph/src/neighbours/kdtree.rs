//! kiddo's `ImmutableKdTree`, rebuilt at each neighbour update.

use super::{NeighbourLists, NeighbourSearch};
use crate::config::Periodicity;
use crate::error::SpedError;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use sped_math::{DVec3, Dimension};

/// kd-tree search (kiddo 6 `ImmutableKdTree`, which, unlike its mutable
/// tree, handles lattices with many equal coordinates). Periodic axes are
/// handled by querying the images of points within one radius of a face.
/// Each query allocates its result vector (kiddo's API).
#[derive(Default)]
pub struct KdTree {
    points: Vec<[f64; 3]>,
    tree: Option<ImmutableKdTree<f64, 3>>,
    lists: NeighbourLists,
}

impl std::fmt::Debug for KdTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KdTree").field("points", &self.points.len()).finish()
    }
}

impl NeighbourSearch for KdTree {
    const NAME: &'static str = "kd_tree";

    fn build<D: Dimension>(
        &mut self,
        positions: &[DVec3],
        radius: f64,
        periodic: &Periodicity,
    ) -> Result<(), SpedError> {
        super::check_radius(radius)?;
        self.points.clear();
        self.points.extend(positions.iter().map(|p| [p.x, p.y, p.z]));
        if positions.is_empty() {
            self.lists.fill(0, |_, _| 0);
            return Ok(());
        }
        let tree = ImmutableKdTree::<f64, 3>::new_from_slice(&self.points)
            .map_err(|e| SpedError::Neighbours(format!("kd-tree construction: {e:?}")))?;
        let r2 = radius * radius;
        let axes = periodic.axes;
        self.lists.fill(positions.len(), |i, out| {
            let x = positions[i];
            // Images: shift by ±L along each periodic axis where x is within
            // `radius` of a face; with L ≥ 2·radius each neighbour is found
            // through exactly one image.
            let mut shifts: [[f64; 3]; 8] = [[0.0; 3]; 8];
            let mut m = 1;
            for k in 0..3 {
                if let Some((lo, hi)) = axes[k] {
                    let l = hi - lo;
                    let s = if x[k] - lo < radius {
                        l
                    } else if hi - x[k] <= radius {
                        -l
                    } else {
                        0.0
                    };
                    if s != 0.0 {
                        for t in 0..m {
                            let mut sh = shifts[t];
                            sh[k] = s;
                            shifts[m + t] = sh;
                        }
                        m *= 2;
                    }
                }
            }
            let mut found = 0usize;
            for sh in &shifts[..m] {
                let q = [x.x + sh[0], x.y + sh[1], x.z + sh[2]];
                let res = tree.query(&q).within::<SquaredEuclidean<f64>>(r2).unsorted().execute();
                for r in res {
                    let j = r.item as usize;
                    if j == i || r.distance >= r2 {
                        continue;
                    }
                    if found < out.len() {
                        out[found] = j as u32;
                    }
                    found += 1;
                }
            }
            let k = found.min(out.len());
            out[..k].sort_unstable();
            found
        });
        self.tree = Some(tree);
        Ok(())
    }

    fn lists(&self) -> &NeighbourLists {
        &self.lists
    }

    fn bytes(&self) -> usize {
        // The tree stores each point once more plus its stems.
        self.lists.bytes() + self.points.capacity() * 24 * 2
    }
}
