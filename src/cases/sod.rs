//! The Sod (1978) shock tube with an ideal gas (γ = 1.4): left ρ = 1,
//! P = 1; right ρ = 0.125, P = 0.1; interface at x = 0.5; t = 0.2. The L1
//! error of the density over [0, 1] against the exact Riemann solution
//! (Toro 2009, *Riemann Solvers and Numerical Methods for Fluid Dynamics*,
//! §4.2–4.5). 1D, equal-mass particles (spacings in the ratio 1 : 8), the
//! density by summation, h following the density, Monaghan viscosity
//! α = 1, β = 2; the tube reaches from −0.5 to 1.5 so the free ends'
//! rarefactions do not reach [0, 1] by t = 0.2.

use sped::kernels::Kernel;
use sped::prelude::*;

const GAMMA: f64 = 1.4;
const LEFT: (f64, f64, f64) = (1.0, 0.0, 1.0);
const RIGHT: (f64, f64, f64) = (0.125, 0.0, 0.1);

/// The exact solution of the Riemann problem: (ρ, u, P) at `x` and `t` for
/// states `(ρ, u, P)` left and right of `x0`.
pub fn exact(x: f64, t: f64, x0: f64, left: (f64, f64, f64), right: (f64, f64, f64), gamma: f64) -> (f64, f64, f64) {
    let (rl, ul, pl) = left;
    let (rr, ur, pr) = right;
    let (cl, cr) = ((gamma * pl / rl).sqrt(), (gamma * pr / rr).sqrt());
    let g = gamma;
    // f_K(p) and its derivative (Toro eq. 4.6–4.7).
    let f = |p: f64, rk: f64, pk: f64, ck: f64| -> (f64, f64) {
        if p > pk {
            let a = 2.0 / ((g + 1.0) * rk);
            let b = (g - 1.0) / (g + 1.0) * pk;
            let s = (a / (p + b)).sqrt();
            ((p - pk) * s, s * (1.0 - 0.5 * (p - pk) / (p + b)))
        } else {
            let e = (g - 1.0) / (2.0 * g);
            (2.0 * ck / (g - 1.0) * ((p / pk).powf(e) - 1.0), (p / pk).powf(-(g + 1.0) / (2.0 * g)) / (rk * ck))
        }
    };
    let mut p = 0.5 * (pl + pr);
    for _ in 0..100 {
        let (fl, dl) = f(p, rl, pl, cl);
        let (fr, dr) = f(p, rr, pr, cr);
        let next = (p - (fl + fr + ur - ul) / (dl + dr)).max(1e-12);
        if (next - p).abs() < 1e-14 * p {
            p = next;
            break;
        }
        p = next;
    }
    let (fl, _) = f(p, rl, pl, cl);
    let (fr, _) = f(p, rr, pr, cr);
    let u = 0.5 * (ul + ur) + 0.5 * (fr - fl);
    let s = (x - x0) / t.max(f64::MIN_POSITIVE);
    let gm = (g - 1.0) / (g + 1.0);
    if s <= u {
        // Left of the contact.
        if p > pl {
            let shock = ul - cl * ((g + 1.0) / (2.0 * g) * p / pl + (g - 1.0) / (2.0 * g)).sqrt();
            if s < shock { left } else { (rl * (p / pl + gm) / (gm * p / pl + 1.0), u, p) }
        } else {
            let head = ul - cl;
            let cstar = cl * (p / pl).powf((g - 1.0) / (2.0 * g));
            let tail = u - cstar;
            if s < head {
                left
            } else if s > tail {
                (rl * (p / pl).powf(1.0 / g), u, p)
            } else {
                let c = 2.0 / (g + 1.0) * (cl + 0.5 * (g - 1.0) * (ul - s));
                let r = rl * (c / cl).powf(2.0 / (g - 1.0));
                (r, 2.0 / (g + 1.0) * (cl + 0.5 * (g - 1.0) * ul + s), pl * (c / cl).powf(2.0 * g / (g - 1.0)))
            }
        }
    } else if p > pr {
        let shock = ur + cr * ((g + 1.0) / (2.0 * g) * p / pr + (g - 1.0) / (2.0 * g)).sqrt();
        if s > shock { right } else { (rr * (p / pr + gm) / (gm * p / pr + 1.0), u, p) }
    } else {
        let head = ur + cr;
        let cstar = cr * (p / pr).powf((g - 1.0) / (2.0 * g));
        let tail = u + cstar;
        if s > head {
            right
        } else if s < tail {
            (rr * (p / pr).powf(1.0 / g), u, p)
        } else {
            let c = 2.0 / (g + 1.0) * (cr - 0.5 * (g - 1.0) * (ur - s));
            let r = rr * (c / cr).powf(2.0 / (g - 1.0));
            (r, 2.0 / (g + 1.0) * (-cr + 0.5 * (g - 1.0) * ur + s), pr * (c / cr).powf(2.0 * g / (g - 1.0)))
        }
    }
}

