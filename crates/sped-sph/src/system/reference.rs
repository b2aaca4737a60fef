//! The right-hand side against a naive reference (in the manner of SWIFT's
//! `test27cells`): random clouds with non-uniform smoothing lengths, two
//! materials, boundary particles and a sparse fragment, every pair term on
//! and each kernel correction in turn, evaluated by [`SphSystem`] and by an
//! O(N²) scalar loop written for clarity below, which finds its pairs by
//! testing every other particle (no neighbour lists), takes the kernel from
//! its shape function (not the fused lane forms) and sums in index order.
//!
//! The per-particle models (EOS, rheology, `correction_weight`) are those
//! of the solver: they are tested on their own; this test is about the pair
//! sums and how they are combined.

use super::stress_divergence::{conditioning_weight, correction_weight, stiffness};
use super::*;
use crate::config::{
    ArtificialStress, ArtificialViscosity, DensityMode, KernelCorrection, Periodicity, SignalSpeed, SphConfig,
};
use crate::neighbours::CellList;
use crate::particles::ParticleInit;
use crate::terms::{Xsph, standard_terms};
use sped_eos::LinearElastic;
use sped_gravity::NoGravity;
use sped_kernels::{CubicSpline, WendlandC4};
use sped_math::{D2, D3};
use sped_rheology::{HookeElastic, StressInput};

type Mat = Material<LinearElastic, HookeElastic>;

fn materials() -> Vec<Mat> {
    vec![
        Material::new("rock", LinearElastic::new(2700.0, 26.7e9).unwrap(), HookeElastic::new(22.7e9).unwrap()),
        Material::new("soft", LinearElastic::new(1800.0, 2.0e9).unwrap(), HookeElastic::new(0.8e9).unwrap()),
    ]
}

/// A deterministic generator of uniform numbers in [−½, ½).
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
    fn vec(&mut self, dim: usize) -> DVec3 {
        let mut v = DVec3::new(self.next(), self.next(), self.next());
        for a in dim..3 {
            v[a] = 0.0;
        }
        v
    }
}

/// A jittered lattice of `side^D` particles of spacing 1 (material 0 below
/// the middle plane, material 1 above, the bottom layer boundary), with
/// h = 1.3 (1 ± 0.25), density ±5 %, random velocities (including
/// compression, so the viscosity acts) and random deviatoric stresses (with
/// tensile principal parts, so the artificial stress acts); and a sparse
/// fragment of four particles apart from it (partial or no support).
fn cloud(dim: usize, side: usize, seed: u64) -> Particles<()> {
    let mut d = Draw(seed);
    let mut points = Vec::new();
    for k in 0..if dim == 3 { side } else { 1 } {
        for j in 0..side {
            for i in 0..side {
                let x = DVec3::new(i as f64, j as f64, k as f64) + d.vec(dim) * 0.3;
                points.push(x);
            }
        }
    }
    // (Within the lattice's x range, so that x can be made periodic.)
    let far = DVec3::new(1.0, side as f64 + 6.0, if dim == 3 { side as f64 + 6.0 } else { 0.0 });
    for o in [DVec3::ZERO, DVec3::X * 1.4, DVec3::Y * 1.5, DVec3::new(0.9, 0.9, 0.0)] {
        points.push(far + o + d.vec(dim) * 0.2);
    }
    // Material 0 first: the store is sorted by material.
    let mid = side as f64 / 2.0;
    points.sort_by_key(|x| x.y >= mid);
    let mut p = Particles::new();
    for x in points {
        let m = u32::from(x.y >= mid);
        let rho0 = if m == 0 { 2700.0 } else { 1800.0 };
        let rho = rho0 * (1.0 + 0.1 * d.next());
        let mut s =
            SymTensor { xx: d.next(), yy: d.next(), zz: d.next(), xy: d.next(), xz: d.next(), yz: d.next() } * 4e7;
        if dim == 2 {
            (s.xz, s.yz) = (0.0, 0.0);
        }
        p.push(ParticleInit {
            position: x,
            velocity: d.vec(dim) * 40.0 - x * 3.0,
            mass: rho,
            density: rho,
            energy: 1e4 * (1.0 + d.next()),
            deviatoric_stress: s,
            smoothing_length: 1.3 * (1.0 + 0.5 * d.next()),
            material: m,
            kind: if x.y < 0.5 { ParticleKind::Boundary } else { ParticleKind::Free },
            rheology_state: (),
        });
    }
    p
}

