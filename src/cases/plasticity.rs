//! Elastic–perfectly-plastic solids in uniaxial strain (1D), against exact
//! solutions of the model (linear EOS, Hooke with the Jaumann rate, von
//! Mises with a radial return):
//!
//! - [`cycle`]: a loading–unloading–reloading cycle of prescribed
//!   homogeneous strain, read from the *stored* state of every particle and
//!   compared step by step with the exact stress–strain loop;
//! - [`flyer_plate`]: a symmetric plate impact: elastic precursor at `c_L`,
//!   the Hugoniot elastic limit, the plastic plateau on the model's own
//!   Hugoniot, and the kinetic energy left after release.
//!
//! In uniaxial strain with log strain `e = ∫ ∂v_x/∂x dt` (tension positive)
//! the model is exact in closed form: `ρ = ρ0 e^{−e}`, `P = K (e^{−e} − 1)`,
//! `S_xx` changes by `(4/3) μ de` and is capped at `|S_xx| = (2/3) Y0`
//! (`sqrt(J2) = (√3/2)|S_xx| = Y0/√3`), `S_yy = S_zz = −S_xx/2`, and
//! `σ_xx = −P + S_xx`. The yield strain is `e_Y = Y0/(2μ)` and the elastic
//! limit `σ_HEL = K (e^{e_Y} − 1) + (2/3) Y0 ≈ Y0 (K + 4μ/3)/(2μ)`.

use sped::prelude::*;
use std::time::Instant;

/// Linear EOS + Hooke + von Mises: the elastic–perfectly-plastic solid.
pub type EppSolid = Solid<VonMises, NoFracture>;

/// An elastic–perfectly-plastic material.
#[derive(Copy, Clone, Debug)]
pub struct EppMaterial {
    /// Reference density ρ0 (kg/m³).
    pub density: f64,
    /// Bulk modulus K (Pa).
    pub bulk: f64,
    /// Shear modulus μ (Pa).
    pub shear: f64,
    /// Uniaxial yield stress Y0 (Pa).
    pub uniaxial_yield: f64,
}

impl EppMaterial {
    /// Aluminium 6061-T6 as in Steinberg (1991)'s tables, the usual
    /// flyer-plate metal: ρ0 = 2703 kg/m³, bulk sound speed 5.24 km/s
    /// (K = 74.2 GPa), μ = 27.6 GPa, Y0 = 0.29 GPa.
    pub const ALUMINIUM: Self = Self { density: 2703.0, bulk: 74.2e9, shear: 27.6e9, uniaxial_yield: 0.29e9 };

    /// `K + 4μ/3`, the slope of elastic uniaxial strain.
    pub fn longitudinal_modulus(&self) -> f64 {
        self.bulk + 4.0 * self.shear / 3.0
    }
    /// `c_L = sqrt((K + 4μ/3)/ρ0)`.
    pub fn longitudinal_speed(&self) -> f64 {
        (self.longitudinal_modulus() / self.density).sqrt()
    }
    /// `c_B = sqrt(K/ρ0)`.
    pub fn bulk_speed(&self) -> f64 {
        (self.bulk / self.density).sqrt()
    }
    /// Yield log strain `e_Y = Y0/(2μ)`.
    pub fn yield_strain(&self) -> f64 {
        self.uniaxial_yield / (2.0 * self.shear)
    }
    /// The cap of `|S_xx|` in uniaxial strain, `(2/3) Y0`.
    pub fn deviator_cap(&self) -> f64 {
        2.0 * self.uniaxial_yield / 3.0
    }
    /// Longitudinal stress (tension positive) at log strain `e` with
    /// deviator `s_xx`.
    pub fn stress(&self, e: f64, s_xx: f64) -> f64 {
        -self.bulk * ((-e).exp() - 1.0) + s_xx
    }
    /// `σ_xx` (tension positive) of a stored state: `−P(ρ) + S_xx` with the
    /// linear EOS `P = K (ρ/ρ0 − 1)`.
    pub fn stress_of_state(&self, density: f64, s_xx: f64) -> f64 {
        -self.bulk * (density / self.density - 1.0) + s_xx
    }
    /// The Hugoniot elastic limit (compression positive), exact in the model.
    pub fn hugoniot_elastic_limit(&self) -> f64 {
        -self.stress(-self.yield_strain(), -self.deviator_cap())
    }
    /// The textbook small-strain form `Y0 (K + 4μ/3)/(2μ)`.
    pub fn hugoniot_elastic_limit_linear(&self) -> f64 {
        self.uniaxial_yield * self.longitudinal_modulus() / (2.0 * self.shear)
    }
    /// The materials of a scene.
    pub fn materials(&self) -> Vec<Material<LinearElastic, EppSolid>> {
        let eos = LinearElastic::new(self.density, self.bulk).expect("valid EOS parameters");
        let solid = Solid::new(
            HookeElastic::new(self.shear).expect("valid shear modulus"),
            VonMises::from_uniaxial(self.uniaxial_yield).expect("valid yield stress"),
            NoFracture,
        );
        vec![Material::new("epp", eos, solid)]
    }
    /// Exact uniaxial-strain update of the deviator over a monotone strain
    /// increment `de`.
    pub fn advance_deviator(&self, s_xx: f64, de: f64) -> f64 {
        (s_xx + 4.0 / 3.0 * self.shear * de).clamp(-self.deviator_cap(), self.deviator_cap())
    }
}

