//! Gravitational softening consistent with the SPH kernel.
//!
//! A particle of mass `m` is a smoothed mass distribution `m W(r, h)`, so
//! the field it makes is that of the mass enclosed within `r`
//! (Price & Monaghan 2007, MNRAS 374, 1347, eq. 13–15):
//! `g(r) = −G m M(q)/r²`, `M(q) = 4π σ₃ ∫₀^q f(s) s² ds`, `q = r/h`,
//! and the potential `φ(r) = −G m ψ(q)/h` with
//! `ψ(q) = 1/κ + ∫_q^κ M(s)/s² ds` inside the support and `1/q` beyond it.
//! For a pair with different smoothing lengths the force and potential are
//! the mean of the two (their eq. 20), which keeps the pair force
//! antisymmetric, so momentum is conserved by direct summation.
//!
//! The two functions are tabulated once per kernel (2048 intervals over
//! `[0, κ]`, integrated with Simpson's rule on 16 sub-intervals each) and
//! interpolated linearly; the tabulation error is below 1e-7 relative
//! (tested against the closed form of the cubic spline).

use sped_kernels::Kernel;
use std::fmt;
use std::sync::Arc;

const INTERVALS: usize = 2048;

/// Tables of `M(q)/q³` and `ψ(q)` for one kernel.
#[derive(Clone)]
pub struct KernelSoftening {
    support: f64,
    inv_dq: f64,
    /// `M(q)/q³` at `q_k = k κ / INTERVALS` (finite at 0).
    force: Arc<[f64]>,
    /// `ψ(q)` at the same nodes.
    potential: Arc<[f64]>,
    name: &'static str,
}

impl fmt::Debug for KernelSoftening {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("KernelSoftening").field("kernel", &self.name).field("support", &self.support).finish()
    }
}

