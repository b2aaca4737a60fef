//! Symmetric and general 3×3 tensors for stress, strain rate and rotation.
//!
//! glam's `DMat3` has neither trace nor double contraction and stores nine
//! numbers where a symmetric tensor needs six, so stresses use [`SymTensor`].

use glam::DVec3;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A symmetric 3×3 tensor (stress, strain rate), six independent components.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct SymTensor {
    /// xx component.
    pub xx: f64,
    /// yy component.
    pub yy: f64,
    /// zz component.
    pub zz: f64,
    /// xy = yx component.
    pub xy: f64,
    /// xz = zx component.
    pub xz: f64,
    /// yz = zy component.
    pub yz: f64,
}

impl SymTensor {
    /// The zero tensor.
    pub const ZERO: Self = Self::diagonal(0.0);
    /// The identity δ.
    pub const IDENTITY: Self = Self::diagonal(1.0);

    /// A tensor from its components.
    pub const fn new(xx: f64, yy: f64, zz: f64, xy: f64, xz: f64, yz: f64) -> Self {
        Self { xx, yy, zz, xy, xz, yz }
    }

    /// `d δ`.
    pub const fn diagonal(d: f64) -> Self {
        Self::new(d, d, d, 0.0, 0.0, 0.0)
    }

    /// The dyad `v ⊗ v`.
    #[inline]
    pub fn outer(v: DVec3) -> Self {
        Self::new(v.x * v.x, v.y * v.y, v.z * v.z, v.x * v.y, v.x * v.z, v.y * v.z)
    }

    /// The same tensor as a general [`Tensor3`].
    #[inline]
    pub fn to_tensor3(&self) -> Tensor3 {
        Tensor3 { m: [[self.xx, self.xy, self.xz], [self.xy, self.yy, self.yz], [self.xz, self.yz, self.zz]] }
    }

