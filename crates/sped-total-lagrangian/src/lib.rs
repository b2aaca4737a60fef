//! Total-Lagrangian SPH for elastic structures.
//!
//! The updated-Lagrangian solver ([`sped_core::Simulation`]) takes gradients in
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
//!   least squares, as in [`sped_core::KernelCorrection::Quadratic`], and
//!   with its basis and solver, [`sped_core::quadratic`]), exact
//!   for quadratic deformations also at free faces and corners;
//! - the material is hyperelastic ([`StVenantKirchhoff`] from
//!   `sped-rheology`: frame indifferent, so finite rotations of a bending
//!   plate cost no energy);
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
#![warn(missing_docs)]

use rayon::prelude::*;
use sped_core::quadratic::{MAX_BASIS, basis, basis_len, solve_normal};
use sped_core::snapshot::{PointData, write_csv_points, write_vtu_points};
use sped_core::{CellList, NeighbourSearch, Periodicity, SearchRadii, SpedError};
use sped_integrators::{Integrator, Leapfrog, StepLimit, StepLimits, System};
use sped_kernels::Kernel;
use sped_math::error::{require_non_negative, require_positive};
use sped_math::{DVec3, Dimension, SymTensor, Tensor3};
use sped_rheology::StVenantKirchhoff;
use std::marker::PhantomData;

#[cfg(test)]
mod tests;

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
    /// that rings the highest modes errs by a few per cent. (The explicit
    /// midpoint rule, `MidpointRk2`, has no stability interval for undamped
    /// modes: each grows by `(ω dt)⁴/8` per step, so use it only at small
    /// fractions, ≲ 0.1.)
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

/// An elastic structure in total-Lagrangian SPH (see the crate doc).
///
/// ```
/// use sped_kernels::CubicSpline;
/// use sped_math::{D2, DVec3};
/// use sped_rheology::StVenantKirchhoff;
/// use sped_total_lagrangian::*;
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
/// let mut solid = TotalLagrangianSolid::<D2, CubicSpline>::new(material, config, &particles).unwrap();
/// solid.deform(|_, x| DVec3::new(1.01 * x.x, x.y, 0.0)).unwrap();
/// let e0 = solid.energy();
/// for _ in 0..200 {
///     solid.step().unwrap();
/// }
/// // The sudden release rings the highest modes, where the leapfrog's
/// // energy error is ≈ (ω dt)²/8 ≈ 1 % at this Courant fraction.
/// assert!(e0.strain > 0.0 && (solid.energy().total() - e0.total()).abs() < 5e-2 * e0.total());
/// ```
///
/// The type parameters come in the order of [`sped_core::Simulation`]'s:
/// dimension `D`, kernel `K`, integrator `I`. The integrator is any of
/// `sped-integrators` (default [`Leapfrog`]), driven through the same
/// [`System`] interface as the SPH system.
#[derive(Clone, Debug)]
pub struct TotalLagrangianSolid<D: Dimension, K: Kernel, I: Integrator = Leapfrog> {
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
    integrator: I,
    /// The integrators' saved copy of positions and velocities.
    saved: (Vec<DVec3>, Vec<DVec3>),
    _model: PhantomData<(D, K)>,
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

impl<D: Dimension, K: Kernel, I: Integrator + Default> TotalLagrangianSolid<D, K, I> {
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
        search.build::<D>(&reference, SearchRadii::Uniform(K::SUPPORT * h), &Periodicity::NONE)?;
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
            integrator: I::default(),
            saved: (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]),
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

    /// One step of the integrator `I` with the constant time step.
    pub fn step(&mut self) -> Result<(), SpedError> {
        if self.energy_limit.is_some() && self.energy_reference.is_none() {
            self.energy_reference = Some(self.energy().total());
        }
        let dt = self.dt;
        let mut integrator = self.integrator.clone();
        integrator.step(self, self.time, dt)?;
        self.integrator = integrator;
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

    /// Writes the current state as VTU (ParaView) or, for a path ending in
    /// `.csv`, as CSV, atomically (temporary file, then rename). The fields:
    /// displacement, velocity, Cauchy stress, strain-energy density,
    /// hourglass-energy density, fixed flag.
    pub fn write_snapshot(&self, path: &std::path::Path) -> std::io::Result<()> {
        let displacement: Vec<DVec3> = self.position.iter().zip(&self.reference).map(|(x, x0)| *x - *x0).collect();
        let stress: Vec<SymTensor> = (0..self.len()).map(|i| self.cauchy_stress(i)).collect();
        let strain: Vec<f64> = self.particle_energy.iter().zip(&self.volume).map(|(e, v)| e.0 / v).collect();
        let hourglass: Vec<f64> = self.particle_energy.iter().zip(&self.volume).map(|(e, v)| e.1 / v).collect();
        let fixed: Vec<f64> = self.fixed.iter().map(|&f| f64::from(u8::from(f))).collect();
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

impl<D: Dimension, K: Kernel, I: Integrator + Default> System for TotalLagrangianSolid<D, K, I> {
    type Error = SpedError;
    fn derivatives(&mut self, _time: f64) -> Result<(), SpedError> {
        self.compute_forces()
    }
    fn drift(&mut self, dt: f64) {
        for ((x, v), &fixed) in self.position.iter_mut().zip(&self.velocity).zip(&self.fixed) {
            if !fixed {
                *x += *v * dt;
            }
        }
    }
    fn kick(&mut self, dt: f64) {
        for ((v, a), &fixed) in self.velocity.iter_mut().zip(&self.acceleration).zip(&self.fixed) {
            if !fixed {
                *v += *a * dt;
            }
        }
    }
    fn save(&mut self) {
        self.saved.0.copy_from_slice(&self.position);
        self.saved.1.copy_from_slice(&self.velocity);
    }
    fn drift_from_saved_mean(&mut self, dt: f64) {
        for (i, x) in self.position.iter_mut().enumerate() {
            if !self.fixed[i] {
                *x = self.saved.0[i] + (self.saved.1[i] + self.velocity[i]) * (0.5 * dt);
            }
        }
    }
    fn kick_from_saved(&mut self, dt: f64) {
        for (i, v) in self.velocity.iter_mut().enumerate() {
            if !self.fixed[i] {
                *v = self.saved.1[i] + self.acceleration[i] * dt;
            }
        }
    }
    /// The constant step, reported as a Courant limit (the solver does not
    /// adapt it: the stability limit was measured at construction).
    fn step_limits(&self) -> StepLimits {
        StepLimits { courant: StepLimit { value: self.dt, particle: 0 }, ..Default::default() }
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