/// Largest `sqrt(J2)/Y − 1` over the stored stresses of a von Mises scene
/// (negative when every particle is inside the yield surface).
pub fn max_yield_excess(p: &Particles<()>, material: &EppMaterial) -> f64 {
    let y = material.uniaxial_yield / 3f64.sqrt();
    p.deviatoric_stress.iter().map(|s| s.j2().sqrt() / y - 1.0).fold(f64::NEG_INFINITY, f64::max)
}

/// Parameters of the strain cycle.
#[derive(Copy, Clone, Debug)]
pub struct CycleParams {
    /// The material.
    pub material: EppMaterial,
    /// Particles on the line.
    pub particles: usize,
    /// Steps per yield strain of the path.
    pub steps_per_yield_strain: usize,
    /// Compression amplitude in yield strains.
    pub amplitude: f64,
}

impl Default for CycleParams {
    fn default() -> Self {
        Self { material: EppMaterial::ALUMINIUM, particles: 24, steps_per_yield_strain: 40, amplitude: 4.0 }
    }
}

/// One step of the cycle, at the middle particle.
#[derive(Copy, Clone, Debug)]
pub struct CyclePoint {
    /// Log strain of the middle pair (tension positive).
    pub strain: f64,
    /// `σ_xx = −P(ρ, u) + S_xx` from the stored state.
    pub stress: f64,
    /// The exact `σ_xx` at that strain and history.
    pub exact: f64,
    /// Specific internal energy.
    pub energy: f64,
}

/// Result of a strain cycle.
#[derive(Clone, Debug)]
pub struct CycleResult {
    /// The path, step by step.
    pub points: Vec<CyclePoint>,
    /// Largest `|σ − σ_exact|/σ_HEL` over the path.
    pub max_stress_error: f64,
    /// Largest `sqrt(J2)/Y − 1` over every particle and step.
    pub max_yield_excess: f64,
    /// Least-squares slope `dσ/de` of the first elastic loading.
    pub elastic_slope: f64,
    /// Internal energy gained over the closed loop (reload to the first
    /// turning point again), per unit mass.
    pub dissipated: f64,
    /// The exact loop integral `∮ σ/ρ de` over the same path.
    pub dissipated_exact: f64,
    /// Steps.
    pub steps: u64,
}

