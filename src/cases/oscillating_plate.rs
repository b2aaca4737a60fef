//! The oscillating plate of Gray, Monaghan & Swift (2001): a 2D plane-strain
//! cantilever, clamped over L/4, set swinging in its first bending mode.
//! Thin-plate theory gives ω² = E H² k⁴ / (12 ρ (1 − ν²)), T = 0.2541 s.
//!
//! Two formulations: the updated-Lagrangian solver ([`Simulation`], the
//! one collisions use) and the total-Lagrangian solver for elastic
//! structures ([`sped::total_lagrangian`]), which is the one that
//! meets thin-plate theory at this resolution.

use sped::prelude::*;
use sped::total_lagrangian::{SolidConfig, SolidParticle, TotalLagrangianSolid};

/// Which solver runs the plate.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Formulation {
    /// [`Simulation`]: current-configuration gradients, Hooke in rate
    /// form, artificial viscosity and stress.
    UpdatedLagrangian,
    /// [`TotalLagrangianSolid`]: reference-configuration quadratic fit,
    /// Saint Venant–Kirchhoff, hourglass control.
    TotalLagrangian,
}

impl Formulation {
    /// Short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::UpdatedLagrangian => "updated_lagrangian",
            Self::TotalLagrangian => "total_lagrangian",
        }
    }
}

/// Parameters.
#[derive(Copy, Clone, Debug)]
pub struct PlateParams {
    /// Solver.
    pub formulation: Formulation,
    /// Particle rows across the thickness (dx = H / rows).
    pub rows: usize,
    /// Tip velocity amplitude over the bulk sound speed.
    pub vf: f64,
    /// `h / dx`.
    pub h_over_dx: f64,
    /// Kernel-gradient correction.
    pub kernel_correction: KernelCorrection,
    /// Artificial stress on.
    pub artificial_stress: bool,
    /// Its strength ε (Gray et al. 2001: 0.3).
    pub artificial_stress_epsilon: f64,
    /// Hourglass stiffness α of the total-Lagrangian solver.
    pub hourglass: f64,
}

impl PlateParams {
    /// Gray et al.'s resolution, dx = H/10, updated-Lagrangian.
    pub fn example() -> Self {
        Self {
            formulation: Formulation::UpdatedLagrangian,
            rows: 10,
            vf: 0.01,
            h_over_dx: 1.3,
            kernel_correction: KernelCorrection::VelocityGradient,
            artificial_stress: true,
            artificial_stress_epsilon: 0.3,
            hourglass: 1.0,
        }
    }
    /// The same resolution in the total-Lagrangian solver.
    pub fn total_lagrangian() -> Self {
        Self { formulation: Formulation::TotalLagrangian, ..Self::example() }
    }
    /// The CI test: dx = H/5.
    pub fn ci() -> Self {
        Self { rows: 5, ..Self::example() }
    }
}

/// Free length (m).
pub const LENGTH: f64 = 0.2;
/// Thickness (m).
pub const THICKNESS: f64 = 0.02;
/// Density (kg/m³).
pub const DENSITY: f64 = 1000.0;
/// Young's modulus (Pa).
pub const YOUNG: f64 = 2e6;
/// Poisson's ratio.
pub const POISSON: f64 = 0.3975;
/// First root of cos(kL) cosh(kL) = −1.
pub const KL: f64 = 1.875_104_068_711_961;

/// Thin-plate period `2π / ω`.
pub fn thin_plate_period() -> f64 {
    let k = KL / LENGTH;
    let omega2 = YOUNG * THICKNESS * THICKNESS * k.powi(4) / (12.0 * DENSITY * (1.0 - POISSON * POISSON));
    2.0 * std::f64::consts::PI / omega2.sqrt()
}

/// The first bending mode's shape, normalised as in Gray et al. (2001).
fn mode(x: f64) -> f64 {
    let k = KL / LENGTH;
    let (s, c, sh, ch) = (KL.sin(), KL.cos(), KL.sinh(), KL.cosh());
    let (m, n, q) = (s + sh, c + ch, 2.0 * (c * sh - s * ch));
    (m * ((k * x).cos() - (k * x).cosh()) - n * ((k * x).sin() - (k * x).sinh())) / q
}

/// Thin-plate tip deflection at time `t` for tip-velocity amplitude `vf`
/// (over the bulk sound speed): `(v_tip/ω) sin ωt`.
pub fn thin_plate_tip(t: f64, vf: f64) -> f64 {
    let c0 = (YOUNG / (3.0 * (1.0 - 2.0 * POISSON)) / DENSITY).sqrt();
    let omega = 2.0 * std::f64::consts::PI / thin_plate_period();
    vf * c0 * mode(LENGTH) / omega * (omega * t).sin()
}

