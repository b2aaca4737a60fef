//! SPH smoothing kernels.
//!
//! # Convention for `h`
//! Every kernel is written `W(r, h) = σ_d / h^d · f(q)`, `q = r/h`, and is
//! zero for `q ≥ κ`, the support radius in units of `h`
//! ([`Kernel::SUPPORT`]):
//!
//! | kernel | κ (support / h) | reference |
//! |---|---|---|
//! | [`CubicSpline`] (M4) | 2 | Monaghan & Lattanzio 1985 |
//! | [`WendlandC2`] | 2 | Wendland 1995; Dehnen & Aly 2012 |
//! | [`WendlandC4`] | 2 | Wendland 1995; Dehnen & Aly 2012 |
//! | [`Gaussian`] | 3 (truncated) | the seed document; Libersky & Petschek 1990 |
//!
//! So an `h` here is the `h` of Monaghan's papers; codes that call the
//! support radius "smoothing length" (miluphcuda) use `κh`. Kernels are
//! compared fairly at equal neighbour number: [`smoothing_length_for_neighbours`]
//! picks `h` for a target count on a lattice of spacing `dx`.
//!
//! The gradient is returned as `(1/r) ∂W/∂r`, so `∇_i W_ij = (x_i − x_j) ·`
//! [`Kernel::gradient_factor`]; this avoids a division by `r` in the pair loop.
#![warn(missing_docs)]

use sped_math::Dimension;
use sped_math::lanes::{self, CmpLt, f64x2, pack};
use std::f64::consts::PI;
use std::fmt::Debug;

/// A radially symmetric smoothing kernel with compact support.
pub trait Kernel: Copy + Clone + Debug + Default + Send + Sync + 'static {
    /// Support radius in units of `h`.
    const SUPPORT: f64;
    /// Name for reports.
    const NAME: &'static str;

    /// Normalisation `σ_d` so that `∫ W dV = 1` in `dim` dimensions.
    fn normalisation(dim: usize) -> f64;
    /// Dimensionless shape `f(q)`, zero for `q ≥ κ`.
    fn shape(q: f64, dim: usize) -> f64;
    /// `f'(q)/q`, finite at `q = 0`, zero for `q ≥ κ`.
    fn shape_derivative_over_q(q: f64, dim: usize) -> f64;

    /// Kernel value `W(r, h)` in dimension `D`.
    #[inline(always)]
    fn w<D: Dimension>(r: f64, h: f64) -> f64 {
        let hinv = 1.0 / h;
        Self::normalisation(D::DIM) * D::pow(hinv) * Self::shape(r * hinv, D::DIM)
    }

    /// `(1/r) ∂W/∂r` in dimension `D`: `∇_i W(x_i − x_j) = (x_i − x_j) · this`.
    #[inline(always)]
    fn gradient_factor<D: Dimension>(r: f64, h: f64) -> f64 {
        let hinv = 1.0 / h;
        Self::normalisation(D::DIM) * D::pow(hinv) * hinv * hinv * Self::shape_derivative_over_q(r * hinv, D::DIM)
    }

    /// `(1/r) ∂W/∂r` from `1/h` (saves the division when the caller has it).
    #[inline(always)]
    fn gradient_factor_hinv<D: Dimension>(r: f64, hinv: f64) -> f64 {
        Self::normalisation(D::DIM) * D::pow(hinv) * hinv * hinv * Self::shape_derivative_over_q(r * hinv, D::DIM)
    }

    /// `W` and `(1/r) ∂W/∂r` from `1/h`.
    #[inline(always)]
    fn w_and_gradient_factor_hinv<D: Dimension>(r: f64, hinv: f64) -> (f64, f64) {
        let n = Self::normalisation(D::DIM) * D::pow(hinv);
        let q = r * hinv;
        (n * Self::shape(q, D::DIM), n * hinv * hinv * Self::shape_derivative_over_q(q, D::DIM))
    }

    /// [`Kernel::w_and_gradient_factor_hinv`] for two pairs at once, one
    /// per lane; each lane equals the scalar result bit for bit. The
    /// default evaluates the lanes one after the other; kernels whose
    /// shape has no data-dependent branch evaluate both together.
    #[inline(always)]
    fn w_and_gradient_factor_hinv_x2<D: Dimension>(r: f64x2, hinv: f64x2) -> (f64x2, f64x2) {
        let (r, hinv) = (r.to_array(), hinv.to_array());
        let (w0, f0) = Self::w_and_gradient_factor_hinv::<D>(r[0], hinv[0]);
        let (w1, f1) = Self::w_and_gradient_factor_hinv::<D>(r[1], hinv[1]);
        (pack(w0, w1), pack(f0, f1))
    }

    /// The gradient factor of [`Kernel::w_and_gradient_factor_hinv_x2`]
    /// alone, bit for bit, for passes that keep no kernel values. The
    /// default drops `W`; kernels whose `W` costs operations the compiler
    /// cannot drop evaluate the factor alone.
    #[inline(always)]
    fn gradient_factor_hinv_x2<D: Dimension>(r: f64x2, hinv: f64x2) -> f64x2 {
        Self::w_and_gradient_factor_hinv_x2::<D>(r, hinv).1
    }

    /// `W` from `1/h`.
    #[inline(always)]
    fn w_hinv<D: Dimension>(r: f64, hinv: f64) -> f64 {
        Self::normalisation(D::DIM) * D::pow(hinv) * Self::shape(r * hinv, D::DIM)
    }

    /// `W` and `(1/r) ∂W/∂r` together, sharing the powers of `1/h`.
    #[inline(always)]
    fn w_and_gradient_factor<D: Dimension>(r: f64, h: f64) -> (f64, f64) {
        let hinv = 1.0 / h;
        let n = Self::normalisation(D::DIM) * D::pow(hinv);
        let q = r * hinv;
        (n * Self::shape(q, D::DIM), n * hinv * hinv * Self::shape_derivative_over_q(q, D::DIM))
    }
}

