//! Helpers to lay out particles.

use crate::particles::{ParticleInit, ParticleKind, Particles};
use sped_eos::EquationOfState;
use sped_math::{DVec3, Dimension, ParameterError};
use sped_rheology::RheologyState;

/// Cell-centred points of a square (2D) or cubic (3D) lattice of spacing
/// `dx` inside the box `[lo, hi)` that satisfy `inside`. Unused axes are 0.
/// A box an integer number of spacings wide is filled exactly: the first
/// row sits `dx/2` inside `lo`, the last `dx/2` inside `hi`. Otherwise the
/// rows whose centres lie in the box are kept (never a point outside it),
/// and a box narrower than `dx/2` holds none.
pub fn lattice<D: Dimension>(lo: DVec3, hi: DVec3, dx: f64, inside: impl Fn(DVec3) -> bool) -> Vec<DVec3> {
    // Centres `lo + (i + ½) dx < hi` (with a round-off allowance of 1e-9
    // spacings, so that an integer width keeps its last row).
    let count = |k: usize| -> usize {
        if k < D::DIM { ((hi[k] - lo[k]) / dx - 0.5 - 1e-9).ceil().max(0.0) as usize } else { 1 }
    };
    let (nx, ny, nz) = (count(0), count(1), count(2));
    let mut out = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut p = DVec3::new(
                    lo.x + (i as f64 + 0.5) * dx,
                    lo.y + (j as f64 + 0.5) * dx,
                    lo.z + (k as f64 + 0.5) * dx,
                );
                for a in D::DIM..3 {
                    p[a] = 0.0;
                }
                if inside(p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// Append a body: one particle per point, mass `ρ dx^d`, the given
/// smoothing length, material and kind; `init` may then set velocity,
/// stress or energy per particle.
pub fn add_body<D: Dimension, S: RheologyState>(
    particles: &mut Particles<S>,
    points: &[DVec3],
    dx: f64,
    density: f64,
    smoothing_length: f64,
    material: u32,
    kind: ParticleKind,
    mut init: impl FnMut(&mut ParticleInit<S>),
) {
    let mass = density * D::pow(dx);
    for &x in points {
        let mut p = ParticleInit::new(x, mass, density, smoothing_length, material);
        p.kind = kind;
        init(&mut p);
        particles.push(p);
    }
}

/// Points of a hexagonal close packing inside the ball of `radius` about
/// `centre`, with one point per volume `dx³` (nearest-neighbour distance
/// `2^{1/6} dx`), so [`add_body`] with the same `dx` gives each particle
/// mass `ρ dx³` and the body its mass `ρ V`. The lattice has a point at the
/// centre; its close-packed layers are normal to z.
pub fn hcp_ball(centre: DVec3, radius: f64, dx: f64) -> Vec<DVec3> {
    let a = dx * 2f64.powf(1.0 / 6.0);
    let (sx, sy, sz) = (a, a * 3f64.sqrt() / 2.0, a * (2.0f64 / 3.0).sqrt());
    let n = (radius / sy).ceil() as i64 + 2;
    let mut out = Vec::new();
    for k in -n..=n {
        let layer = k.rem_euclid(2);
        for j in -n..=n {
            for i in -n..=n {
                let p = DVec3::new(
                    (i as f64 + 0.5 * (j.rem_euclid(2) as f64) + 0.5 * layer as f64) * sx,
                    (j as f64 + layer as f64 / 3.0) * sy,
                    k as f64 * sz,
                );
                if p.length_squared() <= radius * radius {
                    out.push(centre + p);
                }
            }
        }
    }
    out
}

/// Pressure at radius `r` inside a self-gravitating uniform sphere of
/// density `density` and radius `radius`: `P = (2/3) π G ρ² (R² − r²)`
/// (0 outside).
pub fn uniform_sphere_pressure(density: f64, radius: f64, r: f64, gravitational_constant: f64) -> f64 {
    (2.0 / 3.0 * std::f64::consts::PI * gravitational_constant * density * density * (radius * radius - r * r)).max(0.0)
}

/// The density at which `eos` gives `pressure` at specific energy `energy`,
/// by bisection on `[ρ0/2, 4ρ0]` (pressure increases with density there for
/// every equation of state of sped); relative accuracy 1e-14.
pub fn density_at_pressure<E: EquationOfState>(eos: &E, pressure: f64, energy: f64) -> Result<f64, ParameterError> {
    let rho0 = eos.reference_density();
    let (mut lo, mut hi) = (0.5 * rho0, 4.0 * rho0);
    let f = |rho: f64| eos.evaluate(rho, energy).pressure - pressure;
    if !(f(lo) <= 0.0 && f(hi) >= 0.0) {
        return Err(ParameterError::new(
            "density_at_pressure",
            "pressure",
            pressure,
            "reachable between ρ0/2 and 4ρ0 at the given energy",
        ));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * rho0 {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Append a uniform sphere in hydrostatic equilibrium under its own gravity
/// (Newtonian, constant `gravitational_constant`): the [`hcp_ball`]
/// points, each particle's density chosen so that `eos` gives the pressure
/// of [`uniform_sphere_pressure`] at its radius (energy `energy`), zero
/// deviatoric stress, so the pressure alone carries the load. The particle
/// mass is `ρ0 dx³`: the compression is tiny for rock (δρ/ρ0 ≈ 1e-4 at the
/// centre of a 50 km basalt body), so the mean density is ρ0 to that order.
/// Such a body must be run with the continuity equation for the density
/// ([`crate::DensityMode::Continuity`]): the summation density's error at
/// the surface (~10 %) is a thousand times the compression it must hold.
/// `init` may then set velocity or state per particle.
pub fn add_hydrostatic_sphere<S: RheologyState, E: EquationOfState>(
    particles: &mut Particles<S>,
    eos: &E,
    centre: DVec3,
    radius: f64,
    dx: f64,
    smoothing_length: f64,
    energy: f64,
    material: u32,
    gravitational_constant: f64,
    mut init: impl FnMut(&mut ParticleInit<S>),
) -> Result<usize, ParameterError> {
    sped_math::error::require_positive("add_hydrostatic_sphere", "radius", radius)?;
    sped_math::error::require_positive("add_hydrostatic_sphere", "dx", dx)?;
    sped_math::error::require_positive("add_hydrostatic_sphere", "smoothing_length", smoothing_length)?;
    let rho0 = eos.reference_density();
    let points = hcp_ball(centre, radius, dx);
    let mass = rho0 * dx * dx * dx;
    for &x in &points {
        let r = (x - centre).length();
        let pressure = uniform_sphere_pressure(rho0, radius, r, gravitational_constant);
        let rho = density_at_pressure(eos, pressure, energy)?;
        let mut p = ParticleInit::new(x, mass, rho, smoothing_length, material);
        p.energy = energy;
        init(&mut p);
        particles.push(p);
    }
    Ok(points.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::{D2, D3};

    #[test]
    fn lattice_fills_box_exactly() {
        let pts = lattice::<D2>(DVec3::ZERO, DVec3::new(1.0, 0.2, 0.0), 0.02, |_| true);
        assert_eq!(pts.len(), 50 * 10);
        assert!(pts.iter().all(|p| p.z == 0.0));
        let pts = lattice::<D3>(DVec3::ZERO, DVec3::splat(1.0), 0.25, |p| p.x < 0.5);
        assert_eq!(pts.len(), 2 * 4 * 4);
    }

    #[test]
    fn lattice_never_places_a_point_outside_its_box() {
        // A 0.4 m box at spacing 10 holds no centre (it got one at (5, 5, 5)).
        assert!(lattice::<D3>(DVec3::ZERO, DVec3::splat(0.4), 10.0, |_| true).is_empty());
        // Fractional widths: the rows whose centres fit, every point inside.
        for (width, rows) in [(2.4, 2), (2.5, 2), (2.6, 3), (3.0, 3), (0.3 / 0.1, 3), (0.7 / 0.1, 7)] {
            let hi = DVec3::new(width, 1.0, 1.0);
            let pts = lattice::<D3>(DVec3::ZERO, hi, 1.0, |_| true);
            assert_eq!(pts.len(), rows, "width {width}");
            assert!(pts.iter().all(|p| p.x >= 0.0 && p.x < width), "width {width}");
        }
    }

    #[test]
    fn hcp_ball_has_one_point_per_dx_cubed() {
        let pts = hcp_ball(DVec3::ZERO, 10.0, 1.0);
        let volume = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
        // Surface cells are cut: the count matches the volume to O(dx/R).
        assert!((pts.len() as f64 / volume - 1.0).abs() < 0.03, "{}", pts.len());
        let mut dmin = f64::INFINITY;
        for (i, a) in pts.iter().enumerate().take(200) {
            for b in &pts[i + 1..] {
                dmin = dmin.min((*a - *b).length());
            }
        }
        assert!((dmin - 2f64.powf(1.0 / 6.0)).abs() < 1e-9, "{dmin}");
        assert!(pts.contains(&DVec3::ZERO));
    }

    #[test]
    fn hydrostatic_density_inverts_the_eos() {
        let eos = sped_eos::Tillotson::new(sped_eos::TillotsonParameters::BASALT).unwrap();
        let pc = uniform_sphere_pressure(2700.0, 50e3, 0.0, 6.674e-11);
        // The seed's central pressure of a 50 km basalt body.
        assert!((pc / 2.55e6 - 1.0).abs() < 2e-3, "{pc}");
        let rho = density_at_pressure(&eos, pc, 0.0).unwrap();
        assert!((eos.evaluate(rho, 0.0).pressure / pc - 1.0).abs() < 1e-9);
        assert!((rho / 2700.0 - 1.0 - pc / 26.7e9).abs() < 1e-6);
        assert!(density_at_pressure(&eos, 1e14, 0.0).is_err());
    }
}
