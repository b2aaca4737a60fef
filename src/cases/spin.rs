//! A spinning elastic sphere: a rigid rotation must stay one. Linear EOS
//! and Hooke, `R = 1`, `ρ0 = 1`, bulk sound speed 1, `ω = 2π/100`, from
//! zero stress; the body's own angular momentum `|L| = (2/5) M R² ω` is the
//! scale of the error. With the plain kernel gradient the near-surface
//! velocity gradient of the rotation has a shear part, whose stress brakes
//! the body; with the corrected gradient only the centrifugal
//! strain (`ω² R²/c² = 4e-3`) remains.

use sped::prelude::*;
use sped::rheology::DamageState;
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
    /// Largest `|E(t) − E(0)|/E(0)` (total energy over the initial kinetic;
    /// over `|E(0)|` for the self-gravitating sphere).
    pub energy_error: f64,
    /// At the end, `|∫ Σ m x × g dt|/|L(0)|`: the gravity solver's torque.
    pub gravity_share: f64,
    /// At the end, `|L − L(0) − ∫ Σ m x × g dt|/|L(0)|`: everything else.
    pub rest: f64,
    /// Turns completed.
    pub turns: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// The sphere's particles (hcp, spacing `p.dx`, spinning at `ω = 2π/100`),
/// its material and SPH options: `(ω, points, particles, materials,
/// config)`.
#[allow(clippy::type_complexity)]
fn sphere(
    p: &SpinParams,
) -> Result<(f64, Vec<DVec3>, Particles<()>, Vec<Material<LinearElastic, HookeElastic>>, SphConfig), SpedError> {
    let omega = 2.0 * std::f64::consts::PI / 100.0;
    let pts = scene::hcp_ball(DVec3::ZERO, 1.0, p.dx);
    let mut particles = Particles::new();
    Body::points(&pts).spacing(p.dx).density(1.0).add_with::<D3, _>(&mut particles, |q| {
        q.velocity = DVec3::new(-omega * q.position.y, omega * q.position.x, 0.0);
    })?;
    let materials =
        vec![Material::new("elastic", LinearElastic::from_sound_speed(1.0, 1.0)?, HookeElastic::new(p.shear)?)];
    let config = SphConfig { kernel_correction: p.kernel_correction, ..Default::default() };
    Ok((omega, pts, particles, materials, config))
}