    /// Trace `T^γγ`.
    #[inline]
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }

    /// The traceless part `T − ⅓ tr(T) δ`.
    #[inline]
    pub fn deviatoric(&self) -> Self {
        let m = self.trace() / 3.0;
        Self { xx: self.xx - m, yy: self.yy - m, zz: self.zz - m, ..*self }
    }

    /// Double contraction `A : B = A^αβ B^αβ`.
    #[inline]
    pub fn double_dot(&self, o: &Self) -> f64 {
        self.xx * o.xx + self.yy * o.yy + self.zz * o.zz + 2.0 * (self.xy * o.xy + self.xz * o.xz + self.yz * o.yz)
    }

    /// `½ T:T`, which is the second invariant `J2` when `T` is a deviator.
    #[inline]
    pub fn j2(&self) -> f64 {
        0.5 * self.double_dot(self)
    }

    /// Double contraction with a general tensor, `T^αβ G^αβ`.
    #[inline]
    pub fn double_dot_full(&self, g: &Tensor3) -> f64 {
        let m = &g.m;
        self.xx * m[0][0]
            + self.yy * m[1][1]
            + self.zz * m[2][2]
            + self.xy * (m[0][1] + m[1][0])
            + self.xz * (m[0][2] + m[2][0])
            + self.yz * (m[1][2] + m[2][1])
    }

    /// The matrix–vector product `T · v`.
    #[inline]
    pub fn dot(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            self.xx * v.x + self.xy * v.y + self.xz * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.xz * v.x + self.yz * v.y + self.zz * v.z,
        )
    }

    /// The co-rotational (Jaumann) term `W·T − T·W` for a spin tensor `W`
    /// (antisymmetric), i.e. `T^αγ W^βγ + T^βγ W^αγ` in the index form of
    /// Libersky & Petschek (1990). Symmetric when `T` is.
    #[inline]
    pub fn jaumann(&self, w: &Spin) -> Self {
        // W = [[0, a, b], [-a, 0, c], [-b, -c, 0]] with a = xy, b = xz, c = yz.
        let (a, b, c) = (w.xy, w.xz, w.yz);
        let t = self;
        // (W T)^{αβ} − (T W)^{αβ}; (T W) = −(W T)^T for symmetric T, so the
        // result is (W T) + (W T)^T.
        let wt_xx = a * t.xy + b * t.xz;
        let wt_yy = -a * t.xy + c * t.yz;
        let wt_zz = -b * t.xz - c * t.yz;
        let wt_xy = a * t.yy + b * t.yz;
        let wt_yx = -a * t.xx + c * t.xz;
        let wt_xz = a * t.yz + b * t.zz;
        let wt_zx = -b * t.xx - c * t.xy;
        let wt_yz = -a * t.xz + c * t.zz;
        let wt_zy = -b * t.xy - c * t.yy;
        Self::new(2.0 * wt_xx, 2.0 * wt_yy, 2.0 * wt_zz, wt_xy + wt_yx, wt_xz + wt_zx, wt_yz + wt_zy)
    }

    /// Largest absolute component.
    #[inline]
    pub fn max_abs(&self) -> f64 {
        self.xx.abs().max(self.yy.abs()).max(self.zz.abs()).max(self.xy.abs()).max(self.xz.abs()).max(self.yz.abs())
    }

    /// Frobenius norm `sqrt(T:T)`.
    #[inline]
    pub fn norm(&self) -> f64 {
        self.double_dot(self).sqrt()
    }

    /// True when all components are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.xx.is_finite()
            && self.yy.is_finite()
            && self.zz.is_finite()
            && self.xy.is_finite()
            && self.xz.is_finite()
            && self.yz.is_finite()
    }

    /// Components in the fixed order xx, yy, zz, xy, xz, yz.
    pub fn to_array(&self) -> [f64; 6] {
        [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz]
    }

    fn to_matrix(self) -> [[f64; 3]; 3] {
        [[self.xx, self.xy, self.xz], [self.xy, self.yy, self.yz], [self.xz, self.yz, self.zz]]
    }

    /// Eigenvalues and orthonormal eigenvectors, by cyclic Jacobi rotations
    /// (robust for the repeated eigenvalues of lattice and plane-strain
    /// states, where closed forms lose accuracy). `T = Σ λ_k e_k ⊗ e_k`.
    pub fn eigen(&self) -> ([f64; 3], [DVec3; 3]) {
        let mut a = self.to_matrix();
        let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let scale = self.max_abs();
        if scale == 0.0 || !scale.is_finite() {
            return ([a[0][0], a[1][1], a[2][2]], [DVec3::X, DVec3::Y, DVec3::Z]);
        }
        for _sweep in 0..16 {
            let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
            if off <= 1e-15 * scale {
                break;
            }
            for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
                let apq = a[p][q];
                if apq.abs() <= 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // A ← Jᵀ A J with the rotation in the (p, q) plane.
                for k in 0..3 {
                    let akp = a[k][p];
                    let akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..3 {
                    let apk = a[p][k];
                    let aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for k in 0..3 {
                    let vkp = v[k][p];
                    let vkq = v[k][q];
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
        }
        let vecs = [
            DVec3::new(v[0][0], v[1][0], v[2][0]),
            DVec3::new(v[0][1], v[1][1], v[2][1]),
            DVec3::new(v[0][2], v[1][2], v[2][2]),
        ];
        ([a[0][0], a[1][1], a[2][2]], vecs)
    }

    /// `Σ λ_k e_k ⊗ e_k`, the inverse of [`SymTensor::eigen`].
    pub fn from_eigen(values: [f64; 3], vectors: [DVec3; 3]) -> Self {
        let mut t = Self::ZERO;
        for k in 0..3 {
            if values[k] != 0.0 {
                t += Self::outer(vectors[k]) * values[k];
            }
        }
        t
    }

    /// The positive part `Σ max(λ_k, 0) e_k ⊗ e_k` (the tensile part of a
    /// stress), without iterating: eigenvalues in closed form (Smith 1961)
    /// and at most one eigenvector, by cross products of two rows of
    /// `T − λI`. The eigenvector needed is always the one whose eigenvalue
    /// is alone on its side of zero (`λ₁ > 0 ≥ λ₂`: `λ₁ e₁e₁`;
    /// `λ₂ > 0 ≥ λ₃`: `T − λ₃ e₃e₃`), so its gap to the others is at least
    /// its own magnitude and the error stays at round-off of `|T|` even when
    /// eigenvalues nearly coincide. Falls back to [`SymTensor::eigen`] when
    /// the rows are degenerate (the Jacobi rotations are 10× slower).
    pub fn positive_part(&self) -> Self {
        let [l1, l2, l3] = self.eigenvalues();
        if l1 <= 0.0 {
            return Self::ZERO;
        }
        if l3 > 0.0 {
            return *self;
        }
        let (mu, lone_positive) = if l2 <= 0.0 { (l1, true) } else { (l3, false) };
        // The Rayleigh quotient of the eigenvector refines μ (the closed form
        // loses half the digits where two eigenvalues nearly coincide).
        match self.eigenvector(mu) {
            Some(e) if lone_positive => Self::outer(e) * e.dot(self.dot(e)),
            Some(e) => *self - Self::outer(e) * e.dot(self.dot(e)),
            None => {
                let (l, v) = self.eigen();
                Self::from_eigen([l[0].max(0.0), l[1].max(0.0), l[2].max(0.0)], v)
            }
        }
    }

    /// The three eigenvalues in descending order, in closed form (the
    /// trigonometric solution of the characteristic cubic, Smith 1961).
    pub fn eigenvalues(&self) -> [f64; 3] {
        let Some((q, p, phi)) = self.characteristic_angle() else {
            let mut d = [self.xx, self.yy, self.zz];
            d.sort_by(|a, b| b.total_cmp(a));
            return d;
        };
        let l1 = q + 2.0 * p * phi.cos();
        let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
        [l1, 3.0 * q - l1 - l3, l3]
    }

    /// Smith's (1961) form of the characteristic cubic: eigenvalues
    /// `q + 2p cos(φ + 2πk/3)`, `q = tr/3`, `p² = |T − qI|²/6`,
    /// `φ = acos(det(T − qI)/(2p³))/3`. `None` for a diagonal tensor (its
    /// eigenvalues are the diagonal; `p` may vanish).
    #[inline]
    fn characteristic_angle(&self) -> Option<(f64, f64, f64)> {
        let off = self.xy * self.xy + self.xz * self.xz + self.yz * self.yz;
        if off == 0.0 {
            return None;
        }
        let q = self.trace() / 3.0;
        let (a, b, c) = (self.xx - q, self.yy - q, self.zz - q);
        let p = ((a * a + b * b + c * c + 2.0 * off) / 6.0).sqrt();
        // det(A − qI) / (2 p³), clamped against round-off.
        let det = a * (b * c - self.yz * self.yz) - self.xy * (self.xy * c - self.yz * self.xz)
            + self.xz * (self.xy * self.yz - b * self.xz);
        let r = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
        Some((q, p, r.acos() / 3.0))
    }

    /// Unit eigenvector of a simple eigenvalue `mu`: the longest cross
    /// product of two rows of `T − μI`; `None` when all three are tiny
    /// (`mu` repeated, or the tensor zero).
    fn eigenvector(&self, mu: f64) -> Option<DVec3> {
        let r0 = DVec3::new(self.xx - mu, self.xy, self.xz);
        let r1 = DVec3::new(self.xy, self.yy - mu, self.yz);
        let r2 = DVec3::new(self.xz, self.yz, self.zz - mu);
        let c = [r0.cross(r1), r0.cross(r2), r1.cross(r2)];
        let best = c.into_iter().max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))?;
        let n2 = best.length_squared();
        let scale = self.max_abs().max(mu.abs());
        if n2 > (1e-10 * scale * scale).powi(2) { Some(best / n2.sqrt()) } else { None }
    }

    /// Largest eigenvalue (the maximum principal value), in closed form
    /// (the trigonometric solution of the characteristic cubic, Smith 1961,
    /// Comm. ACM 4, 168): no iteration, a few transcendental calls.
    pub fn max_eigenvalue(&self) -> f64 {
        match self.characteristic_angle() {
            Some((q, p, phi)) => q + 2.0 * p * phi.cos(),
            None => self.xx.max(self.yy).max(self.zz),
        }
    }
}

