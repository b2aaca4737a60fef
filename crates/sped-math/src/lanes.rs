//! Two neighbours at a time: vectors and symmetric tensors whose components
//! are [`f64x2`] lanes, one lane per neighbour.
//!
//! The pair loops of SPH gather each neighbour's data from its own record,
//! so they cannot run wide over particles; they can over a particle's
//! neighbours. Every operation here is the scalar operation of
//! [`DVec3`]/[`SymTensor`] applied lane by lane, in the same order, so each
//! lane is bit for bit what the scalar code gives; only the final sum over
//! the lanes ([`Vec3x2::sum`]) differs from a one-neighbour-at-a-time sum
//! (rounding of a different order). Two lanes are the native width of
//! SSE2, which every x86-64 has, and of NEON.

use crate::{DVec3, SymTensor, Tensor3};
use std::ops::{Add, AddAssign, Mul, Sub, SubAssign};
pub use wide::{CmpLt, f64x2};

/// A lane vector from two scalars.
#[inline(always)]
pub fn pack(a: f64, b: f64) -> f64x2 {
    f64x2::new([a, b])
}

/// `x^dim` (dimension 1, 2 or 3) in each lane.
#[inline(always)]
pub fn pow_dim(x: f64x2, dim: usize) -> f64x2 {
    match dim {
        1 => x,
        2 => x * x,
        _ => x * x * x,
    }
}

/// `x^n` for the small integer exponents of the artificial stress, by
/// repeated squaring inline (`powi` is an out-of-line call).
#[inline(always)]
pub fn small_power(x: f64x2, n: i32) -> f64x2 {
    match n {
        1 => x,
        2 => x * x,
        3 => x * x * x,
        4 => {
            let x2 = x * x;
            x2 * x2
        }
        _ => {
            let [a, b] = x.to_array();
            pack(a.powi(n), b.powi(n))
        }
    }
}

/// Two 3-vectors, one per lane.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Vec3x2 {
    /// x components.
    pub x: f64x2,
    /// y components.
    pub y: f64x2,
    /// z components.
    pub z: f64x2,
}

impl Vec3x2 {
    /// Both lanes zero.
    pub const ZERO: Self = Self { x: f64x2::ZERO, y: f64x2::ZERO, z: f64x2::ZERO };

    /// `a` in lane 0, `b` in lane 1.
    #[inline(always)]
    pub fn new(a: DVec3, b: DVec3) -> Self {
        Self { x: pack(a.x, b.x), y: pack(a.y, b.y), z: pack(a.z, b.z) }
    }

    /// The same vector in both lanes.
    #[inline(always)]
    pub fn splat(v: DVec3) -> Self {
        Self { x: f64x2::splat(v.x), y: f64x2::splat(v.y), z: f64x2::splat(v.z) }
    }

    /// Dot product per lane.
    #[inline(always)]
    pub fn dot(self, o: Self) -> f64x2 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Squared length per lane.
    #[inline(always)]
    pub fn length_squared(self) -> f64x2 {
        self.dot(self)
    }

    /// The sum of the two lanes.
    #[inline(always)]
    pub fn sum(self) -> DVec3 {
        DVec3::new(self.x.reduce_add(), self.y.reduce_add(), self.z.reduce_add())
    }

    /// The two lanes as vectors.
    #[inline(always)]
    pub fn lanes(self) -> [DVec3; 2] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        [DVec3::new(x[0], y[0], z[0]), DVec3::new(x[1], y[1], z[1])]
    }
}

impl Add for Vec3x2 {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl Sub for Vec3x2 {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl AddAssign for Vec3x2 {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl SubAssign for Vec3x2 {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl Mul<f64x2> for Vec3x2 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: f64x2) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }
}

/// Two symmetric tensors, one per lane.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct SymTensorx2 {
    /// xx components.
    pub xx: f64x2,
    /// yy components.
    pub yy: f64x2,
    /// zz components.
    pub zz: f64x2,
    /// xy components.
    pub xy: f64x2,
    /// xz components.
    pub xz: f64x2,
    /// yz components.
    pub yz: f64x2,
}

impl SymTensorx2 {
    /// `a` in lane 0, `b` in lane 1.
    #[inline(always)]
    pub fn new(a: &SymTensor, b: &SymTensor) -> Self {
        Self {
            xx: pack(a.xx, b.xx),
            yy: pack(a.yy, b.yy),
            zz: pack(a.zz, b.zz),
            xy: pack(a.xy, b.xy),
            xz: pack(a.xz, b.xz),
            yz: pack(a.yz, b.yz),
        }
    }

    /// The same tensor in both lanes.
    #[inline(always)]
    pub fn splat(t: &SymTensor) -> Self {
        Self::new(t, t)
    }

    /// Tensor–vector product per lane (the products of [`SymTensor::dot`]).
    #[inline(always)]
    pub fn dot(&self, v: Vec3x2) -> Vec3x2 {
        Vec3x2 {
            x: self.xx * v.x + self.xy * v.y + self.xz * v.z,
            y: self.xy * v.x + self.yy * v.y + self.yz * v.z,
            z: self.xz * v.x + self.yz * v.y + self.zz * v.z,
        }
    }
}

impl SymTensorx2 {
    /// Both lanes zero.
    pub const ZERO: Self =
        Self { xx: f64x2::ZERO, yy: f64x2::ZERO, zz: f64x2::ZERO, xy: f64x2::ZERO, xz: f64x2::ZERO, yz: f64x2::ZERO };

    /// `self += a ⊗ b` per lane, upper triangle only: for sums that are
    /// symmetric by construction (`a ∥ b`, as in a moment matrix `d ⊗ d`).
    #[inline(always)]
    pub fn add_outer_upper(&mut self, a: Vec3x2, b: Vec3x2) {
        self.xx += a.x * b.x;
        self.yy += a.y * b.y;
        self.zz += a.z * b.z;
        self.xy += a.x * b.y;
        self.xz += a.x * b.z;
        self.yz += a.y * b.z;
    }

