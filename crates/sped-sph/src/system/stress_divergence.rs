//! The stress divergence of the momentum equation, in the form the
//! configuration chooses (`KernelCorrection`):
//!
//! - plain and velocity-gradient forms (Libersky & Petschek 1990; Gray,
//!   Monaghan & Swift 2001): `dv_i/dt = Σ_j m_j (σ_i/ρ_i² + σ_j/ρ_j²) · ∇W_ij`;
//! - the consistent form (Sugiura & Inutsuka 2017, the seed's eq. 5):
//!   `dv_i/dt = (σ_i L_i Σ_j V_j ∇W_ij + Σ_j V_j σ_j L_j ∇W_ij)/ρ_i`,
//!   `L_i = M_i⁻¹` the inverse of the moment matrix, with the stress power
//!   `σ_i : ∇v_i / ρ_i` of the same corrected gradient, so that the work of
//!   the momentum equation on the velocities is exactly the internal energy.
//!
//! Pass 1 corrects each particle's velocity gradient
//! ([`correct_gradient`]) and computes what its neighbours read of its
//! stress and its own share ([`own_stress`]); pass 2 adds the pair's part
//! ([`pair_stress_x2`]) beside the pair terms.

use sped_math::lanes::{SymTensorx2, Tensor3x2, Vec3x2};
use sped_math::{DVec3, Dimension, SymTensor, Tensor3};

use super::IDENTITY3;

/// The stress of one particle that the pair loop of pass 2 reads, laid out
/// by the momentum equation's form:
///
/// - plain and velocity-gradient forms: `σ/ρ²` (`σ = −P δ + S`) in the
///   first six slots;
/// - consistent form: `V σ L` (row-major, not symmetric) in all nine.
///
/// Which accessor is meaningful follows from the configuration, which both
/// passes read.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct PairStress {
    terms: [f64; 9],
}

impl PairStress {
    /// `σ/ρ²`.
    #[inline(always)]
    pub fn plain(stress_rho2: &SymTensor) -> Self {
        let a = stress_rho2;
        Self { terms: [a.xx, a.yy, a.zz, a.xy, a.xz, a.yz, 0.0, 0.0, 0.0] }
    }

    /// `V σ L`.
    #[inline(always)]
    pub fn consistent(stress_l: &Tensor3) -> Self {
        let m = &stress_l.m;
        Self { terms: [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]] }
    }

    /// `σ/ρ²` (plain forms).
    #[inline(always)]
    pub fn stress_rho2(&self) -> SymTensor {
        let t = &self.terms;
        SymTensor { xx: t[0], yy: t[1], zz: t[2], xy: t[3], xz: t[4], yz: t[5] }
    }

    /// `V σ L` (consistent form).
    #[inline(always)]
    pub fn stress_l(&self) -> Tensor3 {
        let t = &self.terms;
        Tensor3 { m: [[t[0], t[1], t[2]], [t[3], t[4], t[5]], [t[6], t[7], t[8]]] }
    }
}

/// A particle's velocity gradient after the kernel-gradient correction.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Corrected {
    /// The corrected gradient `∇v L_i`.
    pub gradient: Tensor3,
    /// `L_i` (symmetric): the inverse of the moment matrix, blended towards
    /// the identity where the neighbourhood barely supports it; the
    /// identity without correction.
    pub correction: Tensor3,
    /// Consistent form where the inverse applies only in part: the
    /// deviatoric stress acts through `w M⁻¹` (the tensor, and the plain
    /// gradient times it). `None`: through `L_i`, full support.
    pub partial: Option<(Tensor3, Tensor3)>,
}

