//! Conserved quantities and state hashes, reproducible for any thread count.

use rayon::prelude::*;
use sped_math::DVec3;

/// Chunk length of the reproducible reductions.
const CHUNK: usize = 4096;

/// `Σ f(x)` over fixed chunks of 4096 in a fixed order: each chunk is summed
/// serially, the chunk sums left to right. The result is independent of the
/// number of threads (a plain rayon `sum` is not).
pub fn ordered_sum<T: Sync, F: Fn(&T) -> f64 + Sync>(v: &[T], f: F) -> f64 {
    let partial: Vec<f64> = v.par_chunks(CHUNK).map(|c| c.iter().map(&f).sum::<f64>()).collect();
    partial.iter().sum()
}

/// As [`ordered_sum`] for vectors, with the index of each element.
pub fn ordered_sum_vec<F: Fn(usize) -> DVec3 + Sync>(n: usize, f: F) -> DVec3 {
    let chunks = n.div_ceil(CHUNK);
    let partial: Vec<DVec3> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut s = DVec3::ZERO;
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                s += f(i);
            }
            s
        })
        .collect();
    partial.iter().fold(DVec3::ZERO, |a, b| a + *b)
}

/// As [`ordered_sum`], over indices.
pub fn ordered_sum_index<F: Fn(usize) -> f64 + Sync>(n: usize, f: F) -> f64 {
    let chunks = n.div_ceil(CHUNK);
    let partial: Vec<f64> =
        (0..chunks).into_par_iter().map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>()).collect();
    partial.iter().sum()
}

/// As [`ordered_sum_index`], with the chunk sums in `partial` (resized to
/// the number of chunks, so a buffer reused from step to step allocates
/// nothing once it has grown).
pub fn ordered_sum_index_in<F: Fn(usize) -> f64 + Sync>(n: usize, partial: &mut Vec<f64>, f: F) -> f64 {
    partial.resize(n.div_ceil(CHUNK), 0.0);
    partial
        .par_iter_mut()
        .enumerate()
        .for_each(|(c, s)| *s = (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>());
    partial.iter().sum()
}

/// Totals of the conserved quantities.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Conserved {
    /// Σ m.
    pub mass: f64,
    /// Σ m v.
    pub momentum: DVec3,
    /// Σ m x × v.
    pub angular_momentum: DVec3,
    /// Σ ½ m v².
    pub kinetic_energy: f64,
    /// Σ m u.
    pub internal_energy: f64,
    /// Gravitational potential energy.
    pub potential_energy: f64,
    /// Σ m |v| (the scale of momentum errors).
    pub momentum_scale: f64,
    /// Σ m |x − x_cm| |v| (the scale of angular-momentum errors).
    pub angular_momentum_scale: f64,
}

impl Conserved {
    /// Kinetic + internal + potential.
    pub fn total_energy(&self) -> f64 {
        self.kinetic_energy + self.internal_energy + self.potential_energy
    }
}

/// FNV-1a over the bit patterns of a slice of f64: equal hashes mean
/// bit-identical fields.
pub fn hash_f64(h: &mut u64, v: impl IntoIterator<Item = f64>) {
    for x in v {
        for b in x.to_bits().to_le_bytes() {
            *h ^= b as u64;
            *h = h.wrapping_mul(0x100000001b3);
        }
    }
}

/// The FNV-1a offset basis.
pub const HASH_SEED: u64 = 0xcbf29ce484222325;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_sum_is_thread_independent() {
        let v: Vec<f64> = (0..100_000).map(|i| ((i as f64) * 0.37).sin() * 1e8 + 1e-8).collect();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| ordered_sum(&v, |x| *x));
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| ordered_sum(&v, |x| *x));
        assert_eq!(one.to_bits(), two.to_bits());
    }
}

/// Wall-clock seconds spent in each stage of the right-hand side, summed
/// over all evaluations (for performance reports; a few `Instant::now()`
/// per evaluation).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// Neighbour search (list rebuilds and skin checks).
    pub neighbours: f64,
    /// Pass 1: velocity gradient, density rate, EOS and rheology.
    pub pass1: f64,
    /// Pass 2: accelerations, energy rates, viscosity, artificial stress.
    pub pass2: f64,
    /// Gravity.
    pub gravity: f64,
    /// Finite-state check and time-step limits.
    pub checks: f64,
}
