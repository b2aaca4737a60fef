//! Quadratic-consistent velocity gradients
//! ([`crate::KernelCorrection::Quadratic`]).
//!
//! The gradient at particle `i` is the slope of the weighted least-squares
//! fit `f_j − f_i ≈ c · b(x_j − x_i)` over its neighbours, weights
//! `m_j W_ij`, basis `b` the monomials of degree 1 and 2 (moving least
//! squares: Liu, Jun & Zhang 1995; Dilts 1999). It is exact for quadratic
//! fields, also where the neighbourhood is one-sided. Within `κh` of a free
//! surface the first-order estimate (`KernelCorrection::VelocityGradient`)
//! is exact only for linear fields: for a bending field `u_x = −y w'(x)` it
//! returns the strain at the weighted centroid of the neighbourhood, a
//! fraction of `h` inside the body, and the outer rows of a thin plate,
//! which carry most of its bending stiffness, come out too soft.
//!
//! The basis ([`basis`], [`basis_len`], [`MAX_BASIS`]) and the solver of the
//! normal equations ([`solve_normal`]) are public for other fits of the same
//! kind: the total-Lagrangian solid (`sped-total-lagrangian`) fits positions
//! in the reference configuration with them.

use sped_math::{DVec3, Tensor3};

/// The largest basis (3D: 3 linear + 6 quadratic monomials).
pub const MAX_BASIS: usize = 9;

/// Basis size in `d` dimensions.
#[inline(always)]
pub const fn basis_len(d: usize) -> usize {
    d + d * (d + 1) / 2
}

/// The monomials of `u = s Δ` of degree 1 and 2 (the scale `s = 1/h` keeps
/// the normal equations well conditioned): first the `d` linear ones
/// `u_a`, then the quadratic ones `u_a u_c`, `a ≤ c`; entries from
/// [`basis_len`]`(d)` on are zero.
#[inline(always)]
pub fn basis(d: usize, delta: DVec3, s: f64) -> [f64; MAX_BASIS] {
    let u = [delta.x * s, delta.y * s, delta.z * s];
    let mut b = [0.0; MAX_BASIS];
    b[..d].copy_from_slice(&u[..d]);
    let mut k = d;
    for a in 0..d {
        for c in a..d {
            b[k] = u[a] * u[c];
            k += 1;
        }
    }
    b
}

/// The normal equations of one particle's fit.
pub(crate) struct Fit {
    a: [[f64; MAX_BASIS]; MAX_BASIS],
    rhs: [[f64; 3]; MAX_BASIS],
    d: usize,
    s: f64,
}

impl Fit {
    /// An empty fit in `d` dimensions with length scale `1/s`.
    #[inline(always)]
    pub(crate) fn new(d: usize, s: f64) -> Self {
        Self { a: [[0.0; MAX_BASIS]; MAX_BASIS], rhs: [[0.0; 3]; MAX_BASIS], d, s }
    }

    /// Adds neighbour `j`: offset `Δ = x_j − x_i`, weight `m_j W_ij`,
    /// velocity difference `v_j − v_i`.
    #[inline(always)]
    pub(crate) fn add(&mut self, delta: DVec3, weight: f64, dv: DVec3) {
        let n = basis_len(self.d);
        let b = basis(self.d, delta, self.s);
        for p in 0..n {
            let wb = weight * b[p];
            for q in p..n {
                self.a[p][q] += wb * b[q];
            }
            self.rhs[p][0] += wb * dv.x;
            self.rhs[p][1] += wb * dv.y;
            self.rhs[p][2] += wb * dv.z;
        }
    }

    /// The velocity gradient `∂v^α/∂x^β`. Falls back to the linear fit
    /// where the quadratic one is singular (too few or collinear
    /// neighbours: an isolated fragment, a corner), and to zero where that
    /// is singular too.
    pub(crate) fn solve(&self) -> Tensor3 {
        let d = self.d;
        for n in [basis_len(d), d] {
            if let Some(g) = self.solve_with(n) {
                return g;
            }
        }
        Tensor3::ZERO
    }

    /// The gradient from the leading `n × n` block (`n = d`: the linear fit).
    fn solve_with(&self, n: usize) -> Option<Tensor3> {
        let mut x = self.rhs;
        if !solve_normal(&self.a, &mut x, n) {
            return None;
        }
        let mut grad = Tensor3::ZERO;
        for (beta, xb) in x.iter().enumerate().take(self.d) {
            for alpha in 0..3 {
                grad.m[alpha][beta] = self.s * xb[alpha];
            }
        }
        Some(grad)
    }
}

