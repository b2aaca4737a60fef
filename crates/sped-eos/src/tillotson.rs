//! The Tillotson (1962) equation of state for rock, ice and metal.

use crate::{EosValues, EquationOfState};
use sped_math::{ParameterError, error::require_positive};

/// Parameters of the Tillotson EOS (SI units), in the notation of Benz &
/// Asphaug (1999), Table II.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TillotsonParameters {
    /// Reference density ρ0 (kg/m³).
    pub reference_density: f64,
    /// A (Pa), the bulk modulus at ρ0.
    pub a_modulus: f64,
    /// B (Pa).
    pub b_modulus: f64,
    /// E0 (J/kg).
    pub e0: f64,
    /// E_iv, energy of incipient vaporisation (J/kg).
    pub e_iv: f64,
    /// E_cv, energy of complete vaporisation (J/kg).
    pub e_cv: f64,
    /// a (dimensionless).
    pub a: f64,
    /// b (dimensionless).
    pub b: f64,
    /// α (dimensionless).
    pub alpha: f64,
    /// β (dimensionless).
    pub beta: f64,
}

impl TillotsonParameters {
    /// Basalt (Benz & Asphaug 1999, Table II).
    pub const BASALT: Self = Self {
        reference_density: 2700.0,
        a_modulus: 26.7e9,
        b_modulus: 26.7e9,
        e0: 487e6,
        e_iv: 4.72e6,
        e_cv: 18.2e6,
        a: 0.5,
        b: 1.5,
        alpha: 5.0,
        beta: 5.0,
    };
    /// Water ice (Benz & Asphaug 1999, Table II).
    pub const ICE: Self = Self {
        reference_density: 917.0,
        a_modulus: 9.47e9,
        b_modulus: 9.47e9,
        e0: 10e6,
        e_iv: 0.773e6,
        e_cv: 3.04e6,
        a: 0.3,
        b: 0.1,
        alpha: 10.0,
        beta: 5.0,
    };
    /// Iron (Benz, Slattery & Cameron 1987).
    pub const IRON: Self = Self {
        reference_density: 7860.0,
        a_modulus: 128e9,
        b_modulus: 105e9,
        e0: 9.5e6,
        e_iv: 1.42e6,
        e_cv: 8.45e6,
        a: 0.5,
        b: 1.5,
        alpha: 5.0,
        beta: 5.0,
    };
    /// Granite (Melosh 1989).
    pub const GRANITE: Self = Self {
        reference_density: 2680.0,
        a_modulus: 18e9,
        b_modulus: 18e9,
        e0: 16e6,
        e_iv: 3.5e6,
        e_cv: 18e6,
        a: 0.5,
        b: 1.3,
        alpha: 5.0,
        beta: 5.0,
    };
}

/// Tillotson EOS with a floor on the sound speed.
///
/// With `η = ρ/ρ0`, `μ = η − 1`, `ω = u/(E0 η²) + 1`, `z = 1/η − 1`:
/// - compressed (`η ≥ 1`) or cold expanded (`η < 1`, `u ≤ E_iv`):
///   `P_c = (a + b/ω) ρ u + A μ + B μ²`;
/// - hot expanded (`η < 1`, `u ≥ E_cv`):
///   `P_e = a ρ u + (b ρ u/ω + A μ e^{−β z}) e^{−α z²}`;
/// - intermediate (`η < 1`, `E_iv < u < E_cv`): linear in `u` between the two,
///   `P = ((u − E_iv) P_e + (E_cv − u) P_c)/(E_cv − E_iv)` (Melosh 1989).
///
/// The pressure is continuous across all three boundaries. The sound speed is
/// `c² = ∂P/∂ρ|_u + (P/ρ²) ∂P/∂u|_ρ` from the analytic derivatives of the
/// branch in force. In cold expanded states `∂P/∂ρ = (A + 2Bμ)/ρ0 + …` turns
/// negative for `η ≲ 1 − A/(2B)` (0.5 for basalt) and `c²` with it, so `c` is
/// floored at `sound_speed_floor` (default `0.1 sqrt(A/ρ0)`): the floor keeps
/// the time step and the artificial viscosity meaningful and does not touch
/// the pressure. Negative `u` (a numerical undershoot) is evaluated as `u = 0`,
/// so `ω ≥ 1` and no branch divides by zero.
///
/// ```
/// use sped_eos::{EquationOfState, Tillotson, TillotsonParameters};
/// let basalt = Tillotson::new(TillotsonParameters::BASALT)?;
/// // At the reference state the pressure vanishes and c = sqrt(A/ρ0).
/// let s = basalt.evaluate(2700.0, 0.0);
/// assert!(s.pressure.abs() < 1e-6);
/// assert!((s.sound_speed - (26.7e9f64 / 2700.0).sqrt()).abs() < 1e-6);
/// // Compressed by 1 %: P ≈ A μ + B μ².
/// let p = basalt.evaluate(2727.0, 0.0).pressure;
/// assert!((p - (26.7e9 * 0.01 + 26.7e9 * 1e-4)).abs() < 1.0);
/// # Ok::<(), sped_eos::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(try_from = "crate::TillotsonParams", into = "crate::TillotsonParams"))]
pub struct Tillotson {
    p: TillotsonParameters,
    sound_speed_floor: f64,
}

