//! A slice cut into consecutive pieces of different lengths, handed out in
//! parallel: rayon's `par_chunks_mut` for chunks whose lengths vary.
//!
//! Particle `i` of a neighbour list, or of the interacting pairs, owns
//! `data[start[i] .. start[i + 1]]`: a particle with a large smoothing
//! length owns a long slot and its neighbours short ones, so memory follows
//! each particle's own neighbour count. The iterator is indexed, so it zips
//! with the per-particle arrays, and every piece is a disjoint `&mut`
//! borrow, split by `split_at_mut` (no `unsafe`).

use rayon::iter::plumbing::{Consumer, Producer, ProducerCallback, UnindexedConsumer, bridge};
use rayon::prelude::*;

/// `data[start[k] − start[0] .. start[k + 1] − start[0]]` for every `k`
/// below `start.len() − 1`, in parallel; `start` is non-decreasing and
/// `data` holds `start[last] − start[0]` elements.
pub(crate) fn par_ragged_chunks_mut<'a, T: Send>(data: &'a mut [T], start: &'a [usize]) -> RaggedChunksMut<'a, T> {
    assert!(!start.is_empty(), "a ragged layout needs its end offset");
    let len = start[start.len() - 1] - start[0];
    assert!(data.len() >= len, "ragged slots beyond the data ({len} > {})", data.len());
    RaggedChunksMut { data: &mut data[..len], start }
}

/// The iterator of [`par_ragged_chunks_mut`].
#[derive(Debug)]
pub(crate) struct RaggedChunksMut<'a, T> {
    data: &'a mut [T],
    start: &'a [usize],
}

impl<'a, T: Send> ParallelIterator for RaggedChunksMut<'a, T> {
    type Item = &'a mut [T];

    fn drive_unindexed<C: UnindexedConsumer<Self::Item>>(self, consumer: C) -> C::Result {
        bridge(self, consumer)
    }

    fn opt_len(&self) -> Option<usize> {
        Some(self.start.len() - 1)
    }
}

impl<'a, T: Send> IndexedParallelIterator for RaggedChunksMut<'a, T> {
    fn len(&self) -> usize {
        self.start.len() - 1
    }

    fn drive<C: Consumer<Self::Item>>(self, consumer: C) -> C::Result {
        bridge(self, consumer)
    }

    fn with_producer<CB: ProducerCallback<Self::Item>>(self, callback: CB) -> CB::Output {
        callback.callback(RaggedProducer { data: self.data, start: self.start })
    }
}

struct RaggedProducer<'a, T> {
    data: &'a mut [T],
    /// One more offset than pieces; `data` begins at `start[0]`.
    start: &'a [usize],
}

impl<'a, T: Send> Producer for RaggedProducer<'a, T> {
    type Item = &'a mut [T];
    type IntoIter = RaggedIter<'a, T>;

    fn into_iter(self) -> Self::IntoIter {
        RaggedIter { data: self.data, start: self.start }
    }

    fn split_at(self, index: usize) -> (Self, Self) {
        let cut = self.start[index] - self.start[0];
        let (left, right) = self.data.split_at_mut(cut);
        (
            RaggedProducer { data: left, start: &self.start[..=index] },
            RaggedProducer { data: right, start: &self.start[index..] },
        )
    }
}

/// The serial iterator one task runs over its pieces.
pub(crate) struct RaggedIter<'a, T> {
    data: &'a mut [T],
    start: &'a [usize],
}

impl<'a, T> Iterator for RaggedIter<'a, T> {
    type Item = &'a mut [T];

    fn next(&mut self) -> Option<Self::Item> {
        if self.start.len() < 2 {
            return None;
        }
        let len = self.start[1] - self.start[0];
        let (piece, rest) = std::mem::take(&mut self.data).split_at_mut(len);
        self.data = rest;
        self.start = &self.start[1..];
        Some(piece)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.start.len().saturating_sub(1);
        (n, Some(n))
    }
}

impl<T> ExactSizeIterator for RaggedIter<'_, T> {}

impl<T> DoubleEndedIterator for RaggedIter<'_, T> {
    fn next_back(&mut self) -> Option<Self::Item> {
        let n = self.start.len();
        if n < 2 {
            return None;
        }
        let len = self.start[n - 1] - self.start[n - 2];
        let data = std::mem::take(&mut self.data);
        let at = data.len() - len;
        let (rest, piece) = data.split_at_mut(at);
        self.data = rest;
        self.start = &self.start[..n - 1];
        Some(piece)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// Each piece is its own range of the data, whatever the split of
        /// the parallel loop (pieces of zero length included), and the
        /// pieces zip with a per-piece array.
        #[test]
        fn pieces_are_the_ranges_of_their_offsets(
            lengths in proptest::collection::vec(0usize..9, 0..200),
            base in 0usize..5,
            split in 1usize..7,
        ) {
            let mut start = vec![base];
            for l in &lengths {
                start.push(start.last().unwrap() + l);
            }
            let total = start.last().unwrap() - base;
            let mut data = vec![usize::MAX; total + 3];
            let mut tags = vec![0usize; lengths.len()];
            par_ragged_chunks_mut(&mut data, &start)
                .zip(tags.par_iter_mut())
                .enumerate()
                .with_max_len(split)
                .for_each(|(k, (piece, tag))| {
                    *tag = piece.len();
                    for v in piece.iter_mut() {
                        *v = k;
                    }
                });
            proptest::prop_assert_eq!(&tags, &lengths);
            for (k, w) in start.windows(2).enumerate() {
                for v in &data[w[0] - base..w[1] - base] {
                    proptest::prop_assert_eq!(*v, k);
                }
            }
            // Past the layout: untouched.
            proptest::prop_assert!(data[total..].iter().all(|&v| v == usize::MAX));
            // The serial iterator, from both ends.
            let rev: Vec<usize> = RaggedIter { data: &mut data[..total], start: &start }.rev().map(|p| p.len()).collect();
            let mut want = lengths.clone();
            want.reverse();
            proptest::prop_assert_eq!(rev, want);
        }
    }
}
