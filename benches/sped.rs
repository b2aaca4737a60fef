//! Criterion benchmarks of the hot loops, one binary with groups:
//! neighbour search (cell list vs kd-tree), the right-hand side, the whole
//! step (elastic and the seed's rock), gravity (tree build, walk, direct
//! summation), the per-particle models (EOS, kernel, rheology), the
//! total-Lagrangian solid's step (2D plate, 3D block), and what the order of
//! the particles in memory costs (a collision's evaluation in Z-order and
//! shuffled, the renumbering).
//!
//! `cargo bench --bench sped` (the throughput table is `--example bench`).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use sped::core::SearchRadii;
use sped::gravity::{Octree, Sources};
use sped::prelude::*;
use sped::rheology::{BenzAsphaug, Collins, DamageState, StressInput, Weibull};
use sped::total_lagrangian::{SolidConfig, SolidParticle, TotalLagrangianSolid};
use sped_validation::bench::{block, h_over_dx, rock_block};
use sped_validation::cases::gravity::unit_sphere;
use std::hint::black_box;

const SIDE: usize = 30; // 27 000 particles: large enough to leave the caches.

/// Smoothing lengths that differ: a density profile over a factor of 100
/// (`ρ ∝ 1/r`, the block stretched radially, `h ∝ ρ^{−1/3}`: a factor of
/// 4.6 in `h`) searched with each particle's own radius; and one step's
/// evaluation of the 20³ gas lattice with uniform `h` against the same
/// lattice with one corner particle's `h` five times the rest.
fn variable_h(c: &mut Criterion) {
    use sped_validation::cases::variable_h::spiked_lattice;
    let sim = block::<CellList>(SIDE);
    let h0 = h_over_dx() * 10.0;
    let centre = DVec3::splat(SIDE as f64 * 10.0 * 0.5);
    let half = SIDE as f64 * 10.0 * 0.5 * 3f64.sqrt();
    let (mut positions, mut radii) = (Vec::new(), Vec::new());
    for &x in &sim.particles().position {
        // r' = r^{3/2} (in units of the half diagonal): ρ'/ρ = 1/(1.5 r'),
        // clamped where the profile passes a factor of 100.
        let d = (x - centre) / half;
        let r = d.length();
        let stretched = centre + d * r.sqrt() * half;
        let rp = (r * r.sqrt()).max(1.0 / 150.0);
        positions.push(stretched);
        radii.push(CubicSpline::SUPPORT * 1.1 * h0 * (1.5 * rp).cbrt());
    }
    let mut g = c.benchmark_group("variable_h");
    g.sample_size(20);
    let mut cells = CellList::default();
    g.bench_function("cell_list_h_profile", |b| {
        b.iter(|| cells.build::<D3>(black_box(&positions), SearchRadii::PerParticle(&radii), &Periodicity::NONE))
    });
    let mut tree = KdTree::default();
    g.bench_function("kd_tree_h_profile", |b| {
        b.iter(|| tree.build::<D3>(black_box(&positions), SearchRadii::PerParticle(&radii), &Periodicity::NONE))
    });
    for (name, factor) in [("evaluate_uniform_lattice", 1.0), ("evaluate_spiked_lattice", 5.0)] {
        let mut sim = spiked_lattice(20, factor).expect("the lattice builds");
        g.bench_function(name, |b| {
            b.iter(|| {
                sim.invalidate_neighbours();
                sim.evaluate().expect("evaluates")
            })
        });
    }
    g.finish();
}

