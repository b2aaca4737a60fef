//! Self-gravity: force accuracy of the tree against direct summation, the
//! binding energy of a uniform sphere, a 50 km basalt sphere in hydrostatic
//! equilibrium, and a Kepler orbit of two small bodies.

use sped::gravity::{Octree, Sources};
use sped::prelude::*;
use std::time::Instant;

/// A uniform sphere of about `n` equal particles (hexagonal close packing),
/// total mass 1, radius 1; smoothing length 1.3 spacings. Returns positions,
/// masses, smoothing lengths and the radius of the sphere of equal volume
/// (`N dx³ = 4π R³/3`), the radius a continuum sphere of this mass has.
pub fn unit_sphere(n: usize) -> (Vec<DVec3>, Vec<f64>, Vec<f64>, f64) {
    let dx = (4.0 / 3.0 * std::f64::consts::PI / n as f64).cbrt();
    let pos = scene::hcp_ball(DVec3::ZERO, 1.0, dx);
    let n = pos.len();
    let radius = (n as f64 * dx.powi(3) * 3.0 / (4.0 * std::f64::consts::PI)).cbrt();
    (pos, vec![1.0 / n as f64; n], vec![1.3 * dx; n], radius)
}

/// Tree accuracy for one configuration.
#[derive(Clone, Debug)]
pub struct AccuracyRow {
    /// Particles.
    pub particles: usize,
    /// Opening angle.
    pub theta: f64,
    /// Monopole or quadrupole.
    pub multipole: Multipole,
    /// Median of |a_tree − a_direct| / |a_direct| over the sample.
    pub median: f64,
    /// 99th percentile of the same.
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// Tree build and walk time per particle (s), best of three.
    pub seconds_per_particle: f64,
    /// |Σ m a| / Σ m |a| over all particles.
    pub net_force: f64,
}

/// Reference accelerations by direct summation for every `stride`-th particle.
pub fn direct_sample(pos: &[DVec3], mass: &[f64], h: &[f64], stride: usize) -> (Vec<usize>, Vec<DVec3>, f64) {
    let direct = DirectSum::new::<CubicSpline>().with_constant(1.0).expect("G = 1 is valid");
    let s = Sources { positions: pos, masses: mass, smoothing_lengths: h };
    let idx: Vec<usize> = (0..pos.len()).step_by(stride.max(1)).collect();
    let t = Instant::now();
    use rayon::prelude::*;
    let acc: Vec<DVec3> = idx.par_iter().map(|&i| direct.field_at(&s, i).0).collect();
    let per = t.elapsed().as_secs_f64() / idx.len() as f64;
    (idx, acc, per)
}

/// Measure the tree against `reference` (from [`direct_sample`]).
pub fn accuracy(
    pos: &[DVec3],
    mass: &[f64],
    h: &[f64],
    sample: &[usize],
    reference: &[DVec3],
    theta: f64,
    multipole: Multipole,
) -> AccuracyRow {
    let n = pos.len();
    let s = Sources { positions: pos, masses: mass, smoothing_lengths: h };
    let mut tree = BarnesHut::new::<CubicSpline>(theta)
        .expect("theta in range")
        .with_constant(1.0)
        .expect("G = 1 is valid")
        .with_multipole(multipole);
    let mut acc = vec![DVec3::ZERO; n];
    let mut pot = vec![0.0; n];
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        tree.field(s, &mut acc, &mut pot);
        best = best.min(t.elapsed().as_secs_f64());
    }
    let mut err: Vec<f64> = sample
        .iter()
        .zip(reference)
        .map(|(&i, r)| (acc[i] - *r).length() / r.length().max(f64::MIN_POSITIVE))
        .collect();
    err.sort_by(f64::total_cmp);
    let q = |f: f64| err[((err.len() as f64 * f) as usize).min(err.len() - 1)];
    let net = acc.iter().zip(mass).map(|(a, m)| *a * *m).sum::<DVec3>().length();
    let scale: f64 = acc.iter().zip(mass).map(|(a, m)| a.length() * m).sum();
    AccuracyRow {
        particles: n,
        theta,
        multipole,
        median: q(0.5),
        p99: q(0.99),
        max: *err.last().unwrap_or(&f64::NAN),
        seconds_per_particle: best / n as f64,
        net_force: net / scale,
    }
}

