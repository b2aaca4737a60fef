//! A longitudinal pulse in a basalt bar: uniaxial strain (periodic sides)
//! travels at `c_L = sqrt((K + 4μ/3)/ρ)`, a free thin bar at
//! `c_bar = sqrt(E/ρ)`.
//!
//! The measured speed converges to `c_L` as the pulse is resolved by more
//! spacings (1.4 % low at a Gaussian half-width of 10 spacings, 0.8 % at 16,
//! with h = 1.3 dx and the normalised velocity gradient). The free bar,
//! 6 particles across, comes out ~9 % below `c_bar`: every particle lies
//! within the kernel support (2.6 dx) of a free side, where the symmetric SPH
//! stress divergence misses the outside neighbours and under-estimates the
//! force; the error shrinks as the cross-section gets more particles.

use super::linear_fit;
use sped::prelude::*;

/// Side conditions of the bar.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Sides {
    /// Periodic in y and z: the sides cannot expand (uniaxial strain).
    Periodic,
    /// Free sides: a thin bar in uniaxial stress.
    Free,
}

/// Parameters of the case.
#[derive(Copy, Clone, Debug)]
pub struct WaveParams {
    /// Particles along the bar.
    pub length_cells: usize,
    /// Particles across (each lateral axis).
    pub width_cells: usize,
    /// Lattice spacing (m).
    pub dx: f64,
    /// `h / dx`.
    pub h_over_dx: f64,
    /// Gaussian half-width of the pulse in spacings.
    pub pulse_width_cells: f64,
    /// Side condition.
    pub sides: Sides,
    /// Kernel-gradient correction.
    pub kernel_correction: KernelCorrection,
}

impl WaveParams {
    /// The example's default.
    pub fn example(sides: Sides) -> Self {
        Self {
            length_cells: 400,
            width_cells: 6,
            dx: 10.0,
            h_over_dx: 1.3,
            pulse_width_cells: 16.0,
            sides,
            kernel_correction: KernelCorrection::VelocityGradient,
        }
    }
    /// The CI test's size.
    pub fn ci(sides: Sides) -> Self {
        Self {
            length_cells: 200,
            width_cells: 6,
            dx: 10.0,
            h_over_dx: 1.3,
            pulse_width_cells: 8.0,
            sides,
            kernel_correction: KernelCorrection::VelocityGradient,
        }
    }
}

/// Basalt moduli of the reference sheet.
pub const DENSITY: f64 = 2700.0;
/// Bulk modulus K (Pa).
pub const BULK: f64 = 26.7e9;
/// Shear modulus μ (Pa).
pub const SHEAR: f64 = 22.7e9;

/// `c_L = sqrt((K + 4μ/3)/ρ)`.
pub fn longitudinal_speed() -> f64 {
    ((BULK + 4.0 * SHEAR / 3.0) / DENSITY).sqrt()
}

/// `c_bar = sqrt(E/ρ)`, `E = 9Kμ/(3K + μ)`.
pub fn bar_speed() -> f64 {
    (9.0 * BULK * SHEAR / (3.0 * BULK + SHEAR) / DENSITY).sqrt()
}