/// Run the spinning sphere.
pub fn run(p: SpinParams) -> Result<SpinResult, SpedError> {
    let (omega, pts, particles, materials, config) = sphere(&p)?;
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
        gravity_share: 0.0,
        rest: l_err,
        turns: t * omega / (2.0 * std::f64::consts::PI),
        steps: p.steps,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The spinning sphere run to `end` with the default time-step control at
/// Courant factor `courant`: `|L − L0|/|L0|` and `|E − E0|/E0` at their
/// largest over the run (sampled every step), with `E0` the initial
/// (kinetic) energy. A zero-shear sphere sheds its surface particles as
/// it spins: the sparse clusters of debris that remain are the test.
pub fn run_until(p: SpinParams, end: f64, courant: f64) -> Result<SpinResult, SpedError> {
    let (omega, pts, particles, materials, config) = sphere(&p)?;
    let mut control = TimeStepControl::default();
    control.courant = courant;
    let start = Instant::now();
    let mut sim =
        SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).time_step(control).build()?;
    let c0 = sim.conserved();
    let (l0, e0) = (c0.angular_momentum, c0.total_energy());
    let (mut l_err, mut e_err) = (0.0f64, 0.0f64);
    while sim.time() < end {
        sim.step()?;
        let c = sim.conserved();
        l_err = l_err.max((c.angular_momentum - l0).length() / l0.length());
        e_err = e_err.max((c.total_energy() - e0).abs() / e0);
    }
    Ok(SpinResult {
        particles: pts.len(),
        angular_momentum_error: l_err,
        energy_error: e_err,
        gravity_share: 0.0,
        rest: l_err,
        turns: sim.time() * omega / (2.0 * std::f64::consts::PI),
        steps: sim.step_count(),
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

/// A spinning, fully damaged basalt sphere held together by its own
/// gravity: the collision's rock (Tillotson, Hooke, Collins with the
/// friction μ_d = tan 40° of damaged rock, Benz–Asphaug with `D = 1`
/// everywhere) in hydrostatic equilibrium, radius 25 km, spinning at
/// `ω = f ω_c` with `ω_c = sqrt(4π G ρ/3)` the rate at which the equator's
/// centrifugal acceleration equals gravity. The remnant's situation after a
/// collision: the stress is frictional flow under self-gravity, and the
/// body's own `|L|` is the scale of the error.
#[derive(Copy, Clone, Debug)]
pub struct DamagedSpinParams {
    /// Particle spacing (m).
    pub dx: f64,
    /// Spin over `ω_c`.
    pub spin: f64,
    /// Rotations to run.
    pub rotations: f64,
    /// Direct summation (exact pairwise gravity) or the collision's tree.
    pub direct_gravity: bool,
    /// The tree's opening angle.
    pub opening_angle: f64,
    /// The tree's update policy.
    pub update: UpdatePolicy,
}

impl DamagedSpinParams {
    /// 7 km spacing (≈ 200 particles), `ω = 0.5 ω_c`, direct gravity.
    pub fn new(rotations: f64) -> Self {
        Self {
            dx: 7000.0,
            spin: 0.5,
            rotations,
            direct_gravity: true,
            opening_angle: 0.4,
            update: UpdatePolicy::Displacement { fraction: 0.05, max_reuse: 20 },
        }
    }
}

/// Run `sim` to `end`: the largest `|ΔL|/|L0|` and `|ΔE|/|E0|` (sampled
/// every 100 steps and at the end), steps, time, and at the end the gravity
/// solver's integrated torque and the rest of `ΔL`, over `|L0|`.
fn follow_spin<E, R, G>(
    mut sim: Simulation<Models<D3, CubicSpline, E, R, G>>,
    end: f64,
) -> Result<(f64, f64, u64, f64, f64, f64), SpedError>
where
    E: EquationOfState,
    R: Rheology,
    G: Gravity,
{
    let c0 = sim.conserved();
    let l0 = c0.angular_momentum.length();
    let track = |c: Conserved| {
        (
            (c.angular_momentum - c0.angular_momentum).length() / l0,
            (c.total_energy() - c0.total_energy()).abs() / c0.total_energy().abs(),
        )
    };
    let (mut l, mut e) = (0.0f64, 0.0f64);
    while sim.time() < end {
        sim.step()?;
        if sim.step_count().is_multiple_of(100) {
            let (a, b) = track(sim.conserved());
            (l, e) = (l.max(a), e.max(b));
        }
    }
    let c = sim.conserved();
    let (a, b) = track(c);
    let imp = sim.gravity_angular_impulse();
    let rest = (c.angular_momentum - c0.angular_momentum - imp).length() / l0;
    Ok((l.max(a), e.max(b), sim.step_count(), sim.time(), imp.length() / l0, rest))
}

/// Run the damaged spinning sphere: `|ΔL|/|L0|` and the energy drift
/// `|ΔE|/|E0|` (largest over the run), turns, steps, wall time.
pub fn run_damaged(p: DamagedSpinParams) -> Result<SpinResult, SpedError> {
    use sped::collision::RockPreset;
    let (eos, rock) = RockPreset::Basalt.models()?;
    let radius = 25e3;
    let g = GRAVITATIONAL_CONSTANT;
    let rho = eos.reference_density();
    let omega = p.spin * (4.0 / 3.0 * std::f64::consts::PI * g * rho).sqrt();
    let mut particles: Particles<DamageState> = Particles::new();
    Body::sphere(DVec3::ZERO, radius).spacing(p.dx).add_hydrostatic(&mut particles, &eos, g, |q| {
        q.velocity = DVec3::new(-omega * q.position.y, omega * q.position.x, 0.0);
        // Fully damaged with its one flaw active: a bare `damage_cbrt = 1`
        // without flaws is capped back to intact rock at the first kick.
        q.rheology_state = DamageState::fully_damaged();
    })?;
    let n = particles.len();
    let materials = vec![Material::new("damaged basalt", eos, rock)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        artificial_stress: None,
        ..Default::default()
    };
    let end = p.rotations * 2.0 * std::f64::consts::PI / omega;
    let start = Instant::now();
    let builder = SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config);
    let (l_err, e_err, steps, t, gravity_share, rest) = if p.direct_gravity {
        follow_spin(builder.gravity(DirectSum::new::<CubicSpline>()).build()?, end)?
    } else {
        let gravity = BarnesHut::new::<CubicSpline>(p.opening_angle)?.with_update(p.update)?;
        follow_spin(builder.gravity(gravity).build()?, end)?
    };
    Ok(SpinResult {
        particles: n,
        angular_momentum_error: l_err,
        energy_error: e_err,
        gravity_share,
        rest,
        turns: t * omega / (2.0 * std::f64::consts::PI),
        steps,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// A sparse cluster: `n` particles scattered at random (uniformly, seed
/// `seed`) in a ball (3D) or disk (2D) whose mean spacing is `s = 1`, `h =
/// 1.3 s`, linear elastic (`ρ0 = 1`, `c = 1`) with shear modulus `shear`
/// (over `ρ0 c²`), spinning at `ω = 0.02 c/s` about z with a random velocity
/// of 0.01 c on top, run to `end` with the default time-step control at
/// Courant factor `courant`: the largest `|E − E0|/E0` (sampled every
/// step; `E0` the initial kinetic energy). Random neighbourhoods of a few
/// particles are where the corrected gradient's conditioning matters
/// (debris after a collision).
pub fn sparse_cluster<D: Dimension>(n: usize, shear: f64, seed: u64, end: f64, courant: f64) -> Result<f64, SpedError> {
    let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
    let mut rnd = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let d = D::DIM as i32;
    // A ball or disk of n unit volumes.
    let unit = if d == 3 { 4.0 / 3.0 * std::f64::consts::PI } else { std::f64::consts::PI };
    let radius = (n as f64 / unit).powf(1.0 / d as f64);
    let mut points = Vec::new();
    while points.len() < n {
        let x = DVec3::new(rnd(), rnd(), if d == 3 { rnd() } else { 0.0 }) * (2.0 * radius);
        // At least 0.3 s from the others (no coincident pairs).
        if x.length() <= radius && points.iter().all(|y: &DVec3| (*y - x).length() > 0.3) {
            points.push(x);
        }
    }
    let omega = 0.02;
    let mut particles = Particles::new();
    Body::points(&points).spacing(1.0).density(1.0).add_with::<D, _>(&mut particles, |q| {
        q.velocity = DVec3::new(-omega * q.position.y, omega * q.position.x, 0.0);
    })?;
    for v in particles.velocity.iter_mut() {
        *v += DVec3::new(rnd(), rnd(), if d == 3 { rnd() } else { 0.0 }) * 0.02;
    }
    let materials =
        vec![Material::new("elastic", LinearElastic::from_sound_speed(1.0, 1.0)?, HookeElastic::new(shear)?)];
    let mut control = TimeStepControl::default();
    control.courant = courant;
    let mut sim = SimulationBuilder::new(D::default(), CubicSpline, materials, particles).time_step(control).build()?;
    let e0 = sim.conserved().total_energy();
    let mut err = 0.0f64;
    while sim.time() < end {
        sim.step()?;
        err = err.max((sim.conserved().total_energy() - e0).abs() / e0);
    }
    Ok(err)
}
