//! Total-Lagrangian SPH for elastic structures.
//!
//! The updated-Lagrangian solver ([`crate::Simulation`]) takes gradients in
//! the current configuration and advances the stress in rate form; it
//! handles fracture, flow and large deformation, but a thin elastic plate
//! in bending comes out too soft (docs/verification.md): the symmetric
//! stress divergence misses the outside neighbours at the free faces, and
//! its zero-energy modes cannot be penalised without a reference state.
//! For elastic structures that deform moderately and do not break, this
//! solver works in the reference configuration instead (total-Lagrangian
//! SPH: Bonet & Kulasegaram 2000; Vignjevic, Reveles & Campbell 2006;
//! Ganzenmüller 2015):
//!
//! - each particle's neighbourhood and fit are fixed at `t = 0`: the
//!   deformation gradient `F_i = ∂x/∂X` is the slope of the weighted
//!   least-squares fit `x_j − x_i ≈ c_i · b(X_j − X_i)` with linear and
//!   quadratic monomials `b` and weights `V_j W(|X_j − X_i|, h)` (moving
//!   least squares, as in [`crate::KernelCorrection::Quadratic`]), exact
//!   for quadratic deformations also at free faces and corners;
//! - the material is hyperelastic (Saint Venant–Kirchhoff: frame
//!   indifferent, so finite rotations of a bending plate cost no energy);
//! - the forces are the exact negative gradient of the discrete energy
//!   `Σ_i V_i ψ(F_i)` (the adjoint of the fit), so momentum is conserved
//!   to round-off and the semi-discrete energy exactly;
//! - the fit's zero-energy (hourglass) modes are penalised by the part of
//!   each particle's neighbourhood the fit does not explain,
//!   `r_ij = x_j − x_i − c_i · b(X_j − X_i)`, with energy
//!   `½ α (E V_i / h²) Σ_j V_j W_ij |r_ij|²`: a stiffness-based hourglass
//!   control in the spirit of Ganzenmüller (2015), whose residual is that
//!   of a first-order fit; the quadratic fit's residual vanishes for every
//!   smooth deformation to second order, so the control does not stiffen
//!   bending. Because the weights are those of the fit, `r_i` is the
//!   weighted-orthogonal complement of the fit and the control's force is
//!   simply `α (E V_i / h²) V_j W_ij r_ij` on each pair.

use crate::config::Periodicity;
use crate::error::SpedError;
use crate::neighbours::{CellList, NeighbourSearch};
use crate::quadratic::{MAX_BASIS, basis, basis_len, solve_normal};
use crate::snapshot::{PointData, write_csv_points, write_vtu_points};
use rayon::prelude::*;
use sped_kernels::Kernel;
use sped_math::error::{require_non_negative, require_positive};
use sped_math::{DVec3, Dimension, ParameterError, SymTensor, Tensor3};
use std::marker::PhantomData;

/// The Saint Venant–Kirchhoff hyperelastic solid: second Piola–Kirchhoff
/// stress `S = λ tr(E) I + 2μ E` of the Green–Lagrange strain
/// `E = ½ (FᵀF − I)`, energy density `ψ = ½ λ tr(E)² + μ E : E` per unit
/// reference volume. Linear elasticity for small strain at any rotation; in
/// 2D, plane strain (`F_zz = 1`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StVenantKirchhoff {
    /// Reference density (kg/m³).
    pub density: f64,
    /// Lamé's first parameter λ (Pa).
    pub lambda: f64,
    /// Shear modulus μ (Pa).
    pub shear: f64,
}

impl StVenantKirchhoff {
    /// From density, Young's modulus `E` and Poisson's ratio `ν`
    /// (−1 < ν < ½).
    pub fn new(density: f64, young: f64, poisson: f64) -> Result<Self, SpedError> {
        require_positive("StVenantKirchhoff", "density", density)?;
        require_positive("StVenantKirchhoff", "young", young)?;
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(ParameterError::new("StVenantKirchhoff", "poisson", poisson, "-1 < ν < 0.5").into());
        }
        let shear = young / (2.0 * (1.0 + poisson));
        let lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
        Ok(Self { density, lambda, shear })
    }

    /// Young's modulus.
    pub fn young(&self) -> f64 {
        self.shear * (3.0 * self.lambda + 2.0 * self.shear) / (self.lambda + self.shear)
    }

    /// Longitudinal (P-wave) speed `sqrt((λ + 2μ)/ρ)`.
    pub fn longitudinal_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.shear) / self.density).sqrt()
    }

    /// First Piola–Kirchhoff stress `P = F S` and the energy density `ψ`.
    pub fn first_piola(&self, f: &Tensor3) -> (Tensor3, f64) {
        let mut e = [[0.0; 3]; 3];
        for (a, row) in e.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                let c: f64 = (0..3).map(|k| f.m[k][a] * f.m[k][b]).sum();
                *v = 0.5 * (c - if a == b { 1.0 } else { 0.0 });
            }
        }
        let tr = e[0][0] + e[1][1] + e[2][2];
        let mut s = [[0.0; 3]; 3];
        let mut ee = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] = 2.0 * self.shear * e[a][b] + if a == b { self.lambda * tr } else { 0.0 };
                ee += e[a][b] * e[a][b];
            }
        }
        let mut p = Tensor3::ZERO;
        for a in 0..3 {
            for b in 0..3 {
                p.m[a][b] = (0..3).map(|k| f.m[a][k] * s[k][b]).sum();
            }
        }
        (p, 0.5 * self.lambda * tr * tr + self.shear * ee)
    }
}

/// Initial state of one particle of a [`TotalLagrangianSolid`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SolidParticle {
    /// Reference (and initial) position.
    pub position: DVec3,
    /// Initial velocity.
    pub velocity: DVec3,
    /// Reference volume (m³; m² per unit depth in 2D).
    pub volume: f64,
    /// Held at its reference position (a clamp).
    pub fixed: bool,
}

