//! Conservation in a free 3D body with random initial velocities.
//!
//! Momentum is conserved to round-off by the antisymmetric pair forces of the
//! symmetric SPH momentum equation, for any stress. Angular momentum is
//! conserved to round-off only when the pair forces are central, i.e. for a
//! fluid (μ = 0, no artificial stress); with shear stress it drifts at the
//! discretisation error, which shrinks with resolution.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sped::prelude::*;

/// Parameters.
#[derive(Copy, Clone, Debug)]
pub struct ConservationParams {
    /// Particles along each side of the cube.
    pub cells: usize,
    /// Steps.
    pub steps: u64,
    /// Shear modulus (0 for a fluid).
    pub shear_modulus: f64,
    /// Random velocity amplitude (m/s).
    pub velocity: f64,
    /// Seed.
    pub seed: u64,
    /// Side of the cube (m).
    pub side: f64,
    /// Integrator: leapfrog (false) or midpoint RK2 (true).
    pub rk2: bool,
}

impl ConservationParams {
    /// Defaults: 10³ particles of 1 km basalt-like rock, 1000 steps.
    pub fn new(cells: usize, shear_modulus: f64) -> Self {
        Self { cells, steps: 1000, shear_modulus, velocity: 20.0, seed: 7, side: 1000.0, rk2: false }
    }
}

/// Relative errors after the run.
#[derive(Copy, Clone, Debug)]
pub struct ConservationResult {
    /// Particles.
    pub particles: usize,
    /// |ΔP| / Σ m|v|.
    pub momentum_error: f64,
    /// |ΔL| / Σ m |x − x_cm| |v|.
    pub angular_momentum_error: f64,
    /// |ΔE| / (initial kinetic energy).
    pub energy_error: f64,
    /// Mass change relative to the mass.
    pub mass_error: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// Run the case.
pub fn run(p: ConservationParams) -> Result<ConservationResult, SpedError> {
    let dx = p.side / p.cells as f64;
    let h = 1.3 * dx;
    let rho0 = 2700.0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
    let points = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(p.side), dx, |_| true);
    let mut particles = Particles::new();
    scene::add_body::<D3, _>(&mut particles, &points, dx, rho0, h, 0, ParticleKind::Free, |q| {
        q.velocity = DVec3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)) * p.velocity;
    });
    let n = particles.len();
    let eos = LinearElastic::new(rho0, 26.7e9)?;
    let materials = vec![Material::new("rock", eos, HookeElastic::new(p.shear_modulus)?)];
    // No artificial stress: its pair term is a tensor, not central.
    let config = SphConfig { artificial_stress: None, ..Default::default() };
    let (summary, c0, c1) = if p.rk2 {
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles)
            .config(config)
            .integrator(MidpointRk2)
            .build()?;
        sim.observe(Schedule::Steps(50), Progress::steps("conservation", p.steps));
        let c0 = sim.conserved();
        let s = sim.run_steps(p.steps)?;
        (s, c0, sim.conserved())
    } else {
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build()?;
        sim.observe(Schedule::Steps(50), Progress::steps("conservation", p.steps));
        let c0 = sim.conserved();
        let s = sim.run_steps(p.steps)?;
        (s, c0, sim.conserved())
    };
    Ok(ConservationResult {
        particles: n,
        momentum_error: (c1.momentum - c0.momentum).length() / c0.momentum_scale,
        angular_momentum_error: (c1.angular_momentum - c0.angular_momentum).length() / c0.angular_momentum_scale,
        energy_error: (c1.total_energy() - c0.total_energy()).abs() / c0.kinetic_energy,
        mass_error: (c1.mass - c0.mass).abs() / c0.mass,
        steps: summary.steps,
        wall_s: summary.wall_seconds,
    })
}
