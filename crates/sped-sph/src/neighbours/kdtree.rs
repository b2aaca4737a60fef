//! kiddo's `ImmutableKdTree`, rebuilt at each neighbour update.

use super::{Levels, NeighbourLists, NeighbourSearch, SearchRadii};
use crate::config::Periodicity;
use crate::error::SpedError;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use sped_math::{DVec3, Dimension};

/// kd-tree search (kiddo 6 `ImmutableKdTree`, which, unlike its mutable
/// tree, handles lattices with many equal coordinates), one tree per octave
/// of the search radii ([`SearchRadii`]: one tree where they are uniform).
/// Periodic axes are handled by querying the images of points within one
/// reach of a face. Each query allocates its result vector (kiddo's API).
#[derive(Default)]
pub struct KdTree {
    levels: Levels,
    /// Per level, the particles (by index) and their points.
    members: Vec<Vec<u32>>,
    points: Vec<Vec<[f64; 3]>>,
    trees: Vec<Option<ImmutableKdTree<f64, 3>>>,
    lists: NeighbourLists,
}

impl std::fmt::Debug for KdTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KdTree").field("levels", &self.members.len()).field("points", &self.lists.len()).finish()
    }
}

impl NeighbourSearch for KdTree {
    const NAME: &'static str = "kd_tree";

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
        let nlev = self.levels.len();
        self.members.resize_with(nlev, Vec::new);
        self.points.resize_with(nlev, Vec::new);
        self.trees.resize_with(nlev, || None);
        for l in 0..nlev {
            self.members[l].clear();
            self.points[l].clear();
        }
        for (i, p) in positions.iter().enumerate() {
            let l = self.levels.of(i);
            self.members[l].push(i as u32);
            self.points[l].push([p.x, p.y, p.z]);
        }
        for l in 0..nlev {
            self.trees[l] = if self.points[l].is_empty() {
                None
            } else {
                Some(
                    ImmutableKdTree::<f64, 3>::new_from_slice(&self.points[l])
                        .map_err(|e| SpedError::Neighbours(format!("kd-tree construction: {e:?}")))?,
                )
            };
        }
        let axes = periodic.axes;
        let lengths = periodic.lengths();
        let (levels, trees, members) = (&self.levels, &self.trees, &self.members);
        self.lists.fill(n, |i, out| {
            let x = positions[i];
            let ri = radii.of(i);
            let mut found = 0usize;
            for l in 0..levels.len() {
                let (Some(tree), members) = (&trees[l], &members[l]) else { continue };
                // Every pair of this level within reach of `i` is within
                // `(r_i + R_L)/2`; each candidate is then held to its own.
                let reach = 0.5 * (ri + levels.largest[l]);
                // Images: shift by ±L along each periodic axis where x is
                // within `reach` of a face; with L ≥ 2·reach each neighbour
                // is found through exactly one image.
                let mut shifts: [[f64; 3]; 8] = [[0.0; 3]; 8];
                let mut m = 1;
                for k in 0..3 {
                    if let Some((lo, hi)) = axes[k] {
                        let s = if x[k] - lo < reach {
                            lengths[k]
                        } else if hi - x[k] <= reach {
                            -lengths[k]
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
                for sh in &shifts[..m] {
                    let q = [x.x + sh[0], x.y + sh[1], x.z + sh[2]];
                    let res = tree.query(&q).within::<SquaredEuclidean<f64>>(reach * reach).unsorted().execute();
                    for r in res {
                        let j = members[r.item as usize] as usize;
                        let pair = 0.5 * (ri + radii.of(j));
                        if j == i || r.distance >= pair * pair {
                            continue;
                        }
                        if found < out.len() {
                            out[found] = j as u32;
                        }
                        found += 1;
                    }
                }
            }
            let k = found.min(out.len());
            out[..k].sort_unstable();
            found
        });
        Ok(())
    }

    fn lists(&self) -> &NeighbourLists {
        &self.lists
    }

    fn bytes(&self) -> usize {
        // The tree stores each point once more plus its stems.
        let points: usize = self.points.iter().map(|p| p.capacity() * 24 * 2).sum();
        let members: usize = self.members.iter().map(|m| m.capacity() * 4).sum();
        self.lists.bytes() + self.levels.bytes() + points + members
    }
}