/// Settings of a [`TotalLagrangianSolid`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SolidConfig {
    /// Smoothing length `h` (reference configuration).
    pub smoothing_length: f64,
    /// Hourglass stiffness α (dimensionless, in units of `E V_i / h²`).
    pub hourglass: f64,
    /// Time step as a fraction of the leapfrog's stability limit `2/ω_max`,
    /// `ω_max` the highest frequency of the linearised system at the
    /// reference state (measured at construction). The leapfrog's energy
    /// error in a mode of frequency ω is of order `(ω dt)²/8`; 0.3 keeps the
    /// smooth modes of a structure at 1e-6 (the plate) while a sudden release
    /// that rings the highest modes errs by a few per cent.
    pub courant: f64,
}

/// Power iterations for the highest frequency (the estimate is within a
/// few per cent of the top of the spectrum after a few dozen).
const POWER_ITERATIONS: usize = 40;

/// Per-pair data of the reference neighbourhoods, fixed at `t = 0`.
#[derive(Clone, Debug, Default)]
struct Pairs {
    /// Particle `i` owns `start[i] .. start[i + 1]`.
    start: Vec<usize>,
    neighbour: Vec<u32>,
    /// Index of the pair `(j, i)` in `j`'s range.
    reverse: Vec<u32>,
    /// Basis `b(X_j − X_i)` (entries past the particle's basis size zero).
    basis: Vec<[f64; MAX_BASIS]>,
    /// Fit operator `A_i⁻¹ b_ij V_j W_ij`: `c_i = Σ_j operator_ij (x_j − x_i)ᵀ`.
    operator: Vec<[f64; MAX_BASIS]>,
    /// Hourglass stiffness of the pair, `α E V_i V_j W_ij / h²`.
    stiffness: Vec<f64>,
}

/// An elastic structure in total-Lagrangian SPH (see the module doc).
///
/// ```
/// use sped_core::total_lagrangian::*;
/// use sped_kernels::CubicSpline;
/// use sped_math::{D2, DVec3};
/// // A 2D block, stretched 1 % along x: it rings about its stretched state.
/// let dx = 0.01;
/// let mut particles = Vec::new();
/// for i in 0..10 {
///     for j in 0..10 {
///         let x = DVec3::new(i as f64 * dx, j as f64 * dx, 0.0);
///         particles.push(SolidParticle { position: x, velocity: DVec3::ZERO, volume: dx * dx, fixed: false });
///     }
/// }
/// let material = StVenantKirchhoff::new(1000.0, 1e6, 0.3).unwrap();
/// let config = SolidConfig { smoothing_length: 1.3 * dx, hourglass: 1.0, courant: 0.3 };
/// let mut solid = TotalLagrangianSolid::<CubicSpline, D2>::new(material, config, &particles).unwrap();
/// solid.deform(|_, x| DVec3::new(1.01 * x.x, x.y, 0.0)).unwrap();
/// let e0 = solid.energy();
/// for _ in 0..200 {
///     solid.step().unwrap();
/// }
/// // The sudden release rings the highest modes, where the leapfrog's
/// // energy error is ≈ (ω dt)²/8 ≈ 1 % at this Courant fraction.
/// assert!(e0.strain > 0.0 && (solid.energy().total() - e0.total()).abs() < 5e-2 * e0.total());
/// ```
#[derive(Clone, Debug)]
pub struct TotalLagrangianSolid<K: Kernel, D: Dimension> {
    material: StVenantKirchhoff,
    config: SolidConfig,
    reference: Vec<DVec3>,
    position: Vec<DVec3>,
    velocity: Vec<DVec3>,
    acceleration: Vec<DVec3>,
    mass: Vec<f64>,
    volume: Vec<f64>,
    fixed: Vec<bool>,
    pairs: Pairs,
    /// Per particle: fit coefficients `c_i` (rows: basis entries).
    coefficients: Vec<[DVec3; MAX_BASIS]>,
    /// Per particle: `Σ_j s operator_ij[..d]`, the gradient weights' sum.
    gradient_sum: Vec<DVec3>,
    /// Per particle: `V_i P_i`.
    piola_volume: Vec<Tensor3>,
    /// Per particle: `Σ_j k_ij r_ij`.
    hourglass_sum: Vec<DVec3>,
    /// Per particle: strain and hourglass energy.
    particle_energy: Vec<(f64, f64)>,
    time: f64,
    steps: u64,
    dt: f64,
    /// Stop when the total energy leaves `(1 ± limit)` of its value at the
    /// first step after the state was last set.
    energy_limit: Option<f64>,
    energy_reference: Option<f64>,
    _model: PhantomData<(K, D)>,
}

/// Energies of a [`TotalLagrangianSolid`] (J; J/m in 2D).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct SolidEnergy {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Elastic strain energy `Σ V_i ψ(F_i)`.
    pub strain: f64,
    /// Energy stored in the hourglass control.
    pub hourglass: f64,
}

impl SolidEnergy {
    /// The sum.
    pub fn total(&self) -> f64 {
        self.kinetic + self.strain + self.hourglass
    }
}