/// `h` that gives about `neighbours` particles inside the support sphere on a
/// lattice of spacing `dx` (one particle per `dx^d`):
/// `V_d (κh)^d = neighbours · dx^d`.
///
/// ```
/// use sped_kernels::{CubicSpline, WendlandC4, smoothing_length_for_neighbours};
/// use sped_math::D3;
/// // Equal neighbour number (≈ 57 in 3D) for kernels of different support.
/// let h_cubic = smoothing_length_for_neighbours::<CubicSpline, D3>(57.0, 0.1);
/// let h_w4 = smoothing_length_for_neighbours::<WendlandC4, D3>(57.0, 0.1);
/// assert!((h_cubic - 0.1195).abs() < 1e-3 && (h_w4 - h_cubic).abs() < 1e-12);
/// ```
pub fn smoothing_length_for_neighbours<K: Kernel, D: Dimension>(neighbours: f64, dx: f64) -> f64 {
    D::root(neighbours / D::unit_ball_volume()) * dx / K::SUPPORT
}

/// Expected neighbour count inside the support for a given `h/dx`.
pub fn neighbours_for_smoothing_length<K: Kernel, D: Dimension>(h_over_dx: f64) -> f64 {
    D::unit_ball_volume() * D::pow(K::SUPPORT * h_over_dx)
}

