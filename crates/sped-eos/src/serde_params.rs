//! The parameter sets of the equations of state as read from and written to
//! files (feature `serde`).
//!
//! Each model deserializes through its `*Params` (`#[serde(try_from)]`), so
//! its own constructor is the one place that checks the values; the keys
//! of a set are those of the file, and a [`ParamsError`] names them. A
//! front end that wants to say where a set came from reads the `*Params`
//! and converts it itself (`TryFrom`), prefixing the key of the error.
//!
//! ```
//! use sped_eos::{AnyEos, AnyEosParams, EquationOfState};
//! // A preset, one of its values replaced.
//! let p: AnyEosParams = serde_json::from_str(r#"{"model": "tillotson", "preset": "basalt", "e_iv": 5e6}"#).unwrap();
//! let eos = AnyEos::try_from(p)?;
//! assert_eq!(eos.reference_density(), 2700.0);
//! # Ok::<(), sped_eos::ParamsError>(())
//! ```

use crate::{AnyEos, EquationOfState, IdealGas, LinearElastic, PAlpha, Tillotson, TillotsonParameters};
use serde::{Deserialize, Serialize};
use sped_math::ParamsError;

/// [`LinearElastic`]: `density` and exactly one of `bulk_modulus` and
/// `sound_speed`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinearElasticParams {
    /// Reference density ρ0 (kg/m³).
    pub density: f64,
    /// Bulk modulus K (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bulk_modulus: Option<f64>,
    /// Bulk sound speed C_s (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sound_speed: Option<f64>,
}

/// The model's names of its parameters as the keys of the parameter sets.
fn density_key(name: &'static str) -> &'static str {
    if name == "reference_density" { "density" } else { name }
}

impl TryFrom<LinearElasticParams> for LinearElastic {
    type Error = ParamsError;
    fn try_from(p: LinearElasticParams) -> Result<Self, ParamsError> {
        let made = match (p.bulk_modulus, p.sound_speed) {
            (Some(k), None) => LinearElastic::new(p.density, k),
            (None, Some(c)) => LinearElastic::from_sound_speed(p.density, c),
            (k, c) => {
                return Err(ParamsError::choice(
                    "LinearElastic",
                    None,
                    if k.is_some() && c.is_some() { "both bulk_modulus and sound_speed" } else { "neither" },
                    "exactly one of bulk_modulus (Pa) and sound_speed (m/s)",
                ));
            }
        };
        made.map_err(|e| ParamsError::from(e).renamed(density_key))
    }
}

impl From<LinearElastic> for LinearElasticParams {
    fn from(e: LinearElastic) -> Self {
        Self { density: e.reference_density(), bulk_modulus: None, sound_speed: Some(e.sound_speed()) }
    }
}

/// [`IdealGas`]: γ and the density bodies start at.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct IdealGasParams {
    /// Adiabatic index γ (> 1).
    pub gamma: f64,
    /// Reference density (kg/m³), used to initialise bodies.
    pub density: f64,
}

impl TryFrom<IdealGasParams> for IdealGas {
    type Error = ParamsError;
    fn try_from(p: IdealGasParams) -> Result<Self, ParamsError> {
        IdealGas::new(p.gamma, p.density).map_err(|e| ParamsError::from(e).renamed(density_key))
    }
}

impl From<IdealGas> for IdealGasParams {
    fn from(e: IdealGas) -> Self {
        Self { gamma: e.gamma(), density: e.reference_density() }
    }
}

/// The names of the [`TillotsonParameters`] presets.
pub const TILLOTSON_PRESETS: &[(&str, TillotsonParameters)] = &[
    ("basalt", TillotsonParameters::BASALT),
    ("granite", TillotsonParameters::GRANITE),
    ("ice", TillotsonParameters::ICE),
    ("iron", TillotsonParameters::IRON),
];

/// [`Tillotson`]: a `preset` (`basalt`, `granite`, `ice`, `iron`) whose
/// values any key given replaces, or all ten parameters; the sound-speed
/// floor is optional.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TillotsonParams {
    /// A preset's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// ρ0 (kg/m³).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_density: Option<f64>,
    /// A (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_modulus: Option<f64>,
    /// B (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_modulus: Option<f64>,
    /// E0 (J/kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e0: Option<f64>,
    /// E_iv (J/kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e_iv: Option<f64>,
    /// E_cv (J/kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e_cv: Option<f64>,
    /// a.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    /// α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// β.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// Floor of the sound speed (m/s); default `0.1 sqrt(A/ρ0)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sound_speed_floor: Option<f64>,
}