/// Result of one run.
#[derive(Clone, Debug)]
pub struct WaveResult {
    /// Measured front (peak) speed.
    pub speed: f64,
    /// Theoretical speed for the side condition.
    pub reference: f64,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Position of the peak of the x-velocity profile: layer means, then a
/// parabola through the largest layer and its two neighbours.
fn peak_position(p: &Particles<()>, dx: f64, layers: usize, buf: &mut [(f64, usize)]) -> f64 {
    for b in buf.iter_mut() {
        *b = (0.0, 0);
    }
    for i in 0..p.len() {
        let k = (p.position[i].x / dx).floor();
        if k >= 0.0 && (k as usize) < layers {
            let b = &mut buf[k as usize];
            b.0 += p.velocity[i].x;
            b.1 += 1;
        }
    }
    let mean = |k: usize| {
        if buf[k].1 > 0 { buf[k].0 / buf[k].1 as f64 } else { 0.0 }
    };
    let mut best = 1;
    for k in 1..layers - 1 {
        if mean(k) > mean(best) {
            best = k;
        }
    }
    let (a, b, c) = (mean(best - 1), mean(best), mean(best + 1));
    let denom = a - 2.0 * b + c;
    let shift = if denom != 0.0 { 0.5 * (a - c) / denom } else { 0.0 };
    (best as f64 + 0.5 + shift) * dx
}

/// Run the case: a right-moving Gaussian pulse with the stress and density
/// of a simple wave, tracked from 20 % to 70 % of the bar.
pub fn run(params: WaveParams) -> Result<WaveResult, SpedError> {
    run_with::<CubicSpline, Leapfrog>(params)
}

/// The same with kernel `K` and integrator `I` (for work–precision runs).
pub fn run_with<K: sped::kernels::Kernel, I: Integrator + Default>(
    params: WaveParams,
) -> Result<WaveResult, SpedError> {
    let WaveParams { length_cells, width_cells, dx, h_over_dx, pulse_width_cells, sides, kernel_correction } = params;
    let h = h_over_dx * dx;
    let (length, width) = (length_cells as f64 * dx, width_cells as f64 * dx);
    let (speed, reference) = match sides {
        Sides::Periodic => (longitudinal_speed(), longitudinal_speed()),
        Sides::Free => (bar_speed(), bar_speed()),
    };
    let young = 9.0 * BULK * SHEAR / (3.0 * BULK + SHEAR);
    let poisson = (3.0 * BULK - 2.0 * SHEAR) / (2.0 * (3.0 * BULK + SHEAR));
    let amplitude = 1.0; // m/s: strain 2e-4, linear.
    let x0 = 0.2 * length;
    let sigma = pulse_width_cells * dx;
    let points = scene::lattice::<D3>(DVec3::ZERO, DVec3::new(length, width, width), dx, |_| true);
    let mut particles = Particles::new();
    Body::points(&points).spacing(dx).density(DENSITY).smoothing_length(h).add_with::<D3, _>(&mut particles, |p| {
        let g = (-((p.position.x - x0) / sigma).powi(2)).exp();
        let v = amplitude * g;
        // Simple right-moving wave: ε_xx = −v/c.
        let eps = -v / speed;
        p.velocity = DVec3::new(v, 0.0, 0.0);
        match sides {
            Sides::Periodic => {
                // Uniaxial strain: volumetric strain ε, S = 2μ dev(ε).
                p.density = DENSITY / (1.0 + eps);
                p.deviatoric_stress = SymTensor::new(
                    4.0 / 3.0 * SHEAR * eps,
                    -2.0 / 3.0 * SHEAR * eps,
                    -2.0 / 3.0 * SHEAR * eps,
                    0.0,
                    0.0,
                    0.0,
                );
            }
            Sides::Free => {
                // Uniaxial stress σ_xx = E ε: volumetric strain ε(1 − 2ν).
                p.density = DENSITY / (1.0 + eps * (1.0 - 2.0 * poisson));
                let s = young * eps;
                p.deviatoric_stress = SymTensor::new(2.0 / 3.0 * s, -s / 3.0, -s / 3.0, 0.0, 0.0, 0.0);
            }
        }
        p.mass = DENSITY * dx * dx * dx;
    })?;
    let n = particles.len();
    let eos = LinearElastic::new(DENSITY, BULK)?;
    let materials = vec![Material::new("basalt", eos, HookeElastic::new(SHEAR)?)];
    let periodic = match sides {
        Sides::Periodic => Periodicity::NONE.with_axis(1, 0.0, width).with_axis(2, 0.0, width),
        Sides::Free => Periodicity::NONE,
    };
    let config = SphConfig {
        periodic,
        kernel_correction,
        // A linear, smooth pulse needs no shock capturing; viscosity would
        // only damp it.
        viscosity: None,
        ..Default::default()
    };
    let mut sim = SimulationBuilder::new(D3, K::default(), materials, particles)
        .config(config)
        .integrator(I::default())
        .build()?;
    let t_end = 0.5 * length / speed;
    let mut times = Vec::new();
    let mut peaks = Vec::new();
    let mut buf = vec![(0.0, 0usize); length_cells];
    let warmup = 0.1 * t_end;
    sim.observe(Schedule::Steps(20), Progress::new("elastic_wave", t_end));
    let summary = sim.run(Some(t_end), None, |info, p| {
        if info.time > warmup && info.step % 4 == 0 {
            times.push(info.time);
            peaks.push(peak_position(p, dx, length_cells, &mut buf));
        }
        false
    })?;
    if std::env::var_os("SPED_DEBUG_WAVE").is_some() {
        for (t, x) in times.iter().zip(&peaks).step_by(10) {
            eprintln!("{t:.5e} {x:.2}");
        }
    }
    let (slope, _) = linear_fit(&times, &peaks);
    Ok(WaveResult { speed: slope, reference, particles: n, steps: summary.steps, wall_s: summary.wall_seconds })
}
