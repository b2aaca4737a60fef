//! The benchmark scenes: a 3D basalt block, cubic spline, ~57 neighbours,
//! artificial viscosity and stress; linear elastic + Hooke (the elastic
//! step), or Tillotson + Hooke + Benz–Asphaug fracture + Collins strength
//! with friction (the seed's rheology); optionally with gravity.

use sped::collision::{self, CollisionParams};
use sped::prelude::*;
use sped::rheology::{BenzAsphaug, Collins, DamageState, RheologyState, Solid, Weibull, deal_flaws};

/// Particles per side for about `n` particles.
pub fn side_for(n: usize) -> usize {
    (n as f64).cbrt().round() as usize
}

/// `h/dx` for 57 neighbours with the cubic spline in 3D.
pub fn h_over_dx() -> f64 {
    smoothing_length_for_neighbours::<CubicSpline, D3>(57.0, 1.0)
}

const DX: f64 = 10.0;

/// The block's particles with small random velocities and the given
/// per-particle rheology state.
fn block_particles<S: RheologyState>(side: usize, mut state: impl FnMut(usize) -> S) -> Particles<S> {
    let h = h_over_dx() * DX;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(side as f64 * DX), DX, |_| true);
    let mut particles = Particles::new();
    let mut s: u64 = 1;
    let mut k = 0;
    Body::points(&pts)
        .spacing(DX)
        .density(2700.0)
        .smoothing_length(h)
        .add_with::<D3, _>(&mut particles, |p| {
            let mut r = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            p.velocity = DVec3::new(r(), r(), r());
            p.rheology_state = state(k);
            k += 1;
        })
        .expect("the bench block is valid");
    particles
}

fn config() -> SphConfig {
    SphConfig { artificial_stress: Some(ArtificialStress::gray(1.0 / h_over_dx())), ..Default::default() }
}

/// The elastic block, ready to step.
pub fn block<N: NeighbourSearch>(
    side: usize,
) -> Simulation<Models<D3, CubicSpline, LinearElastic, HookeElastic, NoGravity, Leapfrog, N>> {
    block_with_gravity::<N, _>(side, NoGravity)
}

/// The elastic block with a gravity model.
pub fn block_with_gravity<N: NeighbourSearch, G: Gravity>(
    side: usize,
    gravity: G,
) -> Simulation<Models<D3, CubicSpline, LinearElastic, HookeElastic, G, Leapfrog, N>> {
    let materials = vec![Material::new(
        "basalt",
        LinearElastic::new(2700.0, 26.7e9).expect("valid"),
        HookeElastic::new(22.7e9).expect("valid"),
    )];
    SimulationBuilder::new(D3, CubicSpline, materials, block_particles(side, |_| ()))
        .config(config())
        .gravity(gravity)
        .search::<N>()
        .build()
        .expect("benchmark scene builds")
}

/// The seed's rock.
pub type Rock = Solid<Collins, BenzAsphaug>;

/// The block of the seed's rock: Tillotson basalt, Hooke, Benz–Asphaug
/// fracture with basalt Weibull flaws dealt over the block, Collins
/// strength blended with friction μ_d = tan 40°.
pub fn rock_block<N: NeighbourSearch>(
    side: usize,
) -> Simulation<Models<D3, CubicSpline, Tillotson, Rock, NoGravity, Leapfrog, N>> {
    rock_block_with::<N>(side, KernelCorrection::Auto)
}

/// [`rock_block`] with another kernel-gradient correction (the default
/// resolves to the consistent form).
pub fn rock_block_with<N: NeighbourSearch>(
    side: usize,
    kernel_correction: KernelCorrection,
) -> Simulation<Models<D3, CubicSpline, Tillotson, Rock, NoGravity, Leapfrog, N>> {
    rock_block_configured::<N>(side, SphConfig { kernel_correction, ..config() })
}

/// The SPH options of the collision scene ([`collision::sph_config`]) with
/// the given kernel-gradient correction (the collision's own is the
/// consistent form).
pub fn collision_config(kernel_correction: KernelCorrection) -> SphConfig {
    collision::sph_config(&CollisionParams { kernel_correction, ..CollisionParams::new(1000, 200.0, 15.0) })
}

/// The block of the seed's rock with any SPH options.
pub fn rock_block_configured<N: NeighbourSearch>(
    side: usize,
    config: SphConfig,
) -> Simulation<Models<D3, CubicSpline, Tillotson, Rock, NoGravity, Leapfrog, N>> {
    let n = side * side * side;
    let volume = n as f64 * DX.powi(3);
    let flaws = deal_flaws(Weibull::BASALT, volume, n, 1).expect("valid");
    let particles: Particles<DamageState> = block_particles(side, |k| flaws[k]);
    let rock = Solid::new(
        HookeElastic::new(22.7e9).expect("valid"),
        Collins::sugiura_basalt(),
        BenzAsphaug::new(26.7e9, 22.7e9, 2700.0, Weibull::BASALT.m).expect("valid"),
    );
    let eos = Tillotson::new(TillotsonParameters::BASALT).expect("valid");
    SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, rock)], particles)
        .config(config)
        .search::<N>()
        .build()
        .expect("benchmark scene builds")
}
