//! The hyperelastic material of the total-Lagrangian solid.

use crate::error::SpedError;
use sped_math::error::require_positive;
use sped_math::{ParameterError, Tensor3};

/// The Saint Venant–Kirchhoff hyperelastic solid: second Piola–Kirchhoff
/// stress `S = λ tr(E) I + 2μ E` of the Green–Lagrange strain
/// `E = ½ (FᵀF − I)`, energy density `ψ = ½ λ tr(E)² + μ E : E` per unit
/// reference volume. Linear elasticity for small strain at any rotation; in
/// 2D, plane strain (`F_zz = 1`).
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
    pub fn new(density: f64, young: f64, poisson: f64) -> Result<Self, SpedError> {
        require_positive("StVenantKirchhoff", "density", density)?;
        require_positive("StVenantKirchhoff", "young", young)?;
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(ParameterError::new("StVenantKirchhoff", "poisson", poisson, "-1 < ν < 0.5").into());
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