impl Tillotson {
    /// Validates the parameters (positive moduli and energies,
    /// `E_iv < E_cv`); the sound-speed floor defaults to `0.1 sqrt(A/ρ0)`.
    pub fn new(p: TillotsonParameters) -> Result<Self, ParameterError> {
        const M: &str = "Tillotson";
        require_positive(M, "reference_density", p.reference_density)?;
        require_positive(M, "A", p.a_modulus)?;
        if !p.b_modulus.is_finite() {
            return Err(ParameterError::new(M, "B", p.b_modulus, "finite"));
        }
        require_positive(M, "E0", p.e0)?;
        require_positive(M, "E_iv", p.e_iv)?;
        require_positive(M, "E_cv", p.e_cv)?;
        if p.e_cv <= p.e_iv {
            return Err(ParameterError::new(M, "E_cv", p.e_cv, "> E_iv"));
        }
        for (name, v) in [("a", p.a), ("b", p.b), ("alpha", p.alpha), ("beta", p.beta)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ParameterError::new(M, name, v, "finite and >= 0"));
            }
        }
        let floor = 0.1 * (p.a_modulus / p.reference_density).sqrt();
        Ok(Self { p, sound_speed_floor: floor })
    }

    /// Basalt preset.
    pub fn basalt() -> Self {
        Self::new(TillotsonParameters::BASALT).expect("preset is valid")
    }
    /// Ice preset.
    pub fn ice() -> Self {
        Self::new(TillotsonParameters::ICE).expect("preset is valid")
    }
    /// Iron preset.
    pub fn iron() -> Self {
        Self::new(TillotsonParameters::IRON).expect("preset is valid")
    }
    /// Granite preset.
    pub fn granite() -> Self {
        Self::new(TillotsonParameters::GRANITE).expect("preset is valid")
    }

    /// Replace the sound-speed floor (m/s, > 0).
    pub fn with_sound_speed_floor(mut self, floor: f64) -> Result<Self, ParameterError> {
        self.sound_speed_floor = require_positive("Tillotson", "sound_speed_floor", floor)?;
        Ok(self)
    }

    /// The parameters.
    pub fn parameters(&self) -> &TillotsonParameters {
        &self.p
    }

    /// The sound-speed floor.
    pub fn sound_speed_floor(&self) -> f64 {
        self.sound_speed_floor
    }

    /// `(P, ∂P/∂ρ, ∂P/∂u)` of the compressed/cold branch.
    #[inline(always)]
    fn compressed(&self, rho: f64, u: f64) -> (f64, f64, f64) {
        let p = &self.p;
        let eta = rho / p.reference_density;
        let mu = eta - 1.0;
        let w0 = 1.0 / (p.e0 * eta * eta);
        let omega = u * w0 + 1.0;
        let g = p.a + p.b / omega;
        let pressure = g * rho * u + p.a_modulus * mu + p.b_modulus * mu * mu;
        let dp_drho = g * u
            + 2.0 * p.b * u * (omega - 1.0) / (omega * omega)
            + (p.a_modulus + 2.0 * p.b_modulus * mu) / p.reference_density;
        let dp_du = g * rho - rho * u * p.b * w0 / (omega * omega);
        (pressure, dp_drho, dp_du)
    }

    /// `(P, ∂P/∂ρ, ∂P/∂u)` of the hot expanded branch.
    #[inline(always)]
    fn expanded(&self, rho: f64, u: f64) -> (f64, f64, f64) {
        let p = &self.p;
        let eta = rho / p.reference_density;
        let mu = eta - 1.0;
        let z = 1.0 / eta - 1.0;
        let w0 = 1.0 / (p.e0 * eta * eta);
        let omega = u * w0 + 1.0;
        let eb = (-p.beta * z).exp();
        let f = (-p.alpha * z * z).exp();
        let g = p.b * rho * u / omega + p.a_modulus * mu * eb;
        let pressure = p.a * rho * u + g * f;
        let dg_drho = p.b * u / omega
            + 2.0 * p.b * u * (omega - 1.0) / (omega * omega)
            + p.a_modulus / p.reference_density * eb
            + p.a_modulus * mu * p.beta * eb * (z + 1.0) / rho;
        let df_drho = f * 2.0 * p.alpha * z * (z + 1.0) / rho;
        let dp_drho = p.a * u + dg_drho * f + g * df_drho;
        let dp_du = p.a * rho + f * (p.b * rho / omega - p.b * rho * u * w0 / (omega * omega));
        (pressure, dp_drho, dp_du)
    }

    /// Pressure and its partial derivatives `(P, ∂P/∂ρ|_u, ∂P/∂u|_ρ)`.
    #[inline]
    pub fn pressure_and_derivatives(&self, density: f64, energy: f64) -> (f64, f64, f64) {
        self.branches(density, energy)
    }

    /// The branch selection of [`Tillotson::pressure_and_derivatives`],
    /// always inlined, so that a caller of the pressure alone lets the
    /// compiler drop the derivatives.
    #[inline(always)]
    fn branches(&self, density: f64, energy: f64) -> (f64, f64, f64) {
        let p = &self.p;
        let rho = density.max(1e-300);
        let u = energy.max(0.0);
        if rho >= p.reference_density || u <= p.e_iv {
            self.compressed(rho, u)
        } else if u >= p.e_cv {
            self.expanded(rho, u)
        } else {
            let (pc, dc_rho, dc_u) = self.compressed(rho, u);
            let (pe, de_rho, de_u) = self.expanded(rho, u);
            let span = p.e_cv - p.e_iv;
            let we = (u - p.e_iv) / span;
            let wc = 1.0 - we;
            (we * pe + wc * pc, we * de_rho + wc * dc_rho, we * de_u + wc * dc_u + (pe - pc) / span)
        }
    }
}

