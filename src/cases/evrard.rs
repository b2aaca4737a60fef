//! The Evrard (1988) collapse: a cold self-gravitating gas sphere falls in,
//! bounces and virialises. Ideal gas γ = 5/3, `G = M = R = 1`,
//! `ρ(r) = M/(2π R² r)` (so `M(<r) = M r²/R²`), `u = 0.05 GM/R`, at rest.
//! The exact initial energies are `W0 = −∫ G M(r) dM/r = −2/3` and
//! `U0 = 0.05`; nothing leaves the system, so `E = K + U + W` is conserved
//! and its drift measures the coupling of hydrodynamics and self-gravity.
//!
//! The particles are a close-packed unit ball stretched radially,
//! `r = r0^{3/2}`, which maps the uniform `M(<r0) = r0³` onto the profile's
//! `M(<r) = r²`.

use sped::prelude::*;
use std::time::Instant;

/// Gravity solver.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum EvrardGravity {
    /// Direct summation (exact pairwise forces).
    Direct,
    /// Barnes–Hut with this opening angle (quadrupoles, rebuilt every
    /// evaluation).
    Tree(f64),
}

/// Parameters.
#[derive(Copy, Clone, Debug)]
pub struct EvrardParams {
    /// Close-packing spacing of the unstretched unit ball.
    pub dx: f64,
    /// End time (in units of `sqrt(R³/GM)`).
    pub end_time: f64,
    /// Courant factor.
    pub courant: f64,
    /// Density: continuity or summation.
    pub density: DensityMode,
    /// Gravity.
    pub gravity: EvrardGravity,
    /// `h = η (m/ρ)^{1/3}`.
    pub eta: f64,
    /// Keep each particle's initial smoothing length instead.
    pub constant_h: bool,
}

impl EvrardParams {
    /// About `n` particles, to `t = 3`, direct gravity, continuity density.
    pub fn new(n: usize) -> Self {
        let dx = (4.0 / 3.0 * std::f64::consts::PI / n as f64).cbrt();
        Self {
            dx,
            end_time: 3.0,
            courant: 0.3,
            density: DensityMode::Continuity,
            gravity: EvrardGravity::Direct,
            eta: 1.2,
            constant_h: false,
        }
    }
}

/// Energies at one time.
#[derive(Copy, Clone, Debug)]
pub struct EvrardSample {
    /// Time.
    pub time: f64,
    /// Kinetic energy.
    pub kinetic: f64,
    /// Internal energy.
    pub internal: f64,
    /// Gravitational energy.
    pub potential: f64,
}

impl EvrardSample {
    /// K + U + W.
    pub fn total(&self) -> f64 {
        self.kinetic + self.internal + self.potential
    }
}

/// Result.
#[derive(Clone, Debug)]
pub struct EvrardResult {
    /// Particles.
    pub particles: usize,
    /// Energies over the run (every 10 steps and at the end).
    pub history: Vec<EvrardSample>,
    /// `max |E(t) − E(0)| / |E(0)|`.
    pub energy_error: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

impl EvrardResult {
    /// The initial state.
    pub fn initial(&self) -> EvrardSample {
        self.history[0]
    }
}

/// The stretched particle set: positions, and the profile's density at
/// each (the innermost particle at half the radius of its shell).
pub fn particles(dx: f64) -> Particles<()> {
    let ball = scene::hcp_ball(DVec3::ZERO, 1.0, dx);
    let n = ball.len();
    let m = 1.0 / n as f64;
    let mut p = Particles::new();
    // The smallest non-zero stretched radius, for a particle at the centre.
    let r_min = ball.iter().map(|x| x.length()).filter(|&r| r > 0.0).fold(f64::INFINITY, f64::min).powf(1.5);
    for x in ball {
        let r0 = x.length();
        let pos = if r0 > 0.0 { x * r0.sqrt() } else { x };
        let r = (r0 * r0.sqrt()).max(0.5 * r_min);
        let rho = 1.0 / (2.0 * std::f64::consts::PI * r);
        let mut init = ParticleInit::new(pos, m, rho, 0.0, 0);
        init.energy = 0.05;
        p.push(init);
    }
    p
}

/// Run the collapse.
pub fn run(p: EvrardParams) -> Result<EvrardResult, SpedError> {
    let mut particles = particles(p.dx);
    let n = particles.len();
    for i in 0..n {
        particles.smoothing_length[i] = p.eta * (particles.mass[i] / particles.density[i]).cbrt();
    }
    let materials = vec![Material::new("gas", IdealGas::new(5.0 / 3.0, 1.0)?, Fluid)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        density: p.density,
        smoothing: if p.constant_h { SmoothingMode::Constant } else { SmoothingMode::FollowDensity { eta: p.eta } },
        ..Default::default()
    };
    let mut control = TimeStepControl::default();
    control.courant = p.courant;
    let start = Instant::now();
    let builder = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).time_step(control);
    let (history, steps) = match p.gravity {
        EvrardGravity::Direct => {
            drive(builder.gravity(DirectSum::new::<CubicSpline>().with_constant(1.0)?).build()?, p.end_time)?
        }
        EvrardGravity::Tree(theta) => {
            drive(builder.gravity(BarnesHut::new::<CubicSpline>(theta)?.with_constant(1.0)?).build()?, p.end_time)?
        }
    };
    let e0 = history[0].total();
    let energy_error = history.iter().map(|s| (s.total() - e0).abs() / e0.abs()).fold(0.0, f64::max);
    Ok(EvrardResult { particles: n, history, energy_error, steps, wall_s: start.elapsed().as_secs_f64() })
}

fn drive<G: Gravity>(
    mut sim: Simulation<Models<D3, CubicSpline, IdealGas, Fluid, G>>,
    end: f64,
) -> Result<(Vec<EvrardSample>, u64), SpedError> {
    let sample = |c: Conserved, t: f64| EvrardSample {
        time: t,
        kinetic: c.kinetic_energy,
        internal: c.internal_energy,
        potential: c.potential_energy,
    };
    let mut history = vec![sample(sim.conserved(), sim.time())];
    while sim.time() < end {
        sim.step()?;
        if sim.step_count().is_multiple_of(10) {
            history.push(sample(sim.conserved(), sim.time()));
        }
    }
    history.push(sample(sim.conserved(), sim.time()));
    Ok((history, sim.step_count()))
}