    /// The sum of the two lanes.
    #[inline(always)]
    pub fn sum(&self) -> SymTensor {
        SymTensor {
            xx: self.xx.reduce_add(),
            yy: self.yy.reduce_add(),
            zz: self.zz.reduce_add(),
            xy: self.xy.reduce_add(),
            xz: self.xz.reduce_add(),
            yz: self.yz.reduce_add(),
        }
    }
}

/// Two general 3×3 tensors, one per lane (row-major components).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Tensor3x2 {
    /// Row-major components.
    pub m: [[f64x2; 3]; 3],
}

impl Tensor3x2 {
    /// Both lanes zero.
    pub const ZERO: Self = Self { m: [[f64x2::ZERO; 3]; 3] };

    /// `self += a ⊗ b` per lane (the products of [`Tensor3::add_outer`]).
    #[inline(always)]
    pub fn add_outer(&mut self, a: Vec3x2, b: Vec3x2) {
        let m = &mut self.m;
        for (row, ak) in m.iter_mut().zip([a.x, a.y, a.z]) {
            row[0] += ak * b.x;
            row[1] += ak * b.y;
            row[2] += ak * b.z;
        }
    }

    /// `a` in lane 0, `b` in lane 1.
    #[inline(always)]
    pub fn new(a: &Tensor3, b: &Tensor3) -> Self {
        let mut m = [[f64x2::ZERO; 3]; 3];
        for (r, row) in m.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = pack(a.m[r][c], b.m[r][c]);
            }
        }
        Self { m }
    }

    /// Tensor–vector product per lane (the products of [`Tensor3::dot`]).
    #[inline(always)]
    pub fn dot(&self, v: Vec3x2) -> Vec3x2 {
        let row = |r: &[f64x2; 3]| r[0] * v.x + r[1] * v.y + r[2] * v.z;
        Vec3x2 { x: row(&self.m[0]), y: row(&self.m[1]), z: row(&self.m[2]) }
    }

    /// The sum of the two lanes.
    #[inline(always)]
    pub fn sum(&self) -> Tensor3 {
        Tensor3 { m: self.m.map(|row| row.map(|c| c.reduce_add())) }
    }
}

impl Add for SymTensorx2 {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
}

impl AddAssign for SymTensorx2 {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl Mul<f64x2> for SymTensorx2 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: f64x2) -> Self {
        Self { xx: self.xx * s, yy: self.yy * s, zz: self.zz * s, xy: self.xy * s, xz: self.xz * s, yz: self.yz * s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: f64) -> SymTensor {
        SymTensor { xx: 1.0 * s, yy: -2.0 * s, zz: 0.5 * s, xy: 0.3 * s, xz: -0.7 * s, yz: 1.1 * s }
    }

    /// Each lane is exactly the scalar operation: the lane code may replace
    /// scalar pair code without changing any single pair's contribution.
    #[test]
    fn lanes_equal_scalar_operations_bit_for_bit() {
        let (a, b) = (DVec3::new(0.1, -2.3, 4.5e3), DVec3::new(-7.0e-3, 1.0 / 3.0, 2.0));
        let (ta, tb) = (t(1.7), t(-0.29));
        let v = Vec3x2::new(a, b);
        let w = Vec3x2::new(b * 3.1, a * 0.7);
        let [l0, l1] = SymTensorx2::new(&ta, &tb).dot(v).lanes();
        assert_eq!(l0, ta.dot(a));
        assert_eq!(l1, tb.dot(b));
        assert_eq!(v.dot(w).to_array(), [a.dot(b * 3.1), b.dot(a * 0.7)]);
        assert_eq!((v - w).lanes(), [a - b * 3.1, b - a * 0.7]);
        assert_eq!(v.sum(), DVec3::new(a.x + b.x, a.y + b.y, a.z + b.z));
        let s = (SymTensorx2::new(&ta, &tb) + SymTensorx2::splat(&tb)) * pack(2.0, 0.5);
        assert_eq!(s.xz.to_array(), [(ta.xz + tb.xz) * 2.0, (tb.xz + tb.xz) * 0.5]);
        let x = pack(0.9, 1.3);
        assert_eq!(small_power(x, 4).to_array(), [(0.9f64 * 0.9) * (0.9 * 0.9), (1.3f64 * 1.3) * (1.3 * 1.3)]);
        assert_eq!(small_power(x, 7).to_array(), [0.9f64.powi(7), 1.3f64.powi(7)]);
        assert_eq!(pow_dim(x, 3).to_array(), [0.9 * 0.9 * 0.9, 1.3 * 1.3 * 1.3]);
        let mut g = Tensor3x2::ZERO;
        g.add_outer(v, w);
        g.add_outer(w, v);
        let mut gs = [Tensor3::ZERO; 2];
        gs[0].add_outer(a, b * 3.1);
        gs[0].add_outer(b * 3.1, a);
        gs[1].add_outer(b, a * 0.7);
        gs[1].add_outer(a * 0.7, b);
        let summed = g.sum();
        for r in 0..3 {
            for c in 0..3 {
                assert_eq!(summed.m[r][c], gs[0].m[r][c] + gs[1].m[r][c]);
            }
        }
        let mut m = SymTensorx2::ZERO;
        m.add_outer_upper(v, v * pack(2.0, -0.5));
        let ms = m.sum();
        assert_eq!(ms.xz, a.x * (a.z * 2.0) + b.x * (b.z * -0.5));
        assert_eq!(ms.yy, a.y * (a.y * 2.0) + b.y * (b.y * -0.5));
    }
}
