//! No allocation inside a step with the cell list (issue 2), counted by an
//! instrumented global allocator. A test binary of its own: the allocator
//! is global, and the other tests' threads would be counted with it.

use sped::prelude::*;
use sped_validation::bench::{block, rock_block};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// (allocations, reallocations) of ten steps of `$sim`, after a warm-up that
/// sizes every buffer (neighbour lists, pair slots, the integrator's saved
/// copy, rayon's queues); one forced list rebuild is among the ten.
macro_rules! allocations_of_steps {
    ($sim:expr) => {{
        let sim = &mut $sim;
        for _ in 0..3 {
            sim.step().expect("warm-up step");
        }
        sim.invalidate_neighbours();
        sim.step().expect("warm-up step after a rebuild");
        let region = Region::new(GLOBAL);
        for k in 0..10 {
            if k == 5 {
                sim.invalidate_neighbours();
            }
            sim.step().expect("counted step");
        }
        let change = region.change();
        (change.allocations, change.reallocations)
    }};
}

#[test]
fn a_step_with_the_cell_list_allocates_nothing() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("thread pool");
    // The counter sees this thread's allocations (so a zero below is a
    // measurement, not a counter that is not installed).
    let region = Region::new(GLOBAL);
    drop(std::hint::black_box(Vec::<u8>::with_capacity(16)));
    assert!(region.change().allocations >= 1, "the instrumented allocator is not counting");
    pool.install(|| {
        // The benchmark's elastic block (1 000 particles) and the seed's rock
        // (Tillotson, fracture state, Collins + friction).
        let counts = allocations_of_steps!(block::<CellList>(10));
        assert_eq!(counts, (0, 0), "elastic block: (allocations, reallocations) in 10 steps");
        let counts = allocations_of_steps!(rock_block::<CellList>(10));
        assert_eq!(counts, (0, 0), "seed's rock: (allocations, reallocations) in 10 steps");
        // The kd-tree variant may allocate (kiddo returns one vector per
        // query); measured, not asserted.
        let (a, r) = allocations_of_steps!(block::<KdTree>(10));
        eprintln!("kd-tree block: {a} allocations and {r} reallocations in 10 steps with one rebuild");
    });
}