impl<K: Kernel, D: Dimension> TotalLagrangianSolid<K, D> {
    /// Builds the reference neighbourhoods (radius `κh`) and their fits,
    /// and evaluates the initial forces.
    pub fn new(
        material: StVenantKirchhoff,
        config: SolidConfig,
        particles: &[SolidParticle],
    ) -> Result<Self, SpedError> {
        let h = require_positive("TotalLagrangianSolid", "smoothing_length", config.smoothing_length)?;
        require_non_negative("TotalLagrangianSolid", "hourglass", config.hourglass)?;
        require_positive("TotalLagrangianSolid", "courant", config.courant)?;
        for (i, p) in particles.iter().enumerate() {
            let bad = |field, value| SpedError::InvalidParticle { particle: i, field, value, expected: "finite" };
            for (field, v) in [("position", p.position), ("velocity", p.velocity)] {
                if let Some(c) = v.to_array().into_iter().find(|c| !c.is_finite()) {
                    return Err(bad(field, c));
                }
            }
            if !(p.volume.is_finite() && p.volume > 0.0) {
                return Err(SpedError::InvalidParticle {
                    particle: i,
                    field: "volume",
                    value: p.volume,
                    expected: "finite and > 0",
                });
            }
        }
        let n = particles.len();
        let reference: Vec<DVec3> = particles.iter().map(|p| p.position).collect();
        let volume: Vec<f64> = particles.iter().map(|p| p.volume).collect();
        let mut search = CellList::default();
        search.build::<D>(&reference, K::SUPPORT * h, &Periodicity::NONE)?;
        let lists = search.lists();
        for i in 0..n {
            if let Some(&j) = lists.of(i).iter().find(|&&j| reference[j as usize] == reference[i]) {
                let x = reference[i];
                return Err(SpedError::CoincidentParticles { first: i, second: j as usize, x: x.x, y: x.y, z: x.z });
            }
        }
        let mut pairs = Pairs { start: Vec::with_capacity(n + 1), ..Default::default() };
        pairs.start.push(0);
        for i in 0..n {
            pairs.neighbour.extend_from_slice(lists.of(i));
            pairs.start.push(pairs.neighbour.len());
        }
        let mut gradient_sum = vec![DVec3::ZERO; n];
        let n_pairs = pairs.neighbour.len();
        pairs.reverse = vec![0; n_pairs];
        pairs.basis = vec![[0.0; MAX_BASIS]; n_pairs];
        pairs.operator = vec![[0.0; MAX_BASIS]; n_pairs];
        pairs.stiffness = vec![0.0; n_pairs];
        let d = D::DIM;
        let s = 1.0 / h;
        let hourglass_scale = config.hourglass * material.young() / (h * h);
        for i in 0..n {
            let range = pairs.start[i]..pairs.start[i + 1];
            let mut a = [[0.0; MAX_BASIS]; MAX_BASIS];
            let mut weights = Vec::with_capacity(range.len());
            for k in range.clone() {
                let j = pairs.neighbour[k] as usize;
                let delta = reference[j] - reference[i];
                let w = volume[j] * K::w::<D>(delta.length(), h);
                let b = basis(d, delta, s);
                for p in 0..MAX_BASIS {
                    for q in p..MAX_BASIS {
                        a[p][q] += w * b[p] * b[q];
                    }
                }
                pairs.basis[k] = b;
                pairs.stiffness[k] = hourglass_scale * volume[i] * w;
                weights.push(w);
            }
            // Quadratic fit, else linear (a corner, a thin strand), else
            // no fit (an isolated particle feels no elastic force).
            let mut size = 0;
            let mut inverse = [[0.0; MAX_BASIS]; MAX_BASIS];
            for nb in [basis_len(d), d] {
                let mut id = [[0.0; MAX_BASIS]; MAX_BASIS];
                for (p, row) in id.iter_mut().enumerate().take(nb) {
                    row[p] = 1.0;
                }
                if solve_normal(&a, &mut id, nb) {
                    inverse = id;
                    size = nb;
                    break;
                }
            }
            if size == 0 {
                // Without a fit there is no residual to penalise either.
                for k in range.clone() {
                    pairs.stiffness[k] = 0.0;
                }
            }
            for (k, &w) in range.clone().zip(&weights) {
                let b = &mut pairs.basis[k];
                for v in b.iter_mut().skip(size) {
                    *v = 0.0;
                }
                let mut op = [0.0; MAX_BASIS];
                for p in 0..size {
                    op[p] = w * (0..size).map(|q| inverse[p][q] * b[q]).sum::<f64>();
                }
                pairs.operator[k] = op;
                gradient_sum[i] +=
                    DVec3::new(op[0], if d > 1 { op[1] } else { 0.0 }, if d > 2 { op[2] } else { 0.0 }) * s;
            }
        }
        for i in 0..n {
            for k in pairs.start[i]..pairs.start[i + 1] {
                let j = pairs.neighbour[k] as usize;
                let js = &pairs.neighbour[pairs.start[j]..pairs.start[j + 1]];
                let pos = js.binary_search(&(i as u32)).map_err(|_| SpedError::InvalidParticle {
                    particle: i,
                    field: "neighbours",
                    value: j as f64,
                    expected: "symmetric",
                })?;
                pairs.reverse[k] = (pairs.start[j] + pos) as u32;
            }
        }
        let mut solid = Self {
            material,
            config,
            position: reference.clone(),
            reference,
            velocity: particles.iter().map(|p| p.velocity).collect(),
            acceleration: vec![DVec3::ZERO; n],
            mass: volume.iter().map(|v| v * material.density).collect(),
            volume,
            fixed: particles.iter().map(|p| p.fixed).collect(),
            pairs,
            coefficients: vec![[DVec3::ZERO; MAX_BASIS]; n],
            gradient_sum,
            piola_volume: vec![Tensor3::ZERO; n],
            hourglass_sum: vec![DVec3::ZERO; n],
            particle_energy: vec![(0.0, 0.0); n],
            time: 0.0,
            steps: 0,
            dt: 0.0,
            energy_limit: None,
            energy_reference: None,
            _model: PhantomData,
        };
        let omega = solid.highest_frequency()?;
        solid.dt = 2.0 * config.courant / omega;
        solid.compute_forces()?;
        Ok(solid)
    }

