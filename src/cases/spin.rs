//! A spinning elastic sphere: a rigid rotation must stay one. Linear EOS
//! and Hooke, `R = 1`, `ρ0 = 1`, bulk sound speed 1, `ω = 2π/100`, from
//! zero stress; the body's own angular momentum `|L| = (2/5) M R² ω` is the
//! scale of the error. With the plain kernel gradient the near-surface
//! velocity gradient of the rotation has a shear part, whose stress brakes
//! the body; with the corrected gradient only the centrifugal
//! strain (`ω² R²/c² = 4e-3`) remains.

use sped::prelude::*;
use std::time::Instant;

/// Parameters.
#[derive(Copy, Clone, Debug)]
pub struct SpinParams {
    /// Particle spacing over the radius.
    pub dx: f64,
    /// Shear modulus over `ρ0 c²`.
    pub shear: f64,
    /// Steps.
    pub steps: u64,
    /// Kernel-gradient correction.
    pub kernel_correction: KernelCorrection,
    /// Integrator: leapfrog (false) or midpoint RK2 (true).
    pub rk2: bool,
}

impl SpinParams {
    /// `dx = R/5`, the default correction for solids (consistent), leapfrog.
    pub fn new(shear: f64, steps: u64) -> Self {
        Self { dx: 0.2, shear, steps, kernel_correction: KernelCorrection::Auto, rk2: false }
    }
}

/// Result.
#[derive(Copy, Clone, Debug)]
pub struct SpinResult {
    /// Particles.
    pub particles: usize,
    /// Largest `|L(t) − L(0)|/|L(0)|` over the run.
    pub angular_momentum_error: f64,
    /// Largest `|E(t) − E(0)|/E(0)` (total energy over the initial kinetic).
    pub energy_error: f64,
    /// Turns completed.
    pub turns: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Run the spinning sphere.
pub fn run(p: SpinParams) -> Result<SpinResult, SpedError> {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    let pts = scene::hcp_ball(DVec3::ZERO, 1.0, p.dx);
    let mut particles = Particles::new();
    scene::add_body::<D3, _>(&mut particles, &pts, p.dx, 1.0, 1.3 * p.dx, 0, ParticleKind::Free, |q| {
        q.velocity = DVec3::new(-omega * q.position.y, omega * q.position.x, 0.0);
    });
    let materials =
        vec![Material::new("elastic", LinearElastic::from_sound_speed(1.0, 1.0)?, HookeElastic::new(p.shear)?)];
    let config = SphConfig { kernel_correction: p.kernel_correction, ..Default::default() };
    let start = Instant::now();
    let (l_err, e_err, t) = if p.rk2 {
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles)
            .config(config)
            .integrator(MidpointRk2)
            .build()?;
        let c0 = sim.conserved();
        track(|| sim.step().map(|_| (sim.conserved(), sim.time())), c0, p.steps)?
    } else {
        let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build()?;
        let c0 = sim.conserved();
        track(|| sim.step().map(|_| (sim.conserved(), sim.time())), c0, p.steps)?
    };
    Ok(SpinResult {
        particles: pts.len(),
        angular_momentum_error: l_err,
        energy_error: e_err,
        turns: t * omega / (2.0 * std::f64::consts::PI),
        steps: p.steps,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

fn track(
    mut step: impl FnMut() -> Result<(Conserved, f64), SpedError>,
    c0: Conserved,
    steps: u64,
) -> Result<(f64, f64, f64), SpedError> {
    let l0 = c0.angular_momentum;
    let e0 = c0.total_energy();
    let (mut l_err, mut e_err, mut t) = (0.0f64, 0.0f64, 0.0);
    for _ in 0..steps {
        let (c, time) = step()?;
        l_err = l_err.max((c.angular_momentum - l0).length() / l0.length());
        e_err = e_err.max((c.total_energy() - e0).abs() / c0.kinetic_energy);
        t = time;
    }
    Ok((l_err, e_err, t))
}