/// Correct the velocity gradient `gradient` (`Σ_j V_j (v_j − v_i) ⊗ ∇W_ij`)
/// by the moment matrix `moment` (`M = −Σ_j V_j f_ij x_ij ⊗ x_ij`) where
/// `correct` (the velocity-gradient, full and consistent forms), as far as
/// the neighbourhood supports the inverse ([`correction_weight`]).
#[inline(always)]
pub(crate) fn correct_gradient<D: Dimension>(
    gradient: Tensor3,
    moment: &SymTensor,
    stiffness: f64,
    correct: bool,
    consistent: bool,
) -> Corrected {
    let mut grad = gradient;
    let mut l_i = IDENTITY3;
    let mut partial: Option<(Tensor3, Tensor3)> = None;
    if correct {
        let mut weight = correction_weight::<D>(moment);
        let plain = grad;
        let mut deviatoric = Tensor3::ZERO;
        let mut full_support = false;
        if weight > 0.0
            && let Some(inv) = moment.to_tensor3().inverse_block(D::DIM)
        {
            weight = weight.min(conditioning_weight::<D>(moment, &inv, stiffness));
            full_support = weight >= 1.0;
            // A blend towards the plain gradient where the
            // neighbourhood barely supports the inverse.
            let blended = if weight < 1.0 {
                deviatoric = inv.scaled(weight);
                inv.scaled(weight).add(&IDENTITY3.scaled(1.0 - weight))
            } else {
                inv
            };
            grad = grad.matmul(&blended);
            l_i = blended;
        }
        if consistent && !full_support {
            partial = Some((deviatoric, plain.matmul(&deviatoric)));
        }
    }
    Corrected { gradient: grad, correction: l_i, partial }
}

/// A particle's own part of the stress divergence, from pass 1.
#[derive(Copy, Clone, Debug)]
pub(crate) struct OwnStress {
    /// What its neighbours read: `σ/ρ²`, or `V σ L` in the consistent form.
    pub record: PairStress,
    /// Consistent form: `σ_i L_i Σ_j V_j ∇W_ij / ρ_i` (zero otherwise).
    pub self_force: DVec3,
    /// Consistent form: the stress power `σ_i : ∇v_i / ρ_i` of the same
    /// gradient (zero otherwise: the pair sum of pass 2 gives `du/dt`).
    pub stress_power: f64,
}

/// What [`own_stress`] needs of a particle besides its corrected gradient.
#[derive(Copy, Clone, Debug)]
pub(crate) struct OwnInput {
    /// Its stress `σ = S − P δ`, with the rheology's effective pressure.
    pub sigma: SymTensor,
    /// That effective pressure `P`.
    pub pressure: f64,
    /// The isotropic stress of self-gravity's softening term, which acts in
    /// the consistent form's `σ L` but not in its stress power (it is the
    /// potential's); zero without it.
    pub gravity_stress: f64,
    /// Its volume `m/ρ`.
    pub volume: f64,
    /// Its density.
    pub density: f64,
}

/// The particle's own part of the stress divergence, from its stress `s`,
/// its corrected gradient `c` and, in the consistent form, `Σ_j V_j ∇W_ij`
/// (`volume_gradient`).
#[inline(always)]
pub(crate) fn own_stress(consistent: bool, s: &OwnInput, c: &Corrected, volume_gradient: &Vec3x2) -> OwnStress {
    let (sigma, pressure, gravity_stress, density) = (&s.sigma, s.pressure, s.gravity_stress, s.density);
    if !consistent {
        let inv_rho2 = 1.0 / (density * density);
        return OwnStress {
            record: PairStress::plain(&(*sigma * inv_rho2)),
            self_force: DVec3::ZERO,
            stress_power: 0.0,
        };
    }
    let l_i = &c.correction;
    let s_l = match &c.partial {
        None => (*sigma + SymTensor::diagonal(gravity_stress)).to_tensor3().matmul(l_i),
        // Partial support: the isotropic part through the blend `L_i`
        // (torque-free: `L_i M_i` is symmetric), the deviatoric part through
        // `w M⁻¹` (torque-free: `w M⁻¹ M_i = w I`).
        Some((deviatoric, _)) => {
            let dev = *sigma + SymTensor::diagonal(pressure);
            l_i.scaled(gravity_stress - pressure).add(&dev.to_tensor3().matmul(deviatoric))
        }
    };
    let self_force = s_l.dot(volume_gradient.sum()) * (1.0 / density);
    let stress_power = match &c.partial {
        None => sigma.double_dot_full(&c.gradient) / density,
        Some((_, grad_deviatoric)) => {
            let dev = *sigma + SymTensor::diagonal(pressure);
            (dev.double_dot_full(grad_deviatoric) - pressure * c.gradient.trace()) / density
        }
    };
    // Kept with the volume: pass 2 then reads one tensor per neighbour.
    OwnStress { record: PairStress::consistent(&s_l.scaled(s.volume)), self_force, stress_power }
}