impl Add for SymTensor {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.xx + o.xx, self.yy + o.yy, self.zz + o.zz, self.xy + o.xy, self.xz + o.xz, self.yz + o.yz)
    }
}
impl Sub for SymTensor {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}
impl Neg for SymTensor {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self * -1.0
    }
}
impl Mul<f64> for SymTensor {
    type Output = Self;
    #[inline]
    fn mul(self, s: f64) -> Self {
        Self::new(self.xx * s, self.yy * s, self.zz * s, self.xy * s, self.xz * s, self.yz * s)
    }
}
impl AddAssign for SymTensor {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl SubAssign for SymTensor {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

/// An antisymmetric tensor (the spin or rotation rate `R^αβ`), stored as its
/// three upper components: `R^xy`, `R^xz`, `R^yz`.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Spin {
    /// `R^xy = −R^yx`.
    pub xy: f64,
    /// `R^xz = −R^zx`.
    pub xz: f64,
    /// `R^yz = −R^zy`.
    pub yz: f64,
}

impl Spin {
    /// No rotation.
    pub const ZERO: Self = Self { xy: 0.0, xz: 0.0, yz: 0.0 };
}

/// A general 3×3 tensor, `m[α][β]`; used for the velocity gradient
/// `∂v^α/∂x^β`.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Tensor3 {
    /// Row-major components.
    pub m: [[f64; 3]; 3],
}