impl EquationOfState for Tillotson {
    const NAME: &'static str = "tillotson";
    type State = ();
    /// The pressure of [`Tillotson::pressure_and_derivatives`]; the
    /// derivatives, unused, are compiled away.
    #[inline]
    fn pressure(&self, density: f64, energy: f64) -> f64 {
        self.branches(density, energy).0
    }
    #[inline]
    fn evaluate(&self, density: f64, energy: f64) -> EosValues {
        let (pressure, dp_drho, dp_du) = self.pressure_and_derivatives(density, energy);
        let rho = density.max(1e-300);
        let c2 = dp_drho + pressure / (rho * rho) * dp_du;
        let floor = self.sound_speed_floor;
        let c = if c2 > floor * floor { c2.sqrt() } else { floor };
        EosValues { pressure, sound_speed: c }
    }
    fn reference_density(&self) -> f64 {
        self.p.reference_density
    }
    fn bulk_modulus(&self) -> f64 {
        self.p.a_modulus
    }
    fn name(&self) -> &'static str {
        "tillotson"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn reference_state_has_zero_pressure_and_bulk_speed() {
        let t = Tillotson::basalt();
        let s = t.evaluate(2700.0, 0.0);
        assert_eq!(s.pressure, 0.0);
        // c² = A/ρ0 at η = 1, u = 0: 3144.6 m/s.
        assert!((s.sound_speed - (26.7e9f64 / 2700.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn compressed_value_by_hand() {
        // η = 1.1, u = 1 MJ/kg, basalt: ω = 1e6/(487e6·1.21) + 1 = 1.0016970;
        // P = (0.5 + 1.5/ω)·2970·1e6 + 26.7e9·0.1 + 26.7e9·0.01.
        let t = Tillotson::basalt();
        let omega = 1e6 / (487e6 * 1.21) + 1.0;
        let expect = (0.5 + 1.5 / omega) * 2970.0 * 1e6 + 26.7e9 * 0.1 + 26.7e9 * 0.01;
        let (p, _, _) = t.pressure_and_derivatives(2970.0, 1e6);
        assert!((p - expect).abs() < 1e-6 * expect);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let t = Tillotson::basalt();
        for &(eta, u) in &[(1.2, 1e6), (0.9, 1e6), (0.8, 10e6), (0.6, 30e6), (0.3, 100e6), (1.5, 1e9)] {
            let rho = eta * 2700.0;
            let (_, dr, du) = t.pressure_and_derivatives(rho, u);
            let hr = 1e-6 * rho;
            let hu = 1e-6 * u;
            let fr =
                (t.pressure_and_derivatives(rho + hr, u).0 - t.pressure_and_derivatives(rho - hr, u).0) / (2.0 * hr);
            let fu =
                (t.pressure_and_derivatives(rho, u + hu).0 - t.pressure_and_derivatives(rho, u - hu).0) / (2.0 * hu);
            // Central differences with relative step 1e-6: truncation ~1e-12,
            // cancellation ~1e-10 relative of P/h; 1e-5 is comfortably above.
            assert!((dr - fr).abs() <= 1e-5 * fr.abs().max(1e3), "dρ at η={eta}, u={u}: {dr} vs {fr}");
            assert!((du - fu).abs() <= 1e-5 * fu.abs().max(1e-3), "du at η={eta}, u={u}: {du} vs {fu}");
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        let mut p = TillotsonParameters::BASALT;
        p.e_cv = p.e_iv;
        assert!(Tillotson::new(p).is_err());
        let mut p = TillotsonParameters::BASALT;
        p.a_modulus = -1.0;
        assert!(Tillotson::new(p).is_err());
        assert!(Tillotson::basalt().with_sound_speed_floor(0.0).is_err());
    }

    #[test]
    fn presets_are_valid() {
        for t in [Tillotson::basalt(), Tillotson::ice(), Tillotson::iron(), Tillotson::granite()] {
            let s = t.evaluate(t.reference_density() * 1.01, 1e5);
            assert!(s.pressure > 0.0 && s.sound_speed > 0.0);
        }
    }

    fn all() -> [Tillotson; 4] {
        [Tillotson::basalt(), Tillotson::ice(), Tillotson::iron(), Tillotson::granite()]
    }

    proptest! {
        /// Finite pressure and sound speed at or above the floor over the
        /// whole range the issue names: ρ/ρ0 ∈ [1e-3, 10], u ∈ [0, 100 E0].
        #[test]
        fn finite_everywhere(log_eta in -3.0f64..1.0, x in 0.0f64..1.0, k in 0usize..4) {
            let t = all()[k];
            let p = t.parameters();
            let rho = p.reference_density * 10f64.powf(log_eta);
            // Sample u log-uniformly over [1e-6 E0, 100 E0], plus exact zero.
            let u = if x < 0.02 { 0.0 } else { p.e0 * 10f64.powf(-6.0 + 8.0 * x) };
            let s = t.evaluate(rho, u);
            prop_assert!(s.pressure.is_finite(), "P({rho}, {u}) = {}", s.pressure);
            prop_assert!(s.sound_speed.is_finite() && s.sound_speed >= t.sound_speed_floor());
            // The pressure alone (the plastic return's) is the same, bit for
            // bit, in every branch this samples (compressed, expanded, mixed).
            prop_assert_eq!(t.pressure(rho, u).to_bits(), s.pressure.to_bits(), "P alone at ({}, {})", rho, u);
        }

        /// Continuity across each branch boundary: η = 1 (all u), u = E_iv and
        /// u = E_cv (η < 1). A relative step of 1e-9 moves P by at most
        /// |∂P| · step, bounded here by 1e-6 of the pressure scale A.
        #[test]
        fn continuous_across_branches(s in 0.0f64..1.0, k in 0usize..4) {
            let t = all()[k];
            let p = *t.parameters();
            let d = 1e-9;
            let scale = p.a_modulus;
            let eta = 1e-3 + s * (1.0 - 1e-3);
            let rho = eta * p.reference_density;
            for &u0 in &[p.e_iv, p.e_cv] {
                let below = t.pressure_and_derivatives(rho, u0 * (1.0 - d)).0;
                let above = t.pressure_and_derivatives(rho, u0 * (1.0 + d)).0;
                prop_assert!((below - above).abs() <= 1e-6 * scale, "u = {u0}, η = {eta}: {below} vs {above}");
            }
            let u = s * 100.0 * p.e0;
            let below = t.pressure_and_derivatives(p.reference_density * (1.0 - d), u).0;
            let above = t.pressure_and_derivatives(p.reference_density * (1.0 + d), u).0;
            prop_assert!((below - above).abs() <= 1e-6 * scale.max(above.abs()), "η = 1, u = {u}: {below} vs {above}");
        }

        /// Compressed states: pressure increases with density and energy.
        #[test]
        fn monotone_when_compressed(eta in 1.0f64..10.0, u in 0.0f64..1e8) {
            let t = Tillotson::basalt();
            let rho = eta * 2700.0;
            let (p0, _, _) = t.pressure_and_derivatives(rho, u);
            let (p1, _, _) = t.pressure_and_derivatives(rho * 1.001, u);
            let (p2, _, _) = t.pressure_and_derivatives(rho, u * 1.001 + 1.0);
            prop_assert!(p1 > p0 && p2 > p0);
        }
    }
}