/// The loading–unloading–reloading cycle `0 → −A e_Y → 0 → −A e_Y` of
/// homogeneous uniaxial strain. Every particle is a boundary particle with
/// a prescribed velocity `v = a (x − x_c)` (so the strain is imposed, the
/// stress and energy evolve through the solver), changed between the
/// three legs; each leg is a whole number of steps, so it ends exactly at
/// its turning strain.
pub fn cycle<I: Integrator>(integrator: I, params: CycleParams) -> Result<CycleResult, SpedError> {
    let m = params.material;
    let n = params.particles.max(4);
    let dx = 1e-3;
    let pts = scene::lattice::<D1>(DVec3::ZERO, DVec3::new(n as f64 * dx, 0.0, 0.0), dx, |_| true);
    let mut particles = Particles::new();
    Body::points(&pts).spacing(dx).density(m.density).kind(ParticleKind::Boundary).add::<D1, _>(&mut particles)?;
    let config = SphConfig { viscosity: None, kernel_correction: KernelCorrection::Full, ..Default::default() };
    let ey = m.yield_strain();
    // The leg's rate is chosen so that a leg of k steps takes k·dt.
    let dt = 1e-6;
    let mut control = TimeStepControl::default();
    control.fixed_dt = Some(dt);
    let mut sim = SimulationBuilder::new(D1, CubicSpline, m.materials(), particles)
        .config(config)
        .time_step(control)
        .integrator(integrator)
        .build()?;
    let (left, right) = ((n / 2 - 1) as u64, (n / 2) as u64);
    let gap0 = dx;
    let find = |p: &Particles<()>, id: u64| p.id.iter().position(|&k| k == id).expect("particle ids persist");
    let strain_of = |p: &Particles<()>| ((p.position[find(p, right)].x - p.position[find(p, left)].x) / gap0).ln();
    let stress_of = |p: &Particles<()>, i: usize| m.stress_of_state(p.density[i], p.deviatoric_stress[i].xx);
    let legs = [-params.amplitude * ey, 0.0, -params.amplitude * ey];
    let mut points = Vec::new();
    let mut exact_s = 0.0;
    let mut e_prev = 0.0;
    let mut worst = f64::NEG_INFINITY;
    let (mut work_exact, mut u_first_turn) = (0.0, 0.0);
    let mut counting = false;
    for (leg, &target) in legs.iter().enumerate() {
        let e_start = strain_of(sim.particles());
        let steps = ((target - e_start).abs() / ey * params.steps_per_yield_strain as f64).round().max(1.0) as u64;
        let rate = ((target - e_start).exp() - 1.0) / (steps as f64 * dt);
        let centre = 0.5 * n as f64 * dx;
        {
            let p = sim.particles_mut();
            for i in 0..p.len() {
                p.velocity[i] = DVec3::new(rate * (p.position[i].x - centre), 0.0, 0.0);
            }
        }
        for _ in 0..steps {
            sim.step()?;
            let p = sim.particles();
            worst = worst.max(max_yield_excess(p, &m));
            let e = strain_of(p);
            // The exact loop integral over this increment (fine midpoint
            // sub-steps of the exact piecewise solution).
            let sub = 64;
            let de = (e - e_prev) / sub as f64;
            for k in 0..sub {
                let s_mid = m.advance_deviator(exact_s, 0.5 * de);
                let e_mid = e_prev + (k as f64 + 0.5) * de;
                if counting {
                    work_exact += m.stress(e_mid, s_mid) / (m.density * (-e_mid).exp()) * de;
                }
                exact_s = m.advance_deviator(exact_s, de);
            }
            e_prev = e;
            let i = find(p, left);
            points.push(CyclePoint {
                strain: e,
                stress: stress_of(p, i),
                exact: m.stress(e, exact_s),
                energy: p.energy[i],
            });
        }
        if leg == 0 {
            counting = true;
            u_first_turn = points.last().map_or(0.0, |q| q.energy);
        }
    }
    let hel = m.hugoniot_elastic_limit();
    let max_stress_error = points.iter().map(|q| (q.stress - q.exact).abs() / hel).fold(0.0, f64::max);
    let elastic: Vec<&CyclePoint> = points.iter().take_while(|q| q.strain > -0.8 * ey).collect();
    let xs: Vec<f64> = elastic.iter().map(|q| q.strain).collect();
    let ys: Vec<f64> = elastic.iter().map(|q| q.stress).collect();
    let (elastic_slope, _) = super::linear_fit(&xs, &ys);
    let dissipated = points.last().map_or(0.0, |q| q.energy) - u_first_turn;
    Ok(CycleResult {
        points,
        max_stress_error,
        max_yield_excess: worst,
        elastic_slope,
        dissipated,
        dissipated_exact: work_exact,
        steps: sim.step_count(),
    })
}