impl Tensor3 {
    /// The zero tensor.
    pub const ZERO: Self = Self { m: [[0.0; 3]; 3] };
    /// The identity.
    pub const IDENTITY: Self = Self { m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };

    /// `a ⊗ b`, i.e. `m[α][β] = a^α b^β`.
    #[inline]
    pub fn outer(a: DVec3, b: DVec3) -> Self {
        Self {
            m: [
                [a.x * b.x, a.x * b.y, a.x * b.z],
                [a.y * b.x, a.y * b.y, a.y * b.z],
                [a.z * b.x, a.z * b.y, a.z * b.z],
            ],
        }
    }

    /// `self += s · a ⊗ b`, the inner step of an SPH gradient sum.
    #[inline(always)]
    pub fn add_outer(&mut self, a: DVec3, b: DVec3) {
        let m = &mut self.m;
        m[0][0] += a.x * b.x;
        m[0][1] += a.x * b.y;
        m[0][2] += a.x * b.z;
        m[1][0] += a.y * b.x;
        m[1][1] += a.y * b.y;
        m[1][2] += a.y * b.z;
        m[2][0] += a.z * b.x;
        m[2][1] += a.z * b.y;
        m[2][2] += a.z * b.z;
    }

    /// Trace.
    #[inline]
    pub fn trace(&self) -> f64 {
        self.m[0][0] + self.m[1][1] + self.m[2][2]
    }

    /// Symmetric part `½(G + Gᵀ)` (the strain rate of a velocity gradient).
    #[inline]
    pub fn symmetric(&self) -> SymTensor {
        let m = &self.m;
        SymTensor::new(
            m[0][0],
            m[1][1],
            m[2][2],
            0.5 * (m[0][1] + m[1][0]),
            0.5 * (m[0][2] + m[2][0]),
            0.5 * (m[1][2] + m[2][1]),
        )
    }

    /// Antisymmetric part `½(G − Gᵀ)` (the rotation rate).
    #[inline]
    pub fn antisymmetric(&self) -> Spin {
        let m = &self.m;
        Spin { xy: 0.5 * (m[0][1] - m[1][0]), xz: 0.5 * (m[0][2] - m[2][0]), yz: 0.5 * (m[1][2] - m[2][1]) }
    }

    /// Scale all components.
    #[inline]
    pub fn scaled(mut self, s: f64) -> Self {
        for row in &mut self.m {
            for x in row {
                *x *= s;
            }
        }
        self
    }

    /// True when all components are finite.
    pub fn is_finite(&self) -> bool {
        self.m.iter().flatten().all(|x| x.is_finite())
    }

    /// The transpose.
    #[inline]
    pub fn transposed(&self) -> Self {
        let m = &self.m;
        Self { m: [[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]] }
    }

