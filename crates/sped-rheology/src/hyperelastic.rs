//! Hyperelasticity: stress as a function of the deformation gradient.
//!
//! Unlike a [`crate::Rheology`], which advances a stored stress in rate
//! form from the velocity gradient, a hyperelastic material derives the
//! stress from a strain energy of the deformation `F = ∂x/∂X` relative to a
//! reference configuration. It is the material of solvers that keep that
//! configuration (the total-Lagrangian solid, crate
//! `sped-total-lagrangian`).

use sped_math::error::require_positive;
use sped_math::{ParameterError, Tensor3};

/// The Saint Venant–Kirchhoff hyperelastic solid (Ciarlet 1988,
/// *Mathematical Elasticity* I; Bonet & Wood 2008, *Nonlinear Continuum
/// Mechanics for Finite Element Analysis*): second Piola–Kirchhoff
/// stress `S = λ tr(E) I + 2μ E` of the Green–Lagrange strain
/// `E = ½ (FᵀF − I)`, energy density `ψ = ½ λ tr(E)² + μ E : E` per unit
/// reference volume. Linear elasticity for small strain at any rotation
/// (frame indifferent, so a finite rotation costs no energy); in 2D, plane
/// strain (`F_zz = 1`).
///
/// ```
/// use sped_math::Tensor3;
/// use sped_rheology::StVenantKirchhoff;
/// let m = StVenantKirchhoff::new(1000.0, 2e6, 0.3)?;
/// // The reference state is stress free.
/// let (p, psi) = m.first_piola(&Tensor3::IDENTITY);
/// assert!(p.m.iter().flatten().all(|&v| v == 0.0) && psi == 0.0);
/// # Ok::<(), sped_rheology::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StVenantKirchhoff {
    /// Reference density (kg/m³).
    pub density: f64,
    /// Lamé's first parameter λ (Pa).
    pub lambda: f64,
    /// Shear modulus μ (Pa).
    pub shear: f64,
}

impl StVenantKirchhoff {
    /// From density, Young's modulus `E` and Poisson's ratio `ν`
    /// (−1 < ν < ½).
    pub fn new(density: f64, young: f64, poisson: f64) -> Result<Self, ParameterError> {
        require_positive("StVenantKirchhoff", "density", density)?;
        require_positive("StVenantKirchhoff", "young", young)?;
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(ParameterError::new("StVenantKirchhoff", "poisson", poisson, "-1 < ν < 0.5"));
        }
        let shear = young / (2.0 * (1.0 + poisson));
        let lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
        Ok(Self { density, lambda, shear })
    }

    /// Young's modulus.
    pub fn young(&self) -> f64 {
        self.shear * (3.0 * self.lambda + 2.0 * self.shear) / (self.lambda + self.shear)
    }

    /// Longitudinal (P-wave) speed `sqrt((λ + 2μ)/ρ)`.
    pub fn longitudinal_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.shear) / self.density).sqrt()
    }

    /// First Piola–Kirchhoff stress `P = F S` and the energy density `ψ`.
    pub fn first_piola(&self, f: &Tensor3) -> (Tensor3, f64) {
        let mut e = [[0.0; 3]; 3];
        for (a, row) in e.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                let c: f64 = (0..3).map(|k| f.m[k][a] * f.m[k][b]).sum();
                *v = 0.5 * (c - if a == b { 1.0 } else { 0.0 });
            }
        }
        let tr = e[0][0] + e[1][1] + e[2][2];
        let mut s = [[0.0; 3]; 3];
        let mut ee = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] = 2.0 * self.shear * e[a][b] + if a == b { self.lambda * tr } else { 0.0 };
                ee += e[a][b] * e[a][b];
            }
        }
        let mut p = Tensor3::ZERO;
        for a in 0..3 {
            for b in 0..3 {
                p.m[a][b] = (0..3).map(|k| f.m[a][k] * s[k][b]).sum();
            }
        }
        (p, 0.5 * self.lambda * tr * tr + self.shear * ee)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn material() -> StVenantKirchhoff {
        StVenantKirchhoff::new(1000.0, 2e6, 0.3975).unwrap()
    }

    #[test]
    fn saint_venant_kirchhoff_is_hooke_at_small_strain_and_frame_indifferent() {
        let m = material();
        // F = I + ε with symmetric ε: P = λ tr ε I + 2μ ε + O(ε²).
        let eps = [[1e-6, 2e-7, 0.0], [2e-7, -3e-7, 0.0], [0.0, 0.0, 0.0]];
        let mut f = Tensor3::IDENTITY;
        for a in 0..3 {
            for b in 0..3 {
                f.m[a][b] += eps[a][b];
            }
        }
        let (p, psi) = m.first_piola(&f);
        let tr = eps[0][0] + eps[1][1];
        for a in 0..3 {
            for b in 0..3 {
                let hooke = 2.0 * m.shear * eps[a][b] + if a == b { m.lambda * tr } else { 0.0 };
                // The quadratic terms are O(E ε²) = 2e-12 E.
                assert!((p.m[a][b] - hooke).abs() < 1e-10 * m.young(), "{a}{b}: {} vs {hooke}", p.m[a][b]);
            }
        }
        assert!(psi > 0.0);
        // ψ(RF) = ψ(F) and P(RF) = R P(F).
        let (c, s) = (1.1f64.cos(), 1.1f64.sin());
        let rot = Tensor3 { m: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]] };
        let big = Tensor3 { m: [[1.1, 0.2, 0.0], [-0.1, 0.95, 0.05], [0.0, 0.1, 1.02]] };
        let (p0, psi0) = m.first_piola(&big);
        let (p1, psi1) = m.first_piola(&rot.matmul(&big));
        assert!((psi1 - psi0).abs() < 1e-12 * psi0);
        let rp0 = rot.matmul(&p0);
        for a in 0..3 {
            for b in 0..3 {
                assert!((p1.m[a][b] - rp0.m[a][b]).abs() < 1e-12 * m.young());
            }
        }
        assert!(StVenantKirchhoff::new(1000.0, 2e6, 0.5).is_err());
        assert!(StVenantKirchhoff::new(-1.0, 2e6, 0.3).is_err());
    }
}