/// Binding energy of the unit sphere.
#[derive(Clone, Debug)]
pub struct BindingEnergy {
    /// Particles.
    pub particles: usize,
    /// Tree (θ = 0.5, quadrupole) potential energy.
    pub tree: f64,
    /// Direct-summation potential energy (kernel-softened).
    pub direct: Option<f64>,
    /// Direct-summation potential energy without softening.
    pub newtonian: Option<f64>,
    /// −3GM²/(5R) of the continuum sphere of equal volume.
    pub reference: f64,
}

/// Potential energy of the `n`-particle unit sphere by the tree and, when
/// `with_direct`, by direct summation with and without softening.
pub fn binding_energy(n: usize, with_direct: bool) -> BindingEnergy {
    let (pos, mass, h, radius) = unit_sphere(n);
    let s = Sources { positions: &pos, masses: &mass, smoothing_lengths: &h };
    let tree = BarnesHut::new::<CubicSpline>(0.5).expect("valid").with_constant(1.0).expect("valid");
    let direct = |hh: &[f64]| {
        let d = DirectSum::new::<CubicSpline>().with_constant(1.0).expect("valid");
        d.potential_energy(Sources { positions: &pos, masses: &mass, smoothing_lengths: hh })
    };
    // A vanishing smoothing length turns the softening off.
    let tiny = vec![1e-12; pos.len()];
    BindingEnergy {
        particles: pos.len(),
        tree: tree.potential_energy(s),
        direct: with_direct.then(|| direct(&h)),
        newtonian: with_direct.then(|| direct(&tiny)),
        reference: -0.6 / radius,
    }
}

/// A 50 km basalt sphere (Tillotson, Hooke, tree gravity) left alone.
#[derive(Copy, Clone, Debug)]
pub struct HydrostaticParams {
    /// Radius (m).
    pub radius: f64,
    /// Particle spacing (m).
    pub dx: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Gravity update policy.
    pub update: UpdatePolicy,
}

impl HydrostaticParams {
    /// The example: ≈1000 particles, 5 free-fall times (1/sqrt(Gρ) ≈ 2.4e3 s).
    pub fn example() -> Self {
        Self {
            radius: 50e3,
            dx: 8e3,
            duration: 1.2e4,
            update: UpdatePolicy::Displacement { fraction: 0.05, max_reuse: 20 },
        }
    }
    /// The CI test: ≈300 particles, one free-fall time.
    pub fn ci() -> Self {
        Self { dx: 12e3, duration: 2.4e3, ..Self::example() }
    }
}

/// What the sphere did.
#[derive(Clone, Debug)]
pub struct HydrostaticResult {
    /// Particles.
    pub particles: usize,
    /// Analytic central pressure (2/3)πGρ²R².
    pub reference_pressure: f64,
    /// Central pressure at the end (fit of P_c(1 − r²/R²) within 0.7 R).
    pub central_pressure: f64,
    /// Smallest and largest fitted central pressure over the run.
    pub central_pressure_range: (f64, f64),
    /// Largest r.m.s. speed over the run (m/s).
    pub max_rms_velocity: f64,
    /// Largest r.m.s. speed in the first and in the last fifth of the run.
    pub rms_first_last: (f64, f64),
    /// |ΔE| / |E_pot,0|.
    pub energy_error: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Full and reused gravity evaluations.
    pub gravity: sped::gravity::GravityStats,
}

/// Central pressure by least squares of `P = P_c (1 − r²/R²)` over the
/// particles within 0.7 R of the centre of mass.
fn fitted_central_pressure(p: &Particles<()>, radius: f64) -> f64 {
    let m: f64 = p.mass.iter().sum();
    let com = p.position.iter().zip(&p.mass).map(|(x, m)| *x * *m).sum::<DVec3>() / m;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..p.len() {
        let r = (p.position[i] - com).length() / radius;
        if r < 0.7 {
            let w = 1.0 - r * r;
            num += w * p.pressure[i];
            den += w * w;
        }
    }
    num / den
}

