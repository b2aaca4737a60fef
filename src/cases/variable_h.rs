//! Scenes whose smoothing lengths differ from particle to particle, where a
//! neighbour search sized for the largest `h` would cost every particle the
//! largest particle's list:
//!
//! - a cubic lattice of ideal gas with one corner particle's `h` raised by
//!   a factor (the defect of issue 40: one large `h` made every list, and
//!   every step, as long as that particle's);
//! - the Sedov–Taylor point explosion (Sedov 1959; Taylor 1950) in an
//!   ideal gas, `γ = 5/3`, with summation density and `h` following it:
//!   the evacuated centre's particles grow `h` by an order of magnitude
//!   while the shell's shrink. Its shock radius is the self-similar
//!   `R(t) = ξ₀ (E t²/ρ₀)^{1/5}`, `ξ₀ = α^{−1/5} = 1.1517` with the energy
//!   integral `α = 0.4936` of the spherical blast for `γ = 5/3` (Kamm &
//!   Timmes 2007, *On efficient generation of numerically robust Sedov
//!   solutions*, LA-UR-07-2849).

use sped::prelude::*;
use std::time::Instant;

/// The lattice's gas: density 1, `u = 1`, `γ = 5/3`, at rest but for a
/// small velocity noise (so that the steps do some work), spacing 1,
/// `h = 1.2`; particle 0 (a corner) has `h · factor`.
pub fn spiked_lattice(
    side: usize,
    factor: f64,
) -> Result<Simulation<Models<D3, CubicSpline, IdealGas, Fluid>>, SpedError> {
    let dx = 1.0;
    let h = 1.2 * dx;
    let pts = scene::lattice::<D3>(DVec3::ZERO, DVec3::splat(side as f64 * dx), dx, |_| true);
    let mut particles = Particles::new();
    let mut s: u64 = 3;
    Body::points(&pts).spacing(dx).density(1.0).smoothing_length(h).add_with::<D3, _>(&mut particles, |p| {
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        p.velocity = DVec3::new(r(), r(), r()) * 1e-3;
        p.energy = 1.0;
    })?;
    particles.smoothing_length[0] *= factor;
    let materials = vec![Material::new("gas", IdealGas::new(5.0 / 3.0, 1.0)?, Fluid)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        ..Default::default()
    };
    SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build()
}

/// `ξ₀` of the Sedov–Taylor blast wave in 3D for `γ = 5/3`.
pub const SEDOV_XI0: f64 = 1.15167;

/// Parameters of the blast wave.
#[derive(Copy, Clone, Debug)]
pub struct SedovParams {
    /// Particles per side of the unit cube `[−½, ½]³`.
    pub side: usize,
    /// End time.
    pub end_time: f64,
    /// `h = η (m/ρ)^{1/3}`.
    pub eta: f64,
}

impl SedovParams {
    /// `side³` particles to `t = 0.05` (the shock at ≈ 0.35), `η = 1.2`.
    pub fn new(side: usize) -> Self {
        Self { side, end_time: 0.05, eta: 1.2 }
    }
}

/// What the blast wave measured.
#[derive(Clone, Debug)]
pub struct SedovResult {
    /// Particles.
    pub particles: usize,
    /// The radius of the density peak at the end (mass-weighted mean
    /// radius of the densest 1 % of the particles).
    pub shock_radius: f64,
    /// `ξ₀ (E t²/ρ₀)^{1/5}` at the end.
    pub sedov_radius: f64,
    /// Largest `h` over smallest at the end.
    pub h_spread: f64,
    /// Largest neighbour count over the median at the end.
    pub neighbour_spread: f64,
    /// Bytes per particle at the end.
    pub bytes_per_particle: f64,
    /// `|E − E₀|/E₀`.
    pub energy_error: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// The blast wave's scene: `E = 1` deposited as internal energy in the
/// particles within `4 dx` of the centre, weighted by the kernel at
/// `h = 2 dx`, in a cold (`u = 10⁻⁶`) gas of density 1; the Verlet skin
/// `skin` (in `h`).
pub fn blast(p: SedovParams, skin: f64) -> Result<Simulation<Models<D3, CubicSpline, IdealGas, Fluid>>, SpedError> {
    let dx = 1.0 / p.side as f64;
    let lo = DVec3::splat(-0.5);
    let pts = scene::lattice::<D3>(lo, -lo, dx, |_| true);
    let mut particles = Particles::new();
    let h = p.eta * dx;
    Body::points(&pts).spacing(dx).density(1.0).smoothing_length(h).add_with::<D3, _>(&mut particles, |q| {
        q.energy = 1e-6;
    })?;
    let n = particles.len();
    let weights: Vec<f64> = (0..n).map(|i| CubicSpline::w::<D3>(particles.position[i].length(), 2.0 * dx)).collect();
    let total: f64 = (0..n).map(|i| weights[i] * particles.mass[i]).sum();
    for i in 0..n {
        particles.energy[i] += weights[i] / total;
    }
    let materials = vec![Material::new("gas", IdealGas::new(5.0 / 3.0, 1.0)?, Fluid)];
    let config = SphConfig {
        viscosity: Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
        density: DensityMode::Summation,
        smoothing: SmoothingMode::FollowDensity { eta: p.eta },
        neighbour_skin: skin,
        ..Default::default()
    };
    SimulationBuilder::new(D3, CubicSpline, materials, particles).config(config).build()
}

/// Run the blast wave ([`blast`], the default skin) to `p.end_time`.
pub fn sedov(p: SedovParams) -> Result<SedovResult, SpedError> {
    let start = Instant::now();
    let mut sim = blast(p, SphConfig::default().neighbour_skin)?;
    let n = sim.particles().len();
    let e0 = sim.conserved().total_energy();
    sim.run_until(p.end_time)?;
    let wall_s = start.elapsed().as_secs_f64();
    let energy_error = (sim.conserved().total_energy() - e0).abs() / e0;
    let q = sim.particles();
    let mut by_density: Vec<usize> = (0..n).collect();
    by_density.sort_by(|&a, &b| q.density[b].total_cmp(&q.density[a]));
    let top = &by_density[..(n / 100).max(1)];
    let mass: f64 = top.iter().map(|&i| q.mass[i]).sum();
    let shock_radius = top.iter().map(|&i| q.mass[i] * q.position[i].length()).sum::<f64>() / mass;
    let t = sim.time();
    let sedov_radius = SEDOV_XI0 * (t * t).powf(0.2);
    let hmax = q.smoothing_length.iter().cloned().fold(0.0, f64::max);
    let hmin = q.smoothing_length.iter().cloned().fold(f64::INFINITY, f64::min);
    let lists = sim.neighbour_search().lists();
    let mut counts: Vec<usize> = (0..n).map(|i| lists.of(i).len()).collect();
    counts.sort_unstable();
    Ok(SedovResult {
        particles: n,
        shock_radius,
        sedov_radius,
        h_spread: hmax / hmin,
        neighbour_spread: counts[n - 1] as f64 / counts[n / 2].max(1) as f64,
        bytes_per_particle: sim.bytes_per_particle(),
        energy_error,
        steps: sim.step_count(),
        wall_s,
    })
}