/// Result.
#[derive(Clone, Debug)]
pub struct PlateResult {
    /// Measured period.
    pub period: f64,
    /// Thin-plate period.
    pub reference: f64,
    /// Largest tip displacement.
    pub amplitude: f64,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
    /// |ΔE| over the initial kinetic energy.
    pub energy_error: f64,
    /// Tip deflection `(t, y)`, about 400 samples over the run.
    pub tip_history: Vec<(f64, f64)>,
}

/// Run one plate to 1.3 thin-plate periods and time the tip's zero
/// crossings (down at ≈ T/2, up at ≈ T, interpolated linearly).
pub fn run(p: PlateParams) -> Result<PlateResult, SpedError> {
    match p.formulation {
        Formulation::UpdatedLagrangian => run_with::<CubicSpline, Leapfrog>(p),
        Formulation::TotalLagrangian => run_total_lagrangian::<CubicSpline>(p),
    }
}

/// The mode shape's initial velocity field and the plate's lattice: `n`
/// rows of spacing H/n centred on y = 0 (the plate is exactly H thick),
/// clamped over ≈ L/4 (x < 0).
struct Setup {
    dx: f64,
    points: Vec<DVec3>,
    bulk: f64,
    shear: f64,
    velocity: Vec<f64>,
}

fn setup(p: &PlateParams) -> Setup {
    let dx = THICKNESS / p.rows as f64;
    let bulk = YOUNG / (3.0 * (1.0 - 2.0 * POISSON));
    let shear = YOUNG / (2.0 * (1.0 + POISSON));
    let c0 = (bulk / DENSITY).sqrt();
    // Whole columns inside the clamp, so that the clamp line x = 0 falls
    // between two columns at every resolution and the free part spans
    // exactly [0, L] (with L/4 / dx a half-integer, as at H/5 and H/7, a
    // column would sit on x = 0 and lengthen the free part by dx).
    let clamp_columns = (0.25 * LENGTH / dx).round();
    let lo = DVec3::new(-clamp_columns * dx, -0.5 * THICKNESS, 0.0);
    let hi = DVec3::new(LENGTH, 0.5 * THICKNESS, 0.0);
    let points = scene::lattice::<D2>(lo, hi, dx, |_| true);
    let velocity = points.iter().map(|x| if x.x < 0.0 { 0.0 } else { p.vf * c0 * mode(x.x) }).collect();
    Setup { dx, points, bulk, shear, velocity }
}

/// Times the tip's zero crossings (down at ≈ T/2, up at ≈ T, interpolated
/// linearly) and its largest excursion.
struct TipClock {
    prev: Option<(f64, f64)>,
    crossings: Vec<f64>,
    amplitude: f64,
    history: Vec<(f64, f64)>,
    sample_every: f64,
}

impl TipClock {
    /// A clock for a run to time `end`.
    fn new(end: f64) -> Self {
        // The history starts at rest position; the crossing detector starts
        // at the first step (y = 0 at t = 0 is not a crossing).
        Self { prev: None, crossings: Vec::new(), amplitude: 0.0, history: vec![(0.0, 0.0)], sample_every: end / 400.0 }
    }
    fn record(&mut self, time: f64, y: f64) {
        self.amplitude = self.amplitude.max(y.abs());
        if self.history.last().is_none_or(|&(t, _)| time - t >= self.sample_every) {
            self.history.push((time, y));
        }
        if let Some((t0, y_prev)) = self.prev
            && (y_prev > 0.0) != (y > 0.0)
        {
            self.crossings.push(t0 + (time - t0) * y_prev / (y_prev - y));
        }
        self.prev = Some((time, y));
    }
    /// Crossings at ≈ T/2 and ≈ T: the average of the two estimates 2·t₁ and t₂.
    fn period(&self) -> f64 {
        match self.crossings.as_slice() {
            [a, b, ..] => 0.5 * (2.0 * a + b),
            [a] => 2.0 * a,
            [] => f64::NAN,
        }
    }
}

