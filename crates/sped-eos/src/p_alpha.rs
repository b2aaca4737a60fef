//! The P–α model of a porous body (Herrmann 1969; Carroll & Holt 1972),
//! in the SPH form of Jutzi, Benz & Michel (2008, Icarus 198, 242).

use crate::{EosValues, EquationOfState, ModelState, paired_eos_state};
use sped_math::ParameterError;
use sped_math::bytes::{DecodeError, Decoder, Encoder};

/// A porous body whose solid matrix follows the equation of state `E`.
///
/// The distention `α = ρ_s/ρ ≥ 1` relates the bulk density `ρ` to the
/// matrix density `ρ_s`, and the bulk pressure is `P = P_s(ρ_s, u)/α`
/// (Jutzi et al. 2008, eq. 4). Pores crush along the quadratic curve of
/// their eq. 8,
///
/// `α(P) = 1 + (α_0 − 1) ((P_s − P)/(P_s − P_e))²` for `P_e < P < P_s`,
///
/// with `α = α_0` below the elastic pressure `P_e` and `α = 1` (no pores
/// left) above the compaction pressure `P_s`. Compaction is irreversible:
/// a particle keeps the smallest distention it has reached ([`Compaction`],
/// its per-particle state), unloads and reloads at that distention, and
/// crushes further only where the pressure exceeds the curve's value there.
/// Where it crushes, the model solves `P = P_s(α(P) ρ, u)/α(P)` for `P` (one
/// root: the left side falls with `P` for any matrix with `ρ_s c_s² > P_s`).
///
/// The sound speed is the matrix's at `ρ_s`, `∂P/∂ρ` at fixed distention:
/// the elastic waves of the porous body, the fastest signal and so the one
/// the time step must resolve. (Jutzi et al. interpolate towards a slower
/// porous elastic speed `c_e` of their own; sped's time step keeps the
/// matrix's.)
///
/// ```
/// use sped_eos::{Compaction, EquationOfState, LinearElastic, PAlpha};
/// let matrix = LinearElastic::new(2700.0, 26.7e9)?;
/// let eos = PAlpha::new(matrix, 1.25, 1e6, 1e8)?;
/// assert_eq!(eos.reference_density(), 2700.0 / 1.25);
/// let mut state = Compaction::default();
/// let s = eos.evaluate_with(2400.0, 0.0, &mut state);
/// assert!(s.pressure > 1e6 && state.distention(&eos) < 1.25);
/// # Ok::<(), sped_eos::ParameterError>(())
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PAlpha<E> {
    matrix: E,
    initial_distention: f64,
    elastic_pressure: f64,
    solid_pressure: f64,
}

/// The compaction history of one particle: `0` for pores as they were made
/// (distention `α_0`), `1` for no pores left (`α = 1`), linear in `α`
/// between ([`Compaction::distention`]). It never decreases.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Compaction {
    /// `(α_0 − α)/(α_0 − 1)`.
    pub compaction: f64,
}

impl Compaction {
    /// The distention `α` of this history in the model `eos`.
    #[inline]
    pub fn distention<E>(&self, eos: &PAlpha<E>) -> f64 {
        1.0 + (eos.initial_distention - 1.0) * (1.0 - self.compaction)
    }
}

impl ModelState for Compaction {
    const FIELD_COUNT: usize = 1;
    fn field_name(_k: usize) -> &'static str {
        "compaction"
    }
    /// No rate: the EOS sets the compaction where it evaluates.
    #[inline(always)]
    fn advance(&mut self, _rate: &Self, _dt: f64) {}
    #[inline(always)]
    fn advance_from(&mut self, _base: &Self, _rate: &Self, _dt: f64) {}
    fn field(&self, _k: usize) -> f64 {
        self.compaction
    }
    fn encode(&self, out: &mut Encoder) {
        out.f64(self.compaction);
    }
    fn decode(input: &mut Decoder<'_>) -> Result<Self, DecodeError> {
        Ok(Self { compaction: input.f64()? })
    }
}

paired_eos_state!(Compaction);

impl<E: EquationOfState<State = ()>> PAlpha<E> {
    /// A porous body of matrix `matrix`, initial distention `α_0 ≥ 1`
    /// (porosity `1 − 1/α_0`), elastic pressure `P_e ≥ 0` where pores begin
    /// to crush and compaction pressure `P_s > P_e` (Pa) where none are
    /// left.
    pub fn new(
        matrix: E,
        initial_distention: f64,
        elastic_pressure: f64,
        solid_pressure: f64,
    ) -> Result<Self, ParameterError> {
        if !(initial_distention.is_finite() && initial_distention >= 1.0) {
            return Err(ParameterError::new("PAlpha", "initial_distention", initial_distention, "finite and >= 1"));
        }
        if !(elastic_pressure.is_finite() && elastic_pressure >= 0.0) {
            return Err(ParameterError::new("PAlpha", "elastic_pressure", elastic_pressure, "finite and >= 0"));
        }
        if !(solid_pressure.is_finite() && solid_pressure > elastic_pressure) {
            return Err(ParameterError::new(
                "PAlpha",
                "solid_pressure",
                solid_pressure,
                "finite and > the elastic pressure",
            ));
        }
        Ok(Self { matrix, initial_distention, elastic_pressure, solid_pressure })
    }