impl TryFrom<TillotsonParams> for Tillotson {
    type Error = ParamsError;
    fn try_from(p: TillotsonParams) -> Result<Self, ParamsError> {
        const M: &str = "Tillotson";
        let base = match p.preset.as_deref() {
            None => None,
            Some(name) => match TILLOTSON_PRESETS.iter().find(|(n, _)| *n == name) {
                Some((_, preset)) => Some(*preset),
                None => {
                    return Err(ParamsError::choice(
                        M,
                        Some("preset"),
                        format!("{name:?}"),
                        "basalt, granite, ice or iron",
                    ));
                }
            },
        };
        let value = |key: &'static str, given: Option<f64>, preset: fn(&TillotsonParameters) -> f64| match (given, base)
        {
            (Some(v), _) => Ok(v),
            (None, Some(b)) => Ok(preset(&b)),
            (None, None) => Err(ParamsError::choice(
                M,
                Some(key),
                "missing",
                "a value, or a preset (basalt, granite, ice, iron) to take it from",
            )),
        };
        let parameters = TillotsonParameters {
            reference_density: value("reference_density", p.reference_density, |b| b.reference_density)?,
            a_modulus: value("a_modulus", p.a_modulus, |b| b.a_modulus)?,
            b_modulus: value("b_modulus", p.b_modulus, |b| b.b_modulus)?,
            e0: value("e0", p.e0, |b| b.e0)?,
            e_iv: value("e_iv", p.e_iv, |b| b.e_iv)?,
            e_cv: value("e_cv", p.e_cv, |b| b.e_cv)?,
            a: value("a", p.a, |b| b.a)?,
            b: value("b", p.b, |b| b.b)?,
            alpha: value("alpha", p.alpha, |b| b.alpha)?,
            beta: value("beta", p.beta, |b| b.beta)?,
        };
        let rename = |name: &'static str| match name {
            "A" => "a_modulus",
            "B" => "b_modulus",
            "E0" => "e0",
            "E_iv" => "e_iv",
            "E_cv" => "e_cv",
            other => other,
        };
        let mut eos = Tillotson::new(parameters).map_err(|e| ParamsError::from(e).renamed(rename))?;
        if let Some(floor) = p.sound_speed_floor {
            eos = eos.with_sound_speed_floor(floor)?;
        }
        Ok(eos)
    }
}

impl From<Tillotson> for TillotsonParams {
    fn from(e: Tillotson) -> Self {
        let p = e.parameters();
        Self {
            preset: None,
            reference_density: Some(p.reference_density),
            a_modulus: Some(p.a_modulus),
            b_modulus: Some(p.b_modulus),
            e0: Some(p.e0),
            e_iv: Some(p.e_iv),
            e_cv: Some(p.e_cv),
            a: Some(p.a),
            b: Some(p.b),
            alpha: Some(p.alpha),
            beta: Some(p.beta),
            sound_speed_floor: Some(e.sound_speed_floor()),
        }
    }
}

/// [`AnyEos`]: the model's name under `model` (`linear`, `tillotson`,
/// `ideal_gas`) beside its parameters.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
#[non_exhaustive]
pub enum AnyEosParams {
    /// [`LinearElasticParams`].
    Linear(LinearElasticParams),
    /// [`TillotsonParams`].
    Tillotson(TillotsonParams),
    /// [`IdealGasParams`].
    IdealGas(IdealGasParams),
}

impl TryFrom<AnyEosParams> for AnyEos {
    type Error = ParamsError;
    fn try_from(p: AnyEosParams) -> Result<Self, ParamsError> {
        Ok(match p {
            AnyEosParams::Linear(p) => AnyEos::LinearElastic(p.try_into()?),
            AnyEosParams::Tillotson(p) => AnyEos::Tillotson(p.try_into()?),
            AnyEosParams::IdealGas(p) => AnyEos::IdealGas(p.try_into()?),
        })
    }
}

impl From<AnyEos> for AnyEosParams {
    fn from(e: AnyEos) -> Self {
        match e {
            AnyEos::LinearElastic(e) => AnyEosParams::Linear(e.into()),
            AnyEos::Tillotson(e) => AnyEosParams::Tillotson(e.into()),
            AnyEos::IdealGas(e) => AnyEosParams::IdealGas(e.into()),
        }
    }
}