/// The M4 cubic B-spline (Monaghan & Lattanzio 1985), support `2h`.
///
/// ```
/// use sped_kernels::{CubicSpline, Kernel};
/// use sped_math::D3;
/// // Support 2h; W(0, h) = 1/(π h³) in 3D.
/// let h = 0.5;
/// assert!((CubicSpline::w::<D3>(0.0, h) - 1.0 / (std::f64::consts::PI * h * h * h)).abs() < 1e-12);
/// assert_eq!(CubicSpline::w::<D3>(2.0 * h, h), 0.0);
/// ```
#[derive(Copy, Clone, Debug, Default)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    const SUPPORT: f64 = 2.0;
    const NAME: &'static str = "cubic_spline";

    #[inline(always)]
    fn normalisation(dim: usize) -> f64 {
        match dim {
            1 => 2.0 / 3.0,
            2 => 10.0 / (7.0 * PI),
            _ => 1.0 / PI,
        }
    }
    // Both pieces are evaluated and one selected: neighbours come in no
    // order of distance, so a branch on q < 1 is mispredicted often, and
    // costs more than the other piece's few operations.
    #[inline(always)]
    fn shape(q: f64, _dim: usize) -> f64 {
        let t = (2.0 - q).max(0.0);
        let inner = 1.0 - 1.5 * q * q + 0.75 * q * q * q;
        let outer = 0.25 * t * t * t;
        if q < 1.0 { inner } else { outer }
    }
    #[inline(always)]
    fn shape_derivative_over_q(q: f64, _dim: usize) -> f64 {
        let t = (2.0 - q).max(0.0);
        let inner = -3.0 + 2.25 * q;
        let outer = -0.75 * t * t / q;
        if q < 1.0 { inner } else { outer }
    }
    // The same operations as `shape` and `shape_derivative_over_q`, lane by
    // lane (a lane at q = 0 divides by zero in the outer piece, which the
    // selection discards, as in the scalar code).
    #[inline(always)]
    fn w_and_gradient_factor_hinv_x2<D: Dimension>(r: f64x2, hinv: f64x2) -> (f64x2, f64x2) {
        let n = f64x2::splat(Self::normalisation(D::DIM)) * lanes::pow_dim(hinv, D::DIM);
        let q = r * hinv;
        let t = (f64x2::splat(2.0) - q).fast_max(f64x2::ZERO);
        let inner_mask = q.cmp_lt(f64x2::ONE);
        let inner = f64x2::ONE - f64x2::splat(1.5) * q * q + f64x2::splat(0.75) * q * q * q;
        let outer = f64x2::splat(0.25) * t * t * t;
        let shape = inner_mask.blend(inner, outer);
        let inner = f64x2::splat(-3.0) + f64x2::splat(2.25) * q;
        let outer = f64x2::splat(-0.75) * t * t / q;
        let derivative = inner_mask.blend(inner, outer);
        (n * shape, n * hinv * hinv * derivative)
    }
    #[inline(always)]
    fn gradient_factor_hinv_x2<D: Dimension>(r: f64x2, hinv: f64x2) -> f64x2 {
        let n = f64x2::splat(Self::normalisation(D::DIM)) * lanes::pow_dim(hinv, D::DIM);
        let q = r * hinv;
        let t = (f64x2::splat(2.0) - q).fast_max(f64x2::ZERO);
        let inner_mask = q.cmp_lt(f64x2::ONE);
        let inner = f64x2::splat(-3.0) + f64x2::splat(2.25) * q;
        let outer = f64x2::splat(-0.75) * t * t / q;
        n * hinv * hinv * inner_mask.blend(inner, outer)
    }
}

/// Wendland (1995) C2 kernel in the form of Dehnen & Aly (2012), support `2h`.
/// In 2D/3D `f = (1 − s)^4 (1 + 4s)`, in 1D `f = (1 − s)^3 (1 + 3s)`, `s = q/2`.
///
/// ```
/// use sped_kernels::{Kernel, WendlandC2};
/// use sped_math::D2;
/// assert_eq!(WendlandC2::SUPPORT, 2.0);
/// assert!(WendlandC2::w::<D2>(0.3, 1.0) > WendlandC2::w::<D2>(1.5, 1.0));
/// ```
#[derive(Copy, Clone, Debug, Default)]
pub struct WendlandC2;

impl Kernel for WendlandC2 {
    const SUPPORT: f64 = 2.0;
    const NAME: &'static str = "wendland_c2";

    #[inline(always)]
    fn normalisation(dim: usize) -> f64 {
        // σ_H / 2^d for support H = 2h.
        match dim {
            1 => 5.0 / 8.0,
            2 => 7.0 / (4.0 * PI),
            _ => 21.0 / (16.0 * PI),
        }
    }
    #[inline(always)]
    fn shape(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        if dim == 1 { t * t * t * (1.0 + 3.0 * s) } else { t * t * t * t * (1.0 + 4.0 * s) }
    }
    #[inline(always)]
    fn shape_derivative_over_q(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        // d/dq = ½ d/ds; 1D: d/ds = −12 s t², 2D/3D: d/ds = −20 s t³; divide by q = 2s.
        if dim == 1 { -3.0 * t * t } else { -5.0 * t * t * t }
    }
}