    /// A body of `matrix` without pores (`α_0 = 1`): its pressure, sound
    /// speed and energy are the matrix's exactly (a material beside porous
    /// ones in a scene whose EOS type is `PAlpha`).
    pub fn without_pores(matrix: E) -> Self {
        Self { matrix, initial_distention: 1.0, elastic_pressure: 0.0, solid_pressure: 1.0 }
    }

    /// The matrix's equation of state.
    pub fn matrix(&self) -> &E {
        &self.matrix
    }

    /// Initial distention `α_0`.
    pub fn initial_distention(&self) -> f64 {
        self.initial_distention
    }

    /// The crush curve `α(P)` (Jutzi et al. 2008, eq. 8).
    pub fn crush_curve(&self, pressure: f64) -> f64 {
        let (pe, ps) = (self.elastic_pressure, self.solid_pressure);
        if pressure <= pe {
            self.initial_distention
        } else if pressure >= ps {
            1.0
        } else {
            let x = (ps - pressure) / (ps - pe);
            1.0 + (self.initial_distention - 1.0) * x * x
        }
    }

    /// The pressure where the crush curve reaches distention `alpha`
    /// (`P_e` at `α_0`, `P_s` at 1).
    fn crush_pressure(&self, alpha: f64) -> f64 {
        let (pe, ps) = (self.elastic_pressure, self.solid_pressure);
        let span = self.initial_distention - 1.0;
        if span <= 0.0 {
            return ps;
        }
        let x = ((alpha - 1.0) / span).clamp(0.0, 1.0).sqrt();
        ps - (ps - pe) * x
    }

    /// Bulk pressure and matrix sound speed at distention `alpha`.
    #[inline]
    fn at(&self, alpha: f64, density: f64, energy: f64) -> EosValues {
        let m = self.matrix.evaluate(alpha * density, energy);
        EosValues { pressure: m.pressure / alpha, sound_speed: m.sound_speed }
    }

    /// The distention where `P = P_s(α(P) ρ, u)/α(P)` on the crush curve
    /// between the pressures `low` (where the bulk pressure exceeds the
    /// curve) and `P_s`: regula falsi with the Illinois step, to the last
    /// bits of `P`.
    fn crushed_distention(&self, low: f64, density: f64, energy: f64) -> f64 {
        let g = |p: f64| {
            let alpha = self.crush_curve(p);
            self.matrix.pressure(alpha * density, energy) / alpha - p
        };
        let (mut a, mut b) = (low, self.solid_pressure);
        let (mut ga, mut gb) = (g(a), g(b));
        if gb >= 0.0 {
            return 1.0;
        }
        let mut side = 0i8;
        for _ in 0..200 {
            let mut p = (a * gb - b * ga) / (gb - ga);
            if !(p > a && p < b) {
                p = 0.5 * (a + b);
            }
            if p <= a || p >= b {
                break;
            }
            let gp = g(p);
            if gp == 0.0 {
                return self.crush_curve(p);
            }
            if gp > 0.0 {
                (a, ga) = (p, gp);
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            } else {
                (b, gb) = (p, gp);
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            }
        }
        self.crush_curve(0.5 * (a + b))
    }
}

impl<E: EquationOfState<State = ()>> EquationOfState for PAlpha<E> {
    const NAME: &'static str = "p_alpha";
    type State = Compaction;

    /// The virgin body (no compaction yet).
    fn evaluate(&self, density: f64, energy: f64) -> EosValues {
        self.evaluate_with(density, energy, &mut Compaction::default())
    }

    fn evaluate_with(&self, density: f64, energy: f64, state: &mut Compaction) -> EosValues {
        let alpha = state.distention(self);
        let trial = self.at(alpha, density, energy);
        if self.initial_distention > 1.0 && self.crush_curve(trial.pressure) < alpha {
            // Beyond the curve: crush to where the pressure meets it.
            let crushed = self.crushed_distention(self.crush_pressure(alpha), density, energy);
            let c = 1.0 - (crushed - 1.0) / (self.initial_distention - 1.0);
            state.compaction = c.clamp(state.compaction, 1.0);
            return self.at(state.distention(self), density, energy);
        }
        trial
    }

