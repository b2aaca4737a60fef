//! Scenes shared by the physics tests' modules (each uses some).
#![allow(dead_code)]

use sped::prelude::*;

pub fn random_block(n_side: usize) -> (Vec<Material<LinearElastic, HookeElastic>>, Particles<()>) {
    let dx = 10.0;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(n_side as f64 * dx), dx, |_| true);
    let mut particles = Particles::new();
    let mut s: u64 = 99;
    Body::points(&pts)
        .spacing(dx)
        .density(2700.0)
        .add_with::<D3, _>(&mut particles, |p| {
            let mut r = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            p.velocity = DVec3::new(r(), r(), r()) * 10.0;
        })
        .unwrap();
    let materials =
        vec![Material::new("basalt", LinearElastic::new(2700.0, 26.7e9).unwrap(), HookeElastic::new(22.7e9).unwrap())];
    (materials, particles)
}

pub fn block_config() -> SphConfig {
    SphConfig {
        artificial_stress: Some(ArtificialStress::gray(1.0 / 1.3)),
        kernel_correction: KernelCorrection::VelocityGradient,
        ..Default::default()
    }
}

/// A 6³ basalt block of 0.1 m particles stretched by `v = ε̇ (x − x_c)`:
/// the seed's rock (Tillotson, Hooke, Benz–Asphaug, Collins + friction).
pub fn stretched_rock(
    rate: f64,
    seed: u64,
) -> Simulation<Models<D3, CubicSpline, Tillotson, Solid<Collins, BenzAsphaug>>> {
    stretched_rock_scene(rate, seed, true).build().unwrap()
}

/// The builder of [`stretched_rock`]; without particles (`with_particles`
/// false) for resuming from a checkpoint.
pub fn stretched_rock_scene(
    rate: f64,
    seed: u64,
    with_particles: bool,
) -> SimulationBuilder<D3, CubicSpline, Tillotson, Solid<Collins, BenzAsphaug>> {
    let dx = 0.1;
    let side = 6;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(side as f64 * dx), dx, |_| true);
    let volume = pts.len() as f64 * dx * dx * dx;
    let flaws = deal_flaws(Weibull::BASALT, volume, pts.len(), seed).unwrap();
    let centre = DVec3::splat(0.5 * side as f64 * dx);
    let mut particles = Particles::new();
    if with_particles {
        let mut k = 0;
        Body::points(&pts)
            .spacing(dx)
            .density(2700.0)
            .add_with::<D3, _>(&mut particles, |p| {
                p.velocity = (p.position - centre) * rate;
                p.rheology_state = flaws[k];
                k += 1;
            })
            .unwrap();
    }
    let rock = Solid::new(
        HookeElastic::new(22.7e9).unwrap(),
        Collins::sugiura_basalt(),
        BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, 9.0).unwrap(),
    );
    let eos = Tillotson::new(TillotsonParameters::BASALT).unwrap();
    SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, rock)], particles).config(block_config())
}

/// Held by each test that runs longer than a second: its solver already
/// spreads over every core (rayon), so two at once only slow each other
/// (on 2 cores the granular column takes 39 s alone and 82 s beside
/// another, and the whole binary 259 s one test at a time against 338 s
/// two at a time). Short tests still run beside it.
pub fn all_cores() -> std::sync::MutexGuard<'static, ()> {
    static CORES: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // (A failed test poisons the lock; the next one still runs.)
    CORES.lock().unwrap_or_else(|e| e.into_inner())
}