/// Wendland (1995) C4 kernel (Dehnen & Aly 2012), support `2h`.
/// In 2D/3D `f = (1 − s)^6 (1 + 6s + 35/3 s²)`, in 1D `f = (1 − s)^5 (1 + 5s + 8s²)`.
///
/// ```
/// use sped_kernels::{Kernel, WendlandC4};
/// use sped_math::D3;
/// // Positive inside the support, zero at its edge.
/// assert!(WendlandC4::w::<D3>(1.9, 1.0) > 0.0);
/// assert_eq!(WendlandC4::w::<D3>(2.0, 1.0), 0.0);
/// ```
#[derive(Copy, Clone, Debug, Default)]
pub struct WendlandC4;

impl Kernel for WendlandC4 {
    const SUPPORT: f64 = 2.0;
    const NAME: &'static str = "wendland_c4";

    #[inline(always)]
    fn normalisation(dim: usize) -> f64 {
        match dim {
            1 => 3.0 / 4.0,
            2 => 9.0 / (4.0 * PI),
            _ => 495.0 / (256.0 * PI),
        }
    }
    #[inline(always)]
    fn shape(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        let t2 = t * t;
        if dim == 1 {
            t2 * t2 * t * (1.0 + 5.0 * s + 8.0 * s * s)
        } else {
            t2 * t2 * t2 * (1.0 + 6.0 * s + 35.0 / 3.0 * s * s)
        }
    }
    #[inline(always)]
    fn shape_derivative_over_q(q: f64, dim: usize) -> f64 {
        let s = 0.5 * q;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        let t2 = t * t;
        // 1D: d/ds = −14 s (1 + 4s) t⁴; 2D/3D: d/ds = −56/3 s (1 + 5s) t⁵.
        // f'(q)/q = ½ f_s / (2s) = f_s / (4s).
        if dim == 1 { -3.5 * (1.0 + 4.0 * s) * t2 * t2 } else { -14.0 / 3.0 * (1.0 + 5.0 * s) * t2 * t2 * t }
    }
}

/// The Gaussian `W = (1/(h√π))^d exp(−q²)` of the seed document (Libersky &
/// Petschek 1990), truncated at `q = 3` and renormalised so that the
/// truncated kernel integrates to one. The jump at the cut is `e^{-9} ≈ 1.2e-4`
/// of the central value.
///
/// ```
/// use sped_kernels::{Gaussian, Kernel};
/// use sped_math::D1;
/// assert_eq!(Gaussian::SUPPORT, 3.0);
/// assert_eq!(Gaussian::w::<D1>(3.0, 1.0), 0.0);
/// ```
#[derive(Copy, Clone, Debug, Default)]
pub struct Gaussian;

impl Gaussian {
    /// Truncation radius in units of `h`.
    pub const CUTOFF: f64 = 3.0;
}

#[cfg(test)]
/// Mass of the unit Gaussian inside `q < 3` in `dim` dimensions.
fn gaussian_truncated_mass(dim: usize) -> f64 {
    let q: f64 = Gaussian::CUTOFF;
    let erf3 = erf(q);
    match dim {
        1 => erf3,
        2 => 1.0 - (-q * q).exp(),
        _ => erf3 - 2.0 * q / PI.sqrt() * (-q * q).exp(),
    }
}

#[cfg(test)]
/// Error function by its Taylor series (test reference only).
fn erf(x: f64) -> f64 {
    let mut sum: f64 = 0.0;
    let mut term = x;
    let mut n = 0.0;
    while term.abs() > 1e-17 * sum.abs().max(1e-300) || n < 3.0 {
        sum += term / (2.0 * n + 1.0);
        n += 1.0;
        term *= -x * x / n;
        if n > 200.0 {
            break;
        }
    }
    2.0 / PI.sqrt() * sum
}

impl Kernel for Gaussian {
    const SUPPORT: f64 = Gaussian::CUTOFF;
    const NAME: &'static str = "gaussian";

    #[inline(always)]
    fn normalisation(dim: usize) -> f64 {
        // Constant-folded per dimension after inlining.
        match dim {
            1 => 1.0 / (PI.sqrt() * GAUSS_MASS[0]),
            2 => 1.0 / (PI * GAUSS_MASS[1]),
            _ => 1.0 / (PI * PI.sqrt() * GAUSS_MASS[2]),
        }
    }
    #[inline(always)]
    fn shape(q: f64, _dim: usize) -> f64 {
        if q < Self::CUTOFF { (-q * q).exp() } else { 0.0 }
    }
    #[inline(always)]
    fn shape_derivative_over_q(q: f64, _dim: usize) -> f64 {
        if q < Self::CUTOFF { -2.0 * (-q * q).exp() } else { 0.0 }
    }
}

