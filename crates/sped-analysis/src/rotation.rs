//! The rigid rotation of a body of particles: angular momentum `L` and
//! inertia tensor `I` about the centre of mass, the angular velocity
//! `ω = I⁻¹ L` of the rigid rotation with that `L`, and its period
//! `2π/|ω|`. The kinetic energy beyond the rigid translation and rotation
//! (`K_int = K − ½ M v_cm² − ½ ω · L`) measures how far the body is from
//! rotating rigidly: a settled remnant has `K_int ≈ 0`.

use sped_math::{DVec3, SymTensor};

/// Rigid rotation of a body.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Rotation {
    /// Angular velocity `ω = I⁻¹ L` (rad/s).
    pub angular_velocity: DVec3,
    /// Angular momentum about the centre of mass.
    pub angular_momentum: DVec3,
    /// Kinetic energy beyond the rigid translation and rotation (≥ 0).
    pub internal_kinetic_energy: f64,
}

impl Rotation {
    /// `2π/|ω|` (infinite for a body at rest).
    pub fn period(&self) -> f64 {
        let w = self.angular_velocity.length();
        if w > 0.0 { 2.0 * std::f64::consts::PI / w } else { f64::INFINITY }
    }

    /// Unit spin axis (zero for a body at rest).
    pub fn axis(&self) -> DVec3 {
        self.angular_velocity.normalize_or_zero()
    }
}

/// The rotation of the body of `points`, `velocities`, `masses` (one entry
/// per particle). `I` is inverted in its eigenbasis, dropping directions of
/// zero moment (a body on a line has no spin about it).
pub fn rotation(points: &[DVec3], velocities: &[DVec3], masses: &[f64]) -> Rotation {
    let m: f64 = masses.iter().sum();
    if m <= 0.0 {
        return Rotation { angular_velocity: DVec3::ZERO, angular_momentum: DVec3::ZERO, internal_kinetic_energy: 0.0 };
    }
    let x0 = points.iter().zip(masses).map(|(x, w)| *x * *w).sum::<DVec3>() / m;
    let v0 = velocities.iter().zip(masses).map(|(v, w)| *v * *w).sum::<DVec3>() / m;
    let mut l = DVec3::ZERO;
    let mut inertia = SymTensor::ZERO;
    let mut ke = 0.0;
    for ((x, v), w) in points.iter().zip(velocities).zip(masses) {
        let d = *x - x0;
        let u = *v - v0;
        l += d.cross(u) * *w;
        inertia += (SymTensor::diagonal(d.length_squared()) - SymTensor::outer(d)) * *w;
        ke += 0.5 * *w * u.length_squared();
    }
    let (vals, vecs) = inertia.eigen();
    let largest = vals.iter().cloned().fold(0.0, f64::max);
    let mut omega = DVec3::ZERO;
    for k in 0..3 {
        // A moment below 1e-12 of the largest is a direction the body does
        // not extend across (round-off of a line of particles).
        if vals[k] > 1e-12 * largest {
            omega += vecs[k] * (vecs[k].dot(l) / vals[k]);
        }
    }
    Rotation {
        angular_velocity: omega,
        angular_momentum: l,
        internal_kinetic_energy: (ke - 0.5 * omega.dot(l)).max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rigid_rotation_is_recovered() {
        // An irregular cloud moving rigidly: translation plus rotation about
        // an axis that is no principal axis. ω, the period and K_int = 0 come
        // back to round-off (1e-12 relative: sums of a few hundred terms).
        let omega = DVec3::new(0.1, -0.2, 0.3);
        let v0 = DVec3::new(5.0, 1.0, -2.0);
        let mut pts = Vec::new();
        let mut vel = Vec::new();
        let mut mass = Vec::new();
        for i in 0..7 {
            for j in 0..5 {
                for k in 0..3 {
                    let x = DVec3::new(i as f64 * 1.1, j as f64 * 0.7 + 0.1 * i as f64, k as f64 * 0.5);
                    pts.push(x);
                    vel.push(v0 + omega.cross(x));
                    mass.push(1.0 + 0.1 * ((i + 2 * j + 3 * k) % 4) as f64);
                }
            }
        }
        let r = rotation(&pts, &vel, &mass);
        assert!((r.angular_velocity - omega).length() < 1e-12 * omega.length(), "{r:?}");
        assert!((r.period() - 2.0 * std::f64::consts::PI / omega.length()).abs() < 1e-10, "{r:?}");
        let k_rot = 0.5 * omega.dot(r.angular_momentum);
        assert!(r.internal_kinetic_energy < 1e-12 * k_rot, "{r:?}");
        // Add a shear flow: K_int becomes positive.
        let sheared: Vec<DVec3> = vel.iter().zip(&pts).map(|(v, x)| *v + DVec3::new(0.05 * x.y, 0.0, 0.0)).collect();
        assert!(rotation(&pts, &sheared, &mass).internal_kinetic_energy > 1e-4 * k_rot);
    }

    #[test]
    fn a_body_at_rest_has_no_spin() {
        let r = rotation(&[DVec3::X, DVec3::Y], &[DVec3::ZERO; 2], &[1.0, 1.0]);
        assert_eq!(r.angular_velocity, DVec3::ZERO);
        assert_eq!(r.period(), f64::INFINITY);
        assert_eq!(rotation(&[], &[], &[]).period(), f64::INFINITY);
    }
}