/// Result of one tube.
#[derive(Clone, Debug)]
pub struct SodResult {
    /// Particles left of the interface in [0, 0.5].
    pub resolution: usize,
    /// Particles in all.
    pub particles: usize,
    /// L1 error of the density over [0, 1].
    pub l1_density: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Run the tube with `n` particles in [0, 0.5] (the left state), kernel
/// `K` at `h = η m/ρ` with η for about `neighbours` neighbours, integrator
/// `I`, Courant factor `courant`.
pub fn run<K: Kernel, I: Integrator + Default>(
    n: usize,
    neighbours: f64,
    courant: f64,
) -> Result<SodResult, SpedError> {
    run_with_terms::<K, I, _>(
        n,
        neighbours,
        courant,
        Some(ArtificialViscosity { alpha: 1.0, beta: 2.0, epsilon: 0.01 }),
    )
}

/// [`run`] with the pair terms `terms` in place of the viscosity α = 1,
/// β = 2 (a viscosity switch, say).
pub fn run_with_terms<K: Kernel, I: Integrator + Default, T: PairTerm>(
    n: usize,
    neighbours: f64,
    courant: f64,
    terms: T,
) -> Result<SodResult, SpedError> {
    let dx_l = 0.5 / n as f64;
    let dx_r = 8.0 * dx_l;
    let mass = LEFT.0 * dx_l;
    let eta = smoothing_length_for_neighbours::<K, D1>(neighbours, 1.0);
    let mut particles = Particles::new();
    let mut push = |x: f64, (rho, _, p): (f64, f64, f64), dx: f64| {
        let mut init = ParticleInit::new(DVec3::new(x, 0.0, 0.0), mass, rho, eta * dx, 0);
        init.energy = p / ((GAMMA - 1.0) * rho);
        particles.push(init);
    };
    let mut x = 0.5 - 0.5 * dx_l;
    while x > -0.5 {
        push(x, LEFT, dx_l);
        x -= dx_l;
    }
    let mut x = 0.5 + 0.5 * dx_r;
    while x < 1.5 {
        push(x, RIGHT, dx_r);
        x += dx_r;
    }
    let total = particles.len();
    let eos = IdealGas::new(GAMMA, 1.0)?;
    let config = SphConfig {
        density: DensityMode::Summation,
        smoothing: SmoothingMode::FollowDensity { eta },
        artificial_stress: None,
        ..Default::default()
    };
    let mut control = TimeStepControl::default();
    control.courant = courant;
    let mut sim = SimulationBuilder::new(D1, K::default(), vec![Material::new("gas", eos, Fluid)], particles)
        .config(config)
        .terms(terms)
        .time_step(control)
        .integrator(I::default())
        .build()?;
    let summary = sim.run_until(0.2)?;
    let p = sim.particles();
    let (mut err, mut len) = (0.0, 0.0);
    for i in 0..p.len() {
        let x = p.position[i].x;
        if (0.0..=1.0).contains(&x) {
            let dv = p.mass[i] / p.density[i];
            err += (p.density[i] - exact(x, 0.2, 0.5, LEFT, RIGHT, GAMMA).0).abs() * dv;
            len += dv;
        }
    }
    Ok(SodResult {
        resolution: n,
        particles: total,
        l1_density: err / len,
        steps: summary.steps,
        wall_s: summary.wall_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_solution_has_toros_star_state() {
        // Toro (2009) Table 4.3, test 1: p* = 0.30313, u* = 0.92745;
        // ρ*L = 0.42632, ρ*R = 0.26557.
        let (r, u, p) = exact(0.5 + 0.5 * 0.2, 0.2, 0.5, LEFT, RIGHT, GAMMA);
        assert!((p - 0.30313).abs() < 1e-4 && (u - 0.92745).abs() < 1e-4, "{r} {u} {p}");
        assert!((r - 0.42632).abs() < 1e-4, "{r}");
        let (r, ..) = exact(0.5 + 1.2 * 0.2, 0.2, 0.5, LEFT, RIGHT, GAMMA);
        assert!((r - 0.26557).abs() < 1e-4, "{r}");
        assert_eq!(exact(0.0, 0.2, 0.5, LEFT, RIGHT, GAMMA), LEFT);
        assert_eq!(exact(1.0, 0.2, 0.5, LEFT, RIGHT, GAMMA), RIGHT);
    }
}