    /// The highest angular frequency of the system linearised about the
    /// reference state: power iteration on `M⁻¹K`, with `K v` from the
    /// forces of a displacement `10⁻⁶ h · v` (`|v|_∞ = 1`) (linear to round-off), and
    /// the Rayleigh quotient `vᵀKv / vᵀMv` as the estimate. It converges
    /// from below; the Courant fraction leaves the margin. Leaves the
    /// particles at their reference positions.
    fn highest_frequency(&mut self) -> Result<f64, SpedError> {
        let d = D::DIM;
        let mut seed: u64 = 0x5eed;
        let mut v: Vec<DVec3> = (0..self.len())
            .map(|i| {
                let mut c = [0.0; 3];
                for x in c.iter_mut().take(d) {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    *x = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                }
                if self.fixed[i] { DVec3::ZERO } else { DVec3::from_array(c) }
            })
            .collect();
        let h = self.config.smoothing_length;
        let mut lambda: f64 = 0.0;
        for _ in 0..POWER_ITERATIONS {
            let norm = v.iter().map(|x| x.abs().max_element()).fold(0.0, f64::max);
            if !(norm > 0.0) {
                break;
            }
            for dv in v.iter_mut() {
                *dv /= norm;
            }
            let scale = 1e-6 * h;
            for ((x, &x0), dv) in self.position.iter_mut().zip(&self.reference).zip(&v) {
                *x = x0 + *dv * scale;
            }
            self.compute_forces()?;
            let (mut vkv, mut vmv) = (0.0, 0.0);
            for ((dv, a), &m) in v.iter_mut().zip(&self.acceleration).zip(&self.mass) {
                let kv = *a * (-1.0 / scale);
                vkv += m * dv.dot(kv);
                vmv += m * dv.length_squared();
                *dv = kv;
            }
            if vmv > 0.0 {
                lambda = lambda.max(vkv / vmv);
            }
        }
        self.position.copy_from_slice(&self.reference);
        let omega = lambda.sqrt();
        if !(omega.is_finite() && omega > 0.0) {
            return Err(SpedError::Configuration(format!(
                "total-Lagrangian solid: highest frequency {omega:e} rad/s; no free particle has neighbours that span the space"
            )));
        }
        Ok(omega)
    }