fn neighbours(c: &mut Criterion) {
    let sim = block::<CellList>(SIDE);
    let positions = sim.particles().position.clone();
    let radius = CubicSpline::SUPPORT * h_over_dx() * 10.0 * 1.1;
    let mut g = c.benchmark_group("neighbours");
    g.sample_size(20);
    let mut cells = CellList::default();
    g.bench_function("cell_list", |b| {
        b.iter(|| cells.build::<D3>(black_box(&positions), SearchRadii::Uniform(radius), &Periodicity::NONE))
    });
    let mut tree = KdTree::default();
    g.bench_function("kd_tree", |b| {
        b.iter(|| tree.build::<D3>(black_box(&positions), SearchRadii::Uniform(radius), &Periodicity::NONE))
    });
    // A late collision: one particle in ten flung over a box a thousand
    // times the body's size (the cell list's hashed cells).
    let mut s: u64 = 7;
    let mut rnd = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let side = SIDE as f64 * 10.0;
    let scattered: Vec<DVec3> = positions
        .iter()
        .enumerate()
        .map(|(i, &x)| if i % 10 == 0 { DVec3::new(rnd(), rnd(), rnd()) * (1000.0 * side) } else { x })
        .collect();
    g.bench_function("cell_list_scattered", |b| {
        b.iter(|| cells.build::<D3>(black_box(&scattered), SearchRadii::Uniform(radius), &Periodicity::NONE))
    });
    g.bench_function("kd_tree_scattered", |b| {
        b.iter(|| tree.build::<D3>(black_box(&scattered), SearchRadii::Uniform(radius), &Periodicity::NONE))
    });
    g.finish();
}

fn rhs_and_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("elastic");
    g.sample_size(10);
    let mut sim = block::<CellList>(SIDE);
    g.bench_function("rhs_reused_lists", |b| b.iter(|| sim.evaluate()));
    let mut sim = block::<CellList>(SIDE);
    g.bench_function("step", |b| b.iter(|| sim.step()));
    g.bench_function("build", |b| b.iter_batched(|| (), |_| block::<CellList>(10), BatchSize::SmallInput));
    let mut rock = rock_block::<CellList>(SIDE);
    g.bench_function("step_seeds_rock", |b| b.iter(|| rock.step()));
    g.finish();
}

fn gravity(c: &mut Criterion) {
    let mut g = c.benchmark_group("gravity");
    g.sample_size(10);
    let (pos, mass, h, _) = unit_sphere(30_000);
    let mut tree = Octree::new(8);
    g.bench_function("octree_build_30k", |b| b.iter(|| tree.build(black_box(&pos), &mass, &h)));
    let s = Sources { positions: &pos, masses: &mass, smoothing_lengths: &h };
    let mut bh = BarnesHut::new::<CubicSpline>(0.5).expect("valid").with_constant(1.0).expect("valid");
    let mut acc = vec![DVec3::ZERO; pos.len()];
    g.bench_function("barnes_hut_walk_30k_theta_0.5", |b| b.iter(|| bh.accelerate(s, &mut acc)));
    let (small, m, hs, _) = unit_sphere(3_000);
    let d = DirectSum::new::<CubicSpline>().with_constant(1.0).expect("valid");
    let mut a = vec![DVec3::ZERO; small.len()];
    let mut p = vec![0.0; small.len()];
    let s = Sources { positions: &small, masses: &m, smoothing_lengths: &hs };
    g.bench_function("direct_3k", |b| b.iter(|| d.field(s, &mut a, &mut p)));
    g.finish();
}

fn models(c: &mut Criterion) {
    let mut g = c.benchmark_group("models");
    let t = Tillotson::basalt();
    let rho: Vec<f64> = (0..1024).map(|i| 2000.0 + i as f64).collect();
    g.bench_function("tillotson_1024", |b| {
        b.iter(|| rho.iter().map(|&r| t.evaluate(black_box(r), 1e6).pressure).sum::<f64>())
    });
    let rock = Solid::new(
        HookeElastic::new(22.7e9).expect("valid"),
        Collins::sugiura_basalt(),
        BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m).expect("valid"),
    );
    let input = StressInput {
        density: 2700.0,
        pressure: -1e7,
        sound_speed: 3145.0,
        strain_rate: SymTensor::new(1e-3, -5e-4, -5e-4, 2e-4, 0.0, 0.0),
        smoothing_length: 10.0,
        ..Default::default()
    };
    let flaws = DamageState { damage_cbrt: 0.0, min_strain: 1e-4, max_strain: 3e-4, flaws: 8, active: 0 };
    g.bench_function("rock_rheology_1024", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for k in 0..1024 {
                let mut stress = SymTensor::new(1e7 + k as f64, -5e6, -5e6, 1e6, 0.0, 0.0);
                let mut state = flaws;
                let mut rate = DamageState::default();
                sum += rock.evaluate(black_box(&input), &mut stress, &mut state, &mut rate).pressure;
            }
            sum
        })
    });
    g.bench_function("cubic_spline_gradient_1024", |b| {
        b.iter(|| (0..1024).map(|i| CubicSpline::gradient_factor::<D3>(black_box(i as f64 * 2e-3), 1.0)).sum::<f64>())
    });
    g.finish();
}