impl KernelSoftening {
    /// Tabulate the softened force and potential of kernel `K` in 3D.
    pub fn new<K: Kernel>() -> Self {
        let kappa = K::SUPPORT;
        let sigma = K::normalisation(3);
        let dq = kappa / INTERVALS as f64;
        let density = |s: f64| 4.0 * std::f64::consts::PI * sigma * K::shape(s, 3) * s * s;
        // Enclosed mass M(q_k) by Simpson's rule on each interval.
        let sub = 16;
        let simpson = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| -> f64 {
            let hs = (b - a) / sub as f64;
            let mut s = f(a) + f(b);
            for k in 1..sub {
                s += f(a + k as f64 * hs) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            s * hs / 3.0
        };
        let mut mass = vec![0.0; INTERVALS + 1];
        for k in 1..=INTERVALS {
            let (a, b) = ((k - 1) as f64 * dq, k as f64 * dq);
            mass[k] = mass[k - 1] + simpson(a, b, &density);
        }
        // Renormalise so M(κ) = 1 exactly (the kernel integrates to 1 up to
        // the quadrature error, ~1e-12).
        let total = mass[INTERVALS];
        for m in &mut mass {
            *m /= total;
        }
        let enclosed = |s: f64| -> f64 {
            let x = (s / dq).min(INTERVALS as f64);
            let k = (x as usize).min(INTERVALS - 1);
            // Within an interval the mass is smooth; integrate density from
            // the node for accuracy instead of interpolating.
            mass[k] + simpson(k as f64 * dq, s, &density) / total
        };
        let mut force = vec![0.0; INTERVALS + 1];
        force[0] = 4.0 * std::f64::consts::PI * sigma * K::shape(0.0, 3) / 3.0 / total;
        for k in 1..=INTERVALS {
            let q = k as f64 * dq;
            force[k] = mass[k] / (q * q * q);
        }
        // ψ(q) = 1/κ + ∫_q^κ M(s)/s² ds, integrated inwards; at q = 0 the
        // integrand tends to 0 (M ∝ s³).
        let integrand = |s: f64| if s == 0.0 { 0.0 } else { enclosed(s) / (s * s) };
        let mut potential = vec![0.0; INTERVALS + 1];
        potential[INTERVALS] = 1.0 / kappa;
        for k in (0..INTERVALS).rev() {
            let (a, b) = (k as f64 * dq, (k + 1) as f64 * dq);
            potential[k] = potential[k + 1] + simpson(a, b, &integrand);
        }
        Self { support: kappa, inv_dq: 1.0 / dq, force: force.into(), potential: potential.into(), name: K::NAME }
    }

    /// Support radius κ in units of h: beyond `κh` gravity is Newtonian.
    pub fn support(&self) -> f64 {
        self.support
    }

    /// `M(q)/q³` and `ψ(q)` for `q = r/h < κ`, linearly interpolated.
    #[inline(always)]
    fn lookup(&self, q: f64) -> (f64, f64) {
        let x = q * self.inv_dq;
        let k = (x as usize).min(INTERVALS - 1);
        let t = x - k as f64;
        let f = self.force[k] + t * (self.force[k + 1] - self.force[k]);
        let p = self.potential[k] + t * (self.potential[k + 1] - self.potential[k]);
        (f, p)
    }

    /// `∂/∂h [ψ(r/h)/h] = −(ψ(q) − q² M(q)/q³)/h²` at `q = r/h` (zero
    /// beyond the support, where the potential is `1/r`): how the softened
    /// potential of a pair deepens as `h` shrinks (`ψ' = −M/q²`).
    #[inline(always)]
    pub fn potential_h_derivative(&self, r: f64, h: f64) -> f64 {
        if r >= self.support * h {
            return 0.0;
        }
        let hinv = 1.0 / h;
        let q = r * hinv;
        let (f, p) = self.lookup(q);
        -(p - q * q * f) * hinv * hinv
    }

    /// Force factor `g` and potential factor `ψ` of one pair at separation
    /// `r`, smoothing lengths `hi`, `hj`: acceleration of i is
    /// `−G m_j (x_i − x_j) g`, its potential `−G m_j ψ`. Newtonian
    /// (`1/r³`, `1/r`) beyond both supports.
    #[inline(always)]
    pub fn pair(&self, r: f64, hi: f64, hj: f64) -> (f64, f64) {
        let kappa = self.support;
        let one = |h: f64| -> (f64, f64) {
            if r >= kappa * h {
                let rinv = 1.0 / r;
                (rinv * rinv * rinv, rinv)
            } else {
                let hinv = 1.0 / h;
                let (f, p) = self.lookup(r * hinv);
                (f * hinv * hinv * hinv, p * hinv)
            }
        };
        let (fi, pi) = one(hi);
        if hi == hj {
            return (fi, pi);
        }
        let (fj, pj) = one(hj);
        (0.5 * (fi + fj), 0.5 * (pi + pj))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_kernels::{CubicSpline, Gaussian, WendlandC2, WendlandC4};

    #[test]
    fn potential_h_derivative_is_the_derivative_of_the_potential() {
        // Central differences of the pair potential in h, step 1e-4 h: the
        // truncation error is ~1e-8, the tables' interpolation error ~1e-7
        // relative; 1e-4 bounds both.
        let soft = KernelSoftening::new::<CubicSpline>();
        for &r in &[0.05, 0.3, 0.7, 1.0, 1.5, 1.9, 2.5] {
            let h = 1.0;
            let phi = |h: f64| soft.pair(r, h, h).1;
            let dh = 1e-4;
            let fd = (phi(h + dh) - phi(h - dh)) / (2.0 * dh);
            let exact = soft.potential_h_derivative(r, h);
            assert!((fd - exact).abs() < 1e-4 * (1.0 + exact.abs()), "r = {r}: {fd} vs {exact}");
            if r >= 2.0 {
                assert_eq!(exact, 0.0);
            } else {
                assert!(exact < 0.0, "a smaller h deepens the potential: {exact}");
            }
        }
    }

    /// Closed-form softened force M(q)/q² and potential of the cubic spline
    /// (Price & Monaghan 2007, eqs. A1–A2).
    fn cubic_exact(q: f64) -> (f64, f64) {
        if q < 1.0 {
            let m = 4.0 / 3.0 * q.powi(3) - 6.0 / 5.0 * q.powi(5) + 0.5 * q.powi(6);
            let psi = -(2.0 / 3.0 * q * q - 3.0 / 10.0 * q.powi(4) + q.powi(5) / 10.0 - 7.0 / 5.0);
            (m / q.powi(3), psi)
        } else if q < 2.0 {
            let m = 8.0 / 3.0 * q.powi(3) - 3.0 * q.powi(4) + 6.0 / 5.0 * q.powi(5) - q.powi(6) / 6.0 - 1.0 / 15.0;
            let psi = -(4.0 / 3.0 * q * q - q.powi(3) + 3.0 / 10.0 * q.powi(4) - q.powi(5) / 30.0 - 8.0 / 5.0
                + 1.0 / (15.0 * q));
            (m / q.powi(3), psi)
        } else {
            (1.0 / q.powi(3), 1.0 / q)
        }
    }

    #[test]
    fn cubic_spline_table_matches_closed_form() {
        let s = KernelSoftening::new::<CubicSpline>();
        for k in 1..400 {
            let q = k as f64 * 0.005 + 1e-4;
            let (f, p) = s.pair(q, 1.0, 1.0);
            let (fe, pe) = cubic_exact(q);
            // Linear interpolation on Δq = 1e-3: error ≈ Δq² f''/8 ≲ 1e-7.
            assert!((f - fe).abs() < 1e-6 * fe, "force q={q}: {f} vs {fe}");
            assert!((p - pe).abs() < 1e-6 * pe, "potential q={q}: {p} vs {pe}");
        }
    }

    #[test]
    fn softening_is_continuous_at_support_for_every_kernel() {
        fn check<K: Kernel>() {
            let s = KernelSoftening::new::<K>();
            let k = K::SUPPORT;
            let (fin, pin) = s.pair(k * (1.0 - 1e-9), 1.0, 1.0);
            let (fout, pout) = s.pair(k * (1.0 + 1e-9), 1.0, 1.0);
            assert!((fin - fout).abs() < 1e-6 * fout, "{}: {fin} {fout}", K::NAME);
            assert!((pin - pout).abs() < 1e-6 * pout, "{}: {pin} {pout}", K::NAME);
            // Finite at the centre; softened gravity never exceeds Newtonian
            // (up to the 1e-6 interpolation error of the table).
            let (f0, p0) = s.pair(0.0, 1.0, 1.0);
            assert!(f0.is_finite() && p0.is_finite() && f0 > 0.0);
            for i in 1..100 {
                let r = i as f64 * k / 100.0;
                let (f, p) = s.pair(r, 1.0, 1.0);
                assert!(
                    f <= 1.0 / r.powi(3) * (1.0 + 1e-6) && p <= 1.0 / r * (1.0 + 1e-6),
                    "{} r={r} f={f} {} p={p} {}",
                    K::NAME,
                    1.0 / r.powi(3),
                    1.0 / r
                );
            }
        }
        check::<CubicSpline>();
        check::<WendlandC2>();
        check::<WendlandC4>();
        check::<Gaussian>();
    }
}
