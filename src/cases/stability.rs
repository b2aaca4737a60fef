//! Stiff and extreme cases: each runs a scene and reports what happened —
//! finished, or stopped with which typed error — and whether any NaN or Inf
//! reached the state (the core checks every evaluation and stops with
//! [`SpedError::NonFinite`] if one does).

use sped::prelude::*;
use sped::rheology::{Friction, Solid};

/// What one case did.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Case name.
    pub case: &'static str,
    /// Particles.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// |ΔE| over the energy scale of the case (kinetic + |internal| + |potential| at the start).
    pub energy_error: f64,
    /// |ΔP| over Σ m|v| (the larger of start and end).
    pub momentum_error: f64,
    /// "finished" or the error's message.
    pub outcome: String,
    /// True when the run stopped because a field became NaN or infinite.
    pub non_finite: bool,
    /// A number the case reports (e.g. smallest density over ρ0).
    pub note: String,
}

fn outcome<E: EquationOfState, R: Rheology, G: Gravity>(
    case: &'static str,
    sim: &mut Simulation<Models<D3, CubicSpline, E, R, G>>,
    steps: u64,
    note: impl Fn(&Simulation<Models<D3, CubicSpline, E, R, G>>) -> String,
) -> Outcome {
    let c0 = sim.conserved();
    let r = sim.run_steps(steps);
    let c1 = sim.conserved();
    let scale = c0.kinetic_energy + c0.internal_energy.abs() + c0.potential_energy.abs();
    let (text, non_finite) = match &r {
        Ok(_) => ("finished".to_string(), false),
        Err(e) => (e.to_string(), matches!(e, SpedError::NonFinite { .. })),
    };
    Outcome {
        case,
        particles: sim.particles().len(),
        steps: sim.step_count(),
        energy_error: (c1.total_energy() - c0.total_energy()).abs() / scale.max(f64::MIN_POSITIVE),
        momentum_error: (c1.momentum - c0.momentum).length()
            / c0.momentum_scale.max(c1.momentum_scale).max(f64::MIN_POSITIVE),
        outcome: text,
        non_finite,
        note: note(sim),
    }
}

fn ball(radius: f64, dx: f64, density: f64, mut init: impl FnMut(&mut ParticleInit<()>)) -> Particles<()> {
    let mut p = Particles::new();
    for x in scene::hcp_ball(DVec3::ZERO, radius, dx) {
        let mut q = ParticleInit::new(x, density * dx.powi(3), density, 1.3 * dx, 0);
        init(&mut q);
        p.push(q);
    }
    p
}

fn config() -> SphConfig {
    SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        artificial_stress: None,
        ..Default::default()
    }
}

/// A hot basalt ball (u = 5 E_cv, vaporised) expanding into vacuum at up
/// to 3 km/s: densities fall towards zero through every Tillotson branch.
pub fn expansion_into_vacuum(steps: u64) -> Result<Outcome, SpedError> {
    let eos = Tillotson::new(TillotsonParameters::BASALT)?;
    let u = 5.0 * 18.2e6;
    let p = ball(10.0, 2.0, 2700.0, |q| {
        q.energy = u;
        q.velocity = q.position * 300.0;
    });
    let mut sim =
        SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, HookeElastic::new(22.7e9)?)], p)
            .config(config())
            .build()?;
    Ok(outcome("expansion into vacuum (u = 5 E_cv, 3 km/s)", &mut sim, steps, |s| {
        let min = s.particles().density.iter().copied().fold(f64::INFINITY, f64::min);
        format!("min ρ/ρ0 = {:.2e}", min / 2700.0)
    }))
}

/// A basalt ball drifting at 0.5 m/s and spinning at 0.5 m/s at its rim
/// (c_L/v ≈ 1e4): energy and momentum drift over many steps.
pub fn slow_spin(steps: u64) -> Result<Outcome, SpedError> {
    let eos = Tillotson::new(TillotsonParameters::BASALT)?;
    let radius = 100.0;
    let omega = 0.5 / radius;
    let p = ball(radius, 20.0, 2700.0, |q| {
        q.velocity = DVec3::new(0.5, 0.0, 0.0) + DVec3::new(0.0, 0.0, omega).cross(q.position);
    });
    let mut sim =
        SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, HookeElastic::new(22.7e9)?)], p)
            .config(config())
            .build()?;
    Ok(outcome("slow drift and spin (c_L/v ≈ 1e4)", &mut sim, steps, |s| format!("t = {:.3e} s", s.time())))
}