fn rms_velocity(p: &Particles<()>) -> f64 {
    let m: f64 = p.mass.iter().sum();
    let mom = p.velocity.iter().zip(&p.mass).map(|(v, m)| *v * *m).sum::<DVec3>() / m;
    (p.velocity.iter().zip(&p.mass).map(|(v, mm)| mm * (*v - mom).length_squared()).sum::<f64>() / m).sqrt()
}

/// Run the hydrostatic sphere.
pub fn hydrostatic(p: HydrostaticParams) -> Result<HydrostaticResult, SpedError> {
    let eos = Tillotson::new(TillotsonParameters::BASALT)?;
    let rho0 = eos.reference_density();
    let mut particles = Particles::new();
    let h = 1.3 * p.dx;
    Body::sphere(DVec3::ZERO, p.radius).spacing(p.dx).smoothing_length(h).add_hydrostatic(
        &mut particles,
        &eos,
        GRAVITATIONAL_CONSTANT,
        |_| {},
    )?;
    let n = particles.len();
    let materials = vec![Material::new("basalt", eos, HookeElastic::new(22.7e9)?)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        artificial_stress: None,
        ..Default::default()
    };
    let gravity = BarnesHut::new::<CubicSpline>(0.5)?.with_update(p.update)?;
    let mut sim = SimulationBuilder::new(D3, CubicSpline, materials, particles)
        .config(config)
        .gravity(gravity)
        .energy_guard(0.5)
        .build()?;
    let reference_pressure = scene::uniform_sphere_pressure(rho0, p.radius, 0.0, GRAVITATIONAL_CONSTANT);
    let e0 = sim.conserved();
    sim.observe(Schedule::Steps(100), Progress::new("hydrostatic_sphere", p.duration));
    let (mut pmin, mut pmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut vmax: f64 = 0.0;
    let (mut first, mut last): (f64, f64) = (0.0, 0.0);
    let radius = p.radius;
    let duration = p.duration;
    let summary = sim.run(Some(duration), None, |info, particles| {
        if info.step % 10 == 0 {
            let pc = fitted_central_pressure(particles, radius);
            pmin = pmin.min(pc);
            pmax = pmax.max(pc);
            let v = rms_velocity(particles);
            vmax = vmax.max(v);
            if info.time < 0.2 * duration {
                first = first.max(v);
            } else if info.time > 0.8 * duration {
                last = last.max(v);
            }
        }
        false
    })?;
    let e1 = sim.conserved();
    Ok(HydrostaticResult {
        particles: n,
        reference_pressure,
        central_pressure: fitted_central_pressure(sim.particles(), radius),
        central_pressure_range: (pmin, pmax),
        max_rms_velocity: vmax,
        rms_first_last: (first, last),
        energy_error: (e1.total_energy() - e0.total_energy()).abs() / e0.potential_energy.abs(),
        steps: summary.steps,
        wall_s: summary.wall_seconds,
        gravity: sim.gravity().stats(),
    })
}

/// Two equal self-gravitating bodies on a circular orbit (code units, G = 1).
#[derive(Copy, Clone, Debug)]
pub struct KeplerParams {
    /// Particle spacing in units of the body radius.
    pub dx: f64,
    /// Separation over body radius.
    pub separation: f64,
    /// Bulk sound speed over the body's escape speed.
    pub stiffness: f64,
    /// Gravity update policy.
    pub update: UpdatePolicy,
}

impl KeplerParams {
    /// About 65 particles per body, ten radii apart.
    pub fn example() -> Self {
        Self { dx: 0.4, separation: 10.0, stiffness: 6.0, update: UpdatePolicy::Always }
    }
}

/// Orbit result.
#[derive(Clone, Debug)]
pub struct KeplerResult {
    /// Particles (both bodies).
    pub particles: usize,
    /// Time for the separation vector to turn by 2π.
    pub period: f64,
    /// Kepler period from the initial two-body energy.
    pub reference: f64,
    /// |ΔE| / |E_orbit|.
    pub energy_error: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Run the orbit for 1.1 Kepler periods.
pub fn kepler(p: KeplerParams) -> Result<KeplerResult, SpedError> {
    let g: f64 = 1.0;
    let radius: f64 = 1.0;
    let rho0 = 3.0 / (4.0 * std::f64::consts::PI);
    let v_esc = (2.0 * g / radius).sqrt();
    let c = p.stiffness * v_esc;
    let eos = LinearElastic::new(rho0, rho0 * c * c)?;
    let a = p.separation;
    let v = 0.5 * (2.0 * g / a).sqrt();
    let mut particles = Particles::new();
    for (side, body) in [(-1.0, 0u32), (1.0, 1u32)] {
        let centre = DVec3::new(side * 0.5 * a, 0.0, 0.0);
        Body::sphere(centre, radius).spacing(p.dx).material(body).add_hydrostatic(&mut particles, &eos, g, |q| {
            q.velocity = DVec3::new(0.0, -side * v, 0.0);
        })?;
    }
    let n = particles.len();
    let body_of: Vec<u32> = particles.material.clone();
    let materials = vec![Material::new("body_a", eos, Fluid), Material::new("body_b", eos, Fluid)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        artificial_stress: None,
        ..Default::default()
    };
    let gravity = BarnesHut::new::<CubicSpline>(0.5)?.with_constant(g)?.with_update(p.update)?;
    let mut sim =
        SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).gravity(gravity).build()?;
    // Two-body reference from the actual masses, positions and velocities.
    let centres = |ps: &Particles<()>| {
        let mut c = [(DVec3::ZERO, DVec3::ZERO, 0.0); 2];
        for i in 0..ps.len() {
            let b = body_of[ps.id[i] as usize] as usize;
            c[b].0 += ps.position[i] * ps.mass[i];
            c[b].1 += ps.velocity[i] * ps.mass[i];
            c[b].2 += ps.mass[i];
        }
        c.map(|(x, v, m)| (x / m, v / m, m))
    };
    let [(x1, v1, m1), (x2, v2, m2)] = centres(sim.particles());
    let mu = g * (m1 + m2);
    let r0 = (x2 - x1).length();
    let semi_major = 1.0 / (2.0 / r0 - (v2 - v1).length_squared() / mu);
    let reference = 2.0 * std::f64::consts::PI * (semi_major.powi(3) / mu).sqrt();
    let e_orbit = -g * m1 * m2 / (2.0 * semi_major);
    let e0 = sim.conserved();
    sim.observe(Schedule::Steps(200), Progress::new("kepler", 1.1 * reference));
    let mut angle = 0.0;
    let mut prev_dir = (x2 - x1).normalize();
    let mut prev_time = 0.0;
    let mut period = f64::NAN;
    let summary = sim.run(Some(1.1 * reference), None, |info, ps| {
        let [(a1, ..), (a2, ..)] = centres(ps);
        let dir = (a2 - a1).normalize();
        // The bodies turn clockwise about z: count the turned angle positive.
        let turn = -prev_dir.cross(dir).z.atan2(prev_dir.dot(dir));
        if angle < 2.0 * std::f64::consts::PI && angle + turn >= 2.0 * std::f64::consts::PI {
            let f = (2.0 * std::f64::consts::PI - angle) / turn;
            period = prev_time + f * (info.time - prev_time);
        }
        angle += turn;
        prev_dir = dir;
        prev_time = info.time;
        false
    })?;
    let e1 = sim.conserved();
    Ok(KeplerResult {
        particles: n,
        period,
        reference,
        energy_error: (e1.total_energy() - e0.total_energy()).abs() / e_orbit.abs(),
        steps: summary.steps,
        wall_s: summary.wall_seconds,
    })
}

/// Tree build time per particle (s), best of three, for `n` particles of
/// the unit sphere.
pub fn build_time(pos: &[DVec3], mass: &[f64], h: &[f64]) -> f64 {
    let mut tree = Octree::new(8);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        tree.build(pos, mass, h);
        best = best.min(t.elapsed().as_secs_f64());
    }
    best / pos.len() as f64
}