/// What the naive reference finds for one particle.
#[derive(Clone, Copy, Debug, Default)]
struct Rates {
    acceleration: DVec3,
    energy_rate: f64,
    density_rate: f64,
    stress_rate: SymTensor,
    xsph: DVec3,
    signal_speed: f64,
    /// Whether the particle has a tensile artificial stress and an
    /// approaching neighbour (so that the test covers both terms).
    artificial: bool,
    viscous: bool,
    /// The support weight of its moment matrix (1: full support).
    support: f64,
}

/// Kernel value and gradient factor (∇W = f x_ij) from the shape function:
/// `W = σ_d h^−d w(q)`, `∇W = σ_d h^−(d+2) (w'(q)/q) x_ij`.
fn kernel<K: Kernel>(dim: usize, r: f64, h: f64) -> (f64, f64) {
    let q = r / h;
    let s = K::normalisation(dim);
    (s * K::shape(q, dim) / h.powi(dim as i32), s * K::shape_derivative_over_q(q, dim) / h.powi(dim as i32 + 2))
}

fn outer(a: DVec3, b: DVec3) -> Tensor3 {
    let mut t = Tensor3::ZERO;
    for r in 0..3 {
        for c in 0..3 {
            t.m[r][c] = a[r] * b[c];
        }
    }
    t
}