/// The pair part of the stress divergence on two lanes: the pair stress
/// `σ_i/ρ_i² + σ_j/ρ_j²` (`own` is particle i's, splat), to which the
/// terms add theirs before the product with the gradient; in the
/// consistent form `Σ_j V_j σ_j L_j ∇W_ij` accumulates in `sum` instead and
/// the pair stress is zero.
#[inline(always)]
pub(crate) fn pair_stress_x2(
    consistent: bool,
    own: &SymTensorx2,
    neighbours: [&PairStress; 2],
    gradient: Vec3x2,
    sum: &mut Vec3x2,
) -> SymTensorx2 {
    let [n0, n1] = neighbours;
    if consistent {
        *sum += Tensor3x2::new(&n0.stress_l(), &n1.stress_l()).dot(gradient);
        SymTensorx2::ZERO
    } else {
        *own + SymTensorx2::new(&n0.stress_rho2(), &n1.stress_rho2())
    }
}

/// Below this support quality the moment matrix is not inverted (plain
/// kernel gradient); above [`FULL_SUPPORT`] it is inverted in full.
const NO_SUPPORT: f64 = 0.05;
/// The support quality from which the correction applies in full.
const FULL_SUPPORT: f64 = 0.15;

/// How far the kernel-gradient correction applies to one particle, from its
/// moment matrix `M = −Σ V_j f_ij x_ij ⊗ x_ij` (the identity in a full,
/// regular neighbourhood; ½ I at a flat free surface). Its support quality
/// `q = det M / (tr M / d)^{d−1}` is `λ` for an isotropic `M = λ I` and
/// at most `(9/4) λ_min` in 3D (`2 λ_min` in 2D), so `q ≥ 0.15` guarantees
/// `λ_min ≥ 0.067` (an inverse of norm ≤ 15), and `q` falls to
/// zero both for a sparse neighbourhood (an isolated particle, a few far
/// neighbours) and for a degenerate one (a pair, a line, a plane of
/// particles), where `M⁻¹` would amplify round-off and noise without bound.
/// The weight is 1 for `q ≥ 0.15`, 0 for `q ≤ 0.05`, linear between, so
/// the gradient varies continuously as a fragment thins out. Every particle
/// of an intact body is above the band with `h = 1.3 dx` (lattice and
/// close-packed spheres: `q ≥ 0.37`; the corners of a cube: 0.24), so a
/// rigid rotation of a body has zero strain rate to round-off.
#[inline(always)]
pub(crate) fn correction_weight<D: Dimension>(m: &SymTensor) -> f64 {
    // q = num/den.
    let (num, den) = match D::DIM {
        1 => (m.xx, 1.0),
        2 => (m.xx * m.yy - m.xy * m.xy, 0.5 * (m.xx + m.yy)),
        _ => {
            let det = m.xx * (m.yy * m.zz - m.yz * m.yz) - m.xy * (m.xy * m.zz - m.yz * m.xz)
                + m.xz * (m.xy * m.yz - m.yy * m.xz);
            let mean = (m.xx + m.yy + m.zz) / 3.0;
            (det, mean * mean)
        }
    };
    // Full support, the common case, without the division.
    if den > 0.0 && num >= FULL_SUPPORT * den {
        return 1.0;
    }
    let q = num / den;
    if q.is_nan() {
        return 0.0;
    }
    ((q - NO_SUPPORT) / (FULL_SUPPORT - NO_SUPPORT)).clamp(0.0, 1.0)
}

/// The dimensionless stiffness of a particle's plain gradient operator,
/// `a = 2 h sqrt(S₀ tr M)` with `S₀ = −Σ_j V_j f_ij` (`f` the kernel's
/// `(1/r) ∂W/∂r`): by Cauchy–Schwarz at least the row sum
/// `2 h Σ_j V_j |∇W_ij|` of the gradient's weights (the neighbours' and the
/// particle's own), which bounds the operator's largest eigenvalue
/// (Gershgorin). Corrected, the row sum is at most `a ‖L‖`.
#[inline(always)]
pub(crate) fn stiffness(moment: &SymTensor, weight_sum: f64, h: f64) -> f64 {
    2.0 * h * (weight_sum * moment.trace()).max(0.0).sqrt()
}