    /// Current positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.position
    }
    /// Moves particle `i` to `place(i, X_i)` (a deformation, given as a
    /// function of the reference position) and re-evaluates the forces.
    pub fn deform(&mut self, place: impl Fn(usize, DVec3) -> DVec3) -> Result<(), SpedError> {
        for (i, (x, &x0)) in self.position.iter_mut().zip(&self.reference).enumerate() {
            *x = place(i, x0);
        }
        self.energy_reference = None;
        self.compute_forces()
    }
    /// Sets the velocity of particle `i` to `velocity(i, X_i)` (fixed
    /// particles stay at rest).
    pub fn set_velocities(&mut self, velocity: impl Fn(usize, DVec3) -> DVec3) {
        for (i, (v, &x0)) in self.velocity.iter_mut().zip(&self.reference).enumerate() {
            *v = if self.fixed[i] { DVec3::ZERO } else { velocity(i, x0) };
        }
        self.energy_reference = None;
    }
    /// Reference positions.
    pub fn reference_positions(&self) -> &[DVec3] {
        &self.reference
    }
    /// Accelerations of the current state.
    pub fn accelerations(&self) -> &[DVec3] {
        &self.acceleration
    }
    /// Particle masses.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
    /// Current velocities.
    pub fn velocities(&self) -> &[DVec3] {
        &self.velocity
    }
    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// The (constant) time step.
    pub fn time_step(&self) -> f64 {
        self.dt
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }
    /// True without particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Deformation gradient, stress and hourglass residual of every
    /// particle's fit, then the accelerations (two gather passes: each
    /// particle writes only its own entries).
    fn compute_forces(&mut self) -> Result<(), SpedError> {
        let d = D::DIM;
        let s = 1.0 / self.config.smoothing_length;
        let pairs = &self.pairs;
        let position = &self.position;
        let material = self.material;
        let volume = &self.volume;
        (&mut self.coefficients, &mut self.piola_volume, &mut self.hourglass_sum, &mut self.particle_energy)
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (coef, pv, hg, energy))| {
                let range = pairs.start[i]..pairs.start[i + 1];
                let mut c = [DVec3::ZERO; MAX_BASIS];
                for k in range.clone() {
                    let dx = position[pairs.neighbour[k] as usize] - position[i];
                    for (cp, &op) in c.iter_mut().zip(&pairs.operator[k]) {
                        *cp += dx * op;
                    }
                }
                let f = deformation_gradient(&c, s, d);
                let mut sum = DVec3::ZERO;
                let mut e_hg = 0.0;
                for k in range {
                    let dx = position[pairs.neighbour[k] as usize] - position[i];
                    let r = residual(dx, &c, &pairs.basis[k]);
                    sum += r * pairs.stiffness[k];
                    e_hg += 0.5 * pairs.stiffness[k] * r.length_squared();
                }
                let (p, psi) = material.first_piola(&f);
                *coef = c;
                *pv = p.scaled(volume[i]);
                *hg = sum;
                *energy = (volume[i] * psi, e_hg);
            });
        let coefficients = &self.coefficients;
        let piola_volume = &self.piola_volume;
        let hourglass_sum = &self.hourglass_sum;
        let gradient_sum = &self.gradient_sum;
        let fixed = &self.fixed;
        let mass = &self.mass;
        self.acceleration.par_iter_mut().enumerate().for_each(|(i, acc)| {
            if fixed[i] {
                *acc = DVec3::ZERO;
                return;
            }
            // −∂/∂x_i of Σ_k V_k ψ(F_k) + hourglass energy.
            let mut force = piola_volume[i].dot(gradient_sum[i]) + hourglass_sum[i];
            for k in pairs.start[i]..pairs.start[i + 1] {
                let j = pairs.neighbour[k] as usize;
                let back = pairs.reverse[k] as usize;
                let op = &pairs.operator[back];
                let g = DVec3::new(op[0], if d > 1 { op[1] } else { 0.0 }, if d > 2 { op[2] } else { 0.0 }) * s;
                force -= piola_volume[j].dot(g);
                let r = residual(position[i] - position[j], &coefficients[j], &pairs.basis[back]);
                force -= r * pairs.stiffness[back];
            }
            *acc = force / mass[i];
        });
        if let Some((i, a)) = self.acceleration.iter().enumerate().find(|(_, a)| !a.is_finite()) {
            let value = a.to_array().into_iter().find(|c| !c.is_finite()).unwrap_or(f64::NAN);
            return Err(SpedError::NonFinite {
                particle: i,
                id: i as u64,
                field: "acceleration",
                value,
                step: self.steps,
                time: self.time,
            });
        }
        Ok(())
    }

    /// Stops the run with [`SpedError::EnergyBlowUp`] when the total energy
    /// departs from its value at the first step (after the last
    /// [`Self::deform`] or [`Self::set_velocities`]) by more than `limit` of
    /// it: an instability is reported as such rather than as the NaN it
    /// would end in.
    pub fn stop_on_energy_change(mut self, limit: f64) -> Result<Self, SpedError> {
        self.energy_limit = Some(require_positive("TotalLagrangianSolid", "energy_limit", limit)?);
        Ok(self)
    }

    /// One leapfrog (kick–drift–kick) step of the constant time step.
    pub fn step(&mut self) -> Result<(), SpedError> {
        if self.energy_limit.is_some() && self.energy_reference.is_none() {
            self.energy_reference = Some(self.energy().total());
        }
        let half = 0.5 * self.dt;
        let dt = self.dt;
        for i in 0..self.len() {
            if !self.fixed[i] {
                self.velocity[i] += self.acceleration[i] * half;
                self.position[i] += self.velocity[i] * dt;
            }
        }
        self.compute_forces()?;
        for i in 0..self.len() {
            if !self.fixed[i] {
                self.velocity[i] += self.acceleration[i] * half;
            }
        }
        self.time += dt;
        self.steps += 1;
        if let (Some(limit), Some(initial)) = (self.energy_limit, self.energy_reference) {
            let energy = self.energy().total();
            if !((energy - initial).abs() <= limit * initial.abs()) {
                return Err(SpedError::EnergyBlowUp { energy, initial, limit, step: self.steps });
            }
        }
        Ok(())
    }

    /// Kinetic, strain and hourglass energy of the current state.
    pub fn energy(&self) -> SolidEnergy {
        let kinetic = self.velocity.iter().zip(&self.mass).map(|(v, m)| 0.5 * m * v.length_squared()).sum();
        let (strain, hourglass) = self.particle_energy.iter().fold((0.0, 0.0), |(a, b), (s, h)| (a + s, b + h));
        SolidEnergy { kinetic, strain, hourglass }
    }

    /// Deformation gradient `F_i` of the current state (from the stored
    /// fit coefficients).
    pub fn deformation_gradient(&self, i: usize) -> Tensor3 {
        deformation_gradient(&self.coefficients[i], 1.0 / self.config.smoothing_length, D::DIM)
    }

    /// Cauchy stress `σ = J⁻¹ P Fᵀ` of particle `i` in the current state
    /// (symmetric for the hyperelastic solid).
    pub fn cauchy_stress(&self, i: usize) -> SymTensor {
        let f = self.deformation_gradient(i);
        let (p, _) = self.material.first_piola(&f);
        let m = &f.m;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        p.matmul(&f.transposed()).symmetric() * (1.0 / det)
    }

    /// The fields a snapshot shows: displacement, velocity, Cauchy stress,
    /// strain-energy density, hourglass-energy density, fixed flag.
    fn point_fields(&self) -> (Vec<DVec3>, Vec<SymTensor>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let displacement = self.position.iter().zip(&self.reference).map(|(x, x0)| *x - *x0).collect();
        let stress = (0..self.len()).map(|i| self.cauchy_stress(i)).collect();
        let strain = self.particle_energy.iter().zip(&self.volume).map(|(e, v)| e.0 / v).collect();
        let hourglass = self.particle_energy.iter().zip(&self.volume).map(|(e, v)| e.1 / v).collect();
        let fixed = self.fixed.iter().map(|&f| f64::from(u8::from(f))).collect();
        (displacement, stress, strain, hourglass, fixed)
    }

    /// Writes the current state as VTU (ParaView) or, for a path ending in
    /// `.csv`, as CSV, atomically (temporary file, then rename).
    pub fn write_snapshot(&self, path: &std::path::Path) -> std::io::Result<()> {
        let (displacement, stress, strain, hourglass, fixed) = self.point_fields();
        let data = PointData {
            scalars: vec![
                ("strain_energy_density", &strain),
                ("hourglass_energy_density", &hourglass),
                ("fixed", &fixed),
            ],
            vectors: vec![("displacement", &displacement), ("velocity", &self.velocity)],
            tensors: vec![("cauchy_stress", &stress)],
        };
        if path.extension().is_some_and(|e| e == "csv") {
            write_csv_points(path, self.time, &self.position, &data)
        } else {
            write_vtu_points(path, self.time, &self.position, &data)
        }
    }

    /// Total angular momentum about the origin.
    pub fn angular_momentum(&self) -> DVec3 {
        self.position.iter().zip(&self.velocity).zip(&self.mass).map(|((x, v), m)| x.cross(*v) * *m).sum()
    }

    /// Total linear momentum.
    pub fn momentum(&self) -> DVec3 {
        self.velocity.iter().zip(&self.mass).map(|(v, m)| *v * *m).sum()
    }
}

/// `F = ∂x/∂X` from the linear coefficients of a fit in units of `1/s`
/// (identity along the axes a 2D or 1D problem does not resolve).
#[inline(always)]
fn deformation_gradient(c: &[DVec3; MAX_BASIS], s: f64, d: usize) -> Tensor3 {
    let mut f = Tensor3::IDENTITY;
    for (beta, cb) in c.iter().enumerate().take(d) {
        let col = *cb * s;
        f.m[0][beta] = col.x;
        f.m[1][beta] = col.y;
        f.m[2][beta] = col.z;
    }
    f
}

