//! Unit tests of the total-Lagrangian solid.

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

fn check_quadratic_exactness<D: Dimension>(n: [usize; 3]) {
    let dx = 0.1;
    let particles = block::<D>(n, dx, 0.2);
    let mut solid = TotalLagrangianSolid::<D, CubicSpline>::new(material(), config(dx), &particles).unwrap();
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
fn potential<D: Dimension>(s: &TotalLagrangianSolid<D, CubicSpline>) -> f64 {
    let e = s.energy();
    e.strain + e.hourglass
}

fn check_forces_are_energy_gradient<D: Dimension>(n: [usize; 3]) {
    let dx = 0.1;
    let particles = block::<D>(n, dx, 0.2);
    let mut solid = TotalLagrangianSolid::<D, CubicSpline>::new(material(), config(dx), &particles).unwrap();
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
    let mut solid = TotalLagrangianSolid::<D3, CubicSpline>::new(material(), config(dx), &particles).unwrap();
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
        let mut solid =
            TotalLagrangianSolid::<D2, CubicSpline>::new(material(), SolidConfig { courant, ..config(dx) }, &particles)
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
    let mut solid = TotalLagrangianSolid::<D2, CubicSpline>::new(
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

/// The same body advanced by the explicit midpoint rule through the
/// integrators' `System` interface: momentum to round-off, energy to its
/// O(dt²) error at a small Courant fraction (its undamped modes grow by
/// (ω dt)⁴/8 per step, negligible here), and the leapfrog and midpoint
/// trajectories agree to the integrators' common O(dt²).
#[test]
fn midpoint_integrator_drives_the_solid() {
    let dx = 0.1;
    let particles = block::<D2>([8, 6, 1], dx, 0.1);
    let cfg = SolidConfig { courant: 0.1, ..config(dx) };
    let mut rk2 =
        TotalLagrangianSolid::<D2, CubicSpline, sped_integrators::MidpointRk2>::new(material(), cfg, &particles)
            .unwrap();
    let mut leap = TotalLagrangianSolid::<D2, CubicSpline>::new(material(), cfg, &particles).unwrap();
    let c_l = material().longitudinal_speed();
    for s in [&mut rk2 as &mut dyn SetVelocity, &mut leap] {
        s.spin(0.01 * c_l / (8.0 * dx));
    }
    let (p0, e0) = (rk2.momentum(), rk2.energy().total());
    for _ in 0..500 {
        rk2.step().unwrap();
        leap.step().unwrap();
    }
    let scale: f64 = rk2.velocities().iter().zip(rk2.masses()).map(|(v, m)| m * v.length()).sum();
    assert!((rk2.momentum() - p0).length() < 1e-12 * scale);
    let drift = (rk2.energy().total() - e0).abs() / e0;
    assert!(drift < 1e-3, "midpoint energy drift {drift:e}");
    let apart = rk2.positions().iter().zip(leap.positions()).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
    let moved =
        rk2.positions().iter().zip(rk2.reference_positions()).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
    assert!(apart < 1e-2 * moved, "leapfrog and midpoint {apart:e} apart after moving {moved:e}");
}

/// Sets a rigid spin about the origin on solids of either integrator.
trait SetVelocity {
    fn spin(&mut self, omega: f64);
}
impl<I: sped_integrators::Integrator + Default> SetVelocity for TotalLagrangianSolid<D2, CubicSpline, I> {
    fn spin(&mut self, omega: f64) {
        self.set_velocities(|_, x| DVec3::new(-x.y, x.x, 0.0) * omega);
    }
}

#[test]
fn parallel_equals_serial() {
    let dx = 0.1;
    let particles = block::<D3>([6, 5, 4], dx, 0.1);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut solid = TotalLagrangianSolid::<D3, CubicSpline>::new(material(), config(dx), &particles).unwrap();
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
    let mut solid = TotalLagrangianSolid::<D2, CubicSpline>::new(material(), config(dx), &particles).unwrap();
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
    let table = sped_core::SnapshotTable::read_csv(&dir.join("s.csv")).unwrap();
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
    let solid = TotalLagrangianSolid::<D2, CubicSpline>::new(material(), config(dx), &particles).unwrap();
    let worst = solid.accelerations().iter().map(|a| a.length()).fold(0.0, f64::max);
    // Round-off of F = I: E · 1e-15 / (ρ dx) ≈ 2e-8 m/s².
    assert!(worst < 1e-6, "largest acceleration at rest {worst:e}");
}

#[test]
fn invalid_input_is_rejected() {
    let dx = 0.1;
    let mut particles = block::<D2>([4, 4, 1], dx, 0.0);
    let bad =
        |p: &[SolidParticle], c: SolidConfig| TotalLagrangianSolid::<D2, CubicSpline>::new(material(), c, p).is_err();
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
        TotalLagrangianSolid::<D2, CubicSpline>::new(material(), config(dx), &particles),
        Err(SpedError::CoincidentParticles { .. })
    ));
    let all_fixed: Vec<SolidParticle> =
        block::<D2>([4, 4, 1], dx, 0.0).into_iter().map(|p| SolidParticle { fixed: true, ..p }).collect();
    assert!(bad(&all_fixed, config(dx)));
}