/// The pores of a [`PAlpha`] body, whose matrix is given apart (a scene
/// file's material `eos`): `initial_distention` α_0 ≥ 1,
/// `elastic_pressure` P_e ≥ 0 and `solid_pressure` P_s > P_e (Pa).
#[derive(Copy, Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PorosityParams {
    /// Initial distention α_0 = ρ_s/ρ ≥ 1 (porosity 1 − 1/α_0).
    pub initial_distention: f64,
    /// Pressure where the pores begin to crush, P_e (Pa).
    pub elastic_pressure: f64,
    /// Pressure where no pores are left, P_s (Pa).
    pub solid_pressure: f64,
}

impl PorosityParams {
    /// The porous body of matrix `matrix` (the constructor's checks).
    pub fn build<E: EquationOfState<State = ()>>(&self, matrix: E) -> Result<PAlpha<E>, ParamsError> {
        Ok(PAlpha::new(matrix, self.initial_distention, self.elastic_pressure, self.solid_pressure)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read<T: serde::de::DeserializeOwned>(json: &str) -> Result<T, String> {
        serde_json::from_str(json).map_err(|e| e.to_string())
    }

    #[test]
    fn the_constructor_checks_and_the_key_is_the_files() {
        let e =
            Tillotson::try_from(TillotsonParams { preset: Some("basalt".into()), a: Some(-1.0), ..Default::default() });
        assert!(matches!(e, Err(ParamsError::Value(ref p)) if p.name == "a" && p.value == -1.0), "{e:?}");
        let e =
            Tillotson::try_from(TillotsonParams { preset: Some("basalt".into()), e0: Some(0.0), ..Default::default() });
        assert!(matches!(e, Err(ParamsError::Value(ref p)) if p.name == "e0"), "{e:?}");
        let e = Tillotson::try_from(TillotsonParams { preset: Some("granit".into()), ..Default::default() });
        assert!(matches!(e, Err(ParamsError::Choice { key: Some("preset"), .. })), "{e:?}");
        let e = Tillotson::try_from(TillotsonParams { a: Some(0.5), ..Default::default() });
        assert!(matches!(e, Err(ParamsError::Choice { key: Some("reference_density"), .. })), "{e:?}");
        let e =
            LinearElastic::try_from(LinearElasticParams { density: -1.0, bulk_modulus: Some(1.0), sound_speed: None });
        assert!(matches!(e, Err(ParamsError::Value(ref p)) if p.name == "density"), "{e:?}");
        // Through serde the model's own check answers too.
        let e = read::<Tillotson>(r#"{"preset": "basalt", "alpha": -2}"#).unwrap_err();
        assert!(e.contains("alpha"), "{e}");
        assert!(read::<AnyEos>(r#"{"model": "linear", "density": 1000, "bulk_modulus": 1e9, "x": 1}"#).is_err());
    }

    #[test]
    fn porosity_builds_through_the_constructor() {
        let p: PorosityParams =
            read(r#"{"initial_distention": 1.25, "elastic_pressure": 1e6, "solid_pressure": 1e8}"#).unwrap();
        let eos = p.build(Tillotson::basalt()).unwrap();
        assert_eq!(eos.initial_distention(), 1.25);
        assert_eq!(eos.reference_density(), Tillotson::basalt().reference_density() / 1.25);
        let low = PorosityParams { solid_pressure: 1e5, ..p };
        let e = low.build(Tillotson::basalt());
        assert!(matches!(e, Err(ParamsError::Value(ref v)) if v.name == "solid_pressure"), "{e:?}");
        assert!(read::<PorosityParams>(r#"{"initial_distention": 1.25, "elastic_pressure": 1e6}"#).is_err());
    }

    #[test]
    fn every_model_round_trips() {
        for eos in [
            AnyEos::Tillotson(Tillotson::granite()),
            AnyEos::LinearElastic(LinearElastic::new(2600.0, 2e7).unwrap()),
            AnyEos::IdealGas(IdealGas::new(1.4, 1.0).unwrap()),
        ] {
            let text = serde_json::to_string(&eos).unwrap();
            let back: AnyEos = read(&text).unwrap();
            assert_eq!(format!("{back:?}"), format!("{eos:?}"), "{text}");
        }
    }
}
