//! The benchmark scene: a 3D basalt block, cubic spline, ~57 neighbours,
//! linear elastic + Hooke + artificial viscosity and stress, no gravity.

use sped::prelude::*;

/// Particles per side for about `n` particles.
pub fn side_for(n: usize) -> usize {
    (n as f64).cbrt().round() as usize
}

/// `h/dx` for 57 neighbours with the cubic spline in 3D.
pub fn h_over_dx() -> f64 {
    smoothing_length_for_neighbours::<CubicSpline, D3>(57.0, 1.0)
}

/// The block with small random velocities, ready to step.
pub fn block<N: NeighbourSearch>(
    side: usize,
) -> Simulation<D3, CubicSpline, LinearElastic, HookeElastic, NoGravity, Leapfrog, N> {
    block_with_gravity::<N, _>(side, NoGravity)
}

/// The same block with a gravity model.
pub fn block_with_gravity<N: NeighbourSearch, G: Gravity>(
    side: usize,
    gravity: G,
) -> Simulation<D3, CubicSpline, LinearElastic, HookeElastic, G, Leapfrog, N> {
    let dx = 10.0;
    let h = h_over_dx() * dx;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(side as f64 * dx), dx, |_| true);
    let mut particles = Particles::new();
    let mut s: u64 = 1;
    scene::add_body::<D3, _>(&mut particles, &pts, dx, 2700.0, h, 0, ParticleKind::Free, |p| {
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        p.velocity = DVec3::new(r(), r(), r());
    });
    let materials = vec![Material::new(
        "basalt",
        LinearElastic::new(2700.0, 26.7e9).expect("valid"),
        HookeElastic::new(22.7e9).expect("valid"),
    )];
    let config = SphConfig { artificial_stress: Some(ArtificialStress::gray(1.0 / h_over_dx())), ..Default::default() };
    SimulationBuilder::new(D3, CubicSpline, materials, particles)
        .config(config)
        .gravity(gravity)
        .search::<N>()
        .build()
        .expect("benchmark scene builds")
}