/// The stresses behind the two waves of a symmetric impact at `speed`
/// (each plate meets the other at `speed/2`), from the jump conditions:
/// `(ρ_e, σ_e)` the elastic precursor at the elastic limit, then the
/// plastic shock to `σ_1 = K(ρ_1/ρ0 − 1) + (2/3) Y0` with particle velocity
/// `speed/2`: `u_1 − u_e = sqrt((σ_1 − σ_e)(1/ρ_e − 1/ρ_1))`,
/// `u_e = sqrt(σ_e (1/ρ0 − 1/ρ_e))` (compression positive). Returns
/// `(σ_1, plastic wave speed relative to the precursor state's material)`.
pub fn symmetric_impact_hugoniot(m: &EppMaterial, speed: f64) -> (f64, f64) {
    let rho0 = m.density;
    let rho_e = rho0 * m.yield_strain().exp();
    let sigma_e = m.hugoniot_elastic_limit();
    let u_e = (sigma_e * (1.0 / rho0 - 1.0 / rho_e)).sqrt();
    let sigma1 = |rho1: f64| m.bulk * (rho1 / rho0 - 1.0) + m.deviator_cap();
    let u1 = |rho1: f64| u_e + ((sigma1(rho1) - sigma_e) * (1.0 / rho_e - 1.0 / rho1)).max(0.0).sqrt();
    let target = 0.5 * speed;
    let (mut lo, mut hi) = (rho_e, 2.0 * rho0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if u1(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let rho1 = 0.5 * (lo + hi);
    let flux = ((sigma1(rho1) - sigma_e) / (1.0 / rho_e - 1.0 / rho1)).sqrt();
    (sigma1(rho1), flux / rho_e)
}

/// Parameters of the flyer-plate impact.
#[derive(Copy, Clone, Debug)]
pub struct PlateParams {
    /// The material of both plates.
    pub material: EppMaterial,
    /// Particles per plate.
    pub particles_per_plate: usize,
    /// Thickness of each plate (m).
    pub thickness: f64,
    /// Relative impact speed (m/s).
    pub impact_speed: f64,
    /// Fixed step in units of `h/c_L`.
    pub courant: f64,
    /// End time in units of the bulk-wave transit `L/c_B`.
    pub end_transits: f64,
    /// Kernel-gradient correction.
    pub kernel_correction: KernelCorrection,
    /// `h/dx`.
    pub h_over_dx: f64,
}

impl PlateParams {
    /// 3 mm plates of `particles` particles each at 400 m/s.
    pub fn new(particles: usize, courant: f64) -> Self {
        Self {
            material: EppMaterial::ALUMINIUM,
            particles_per_plate: particles,
            thickness: 3e-3,
            impact_speed: 400.0,
            courant,
            end_transits: 3.0,
            kernel_correction: KernelCorrection::VelocityGradient,
            h_over_dx: 2.0,
        }
    }
}

/// Result of a flyer-plate run.
#[derive(Clone, Debug)]
pub struct PlateResult {
    /// Lagrangian speed of the precursor's half-height point.
    pub precursor_speed: f64,
    /// `c_L`.
    pub longitudinal_speed: f64,
    /// Compressive stress where the profile between the two fronts is
    /// flattest.
    pub elastic_limit: f64,
    /// The model's exact elastic limit.
    pub elastic_limit_exact: f64,
    /// Mean compressive stress behind the plastic front.
    pub plateau: f64,
    /// The model's Hugoniot stress at the impact speed.
    pub plateau_exact: f64,
    /// Kinetic energy left at the end, over the initial.
    pub kinetic_fraction: f64,
    /// Largest `sqrt(J2)/Y − 1` over every particle and step.
    pub max_yield_excess: f64,
    /// Stress profile at the end: (initial position, σ_xx), target plate.
    pub profile: Vec<(f64, f64)>,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// The symmetric impact: plate `(−L, 0)` at `+v/2` meets plate `(0, L)` at
/// `−v/2`. Stress profiles are read in Lagrangian coordinates (initial
/// positions), where the precursor moves at `c_L` exactly.
pub fn flyer_plate<I: Integrator>(integrator: I, params: PlateParams) -> Result<PlateResult, SpedError> {
    flyer_plate_with_terms(integrator, params, Some(ArtificialViscosity::default()))
}

/// [`flyer_plate`] with the pair terms `terms` in place of Monaghan's
/// viscosity α = 1, β = 2 (a viscosity switch, say).
pub fn flyer_plate_with_terms<I: Integrator, T: PairTerm>(
    integrator: I,
    params: PlateParams,
    terms: T,
) -> Result<PlateResult, SpedError> {
    let m = params.material;
    let n = params.particles_per_plate;
    let l = params.thickness;
    let dx = l / n as f64;
    let h = params.h_over_dx * dx;
    let pts = scene::lattice::<D1>(DVec3::new(-l, 0.0, 0.0), DVec3::new(l, 0.0, 0.0), dx, |_| true);
    let half = 0.5 * params.impact_speed;
    let mut particles = Particles::new();
    Body::points(&pts).spacing(dx).density(m.density).smoothing_length(h).add_with::<D1, _>(&mut particles, |p| {
        p.velocity.x = if p.position.x < 0.0 { half } else { -half };
    })?;
    let initial_x: Vec<f64> = pts.iter().map(|x| x.x).collect();
    let cl = m.longitudinal_speed();
    let dt = params.courant * h / cl;
    let mut control = TimeStepControl::default();
    control.fixed_dt = Some(dt);
    let mut sim = SimulationBuilder::new(D1, CubicSpline, m.materials(), particles)
        .config(SphConfig { kernel_correction: params.kernel_correction, ..Default::default() })
        .terms(terms)
        .time_step(control)
        .integrator(integrator)
        .build()?;
    let start = Instant::now();
    let ke0 = sim.conserved().kinetic_energy;
    let hel = m.hugoniot_elastic_limit();
    let (sigma1, _) = symmetric_impact_hugoniot(&m, params.impact_speed);
    // Compressive stress of the target plate by initial position.
    let profile = |p: &Particles<()>| {
        let mut out: Vec<(f64, f64)> = (0..p.len())
            .filter(|&i| initial_x[p.id[i] as usize] > 0.0)
            .map(|i| (initial_x[p.id[i] as usize], -m.stress_of_state(p.density[i], p.deviatoric_stress[i].xx)))
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    };
    // Where the stress last crosses a level (furthest from the impact),
    // interpolated between the two particles that bracket it.
    let front = |prof: &[(f64, f64)], level: f64| {
        let k = prof.iter().rposition(|q| q.1 >= level).unwrap_or(0);
        match prof.get(k + 1) {
            Some(b) => {
                let a = prof[k];
                a.0 + (b.0 - a.0) * (a.1 - level) / (a.1 - b.1)
            }
            None => prof[k].0,
        }
    };
    let mean = |prof: &[(f64, f64)], a: f64, b: f64| {
        let s: Vec<f64> = prof.iter().filter(|q| q.0 >= a && q.0 <= b).map(|q| q.1).collect();
        s.iter().sum::<f64>() / s.len().max(1) as f64
    };
    // The stress where the profile between the two fronts is flattest
    // (least change over ±2h): the elastic state the precursor carries,
    // away from the tails of both smeared fronts.
    let flattest = |prof: &[(f64, f64)], a: f64, b: f64| {
        let k = (2.0 * h / dx).ceil() as usize;
        (k..prof.len().saturating_sub(k))
            .filter(|&i| prof[i].0 > a && prof[i].0 < b)
            .min_by(|&i, &j| {
                let d = |i: usize| (prof[i + k].1 - prof[i - k].1).abs();
                d(i).total_cmp(&d(j))
            })
            .map_or(f64::NAN, |i| prof[i].1)
    };
    let times = [0.4 * l / cl, 0.8 * l / cl, params.end_transits * l / m.bulk_speed()];
    let mut fronts = [0.0; 2];
    let (mut elastic_limit, mut plateau) = (0.0, 0.0);
    let mut worst = f64::NEG_INFINITY;
    for (k, &t) in times.iter().enumerate() {
        while sim.time() < t - 0.5 * dt {
            sim.step()?;
            worst = worst.max(max_yield_excess(sim.particles(), &m));
        }
        if k < 2 {
            let prof = profile(sim.particles());
            fronts[k] = front(&prof, 0.5 * hel);
            if k == 1 {
                let xp = front(&prof, 0.5 * (hel + sigma1));
                elastic_limit = flattest(&prof, xp, fronts[1]);
                plateau = mean(&prof, 0.2 * xp, 0.8 * xp);
            }
        }
    }
    let precursor_speed = (fronts[1] - fronts[0]) / (times[1] - times[0]);
    Ok(PlateResult {
        precursor_speed,
        longitudinal_speed: cl,
        elastic_limit,
        elastic_limit_exact: hel,
        plateau,
        plateau_exact: sigma1,
        kinetic_fraction: sim.conserved().kinetic_energy / ke0,
        max_yield_excess: worst,
        profile: profile(sim.particles()),
        steps: sim.step_count(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}