/// The plate in the total-Lagrangian solver (kernel `K`, h = `h_over_dx`
/// dx, leapfrog at half its stability limit; no artificial viscosity or
/// stress: the solver needs neither).
pub fn run_total_lagrangian<K: sped::kernels::Kernel>(p: PlateParams) -> Result<PlateResult, SpedError> {
    let st = setup(&p);
    let particles: Vec<SolidParticle> = st
        .points
        .iter()
        .zip(&st.velocity)
        .map(|(&x, &v)| SolidParticle {
            position: x,
            velocity: DVec3::new(0.0, v, 0.0),
            volume: st.dx * st.dx,
            fixed: x.x < 0.0,
        })
        .collect();
    let tip: Vec<usize> = (0..particles.len()).filter(|&i| particles[i].position.x > LENGTH - st.dx).collect();
    let material = StVenantKirchhoff::new(DENSITY, YOUNG, POISSON)?;
    let config = SolidConfig { smoothing_length: p.h_over_dx * st.dx, hourglass: p.hourglass, courant: 0.5 };
    let start = std::time::Instant::now();
    // The energy holds to 1e-6 here: 1 % means the run went unstable.
    let mut solid = TotalLagrangianSolid::<D2, K>::new(material, config, &particles)?.stop_on_energy_change(0.01)?;
    let tip_y =
        |s: &TotalLagrangianSolid<D2, K>| tip.iter().map(|&i| s.positions()[i].y).sum::<f64>() / tip.len() as f64;
    let y0 = tip_y(&solid);
    let e0 = solid.energy();
    let reference = thin_plate_period();
    let end = 1.3 * reference;
    let progress = Progress::new("oscillating_plate (total Lagrangian)", end);
    let mut clock = TipClock::new(end);
    while solid.time() < end {
        solid.step()?;
        clock.record(solid.time(), tip_y(&solid) - y0);
        if solid.steps() % 200 == 0 {
            progress.update(solid.time(), solid.steps(), solid.time_step(), "CFL");
        }
    }
    progress.clear();
    let e1 = solid.energy();
    Ok(PlateResult {
        period: clock.period(),
        reference,
        amplitude: clock.amplitude,
        particles: particles.len(),
        steps: solid.steps(),
        wall_s: start.elapsed().as_secs_f64(),
        energy_error: (e1.total() - e0.total()).abs() / e0.kinetic,
        tip_history: clock.history,
    })
}

/// The same with kernel `K` and integrator `I` (for work–precision runs).
pub fn run_with<K: sped::kernels::Kernel, I: Integrator + Default>(p: PlateParams) -> Result<PlateResult, SpedError> {
    let Setup { dx, points, bulk, shear, velocity } = setup(&p);
    let h = p.h_over_dx * dx;
    let mut particles = Particles::new();
    for (&x, &v) in points.iter().zip(&velocity) {
        let mut init = ParticleInit::new(x, DENSITY * dx * dx, DENSITY, h, 0);
        if x.x < 0.0 {
            init.kind = ParticleKind::Boundary;
        } else {
            init.velocity = DVec3::new(0.0, v, 0.0);
        }
        particles.push(init);
    }
    let is_tip: Vec<bool> = points.iter().map(|x| x.x > LENGTH - dx).collect();
    let n_particles = particles.len();
    let eos = LinearElastic::new(DENSITY, bulk)?;
    let materials = vec![Material::new("plate", eos, HookeElastic::new(shear)?)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 0.5, beta: 1.0, epsilon: 0.01 }),
        artificial_stress: p.artificial_stress.then(|| ArtificialStress {
            epsilon: p.artificial_stress_epsilon,
            ..ArtificialStress::gray(1.0 / p.h_over_dx)
        }),
        kernel_correction: p.kernel_correction,
        ..Default::default()
    };
    let mut sim = SimulationBuilder::new(D2, K::default(), materials, particles)
        .config(config)
        .integrator(I::default())
        .build()?;
    let reference = thin_plate_period();
    let e0 = sim.conserved();
    let tip_y = |p: &Particles<()>| {
        let (mut s, mut c) = (0.0, 0);
        for i in 0..p.len() {
            if is_tip[p.id[i] as usize] {
                s += p.position[i].y;
                c += 1;
            }
        }
        s / c as f64
    };
    let y0 = tip_y(sim.particles());
    sim.observe(Schedule::Steps(200), Progress::new("oscillating_plate", 1.3 * reference));
    let mut clock = TipClock::new(1.3 * reference);
    let summary = sim.run(Some(1.3 * reference), None, |info, particles| {
        clock.record(info.time, tip_y(particles) - y0);
        false
    })?;
    let e1 = sim.conserved();
    Ok(PlateResult {
        period: clock.period(),
        reference,
        amplitude: clock.amplitude,
        particles: n_particles,
        steps: summary.steps,
        wall_s: summary.wall_seconds,
        energy_error: (e1.total_energy() - e0.total_energy()).abs() / e0.kinetic_energy,
        tip_history: clock.history,
    })
}