/// The right-hand side of every particle by the equations of
/// `crate::lib`'s documentation, one pair at a time.
fn naive<D: Dimension, K: Kernel>(start: &Particles<()>, mats: &[Mat], config: &SphConfig) -> Vec<Rates> {
    let n = start.len();
    let dim = D::DIM;
    let (per, lengths) = (config.periodic, config.periodic.lengths());
    let sep = |a: DVec3, b: DVec3| if per.any() { per.minimum_image(a - b, lengths) } else { a - b };
    let inside = |i: usize, j: usize| {
        let p = start;
        j != i
            && sep(p.position[i], p.position[j]).length()
                < 0.5 * K::SUPPORT * (p.smoothing_length[i] + p.smoothing_length[j])
    };
    // Summation density: ρ_i = m_i W(0, h_i) + Σ_j m_j W(r_ij, h̄_ij).
    let mut p = start.clone();
    let summation = config.density == DensityMode::Summation;
    if summation {
        for i in 0..n {
            let mut rho = start.mass[i] * kernel::<K>(dim, 0.0, start.smoothing_length[i]).0;
            for j in (0..n).filter(|&j| inside(i, j)) {
                let h = 0.5 * (start.smoothing_length[i] + start.smoothing_length[j]);
                rho += start.mass[j] * kernel::<K>(dim, sep(start.position[i], start.position[j]).length(), h).0;
            }
            p.density[i] = rho;
        }
    }
    let p = &p;
    let correction = config.kernel_correction;
    let correct = matches!(
        correction,
        KernelCorrection::VelocityGradient | KernelCorrection::Full | KernelCorrection::Consistent
    );
    let consistent = correction == KernelCorrection::Consistent;
    let volume: Vec<f64> = (0..n).map(|i| p.mass[i] / p.density[i]).collect();
    let pairs = |i: usize| (0..n).filter(move |&j| inside(i, j));
    let hbar = |i: usize, j: usize| 0.5 * (p.smoothing_length[i] + p.smoothing_length[j]);

    // Pass 1: velocity gradient, its correction, the models, the stress.
    struct Own {
        sigma: SymTensor,
        sound: f64,
        l: Tensor3,
        stress_l: Tensor3,
        artificial: SymTensor,
        self_force: DVec3,
        stress_power: f64,
        density_rate: f64,
        stress_rate: SymTensor,
        signal_longitudinal: f64,
        support: f64,
    }
    let mut own = Vec::with_capacity(n);
    for i in 0..n {
        let (xi, vi, rho) = (p.position[i], p.velocity[i], p.density[i]);
        let mut plain = Tensor3::ZERO;
        let mut moment = Tensor3::ZERO;
        let mut volume_gradient = DVec3::ZERO;
        let mut weight_sum = 0.0;
        for j in pairs(i) {
            let x = sep(xi, p.position[j]);
            let (_, f) = kernel::<K>(dim, x.length(), hbar(i, j));
            plain = plain.add(&outer(p.velocity[j] - vi, x * f).scaled(volume[j]));
            moment = moment.add(&outer(x, x).scaled(-volume[j] * f));
            volume_gradient += x * (f * volume[j]);
            weight_sum -= volume[j] * f;
        }
        if correction == KernelCorrection::Quadratic {
            let mut fit = crate::quadratic::Fit::new(dim, 1.0 / p.smoothing_length[i]);
            for j in pairs(i) {
                let x = sep(xi, p.position[j]);
                let (w, _) = kernel::<K>(dim, x.length(), hbar(i, j));
                fit.add(-x, p.mass[j] * w, p.velocity[j] - vi);
            }
            plain = fit.solve();
        }
        // L = w M⁻¹ + (1 − w) I with the support weight w (I where the
        // moment matrix is not inverted); in the consistent form the
        // deviatoric stress acts through w M⁻¹ alone where w < 1.
        let (mut l, mut deviatoric_l, mut full_support) = (IDENTITY3, Tensor3::ZERO, false);
        let m = moment.symmetric();
        let a = stiffness(&m, weight_sum, p.smoothing_length[i]);
        let w = correction_weight::<D>(&m);
        if correct
            && w > 0.0
            && let Some(inv) = moment.inverse_block(dim)
        {
            let w = w.min(conditioning_weight::<D>(&m, &inv, a));
            full_support = w >= 1.0;
            l = if full_support { inv } else { inv.scaled(w).add(&IDENTITY3.scaled(1.0 - w)) };
            deviatoric_l = if full_support { Tensor3::ZERO } else { inv.scaled(w) };
        }
        let grad = if correct { plain.matmul(&l) } else { plain };
        let mat = &mats[p.material[i] as usize];
        let eos = mat.eos.evaluate(rho, p.energy[i]);
        let input = StressInput {
            density: rho,
            energy: p.energy[i],
            pressure: eos.pressure,
            sound_speed: eos.sound_speed,
            strain_rate: grad.symmetric(),
            rotation_rate: grad.antisymmetric(),
            smoothing_length: p.smoothing_length[i],
        };
        let (mut s, mut state, mut rate) = (p.deviatoric_stress[i], (), ());
        let resp = mat.rheology.evaluate(&input, &mut s, &mut state, &mut rate);
        let dev = resp.deviatoric_stress;
        let sigma = dev - SymTensor::diagonal(resp.pressure);
        let (stress_l, stress_power) = if !consistent {
            (Tensor3::ZERO, 0.0)
        } else if full_support {
            (sigma.to_tensor3().matmul(&l), sigma.double_dot_full(&grad) / rho)
        } else {
            (
                l.scaled(-resp.pressure).add(&dev.to_tensor3().matmul(&deviatoric_l)),
                (dev.double_dot_full(&plain.matmul(&deviatoric_l)) - resp.pressure * grad.trace()) / rho,
            )
        };
        // Gray et al. (2001): −ε/ρ² times the tensile part of σ, from its
        // eigen-decomposition.
        let artificial = match config.artificial_stress {
            Some(a) => {
                let (values, vectors) = sigma.eigen();
                SymTensor::from_eigen(values.map(|v| v.max(0.0)), vectors) * (-a.epsilon / (rho * rho))
            }
            None => SymTensor::ZERO,
        };
        own.push(Own {
            sigma,
            sound: eos.sound_speed,
            l,
            stress_l,
            artificial,
            self_force: stress_l.dot(volume_gradient) / rho,
            stress_power,
            density_rate: if summation { 0.0 } else { -rho * grad.trace() },
            stress_rate: resp.stress_rate,
            signal_longitudinal: match config.signal_speed {
                SignalSpeed::Longitudinal => mat.speeds(eos.sound_speed, rho, eos.pressure, p.energy[i], &()).1,
                SignalSpeed::Bulk => eos.sound_speed,
            },
            support: w,
        });
    }

    // Pass 2: momentum, energy, viscosity, artificial stress, XSPH.
    (0..n)
        .map(|i| {
            let (xi, vi, rho_i) = (p.position[i], p.velocity[i], p.density[i]);
            let o = &own[i];
            let mut r = Rates {
                density_rate: o.density_rate,
                stress_rate: o.stress_rate,
                artificial: o.artificial != SymTensor::ZERO,
                support: o.support,
                ..Default::default()
            };
            let mut mu_max = 0.0f64;
            let mut neighbours_stress = DVec3::ZERO;
            for j in pairs(i) {
                let (x, v) = (sep(xi, p.position[j]), vi - p.velocity[j]);
                let (rho_j, m_j, h) = (p.density[j], p.mass[j], hbar(i, j));
                let (w, f) = kernel::<K>(dim, x.length(), h);
                let mut gw = x * f;
                if correction == KernelCorrection::Full {
                    gw = o.l.transposed().add(&own[j].l.transposed()).dot(gw) * 0.5;
                }
                let mut t = if consistent {
                    neighbours_stress += own[j].stress_l.scaled(volume[j]).dot(gw);
                    SymTensor::ZERO
                } else {
                    o.sigma * (1.0 / (rho_i * rho_i)) + own[j].sigma * (1.0 / (rho_j * rho_j))
                };
                if let Some(a) = config.artificial_stress {
                    let fij = K::shape(x.length() / h, dim) / K::shape(a.spacing_over_h, dim);
                    t += (o.artificial + own[j].artificial) * fij.powi(a.exponent);
                }
                let mut force = t.dot(gw);
                if let Some(visc) = config.viscosity {
                    // Monaghan (1992): Π = (−α c̄ μ + β μ²)/ρ̄ for
                    // approaching pairs, μ = h̄ v·x/(x² + ε h̄²).
                    let mu = h * v.dot(x).min(0.0) / (x.length_squared() + visc.epsilon * h * h);
                    let c_bar = 0.5 * (o.sound + own[j].sound);
                    let pi = (-visc.alpha * c_bar * mu + visc.beta * mu * mu) / (0.5 * (rho_i + rho_j));
                    force -= gw * pi;
                    mu_max = mu_max.max(-mu);
                }
                r.acceleration += force * m_j;
                r.energy_rate -= 0.5 * m_j * v.dot(force);
                if let Some(e) = config.xsph {
                    r.xsph -= v * (2.0 * e * m_j * w / (rho_i + rho_j));
                }
            }
            if consistent {
                r.acceleration += neighbours_stress / rho_i + o.self_force;
                r.energy_rate += o.stress_power;
            }
            if p.kind[i] != ParticleKind::Free {
                (r.acceleration, r.xsph) = (DVec3::ZERO, DVec3::ZERO);
            }
            let (alpha, beta) = config.viscosity.map_or((0.0, 0.0), |v| (v.alpha, v.beta));
            r.signal_speed = o.signal_longitudinal + 1.2 * (alpha * o.sound + beta * mu_max);
            r.viscous = mu_max > 0.0;
            r
        })
        .collect()
}