/// The largest stiffness `a ‖L‖` the correction may give a particle.
/// Measured (docs/physics.md, "The corrected gradient's conditioning"):
/// every particle of an intact body stays below 8 (the hcp ball at
/// `h = 1.3 dx`: a cap of 8 changes nothing, one of 7 changes its surface),
/// a full neighbourhood has `a ≈ 6.0` (cubic spline); the leapfrog step at
/// the default Courant factor 0.3 stays stable with a cap of 20 and not
/// with 30 (the shedding zero-shear sphere). 12 sits between both by a
/// factor of 1.5.
pub(crate) const STIFFNESS_CAP: f64 = 12.0;

/// How far the correction may apply before the corrected operator's
/// stiffness `a ‖L_w‖`, with `L_w = w M⁻¹ + (1 − w) I` and
/// `‖L_w‖ = w/λ_min + 1 − w`, passes [`STIFFNESS_CAP`]: 1 where it never
/// does, 0 where even the plain gradient is that stiff.
#[inline(always)]
pub(crate) fn conditioning_weight<D: Dimension>(m: &SymTensor, inverse: &Tensor3, stiffness: f64) -> f64 {
    if !stiffness.is_finite() {
        return 0.0;
    }
    // A cheap lower bound of λ_min first (the common case passes on it):
    // Gershgorin's discs (tight where M is nearly diagonal: an intact body's
    // `M ≈ I`, `½ I` at a flat surface), or `4 det/tr²` in 3D
    // (`λ₂ λ₃ ≤ (tr/2)²`), `det/tr` in 2D, whichever is larger.
    let (xy, xz, yz) = (m.xy.abs(), m.xz.abs(), m.yz.abs());
    let bound = match D::DIM {
        1 => m.xx,
        2 => (m.xx - xy).min(m.yy - xy).max((m.xx * m.yy - m.xy * m.xy) / (m.xx + m.yy)),
        _ => {
            let discs = (m.xx - xy - xz).min(m.yy - xy - yz).min(m.zz - xz - yz);
            let tr = m.xx + m.yy + m.zz;
            let det = m.xx * (m.yy * m.zz - m.yz * m.yz) - m.xy * (m.xy * m.zz - m.yz * m.xz)
                + m.xz * (m.xy * m.yz - m.yy * m.xz);
            discs.max(4.0 * det / (tr * tr))
        }
    };
    // (λ_min ≥ 1: the correction never stiffens the plain operator.)
    if bound >= 1.0 || (bound > 0.0 && stiffness <= STIFFNESS_CAP * bound) {
        return 1.0;
    }
    // Then an upper bound of ‖M⁻¹‖: its largest absolute row sum
    // (Gershgorin again; within ~15 % at a curved surface, where `M` has
    // off-diagonal terms the first bound cannot pass).
    let rows = (0..D::DIM).map(|r| (0..D::DIM).map(|c| inverse.m[r][c].abs()).sum::<f64>()).fold(0.0, f64::max);
    if stiffness * rows <= STIFFNESS_CAP {
        return 1.0;
    }
    let lambda = if D::DIM == 1 { m.xx } else { m.eigenvalues()[D::DIM - 1] };
    if !(lambda > 0.0) {
        return 0.0;
    }
    if lambda >= 1.0 || stiffness <= STIFFNESS_CAP * lambda {
        return 1.0;
    }
    if stiffness >= STIFFNESS_CAP {
        return 0.0;
    }
    ((STIFFNESS_CAP / stiffness - 1.0) / (1.0 / lambda - 1.0)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_math::{D1, D2, D3};

    fn diag(a: f64, b: f64, c: f64) -> SymTensor {
        SymTensor { xx: a, yy: b, zz: c, ..SymTensor::ZERO }
    }

    #[test]
    fn correction_weight_follows_the_support_quality() {
        // Isotropic M = λ I: q = λ in every dimension.
        for lambda in [1.0, 0.5, 0.24, 0.15] {
            assert_eq!(correction_weight::<D3>(&diag(lambda, lambda, lambda)), 1.0);
            assert_eq!(correction_weight::<D2>(&diag(lambda, lambda, 0.0)), 1.0);
            assert_eq!(correction_weight::<D1>(&diag(lambda, 0.0, 0.0)), 1.0);
        }
        let mid = correction_weight::<D3>(&diag(0.1, 0.1, 0.1));
        assert!((mid - 0.5).abs() < 1e-12, "{mid}");
        // Degenerate: a pair (rank 1), a plane (rank 2), nothing, NaN.
        assert_eq!(correction_weight::<D3>(&SymTensor::outer(DVec3::new(1.0, 2.0, 0.5))), 0.0);
        assert_eq!(correction_weight::<D3>(&diag(1.0, 1.0, 0.0)), 0.0);
        assert_eq!(correction_weight::<D2>(&diag(1.0, 0.0, 0.0)), 0.0);
        assert_eq!(correction_weight::<D3>(&SymTensor::ZERO), 0.0);
        assert_eq!(correction_weight::<D3>(&diag(f64::NAN, 1.0, 1.0)), 0.0);
        // Strongly anisotropic but full rank: λ_min = 0.01 ⇒ q ≤ 0.0225.
        assert_eq!(correction_weight::<D3>(&diag(1.0, 1.0, 0.01)), 0.0);
    }

    #[test]
    fn conditioning_weight_caps_the_corrected_stiffness() {
        let iso = |l: f64| diag(l, l, l);
        let w3 = |m: &SymTensor, a: f64| {
            let inv = m.to_tensor3().inverse_block(3).unwrap_or(Tensor3::ZERO);
            conditioning_weight::<D3>(m, &inv, a)
        };
        let w2 = |m: &SymTensor, a: f64| {
            let inv = m.to_tensor3().inverse_block(2).unwrap_or(Tensor3::ZERO);
            conditioning_weight::<D2>(m, &inv, a)
        };
        // A full neighbourhood (M = I, a ≈ 6): the correction in full.
        assert_eq!(w3(&iso(1.0), 6.0), 1.0);
        // A flat surface (M = ½ I, half the weights: a ≈ 4.2): ‖L‖ a = 8.4.
        assert_eq!(w3(&iso(0.5), 4.2), 1.0);
        // A thin neighbourhood: λ_min = 0.1, a = 3 ⇒ ‖M⁻¹‖ a = 30 > 12;
        // the blend that reaches the cap: 3 (1 + w (10 − 1)) = 12, w = 1/3.
        let w = w3(&diag(0.1, 0.5, 0.5), 3.0);
        assert!((w - 1.0 / 3.0).abs() < 1e-12, "{w}");
        let w2d = w2(&diag(0.1, 0.5, 0.0), 3.0);
        assert!((w2d - 1.0 / 3.0).abs() < 1e-12, "{w2d}");
        // Stiff even without the correction, or no stiffness at all.
        assert_eq!(w3(&iso(0.5), 12.0), 0.0);
        assert_eq!(w3(&iso(0.5), f64::NAN), 0.0);
        // λ_min ≥ 1 never stiffens: full weight whatever `a`.
        assert_eq!(w3(&iso(1.5), 20.0), 1.0);
        // Nearly degenerate (λ_min = 10⁻⁹): all but no correction.
        assert!(w3(&diag(1.0, 1.0, 1e-9), 5.0) < 1e-8);
        // Rotated, the weight is the diagonal one's (the eigenvalue path).
        let (c, s) = (0.6f64, 0.8f64);
        let r = SymTensor {
            xx: 0.1 * c * c + 0.5 * s * s,
            yy: 0.1 * s * s + 0.5 * c * c,
            zz: 0.5,
            xy: (0.1 - 0.5) * c * s,
            xz: 0.0,
            yz: 0.0,
        };
        let wr = w3(&r, 3.0);
        assert!((wr - 1.0 / 3.0).abs() < 1e-9, "{wr}");
    }
}