/// A total-Lagrangian block `n[0] × n[1] × n[2]`, spacing 1, disturbed so
/// that the forces are not zero.
fn solid<D: Dimension>(n: [usize; 3]) -> TotalLagrangianSolid<D, CubicSpline> {
    let mut particles = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let position = DVec3::new(i as f64, j as f64, k as f64);
                particles.push(SolidParticle { position, velocity: DVec3::ZERO, volume: 1.0, fixed: i == 0 });
            }
        }
    }
    let material = StVenantKirchhoff::new(1000.0, 2e6, 0.3975).expect("valid material");
    let config = SolidConfig { smoothing_length: 1.3, hourglass: 1.0, courant: 0.5 };
    let mut s = TotalLagrangianSolid::new(material, config, &particles).expect("valid solid");
    s.deform(|_, x| x + DVec3::new(0.0, 1e-3 * x.x * x.x, 0.0)).expect("finite");
    s
}

fn total_lagrangian(c: &mut Criterion) {
    let mut g = c.benchmark_group("total_lagrangian");
    g.sample_size(20);
    // The plate at H/10: 125 columns × 10 rows.
    let mut plate = solid::<D2>([125, 10, 1]);
    g.bench_function("step_2d_1250", |b| b.iter(|| plate.step()));
    let mut block = solid::<D3>([20, 20, 20]);
    g.bench_function("step_3d_8000", |b| b.iter(|| block.step()));
    g.finish();
}

/// A random order within each material (xorshift, fixed seed): the worst
/// a run's mixing could leave the store in.
fn shuffled_within_materials(material: &[u32]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..material.len()).collect();
    let mut s = 0x9e37_79b9_7f4a_7c15_u64;
    let mut start = 0;
    while start < material.len() {
        let end = start + material[start..].iter().take_while(|&&k| k == material[start]).count();
        for i in (start + 1..end).rev() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            order.swap(i, start + (s % (i - start + 1) as u64) as usize);
        }
        start = end;
    }
    order
}

/// The two bodies of a collision at 2 × 16 000 particles (as placed, before
/// contact), one evaluation with the particles in Z-order and with each
/// body's particles shuffled (the same pairs, far apart in memory), and
/// one shuffle and renumbering back along the curve (`Simulation::reorder`).
fn memory_order(c: &mut Criterion) {
    use sped::collision::{CollisionParams, setup};
    let mut g = c.benchmark_group("memory_order");
    g.sample_size(10);
    let p = CollisionParams::new(16_000, 200.0, 15.0);
    let (particles, _) = p.scene.particles().expect("the default scene");
    let mut sim = setup(&p, particles).expect("valid").build().expect("builds");
    g.bench_function("collision_rhs_z_order_32k", |b| b.iter(|| sim.evaluate()));
    let order = shuffled_within_materials(&sim.particles().material);
    sim.renumber(&order).expect("a permutation within the bodies");
    g.bench_function("collision_rhs_shuffled_32k", |b| b.iter(|| sim.evaluate()));
    g.bench_function("shuffle_and_reorder_32k", |b| {
        b.iter_batched(
            || (),
            |_| {
                sim.renumber(&order).expect("a permutation within the bodies");
                sim.reorder()
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, neighbours, variable_h, rhs_and_step, gravity, models, total_lagrangian, memory_order);
criterion_main!(benches);
