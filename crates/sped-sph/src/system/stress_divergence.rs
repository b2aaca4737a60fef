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
    correct: bool,
    consistent: bool,
) -> Corrected {
    let mut grad = gradient;
    let mut l_i = IDENTITY3;
    let mut partial: Option<(Tensor3, Tensor3)> = None;
    if correct {
        let weight = correction_weight::<D>(moment);
        let plain = grad;
        let mut deviatoric = Tensor3::ZERO;
        let mut full_support = false;
        if weight > 0.0
            && let Some(inv) = moment.to_tensor3().inverse_block(D::DIM)
        {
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
}