/// Truncated masses of the unit Gaussian (1D, 2D, 3D), checked against
/// [`gaussian_truncated_mass`] in the tests.
const GAUSS_MASS: [f64; 3] = [0.999_977_909_503_001_4, 0.999_876_590_195_913_4, 0.999_560_150_347_161_2];

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use sped_math::{D1, D2, D3};

    /// ∫ W dV by the midpoint rule on a radial grid.
    fn integral<K: Kernel, D: Dimension>(h: f64) -> f64 {
        let n = 20000;
        let rmax = K::SUPPORT * h;
        let dr = rmax / n as f64;
        (0..n)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                let shell = match D::DIM {
                    1 => 2.0,
                    2 => 2.0 * PI * r,
                    _ => 4.0 * PI * r * r,
                };
                K::w::<D>(r, h) * shell * dr
            })
            .sum()
    }

    fn check_norm<K: Kernel>() {
        // Midpoint rule with 2e4 cells: error ~1e-9 for these smooth kernels;
        // the cubic spline's second-derivative kink at q = 1 costs no order.
        for h in [0.1, 1.0, 3.7] {
            assert!((integral::<K, D1>(h) - 1.0).abs() < 1e-7, "{} 1D", K::NAME);
            assert!((integral::<K, D2>(h) - 1.0).abs() < 1e-7, "{} 2D", K::NAME);
            assert!((integral::<K, D3>(h) - 1.0).abs() < 1e-7, "{} 3D", K::NAME);
        }
    }

    #[test]
    fn kernels_are_normalised() {
        check_norm::<CubicSpline>();
        check_norm::<WendlandC2>();
        check_norm::<WendlandC4>();
        check_norm::<Gaussian>();
    }

    #[test]
    fn gaussian_mass_table_matches_formula() {
        // The alternating erf series at x = 3 sums terms up to ~e⁹ ≈ 8e3, so
        // its round-off is ~8e3 · 1e-16 ≈ 1e-12.
        for d in 1..=3 {
            assert!((GAUSS_MASS[d - 1] - gaussian_truncated_mass(d)).abs() < 2e-12, "dim {d}");
        }
        assert!((erf(1.0) - 0.842_700_792_949_714_9).abs() < 1e-15);
    }

    fn check_gradient<K: Kernel>(q: f64, h: f64) -> Result<(), TestCaseError> {
        // Central difference of W against the analytic derivative; step 1e-6 h
        // gives O(1e-12) truncation, so 1e-6 relative covers round-off.
        let r = q * h;
        let eps = 1e-6 * h;
        if r < eps || (r - K::SUPPORT * h).abs() < 2.0 * eps || (K::NAME == "cubic_spline" && (q - 1.0).abs() < 1e-4) {
            return Ok(());
        }
        for dim in 1..=3usize {
            let (fd, an) = match dim {
                1 => (
                    (K::w::<D1>(r + eps, h) - K::w::<D1>(r - eps, h)) / (2.0 * eps),
                    K::gradient_factor::<D1>(r, h) * r,
                ),
                2 => (
                    (K::w::<D2>(r + eps, h) - K::w::<D2>(r - eps, h)) / (2.0 * eps),
                    K::gradient_factor::<D2>(r, h) * r,
                ),
                _ => (
                    (K::w::<D3>(r + eps, h) - K::w::<D3>(r - eps, h)) / (2.0 * eps),
                    K::gradient_factor::<D3>(r, h) * r,
                ),
            };
            let scale = K::w::<D3>(0.0, h).max(K::w::<D1>(0.0, h)) / h;
            prop_assert!((fd - an).abs() <= 1e-6 * scale, "{} dim {dim} q {q}: fd {fd} an {an}", K::NAME);
        }
        Ok(())
    }

    proptest! {
        #[test]
        fn gradients_match_finite_differences(q in 0.0f64..3.2, h in 0.01f64..10.0) {
            check_gradient::<CubicSpline>(q, h)?;
            check_gradient::<WendlandC2>(q, h)?;
            check_gradient::<WendlandC4>(q, h)?;
            check_gradient::<Gaussian>(q, h)?;
        }

        #[test]
        fn gradient_is_antisymmetric_and_attractive_to_centre(
            x in proptest::array::uniform3(-3.0f64..3.0), h in 0.1f64..3.0
        ) {
            // ∇_i W(x_i − x_j) = −∇_j W(x_j − x_i): with the factor form this is
            // exact because r is the same for the pair and the vector flips sign.
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let g = CubicSpline::gradient_factor::<D3>(r, h);
            let gi = [x[0] * g, x[1] * g, x[2] * g];
            let gj = [-x[0] * g, -x[1] * g, -x[2] * g];
            for k in 0..3 { prop_assert_eq!(gi[k], -gj[k]); }
            // W decreases outwards: the factor is never positive.
            prop_assert!(g <= 0.0);
            prop_assert!(WendlandC2::gradient_factor::<D3>(r, h) <= 0.0);
            prop_assert!(WendlandC4::gradient_factor::<D2>(r, h) <= 0.0);
            prop_assert!(Gaussian::gradient_factor::<D1>(r, h) <= 0.0);
        }

        #[test]
        fn two_lane_evaluation_equals_scalar_bit_for_bit(
            q0 in 0.0f64..2.5, q1 in 0.0f64..2.5, h0 in 0.01f64..10.0, h1 in 0.01f64..10.0
        ) {
            // The pair loops use the lane form; it must not change any pair.
            fn check<K: Kernel, D: Dimension>(r: [f64; 2], hinv: [f64; 2]) -> Result<(), TestCaseError> {
                let (w, f) = K::w_and_gradient_factor_hinv_x2::<D>(pack(r[0], r[1]), pack(hinv[0], hinv[1]));
                // The factor alone (pair loops that keep no W) is the same.
                let g = K::gradient_factor_hinv_x2::<D>(pack(r[0], r[1]), pack(hinv[0], hinv[1]));
                for k in 0..2 {
                    let (ws, fs) = K::w_and_gradient_factor_hinv::<D>(r[k], hinv[k]);
                    prop_assert_eq!(w.to_array()[k].to_bits(), ws.to_bits(), "{} W lane {}", K::NAME, k);
                    prop_assert_eq!(f.to_array()[k].to_bits(), fs.to_bits(), "{} f lane {}", K::NAME, k);
                    prop_assert_eq!(g.to_array()[k].to_bits(), fs.to_bits(), "{} f alone, lane {}", K::NAME, k);
                }
                Ok(())
            }
            let (r, hinv) = ([q0 * h0, q1 * h1], [1.0 / h0, 1.0 / h1]);
            check::<CubicSpline, D1>(r, hinv)?;
            check::<CubicSpline, D2>(r, hinv)?;
            check::<CubicSpline, D3>(r, hinv)?;
            check::<WendlandC2, D3>(r, hinv)?;
            check::<WendlandC4, D2>(r, hinv)?;
            check::<Gaussian, D3>(r, hinv)?;
        }

        #[test]
        fn kernels_vanish_outside_support(q in 0.0f64..10.0, h in 0.01f64..10.0) {
            let r = q * h;
            if q >= 2.0 {
                prop_assert_eq!(CubicSpline::w::<D3>(r, h), 0.0);
                prop_assert_eq!(WendlandC2::w::<D2>(r, h), 0.0);
                prop_assert_eq!(WendlandC4::w::<D1>(r, h), 0.0);
            }
            if q >= 3.0 { prop_assert_eq!(Gaussian::w::<D3>(r, h), 0.0); }
            prop_assert!(CubicSpline::w::<D3>(r, h) >= 0.0);
        }
    }

    #[test]
    fn neighbour_helper_inverts() {
        let h = smoothing_length_for_neighbours::<CubicSpline, D3>(57.0, 1.0);
        assert!((neighbours_for_smoothing_length::<CubicSpline, D3>(h) - 57.0).abs() < 1e-10);
        // 57 neighbours in 3D with support 2h is h ≈ 1.19 dx.
        assert!((h - 1.1935).abs() < 1e-3, "{h}");
    }
}