/// A block with random velocities and extreme Poisson ratios: `μ ≫ K`
/// (ν → −1) or `K ≫ μ` (ν → 0.5).
pub fn extreme_poisson(bulk: f64, shear: f64, steps: u64) -> Result<Outcome, SpedError> {
    let eos = LinearElastic::new(2700.0, bulk)?;
    let mut s: u64 = 5;
    let p = ball(50.0, 10.0, 2700.0, |q| {
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        q.velocity = DVec3::new(r(), r(), r());
    });
    let mut sim =
        SimulationBuilder::new(D3, CubicSpline, vec![Material::new("solid", eos, HookeElastic::new(shear)?)], p)
            .config(SphConfig { artificial_stress: Some(ArtificialStress::gray(1.0 / 1.3)), ..config() })
            .build()?;
    let nu = (3.0 * bulk - 2.0 * shear) / (2.0 * (3.0 * bulk + shear));
    let case = if shear > bulk { "stiff in shear (μ ≫ K)" } else { "nearly incompressible (K ≫ μ)" };
    Ok(outcome(case, &mut sim, steps, move |_| format!("ν = {nu:.4}")))
}

/// A 2 m basalt projectile at 10 km/s into a basalt target: shock,
/// vaporised states, time step following the signal speed.
pub fn hypervelocity_impact(steps: u64) -> Result<Outcome, SpedError> {
    let eos = Tillotson::new(TillotsonParameters::BASALT)?;
    let dx = 0.5;
    let mut p = Particles::new();
    let target = scene::lattice::<D3>(DVec3::new(-4.0, -4.0, -4.0), DVec3::new(4.0, 4.0, 0.0), dx, |_| true);
    Body::points(&target).spacing(dx).density(2700.0).add::<D3, _>(&mut p)?;
    let proj = scene::lattice::<D3>(DVec3::new(-1.0, -1.0, 0.25), DVec3::new(1.0, 1.0, 2.25), dx, |_| true);
    Body::points(&proj).spacing(dx).density(2700.0).add_with::<D3, _>(&mut p, |q| {
        q.velocity = DVec3::new(0.0, 0.0, -1e4);
    })?;
    let mut sim =
        SimulationBuilder::new(D3, CubicSpline, vec![Material::new("basalt", eos, HookeElastic::new(22.7e9)?)], p)
            .config(config())
            .build()?;
    Ok(outcome("10 km/s impact", &mut sim, steps, |s| {
        let umax = s.particles().energy.iter().copied().fold(0.0, f64::max);
        let pmax = s.particles().pressure.iter().copied().fold(0.0, f64::max);
        format!("max u/E_cv = {:.1}, max P = {:.0} GPa, t = {:.2e} s", umax / 18.2e6, pmax / 1e9, s.time())
    }))
}

/// A fully damaged (granular, μ_d = tan 40°) 50 km basalt ball under its
/// own gravity.
pub fn rubble_pile(steps: u64) -> Result<Outcome, SpedError> {
    let eos = Tillotson::new(TillotsonParameters::BASALT)?;
    let mut p = Particles::new();
    Body::sphere(DVec3::ZERO, 50e3).spacing(12e3).add_hydrostatic(&mut p, &eos, GRAVITATIONAL_CONSTANT, |_| {})?;
    let rock = Solid::new(HookeElastic::new(22.7e9)?, Friction::new(40f64.to_radians().tan())?, NoFracture);
    let gravity = BarnesHut::new::<CubicSpline>(0.5)?;
    let mut sim = SimulationBuilder::new(D3, CubicSpline, vec![Material::new("rubble", eos, rock)], p)
        .config(config())
        .gravity(gravity)
        .build()?;
    Ok(outcome("fully damaged body under its own gravity", &mut sim, steps, |s| {
        let p = s.particles();
        let rmax = p.position.iter().map(|x| x.length()).fold(0.0, f64::max);
        format!("outermost particle at {:.3} R", rmax / 50e3)
    }))
}