fn compare<D: Dimension, K: Kernel>(side: usize, seed: u64) {
    // The continuity equation, summation density, and x periodic over the
    // lattice's width (pairs across the seam by the minimum image).
    let periodic_x = Periodicity::NONE.with_axis(0, -0.5, side as f64 - 0.5);
    for (density, periodic) in [
        (DensityMode::Continuity, Periodicity::NONE),
        (DensityMode::Summation, Periodicity::NONE),
        (DensityMode::Continuity, periodic_x),
    ] {
        for correction in [
            KernelCorrection::None,
            KernelCorrection::VelocityGradient,
            KernelCorrection::Full,
            KernelCorrection::Consistent,
            KernelCorrection::Quadratic,
        ] {
            for (viscosity, artificial, xsph) in [
                (
                    Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
                    Some(ArtificialStress::gray(1.0 / 1.3)),
                    Some(0.5),
                ),
                (None, None, None),
            ] {
                let config = SphConfig {
                    density,
                    periodic,
                    kernel_correction: correction,
                    viscosity,
                    artificial_stress: artificial,
                    xsph,
                    // The bulk signal speed with the terms, the longitudinal
                    // without: both against the naive loop.
                    signal_speed: if viscosity.is_some() { SignalSpeed::Bulk } else { SignalSpeed::Longitudinal },
                    ..SphConfig::default()
                }
                .resolved(true);
                let particles = cloud(D::DIM, side, seed);
                let start = particles.clone();
                let split = particles.material.iter().take_while(|&&m| m == 0).count();
                let ranges = vec![0..split, split..particles.len()];
                let system = evaluate::<D, K, _>(particles.clone(), &ranges, config, standard_terms(&config));
                // The same terms composed at compile time (no run-time
                // switch): the same bits.
                let same = match (viscosity, artificial, xsph) {
                    (Some(v), Some(a), Some(epsilon)) => {
                        bits(&evaluate::<D, K, _>(particles, &ranges, config, (v, a, Xsph { epsilon })))
                    }
                    _ => bits(&evaluate::<D, K, _>(particles, &ranges, config, ())),
                };
                assert!(bits(&system) == same, "compile-time terms differ from the standard set");
                let want = naive::<D, K>(&start, &materials(), &system.config);
                let case = format!(
                    "{}D {}, {density:?}, periodic {}, {correction:?}, terms {}",
                    D::DIM,
                    K::NAME,
                    periodic.any(),
                    viscosity.is_some()
                );
                // Each field's largest difference over its own scale (its
                // largest magnitude over all particles: pair sums cancel, so
                // a particle's own value is no scale for its round-off).
                let worst = |diff: &dyn Fn(usize) -> (f64, f64)| {
                    let (d, scale) =
                        (0..want.len()).map(diff).fold((0.0f64, 0.0f64), |(d, s), (a, b)| (d.max(a), s.max(b)));
                    d / scale.max(f64::MIN_POSITIVE)
                };
                let (p1, p2, r) = (&system.pass1, &system.pass2, &want);
                let errors = [
                    (
                        "acceleration",
                        worst(&|i| ((system.acceleration[i] - r[i].acceleration).length(), r[i].acceleration.length())),
                    ),
                    ("energy rate", worst(&|i| ((p2[i].energy_rate - r[i].energy_rate).abs(), r[i].energy_rate.abs()))),
                    (
                        "density rate",
                        worst(&|i| ((p1[i].density_rate - r[i].density_rate).abs(), r[i].density_rate.abs())),
                    ),
                    (
                        "stress rate",
                        worst(&|i| ((p1[i].stress_rate - r[i].stress_rate).norm(), r[i].stress_rate.norm())),
                    ),
                    ("XSPH", worst(&|i| ((p2[i].drift - r[i].xsph).length(), r[i].xsph.length()))),
                    (
                        "signal speed",
                        worst(&|i| ((p2[i].signal_speed - r[i].signal_speed).abs(), r[i].signal_speed.abs())),
                    ),
                ];
                for (field, e) in errors {
                    // Sums of ~30–70 terms of one sign pattern, in another order
                    // and with the kernel from another formula: a few ulp times
                    // the number of terms times the cancellation, well below 1e-12.
                    assert!(e < 1e-12, "{case}: {field} differs by {e:e} of its scale");
                }
                if viscosity.is_some() {
                    let count = |f: fn(&Rates) -> bool| want.iter().filter(|r| f(r)).count();
                    let (a, v) = (count(|r| r.artificial), count(|r| r.viscous));
                    assert!(
                        a > want.len() / 10 && v > want.len() / 2,
                        "{case}: artificial stress at {a}, viscosity at {v}"
                    );
                    assert!(want.iter().any(|r| r.xsph != DVec3::ZERO));
                    // The two signal speeds differ by `c_L − c` alone (the
                    // test's rock has its full shear modulus everywhere).
                    let long = SphConfig { signal_speed: SignalSpeed::Longitudinal, ..config };
                    let other = evaluate::<D, K, _>(start.clone(), &ranges, long, standard_terms(&long));
                    for i in 0..want.len() {
                        let gap = other.pass2[i].signal_speed - p2[i].signal_speed;
                        let want_gap = p1[i].longitudinal_speed - system.particles.sound_speed[i];
                        assert!(want_gap > 0.0, "{case}: c_L {} <= c", p1[i].longitudinal_speed);
                        assert!(
                            (gap - want_gap).abs() <= 1e-12 * other.pass2[i].signal_speed,
                            "{case}: {gap} vs {want_gap}"
                        );
                    }
                }
                // The fragment is sparse enough that its correction is partial
                // or off (with the continuity equation: summation gives its
                // few particles a low density, large volumes, full support).
                let quality: Vec<f64> = want[want.len() - 4..].iter().map(|r| r.support).collect();
                if density == DensityMode::Continuity {
                    assert!(quality.iter().any(|&q| q < 1.0), "{case}: the fragment has full support {quality:?}");
                }
            }
        }
    }
}