    /// The sum `self + o`.
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        let mut m = self.m;
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += o.m[i][j];
            }
        }
        Self { m }
    }

    /// The matrix–vector product `self · v`.
    #[inline(always)]
    pub fn dot(&self, v: DVec3) -> DVec3 {
        let m = &self.m;
        DVec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        )
    }

    /// The matrix product `self · o`.
    #[inline]
    pub fn matmul(&self, o: &Self) -> Self {
        let (a, b) = (&self.m, &o.m);
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            }
        }
        Self { m }
    }

    /// Inverse of the leading `dim × dim` block, with the identity on the
    /// unused axes (so a 2D tensor with zero `zz` inverts as a 2×2 matrix).
    /// `None` when the block is singular relative to its scale
    /// (`|det| ≤ 1e-12 · max|m|^dim`).
    #[inline]
    pub fn inverse_block(&self, dim: usize) -> Option<Self> {
        let m = &self.m;
        match dim {
            1 => {
                let a = m[0][0];
                if a.abs() <= 1e-300 {
                    return None;
                }
                Some(Self { m: [[1.0 / a, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] })
            }
            2 => {
                let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
                let scale = m[0][0].abs().max(m[1][1].abs()).max(m[0][1].abs()).max(m[1][0].abs());
                if !(det.abs() > 1e-12 * scale * scale) {
                    return None;
                }
                let inv = 1.0 / det;
                Some(Self {
                    m: [[m[1][1] * inv, -m[0][1] * inv, 0.0], [-m[1][0] * inv, m[0][0] * inv, 0.0], [0.0, 0.0, 1.0]],
                })
            }
            _ => {
                let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
                let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
                let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
                let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
                let scale = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
                if !(det.abs() > 1e-12 * scale * scale * scale) {
                    return None;
                }
                let inv = 1.0 / det;
                Some(Self {
                    m: [
                        [
                            c00 * inv,
                            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv,
                            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv,
                        ],
                        [
                            c01 * inv,
                            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv,
                            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv,
                        ],
                        [
                            c02 * inv,
                            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv,
                            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv,
                        ],
                    ],
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn sym(a: [f64; 6]) -> SymTensor {
        SymTensor::new(a[0], a[1], a[2], a[3], a[4], a[5])
    }

    #[test]
    fn deviator_is_traceless_and_j2_matches_definition() {
        let s = sym([1.0, -2.0, 4.0, 0.5, -0.25, 3.0]).deviatoric();
        assert!(s.trace().abs() < 1e-15);
        let full: f64 = s.to_array()[..3].iter().map(|x| x * x).sum::<f64>()
            + 2.0 * s.to_array()[3..].iter().map(|x| x * x).sum::<f64>();
        assert_relative_eq!(s.j2(), 0.5 * full, epsilon = 1e-14);
    }

    #[test]
    fn jaumann_of_rigid_rotation_rotates_stress() {
        // 2D rotation at rate ω: v = (−ω y, ω x), R^xy = −ω. A uniaxial
        // stress σ_xx = 1 must gain σ_xy at rate ω (dσ/dt = W σ − σ W).
        let omega = 0.3;
        let w = Spin { xy: -omega, xz: 0.0, yz: 0.0 };
        let s = SymTensor::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let r = s.jaumann(&w);
        // Rotating e_x by +ω dt gives σ = (c², s², cs): dσ_xy/dt = ω.
        assert_relative_eq!(r.xy, omega, epsilon = 1e-15);
        assert_relative_eq!(r.xx, 0.0, epsilon = 1e-15);
        assert_relative_eq!(r.yy, 0.0, epsilon = 1e-15);
    }

    /// The reference: Jacobi eigen-decomposition, positive eigenvalues kept.
    fn positive_part_by_jacobi(t: &SymTensor) -> SymTensor {
        let (l, v) = t.eigen();
        SymTensor::from_eigen([l[0].max(0.0), l[1].max(0.0), l[2].max(0.0)], v)
    }

    fn assert_close(a: &SymTensor, b: &SymTensor, tol: f64) {
        let d = (*a - *b).max_abs();
        assert!(d <= tol, "{a:?} vs {b:?}: {d:e} > {tol:e}");
    }

    /// Closed-form positive part against Jacobi, on the states that break
    /// closed forms: diagonal, plane strain (xz = yz = 0), repeated and
    /// nearly repeated eigenvalues on either side of zero, isotropic, zero.
    /// Round-off tolerance: 1e-12 of the largest component.
    #[test]
    fn positive_part_matches_jacobi_on_degenerate_states() {
        let cases = [
            [1.0, 1.0, -1.0, 0.0, 0.0, 0.0],
            [2.0, -1.0, -1.0, 0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
            [-1.0, -1.0, -1.0, 0.0, 0.0, 0.0],
            [0.0; 6],
            [1.0, -0.5, 0.3, 0.7, 0.0, 0.0],
            [1.0, 1.0 + 1e-9, -2.0, 1e-9, 0.0, 0.0],
            [1.0, 1.0, 1.0, 1e-8, 1e-8, 1e-8],
            [1e-12, -1e-12, 0.0, 1e-13, 0.0, 0.0],
            [3.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [-3.0, -1.0, -1.0, -1.0, -1.0, 1.0],
        ];
        for c in cases {
            let t = sym(c);
            let scale = t.max_abs().max(1e-300);
            assert_close(&t.positive_part(), &positive_part_by_jacobi(&t), 1e-12 * scale);
        }
    }

    proptest! {
        /// Random stresses over twelve decades: the closed form agrees with
        /// Jacobi to round-off and the eigenvalues are sorted and sum to the
        /// trace.
        #[test]
        fn positive_part_matches_jacobi(a in prop::array::uniform6(-1.0f64..1.0), e in -6i32..6) {
            let t = sym(a) * 10f64.powi(e);
            let scale = t.max_abs();
            assert_close(&t.positive_part(), &positive_part_by_jacobi(&t), 1e-12 * scale);
            let l = t.eigenvalues();
            prop_assert!(l[0] >= l[1] && l[1] >= l[2]);
            prop_assert!((l[0] + l[1] + l[2] - t.trace()).abs() <= 1e-13 * scale * 3.0);
        }
    }

    #[test]
    fn block_inverse() {
        let t = Tensor3 { m: [[2.0, 1.0, 0.5], [0.0, 3.0, 1.0], [1.0, 0.0, 4.0]] };
        let i = t.inverse_block(3).unwrap().matmul(&t);
        for a in 0..3 {
            for b in 0..3 {
                assert!((i.m[a][b] - if a == b { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        let t2 = Tensor3 { m: [[2.0, 1.0, 0.0], [0.5, 3.0, 0.0], [0.0, 0.0, 0.0]] };
        let i2 = t2.inverse_block(2).unwrap().matmul(&t2);
        assert!((i2.m[0][0] - 1.0).abs() < 1e-15 && (i2.m[1][1] - 1.0).abs() < 1e-15 && i2.m[2][2] == 0.0);
        assert!(Tensor3::ZERO.inverse_block(3).is_none());
    }

    proptest! {
        #[test]
        fn eigen_reconstructs(a in proptest::array::uniform6(-1e3f64..1e3)) {
            let t = sym(a);
            let (l, v) = t.eigen();
            let back = SymTensor::from_eigen(l, v);
            let scale = t.max_abs().max(1e-300);
            prop_assert!((back - t).max_abs() <= 1e-12 * scale);
            for i in 0..3 {
                prop_assert!((v[i].length() - 1.0).abs() < 1e-12);
                for j in 0..i {
                    prop_assert!(v[i].dot(v[j]).abs() < 1e-12);
                }
            }
        }

        #[test]
        fn jaumann_preserves_trace_and_invariant(
            a in proptest::array::uniform6(-10f64..10.0),
            w in proptest::array::uniform3(-10f64..10.0)
        ) {
            let t = sym(a);
            let spin = Spin { xy: w[0], xz: w[1], yz: w[2] };
            let r = t.jaumann(&spin);
            // A rotation changes neither the trace nor T:T to first order.
            prop_assert!(r.trace().abs() < 1e-10);
            prop_assert!(t.double_dot(&r).abs() < 1e-9);
        }
    }

    #[test]
    fn closed_form_max_eigenvalue_matches_jacobi() {
        let mut seed = 99u64;
        let mut r = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let t = SymTensor::new(r(), r(), r(), r(), r(), r());
            let (l, _) = t.eigen();
            let jac = l[0].max(l[1]).max(l[2]);
            assert!((t.max_eigenvalue() - jac).abs() < 1e-9, "{t:?}");
        }
        // Degenerate: a multiple of the identity and a diagonal tensor.
        assert_eq!(SymTensor::diagonal(2.0).max_eigenvalue(), 2.0);
        assert_eq!(SymTensor::new(1.0, 3.0, -2.0, 0.0, 0.0, 0.0).max_eigenvalue(), 3.0);
    }
}