/// The part of `x_j − x_i` the fit does not explain.
#[inline(always)]
fn residual(dx: DVec3, c: &[DVec3; MAX_BASIS], b: &[f64; MAX_BASIS]) -> DVec3 {
    let mut r = dx;
    for (cp, &bp) in c.iter().zip(b) {
        r -= *cp * bp;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_kernels::CubicSpline;
    use sped_math::{D2, D3};

    fn material() -> StVenantKirchhoff {
        StVenantKirchhoff::new(1000.0, 2e6, 0.3975).unwrap()
    }

    /// A lattice block `n[0] × n[1] × n[2]` of spacing `dx`, with a
    /// deterministic jitter of `jitter · dx` (so no test relies on lattice
    /// symmetry).
    fn block<D: Dimension>(n: [usize; 3], dx: f64, jitter: f64) -> Vec<SolidParticle> {
        let mut seed: u64 = 7;
        let mut r = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let mut x = DVec3::new(i as f64, j as f64, k as f64) * dx;
                    x += DVec3::new(r(), r(), if D::DIM == 3 { r() } else { 0.0 }) * (jitter * dx);
                    out.push(SolidParticle { position: x, velocity: DVec3::ZERO, volume: D::pow(dx), fixed: false });
                }
            }
        }
        out
    }

    fn config(dx: f64) -> SolidConfig {
        SolidConfig { smoothing_length: 1.3 * dx, hourglass: 1.0, courant: 0.3 }
    }

    /// A smooth quadratic deformation with a finite rotation.
    fn quadratic_map(x: DVec3, dim: usize) -> DVec3 {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let u = DVec3::new(
            0.02 * x.x + 0.5 * x.x * x.y - 0.3 * x.y * x.y,
            -0.01 * x.y + 0.4 * x.x * x.x + 0.2 * x.x * x.z,
            if dim == 3 { 0.03 * x.z - 0.6 * x.y * x.z + 0.1 * x.z * x.z } else { 0.0 },
        );
        let y = x + u;
        DVec3::new(c * y.x - s * y.y, s * y.x + c * y.y, y.z)
    }

    /// Its exact deformation gradient.
    fn quadratic_gradient(x: DVec3, dim: usize) -> Tensor3 {
        let mut g = Tensor3::IDENTITY;
        let e = 1e-6;
        for b in 0..dim {
            let mut dp = DVec3::ZERO;
            dp[b] = e;
            // Central differences are exact for a quadratic map up to round-off.
            let col = (quadratic_map(x + dp, dim) - quadratic_map(x - dp, dim)) / (2.0 * e);
            for a in 0..3 {
                g.m[a][b] = col[a];
            }
        }
        g
    }

    #[test]
    fn saint_venant_kirchhoff_is_hooke_at_small_strain_and_frame_indifferent() {
        let m = material();
        // F = I + ε with symmetric ε: P = λ tr ε I + 2μ ε + O(ε²).
        let eps = [[1e-6, 2e-7, 0.0], [2e-7, -3e-7, 0.0], [0.0, 0.0, 0.0]];
        let mut f = Tensor3::IDENTITY;
        for a in 0..3 {
            for b in 0..3 {
                f.m[a][b] += eps[a][b];
            }
        }
        let (p, psi) = m.first_piola(&f);
        let tr = eps[0][0] + eps[1][1];
        for a in 0..3 {
            for b in 0..3 {
                let hooke = 2.0 * m.shear * eps[a][b] + if a == b { m.lambda * tr } else { 0.0 };
                // The quadratic terms are O(E ε²) = 2e-12 E.
                assert!((p.m[a][b] - hooke).abs() < 1e-10 * m.young(), "{a}{b}: {} vs {hooke}", p.m[a][b]);
            }
        }
        assert!(psi > 0.0);
        // ψ(RF) = ψ(F) and P(RF) = R P(F).
        let (c, s) = (1.1f64.cos(), 1.1f64.sin());
        let rot = Tensor3 { m: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]] };
        let big = Tensor3 { m: [[1.1, 0.2, 0.0], [-0.1, 0.95, 0.05], [0.0, 0.1, 1.02]] };
        let (p0, psi0) = m.first_piola(&big);
        let (p1, psi1) = m.first_piola(&rot.matmul(&big));
        assert!((psi1 - psi0).abs() < 1e-12 * psi0);
        let rp0 = rot.matmul(&p0);
        for a in 0..3 {
            for b in 0..3 {
                assert!((p1.m[a][b] - rp0.m[a][b]).abs() < 1e-12 * m.young());
            }
        }
        assert!(StVenantKirchhoff::new(1000.0, 2e6, 0.5).is_err());
        assert!(StVenantKirchhoff::new(-1.0, 2e6, 0.3).is_err());
    }

    fn check_quadratic_exactness<D: Dimension>(n: [usize; 3]) {
        let dx = 0.1;
        let particles = block::<D>(n, dx, 0.2);
        let mut solid = TotalLagrangianSolid::<CubicSpline, D>::new(material(), config(dx), &particles).unwrap();
        solid.deform(|_, x| quadratic_map(x, D::DIM)).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..solid.len() {
            let exact = quadratic_gradient(solid.reference_positions()[i], D::DIM);
            let f = solid.deformation_gradient(i);
            for a in 0..3 {
                for b in 0..3 {
                    worst = worst.max((f.m[a][b] - exact.m[a][b]).abs());
                }
            }
        }
        // Exact up to round-off of the 5×5 / 9×9 solve, faces and corners
        // included (the first-order fit is off by O(dx · ∂²x) ≈ 0.05 here).
        assert!(worst < 1e-9, "{} worst |F − F_exact| = {worst:e}", D::NAME);
        let e = solid.energy();
        assert!(e.hourglass < 1e-20 * e.strain, "{} hourglass {:e} strain {:e}", D::NAME, e.hourglass, e.strain);
    }

    #[test]
    fn fit_is_exact_for_quadratic_deformations_at_faces_and_corners() {
        check_quadratic_exactness::<D2>([8, 6, 1]);
        check_quadratic_exactness::<D3>([5, 5, 4]);
    }

    /// Potential energy of the state (strain + hourglass).
    fn potential<D: Dimension>(s: &TotalLagrangianSolid<CubicSpline, D>) -> f64 {
        let e = s.energy();
        e.strain + e.hourglass
    }

    fn check_forces_are_energy_gradient<D: Dimension>(n: [usize; 3]) {
        let dx = 0.1;
        let particles = block::<D>(n, dx, 0.2);
        let mut solid = TotalLagrangianSolid::<CubicSpline, D>::new(material(), config(dx), &particles).unwrap();
        // A large random deformation (a few per cent strain) exercising
        // the nonlinear stress and the hourglass control.
        let mut seed: u64 = 3;
        let noise: Vec<DVec3> = (0..solid.len())
            .map(|_| {
                let mut r = || {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                };
                DVec3::new(r(), r(), if D::DIM == 3 { r() } else { 0.0 }) * (0.05 * dx)
            })
            .collect();
        let place = |noise: &[DVec3], shift: Option<(usize, usize, f64)>| {
            let noise = noise.to_vec();
            move |i: usize, x: DVec3| {
                let mut y = quadratic_map(x, D::DIM) + noise[i];
                if let Some((p, a, e)) = shift
                    && p == i
                {
                    y[a] += e;
                }
                y
            }
        };
        solid.deform(place(&noise, None)).unwrap();
        let force: Vec<DVec3> = solid.accelerations().iter().zip(solid.masses()).map(|(a, m)| *a * *m).collect();
        let scale = force.iter().map(|f| f.length()).fold(0.0, f64::max);
        for p in [0, solid.len() / 2, solid.len() - 1, 7] {
            for a in 0..D::DIM {
                let e = 1e-6 * dx;
                solid.deform(place(&noise, Some((p, a, e)))).unwrap();
                let up = potential(&solid);
                solid.deform(place(&noise, Some((p, a, -e)))).unwrap();
                let down = potential(&solid);
                let numeric = -(up - down) / (2.0 * e);
                // Central differences: O(e²) truncation and round-off of
                // the energy (1e-16 · E_total / e) both far below 1e-5.
                assert!(
                    (numeric - force[p][a]).abs() < 1e-5 * scale,
                    "{} particle {p} axis {a}: −∂E/∂x = {numeric:e}, force {:e}",
                    D::NAME,
                    force[p][a]
                );
            }
        }
    }

    #[test]
    fn forces_are_the_negative_energy_gradient() {
        check_forces_are_energy_gradient::<D2>([7, 5, 1]);
        check_forces_are_energy_gradient::<D3>([4, 4, 3]);
    }

    /// A free 3D body with random velocities and a spin: momentum to
    /// round-off (the pair terms cancel exactly in exact arithmetic),
    /// angular momentum to round-off (hyperelastic `P Fᵀ` is symmetric and
    /// the hourglass energy is rotation invariant), energy to the leapfrog's
    /// O(dt²) error.
    #[test]
    fn free_body_conserves_momentum_angular_momentum_and_energy() {
        let dx = 0.1;
        let particles = block::<D3>([6, 5, 4], dx, 0.1);
        let mut solid = TotalLagrangianSolid::<CubicSpline, D3>::new(material(), config(dx), &particles).unwrap();
        let c_l = material().longitudinal_speed();
        let mut seed: u64 = 11;
        let mut r = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let kicks: Vec<DVec3> = (0..solid.len()).map(|_| DVec3::new(r(), r(), r()) * (0.01 * c_l)).collect();
        let spin = DVec3::new(0.3, -0.2, 1.0) * (0.02 * c_l / (6.0 * dx));
        solid.set_velocities(|i, x| kicks[i] + spin.cross(x));
        let scale: f64 = solid.velocities().iter().zip(solid.masses()).map(|(v, m)| m * v.length()).sum();
        let l_scale: f64 = solid
            .positions()
            .iter()
            .zip(solid.velocities())
            .zip(solid.masses())
            .map(|((x, v), m)| m * x.length() * v.length())
            .sum();
        let (p0, l0, e0) = (solid.momentum(), solid.angular_momentum(), solid.energy());
        for _ in 0..1000 {
            solid.step().unwrap();
        }
        let (p1, l1, e1) = (solid.momentum(), solid.angular_momentum(), solid.energy());
        assert!((p1 - p0).length() < 1e-12 * scale, "momentum drift {:e}", (p1 - p0).length() / scale);
        assert!((l1 - l0).length() < 1e-10 * l_scale, "angular momentum drift {:e}", (l1 - l0).length() / l_scale);
        let drift = (e1.total() - e0.total()).abs() / e0.total();
        // Leapfrog at Courant 0.3 keeps the energy error bounded near
        // (ω dt)² ~ 1e-3 of the oscillating part; 1e-2 fails on a blow-up.
        assert!(drift < 1e-2, "energy drift {drift:e}");
        assert!(e1.strain > 0.0);
    }

    /// The measured stability limit is the real one: at 0.9 of it a
    /// randomly disturbed body rings with bounded energy for 2000 steps, at
    /// 1.1 of it the same body blows up (so the power iteration misses
    /// `ω_max` by less than ≈ 10 %; measured: stable up to 0.95, energy ×100
    /// at 1.0, overflow from 1.05).
    #[test]
    fn time_step_sits_at_the_stability_limit() {
        let dx = 0.1;
        let particles = block::<D2>([8, 6, 1], dx, 0.2);
        let run = |courant: f64| {
            let mut solid = TotalLagrangianSolid::<CubicSpline, D2>::new(
                material(),
                SolidConfig { courant, ..config(dx) },
                &particles,
            )
            .unwrap();
            let mut seed: u64 = 5;
            let mut r = move || {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let noise: Vec<DVec3> = (0..particles.len()).map(|_| DVec3::new(r(), r(), 0.0) * (1e-4 * dx)).collect();
            solid.deform(|i, x| x + noise[i]).unwrap();
            let e0 = solid.energy().total();
            for _ in 0..2000 {
                if solid.step().is_err() {
                    return f64::INFINITY;
                }
            }
            solid.energy().total() / e0
        };
        let stable = run(0.9);
        let unstable = run(1.1);
        assert!((0.5..2.0).contains(&stable), "energy ratio {stable} at 0.9 of the limit");
        assert!(!(unstable < 1e3), "energy ratio {unstable} at 1.1 of the limit");
        // With an energy bound the unstable run stops with a typed error
        // naming the energy, well before any NaN.
        let mut solid = TotalLagrangianSolid::<CubicSpline, D2>::new(
            material(),
            SolidConfig { courant: 1.1, ..config(dx) },
            &particles,
        )
        .unwrap()
        .stop_on_energy_change(0.5)
        .unwrap();
        solid.deform(|i, x| x + DVec3::new((i % 3) as f64, (i % 5) as f64, 0.0) * (1e-5 * dx)).unwrap();
        let err = (0..2000).find_map(|_| solid.step().err()).expect("the unstable run must stop");
        assert!(matches!(err, SpedError::EnergyBlowUp { .. }), "{err}");
    }

    #[test]
    fn parallel_equals_serial() {
        let dx = 0.1;
        let particles = block::<D3>([6, 5, 4], dx, 0.1);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut solid =
                    TotalLagrangianSolid::<CubicSpline, D3>::new(material(), config(dx), &particles).unwrap();
                solid.deform(|_, x| quadratic_map(x, 3)).unwrap();
                for _ in 0..50 {
                    solid.step().unwrap();
                }
                solid
                    .positions()
                    .iter()
                    .chain(solid.velocities())
                    .flat_map(|v| v.to_array())
                    .map(f64::to_bits)
                    .collect::<Vec<u64>>()
            })
        };
        assert_eq!(run(1), run(2));
    }

    /// A uniform stretch `x → (1 + ε) x` (plane strain): `σ_xx = (λ + 2μ) ε`,
    /// `σ_yy = σ_zz = λ ε` to O(E ε²) at every particle, and the snapshot
    /// files carry it (CSV read back).
    #[test]
    fn stretch_gives_hooke_stress_and_snapshots_carry_it() {
        let dx = 0.1;
        let particles = block::<D2>([6, 5, 1], dx, 0.2);
        let mut solid = TotalLagrangianSolid::<CubicSpline, D2>::new(material(), config(dx), &particles).unwrap();
        let eps = 1e-5;
        solid.deform(|_, x| DVec3::new((1.0 + eps) * x.x, x.y, 0.0)).unwrap();
        let m = material();
        for i in 0..solid.len() {
            let s = solid.cauchy_stress(i);
            // O(E ε²) = 2e-4 Pa against σ_xx ≈ 84 Pa: 1e-3 Pa bounds it.
            assert!((s.xx - (m.lambda + 2.0 * m.shear) * eps).abs() < 1e-3, "{i}: {s:?}");
            assert!((s.yy - m.lambda * eps).abs() < 1e-3 && (s.zz - m.lambda * eps).abs() < 1e-3, "{i}: {s:?}");
            assert!(s.xy.abs() < 1e-3, "{i}: {s:?}");
        }
        let dir = std::env::temp_dir().join(format!("sped_tl_snapshot_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        solid.write_snapshot(&dir.join("s.vtu")).unwrap();
        solid.write_snapshot(&dir.join("s.csv")).unwrap();
        let vtu = std::fs::read_to_string(dir.join("s.vtu")).unwrap();
        assert!(vtu.contains(r#"Name="cauchy_stress" NumberOfComponents="6""#));
        let table = crate::snapshot::SnapshotTable::read_csv(&dir.join("s.csv")).unwrap();
        assert_eq!(table.len(), solid.len());
        let ux = table.column("displacement_x").unwrap();
        let sxx = table.column("cauchy_stress_xx").unwrap();
        for i in 0..solid.len() {
            assert!((ux[i] - eps * solid.reference_positions()[i].x).abs() < 1e-12);
            assert!((sxx[i] - solid.cauchy_stress(i).xx).abs() < 1e-9 * sxx[i].abs());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A particle with a single neighbour has no fit (its neighbourhood
    /// spans one direction of two): it must exert no force of its own, so
    /// the reference state stays at rest (a residual taken against no fit
    /// would be the whole separation and pull it in).
    #[test]
    fn particle_without_a_fit_exerts_no_force() {
        let dx = 0.1;
        let mut particles = block::<D2>([5, 5, 1], dx, 0.0);
        particles.push(SolidParticle {
            position: DVec3::new(-1.5 * dx, -1.5 * dx, 0.0),
            velocity: DVec3::ZERO,
            volume: dx * dx,
            fixed: false,
        });
        let solid = TotalLagrangianSolid::<CubicSpline, D2>::new(material(), config(dx), &particles).unwrap();
        let worst = solid.accelerations().iter().map(|a| a.length()).fold(0.0, f64::max);
        // Round-off of F = I: E · 1e-15 / (ρ dx) ≈ 2e-8 m/s².
        assert!(worst < 1e-6, "largest acceleration at rest {worst:e}");
    }

    #[test]
    fn invalid_input_is_rejected() {
        let dx = 0.1;
        let mut particles = block::<D2>([4, 4, 1], dx, 0.0);
        let bad = |p: &[SolidParticle], c: SolidConfig| {
            TotalLagrangianSolid::<CubicSpline, D2>::new(material(), c, p).is_err()
        };
        assert!(bad(&particles, SolidConfig { smoothing_length: 0.0, ..config(dx) }));
        assert!(bad(&particles, SolidConfig { hourglass: f64::NAN, ..config(dx) }));
        assert!(bad(&particles, SolidConfig { courant: -1.0, ..config(dx) }));
        particles[3].volume = 0.0;
        assert!(bad(&particles, config(dx)));
        particles[3].volume = dx * dx;
        particles[5].position.x = f64::NAN;
        assert!(bad(&particles, config(dx)));
        particles[5].position = particles[6].position;
        assert!(matches!(
            TotalLagrangianSolid::<CubicSpline, D2>::new(material(), config(dx), &particles),
            Err(SpedError::CoincidentParticles { .. })
        ));
        let all_fixed: Vec<SolidParticle> =
            block::<D2>([4, 4, 1], dx, 0.0).into_iter().map(|p| SolidParticle { fixed: true, ..p }).collect();
        assert!(bad(&all_fixed, config(dx)));
    }
}