/// The models of the test's scenes.
type TestModels<D, K, T> =
    crate::Models<D, K, LinearElastic, HookeElastic, NoGravity, sped_integrators::Leapfrog, CellList, T>;

/// A system of the test's materials, evaluated once.
fn evaluate<D: Dimension, K: Kernel, T: PairTerm>(
    particles: Particles<()>,
    ranges: &[Range<usize>],
    config: SphConfig,
    terms: T,
) -> SphSystem<TestModels<D, K, T>> {
    let mut system =
        SphSystem::new(particles, materials(), ranges.to_vec(), config, NoGravity, CellList::default(), terms);
    system.derivatives(0.0).unwrap();
    system
}

/// Every rate an evaluation leaves, as bits.
fn bits<S: Scheme>(s: &SphSystem<S>) -> Vec<u64> {
    let v = |x: DVec3| [x.x, x.y, x.z];
    let t = |t: SymTensor| [t.xx, t.yy, t.zz, t.xy, t.xz, t.yz];
    let mut out = Vec::new();
    for i in 0..s.acceleration.len() {
        let (p1, p2) = (&s.pass1[i], &s.pass2[i]);
        out.extend(v(s.acceleration[i]).iter().chain(&v(p2.drift)).chain(&t(p1.stress_rate)).map(|x| x.to_bits()));
        out.extend([p1.density_rate, p1.longitudinal_speed, p2.energy_rate, p2.signal_speed].map(f64::to_bits));
    }
    out
}

#[test]
fn passes_equal_a_naive_reference_in_3d() {
    compare::<D3, CubicSpline>(8, 11);
}

#[test]
fn passes_equal_a_naive_reference_in_2d() {
    compare::<D2, WendlandC4>(12, 5);
}