/// Solves the leading `n × n` block of normal equations `a` (upper triangle
/// stored) for `C` right-hand sides in place, by Gaussian elimination with
/// partial pivoting (the matrix is symmetric positive semi-definite;
/// pivoting keeps nearly singular fits from amplifying round-off). Returns
/// false, leaving `rhs` undefined, where the block is singular.
pub fn solve_normal<const C: usize>(
    a: &[[f64; MAX_BASIS]; MAX_BASIS],
    rhs: &mut [[f64; C]; MAX_BASIS],
    n: usize,
) -> bool {
    let mut m = [[0.0; MAX_BASIS]; MAX_BASIS];
    let mut scale: f64 = 0.0;
    for p in 0..n {
        for q in 0..n {
            m[p][q] = if q >= p { a[p][q] } else { a[q][p] };
        }
        scale = scale.max(m[p][p].abs());
    }
    if !(scale > 0.0) {
        return false;
    }
    let x = rhs;
    for k in 0..n {
        let Some(pivot) = (k..n).max_by(|&a, &b| m[a][k].abs().total_cmp(&m[b][k].abs())) else {
            return false;
        };
        // In units of h the entries are O(Σ w): a pivot 1e-10 of that is a
        // neighbourhood without extent along some monomial.
        if !(m[pivot][k].abs() > 1e-10 * scale) {
            return false;
        }
        m.swap(k, pivot);
        x.swap(k, pivot);
        let inv = 1.0 / m[k][k];
        for r in k + 1..n {
            let f = m[r][k] * inv;
            if f != 0.0 {
                for c in k..n {
                    m[r][c] -= f * m[k][c];
                }
                for c in 0..C {
                    x[r][c] -= f * x[k][c];
                }
            }
        }
    }
    for k in (0..n).rev() {
        for c in 0..C {
            let mut v = x[k][c];
            for q in k + 1..n {
                v -= m[k][q] * x[q][c];
            }
            x[k][c] = v / m[k][k];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-sided 2D neighbourhood (a particle on a free surface, lattice
    /// spacing 1, neighbours within 2.6 below it): the fit reproduces the
    /// gradient of a quadratic field exactly (to round-off), where the
    /// first-order estimate is off by a fraction of a spacing times the
    /// second derivative.
    #[test]
    fn quadratic_fields_have_exact_gradients_on_one_sided_neighbourhoods() {
        let field = |x: DVec3| DVec3::new(x.x * x.y + 0.3 * x.x * x.x, 2.0 * x.y * x.y - x.x, 0.0);
        let xi = DVec3::new(0.2, 0.0, 0.0);
        let mut fit = Fit::new(2, 1.0 / 1.3);
        for a in -3..=3 {
            for b in -3..=0 {
                let xj = DVec3::new(a as f64, b as f64, 0.0);
                let r = (xj - xi).length();
                if r > 1e-12 && r < 2.6 {
                    let w = (1.0 - r / 2.6).powi(3);
                    fit.add(xj - xi, w, field(xj) - field(xi));
                }
            }
        }
        let g = fit.solve();
        // The linear fit over the same neighbours sees ∂(xy)/∂x near the
        // weighted centroid, a quarter spacing below the particle (−0.15
        // instead of 0.12).
        let linear = fit.solve_with(2).unwrap();
        assert!((linear.m[0][0] - 0.12).abs() > 0.2, "{}", linear.m[0][0]);
        // ∂v^x/∂x = y + 0.6x, ∂v^x/∂y = x, ∂v^y/∂x = −1, ∂v^y/∂y = 4y at (0.2, 0).
        let exact = [[0.12, 0.2], [-1.0, 0.0]];
        for (a, row) in exact.iter().enumerate() {
            for (b, e) in row.iter().enumerate() {
                assert!((g.m[a][b] - e).abs() < 1e-12, "{a}{b}: {} vs {e}", g.m[a][b]);
            }
        }
    }

    /// In 3D (9 monomials) on a corner neighbourhood (one octant of a
    /// lattice): exact for a quadratic field with every cross term.
    #[test]
    fn quadratic_fields_have_exact_gradients_in_3d_corners() {
        let f = |x: DVec3| {
            DVec3::new(x.x * x.y - x.z * x.z, 0.5 * x.y * x.z + x.x, x.x * x.x - 2.0 * x.x * x.z + 3.0 * x.y)
        };
        let xi = DVec3::new(0.1, -0.1, 0.05);
        let mut fit = Fit::new(3, 1.0 / 1.3);
        for a in 0..=3 {
            for b in -3..=0 {
                for c in 0..=3 {
                    let xj = DVec3::new(a as f64, b as f64, c as f64);
                    let r = (xj - xi).length();
                    if r < 2.6 {
                        fit.add(xj - xi, (1.0 - r / 2.6).powi(3), f(xj) - f(xi));
                    }
                }
            }
        }
        let g = fit.solve();
        let (x, y, z) = (xi.x, xi.y, xi.z);
        let exact = [[y, x, -2.0 * z], [1.0, 0.5 * z, 0.5 * y], [2.0 * x - 2.0 * z, 3.0, -2.0 * x]];
        for (a, row) in exact.iter().enumerate() {
            for (b, e) in row.iter().enumerate() {
                assert!((g.m[a][b] - e).abs() < 1e-11, "{a}{b}: {} vs {e}", g.m[a][b]);
            }
        }
    }

    /// With three neighbours the quadratic fit is singular and the linear
    /// one, overdetermined, is exact for a linear field; with none the
    /// gradient is zero.
    #[test]
    fn degenerate_fits_fall_back_to_linear_then_zero() {
        let pts = [DVec3::new(1.0, 0.1, 0.0), DVec3::new(-0.7, 0.9, 0.0), DVec3::new(0.2, -1.1, 0.0)];
        let dv = |x: DVec3| DVec3::new(3.0 * x.x, -x.y + x.x, 0.0);
        let mut fit = Fit::new(2, 0.8);
        for &p in &pts {
            fit.add(p, 1.0, dv(p));
        }
        let g = fit.solve();
        let exact = [[3.0, 0.0], [1.0, -1.0]];
        for (a, row) in exact.iter().enumerate() {
            for (b, e) in row.iter().enumerate() {
                assert!((g.m[a][b] - e).abs() < 1e-12, "{a}{b}: {} vs {e}", g.m[a][b]);
            }
        }
        assert_eq!(Fit::new(2, 0.8).solve().m, Tensor3::ZERO.m);
    }
}