    fn pressure_with(&self, density: f64, energy: f64, state: &Compaction) -> f64 {
        let alpha = state.distention(self);
        self.matrix.pressure(alpha * density, energy) / alpha
    }

    /// The bulk density at zero pressure: the matrix's over `α_0`.
    fn reference_density(&self) -> f64 {
        self.matrix.reference_density() / self.initial_distention
    }

    /// `ρ_0 ∂P/∂ρ` at fixed distention: the matrix's over `α_0`.
    fn bulk_modulus(&self) -> f64 {
        self.matrix.bulk_modulus() / self.initial_distention
    }

    fn name(&self) -> &'static str {
        "p_alpha"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LinearElastic, Tillotson, TillotsonParameters};
    use proptest::prelude::*;

    fn porous_basalt() -> PAlpha<Tillotson> {
        // Porosity 20 % (α_0 = 1.25); pores crush between 1 MPa and 100 MPa
        // (the order of the crush pressures of Jutzi et al. 2008, Table 1).
        PAlpha::new(Tillotson::new(TillotsonParameters::BASALT).expect("preset"), 1.25, 1e6, 1e8).expect("valid")
    }

    /// `P = P_s(α ρ, u)/α` at the stored distention, relative to `P`:
    /// the defining relation (eq. 4), to round-off of the matrix EOS.
    fn relation_error(eos: &PAlpha<Tillotson>, rho: f64, u: f64, s: &Compaction, p: f64) -> f64 {
        let alpha = s.distention(eos);
        (eos.matrix().pressure(alpha * rho, u) / alpha - p).abs() / p.abs().max(1.0)
    }

    #[test]
    fn crush_curve_is_continuous_at_both_ends() {
        let eos = porous_basalt();
        assert_eq!(eos.crush_curve(1e6), 1.25);
        assert_eq!(eos.crush_curve(1e8), 1.0);
        assert!((eos.crush_curve(1e6 * (1.0 + 1e-12)) - 1.25).abs() < 1e-12);
        assert!((eos.crush_curve(1e8 * (1.0 - 1e-12)) - 1.0).abs() < 1e-12);
        for a in [1.0, 1.05, 1.2, 1.25] {
            assert!((eos.crush_curve(eos.crush_pressure(a)) - a).abs() < 1e-14, "inverse at α = {a}");
        }
    }

    #[test]
    fn loading_follows_the_crush_curve() {
        // Quasi-static compression: on the crushing branch the stored
        // distention is the curve's at the pressure returned, and the
        // pressure obeys eq. 4 at that distention. Tolerances: the root is
        // found to the last bits of P (1e-12 relative covers the curve's
        // cancellation near P_s) and eq. 4 holds to the EOS's round-off.
        let eos = porous_basalt();
        let rho0 = eos.reference_density();
        let mut s = Compaction::default();
        let mut crushed = 0;
        for k in 0..=400 {
            let rho = rho0 * (1.0 + 0.3 * k as f64 / 400.0);
            let before = s.compaction;
            let v = eos.evaluate_with(rho, 0.0, &mut s);
            assert!(s.compaction >= before, "compaction never decreases");
            assert!(relation_error(&eos, rho, 0.0, &s, v.pressure) < 1e-13, "eq. 4 at ρ = {rho}");
            if v.pressure > 1e6 && v.pressure < 1e8 {
                crushed += 1;
                let alpha = s.distention(&eos);
                assert!((eos.crush_curve(v.pressure) - alpha).abs() < 1e-12, "on the curve at ρ = {rho}");
            }
        }
        assert!(crushed > 100, "the path crosses the crushing branch ({crushed} points)");
        // Fully compacted at the end: the matrix itself.
        assert_eq!(s.compaction, 1.0);
        let rho = rho0 * 1.3;
        assert_eq!(eos.evaluate_with(rho, 0.0, &mut s).pressure, eos.matrix().pressure(rho, 0.0));
    }

    #[test]
    fn unloading_keeps_the_distention_and_reloading_rejoins_the_curve() {
        let eos = porous_basalt();
        let rho0 = eos.reference_density();
        // Load to the middle of the branch.
        let mut s = Compaction::default();
        let peak_rho = rho0 * 1.12;
        let peak = eos.evaluate_with(peak_rho, 0.0, &mut s);
        assert!(peak.pressure > 1e6 && peak.pressure < 1e8, "mid-branch: P = {}", peak.pressure);
        let kept = s;
        // Unload to tension: the distention stays bit for bit and the
        // pressure follows eq. 4 at it (elastic unloading).
        for k in 0..=50 {
            let rho = peak_rho * (1.0 - 0.1 * k as f64 / 50.0);
            let v = eos.evaluate_with(rho, 0.0, &mut s);
            assert_eq!(s, kept, "no change while unloading at ρ = {rho}");
            assert_eq!(v.pressure, eos.pressure_with(rho, 0.0, &s));
        }
        // Reload: elastic up to the old peak (same distention, pressure
        // back at the old peak's to round-off), then crushing resumes where
        // a single monotone loading would be.
        let again = eos.evaluate_with(peak_rho, 0.0, &mut s);
        assert_eq!(s, kept);
        assert!((again.pressure - peak.pressure).abs() < 1e-9 * peak.pressure);
        let further = peak_rho * 1.03;
        let v = eos.evaluate_with(further, 0.0, &mut s);
        let mut fresh = Compaction::default();
        let w = eos.evaluate_with(further, 0.0, &mut fresh);
        assert!(s.compaction > kept.compaction);
        assert!((s.compaction - fresh.compaction).abs() < 1e-12, "path independent on the loading branch");
        assert!((v.pressure - w.pressure).abs() < 1e-9 * w.pressure);
    }

    #[test]
    fn below_the_elastic_pressure_nothing_crushes() {
        let eos = PAlpha::new(LinearElastic::new(2700.0, 26.7e9).expect("valid"), 1.5, 5e7, 2e8).expect("valid");
        let mut s = Compaction::default();
        // P = K/α0 (ρ/ρ0 − 1)·… stays below P_e for small strains.
        for rho in [1700.0, 1800.0, 1802.0] {
            let v = eos.evaluate_with(rho, 0.0, &mut s);
            assert!(v.pressure < 5e7);
            assert_eq!(s.compaction, 0.0);
            assert_eq!(v, eos.evaluate(rho, 0.0), "the virgin body's stateless form");
        }
        assert_eq!(eos.evaluate(1800.0, 0.0).pressure, 0.0, "zero pressure at ρ_s0/α0");
        // (ρ0 c² of the matrix rounds in its last bits.)
        assert!((eos.bulk_modulus() / (26.7e9 / 1.5) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn a_non_porous_body_is_its_matrix() {
        let m = Tillotson::new(TillotsonParameters::BASALT).expect("preset");
        // Bit for bit, in tension and compression, whatever the crush
        // pressures: `P_s(1·ρ, u)/1` is `P_s(ρ, u)`.
        for eos in [PAlpha::new(m, 1.0, 0.0, 1e8).expect("valid"), PAlpha::without_pores(m)] {
            let mut s = Compaction::default();
            for rho in [2500.0, 2700.0, 3200.0, 4000.0] {
                assert_eq!(eos.evaluate_with(rho, 1e5, &mut s), m.evaluate(rho, 1e5));
                assert_eq!(eos.pressure_with(rho, 1e5, &s).to_bits(), m.pressure(rho, 1e5).to_bits());
                assert_eq!(s.compaction, 0.0);
            }
            assert_eq!(eos.reference_density(), m.reference_density());
        }
    }

    #[test]
    fn rejects_invalid_parameters() {
        let m = LinearElastic::new(2700.0, 26.7e9).expect("valid");
        assert_eq!(PAlpha::new(m, 0.9, 0.0, 1.0).unwrap_err().name, "initial_distention");
        assert_eq!(PAlpha::new(m, 1.2, -1.0, 1.0).unwrap_err().name, "elastic_pressure");
        assert_eq!(PAlpha::new(m, 1.2, 2.0, 2.0).unwrap_err().name, "solid_pressure");
        assert_eq!(PAlpha::new(m, f64::NAN, 0.0, 1.0).unwrap_err().name, "initial_distention");
    }

    #[test]
    fn state_codec_round_trips() {
        let s = Compaction { compaction: 0.3712 };
        let mut e = Encoder::new();
        s.encode(&mut e);
        let bytes = e.into_bytes();
        assert_eq!(Compaction::decode(&mut Decoder::new(&bytes)).expect("decodes"), s);
    }

    proptest! {
        /// Along any path of densities and energies the distention stays in
        /// [1, α0], never grows, and eq. 4 holds at the stored distention.
        #[test]
        fn any_path_is_irreversible_and_consistent(
            path in proptest::collection::vec((0.7f64..1.4, 0.0f64..1e6), 1..40)
        ) {
            let eos = porous_basalt();
            let rho0 = eos.reference_density();
            let mut s = Compaction::default();
            for (r, u) in path {
                let before = s.distention(&eos);
                let v = eos.evaluate_with(r * rho0, u, &mut s);
                let alpha = s.distention(&eos);
                prop_assert!(alpha <= before && (1.0..=1.25).contains(&alpha));
                prop_assert!(relation_error(&eos, r * rho0, u, &s, v.pressure) < 1e-12);
                prop_assert_eq!(v.pressure, eos.pressure_with(r * rho0, u, &s));
            }
        }
    }
}
