//! Conservation in a free 3D body with random initial velocities on top of
//! a rigid spin, so that the body's own angular momentum is the scale of
//! the angular-momentum error.
//!
//! Momentum is conserved to round-off by the antisymmetric pair forces of
//! every form of the momentum equation. Angular momentum is conserved to
//! round-off for central pair forces (a fluid: μ = 0, no artificial stress)
//! and, for any symmetric stress, by the consistent form
//! ([`KernelCorrection::Consistent`]); with shear stress and the plain
//! gradient it drifts at the discretisation error, which shrinks with
//! resolution.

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
    /// Rigid spin about the z axis through the centre (rad/s).
    pub spin: f64,
    /// Kernel-gradient correction.
    pub kernel_correction: KernelCorrection,
    /// Courant factor.
    pub courant: f64,
}

impl ConservationParams {
    /// `cells`³ particles of a 1 km cube of basalt-like rock, 1000 steps,
    /// random velocities of up to 20 m/s on a spin of 0.04 rad/s (20 m/s at
    /// the faces' centres), the consistent correction.
    pub fn new(cells: usize, shear_modulus: f64) -> Self {
        Self {
            cells,
            steps: 1000,
            shear_modulus,
            velocity: 20.0,
            seed: 7,
            side: 1000.0,
            rk2: false,
            spin: 0.04,
            kernel_correction: KernelCorrection::Consistent,
            courant: 0.3,
        }
    }
}

/// Relative errors after the run.
#[derive(Copy, Clone, Debug)]
pub struct ConservationResult {
    /// Particles.
    pub particles: usize,
    /// |ΔP| / Σ m|v|.
    pub momentum_error: f64,
    /// |ΔL| / |L(0)|, against the body's own angular momentum.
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
    Body::points(&points).spacing(dx).density(rho0).smoothing_length(h).add_with::<D3, _>(&mut particles, |q| {
        let r = q.position - DVec3::splat(0.5 * p.side);
        q.velocity = DVec3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)) * p.velocity
            + DVec3::new(-p.spin * r.y, p.spin * r.x, 0.0);
    })?;
    let n = particles.len();
    let eos = LinearElastic::new(rho0, 26.7e9)?;
    let materials = vec![Material::new("rock", eos, HookeElastic::new(p.shear_modulus)?)];
    // No artificial stress: its pair term is a tensor, not central.
    let config = SphConfig { artificial_stress: None, kernel_correction: p.kernel_correction, ..Default::default() };
    let mut control = TimeStepControl::default();
    control.courant = p.courant;
    let (summary, c0, c1) = if p.rk2 {
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles)
            .config(config)
            .time_step(control)
            .integrator(MidpointRk2)
            .build()?;
        sim.observe(Schedule::Steps(50), Progress::steps("conservation", p.steps));
        let c0 = sim.conserved();
        let s = sim.run_steps(p.steps)?;
        (s, c0, sim.conserved())
    } else {
        let mut sim =
            SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).time_step(control).build()?;
        sim.observe(Schedule::Steps(50), Progress::steps("conservation", p.steps));
        let c0 = sim.conserved();
        let s = sim.run_steps(p.steps)?;
        (s, c0, sim.conserved())
    };
    Ok(ConservationResult {
        particles: n,
        momentum_error: (c1.momentum - c0.momentum).length() / c0.momentum_scale,
        angular_momentum_error: (c1.angular_momentum - c0.angular_momentum).length() / c0.angular_momentum.length(),
        energy_error: (c1.total_energy() - c0.total_energy()).abs() / c0.kinetic_energy,
        mass_error: (c1.mass - c0.mass).abs() / c0.mass,
        steps: summary.steps,
        wall_s: summary.wall_seconds,
    })
}
