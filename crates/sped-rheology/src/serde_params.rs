//! The parameter sets of the stress models as read from and written to
//! files (feature `serde`).
//!
//! Each model deserializes through its `*Params` (`#[serde(try_from)]`), so
//! its own constructor is the one place that checks the values; the keys of
//! a set are those of the file, and a [`ParamsError`] names them. A front
//! end that wants to say where a set came from reads the `*Params` and
//! converts it itself (`TryFrom`), prefixing the key of the error.
//!
//! A fracture model needs the moduli of its material (Young's modulus and
//! the crack speed come from the EOS's bulk modulus and the shear modulus),
//! so [`FractureParams`] holds what the file gives, the flaw distribution,
//! and the front end builds [`crate::BenzAsphaug`] or [`crate::CrackVolume`]
//! once it knows the material.
//!
//! ```
//! use sped_rheology::{AnyYield, AnyYieldParams, YieldCriterion};
//! let p: AnyYieldParams = serde_json::from_str(r#"{"model": "collins", "preset": "sugiura_basalt"}"#).unwrap();
//! assert_eq!(AnyYield::try_from(p)?.yield_stress(0.0, 0.0, 0.0), 1e7);
//! # Ok::<(), sped_rheology::ParamsError>(())
//! ```

use crate::{AnyYield, Collins, Friction, VonMises, Weibull};
use serde::{Deserialize, Serialize};
use sped_math::ParamsError;

/// [`VonMises`]: exactly one of `yield_stress` (the limit `Y` of
/// `sqrt(J2)`) and `uniaxial_yield_stress` (a data sheet's tensile `Y0 =
/// sqrt(3) Y`), and optionally a melt energy.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VonMisesParams {
    /// Y (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yield_stress: Option<f64>,
    /// Y0 (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniaxial_yield_stress: Option<f64>,
    /// Melt energy (J/kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub melt_energy: Option<f64>,
}

impl TryFrom<VonMisesParams> for VonMises {
    type Error = ParamsError;
    fn try_from(p: VonMisesParams) -> Result<Self, ParamsError> {
        let y = match (p.yield_stress, p.uniaxial_yield_stress) {
            (Some(y), None) => VonMises::new(y)?,
            (None, Some(y0)) => VonMises::from_uniaxial(y0)?,
            _ => {
                return Err(ParamsError::choice(
                    "VonMises",
                    None,
                    "both or neither of yield_stress and uniaxial_yield_stress",
                    "exactly one: uniaxial_yield_stress (tensile Y0) or yield_stress (Y0/sqrt(3), the limit of sqrt(J2))",
                ));
            }
        };
        Ok(match p.melt_energy {
            Some(u) => y.with_melt_energy(u)?,
            None => y,
        })
    }
}

/// [`Collins`]: `preset = "sugiura_basalt"` or all four parameters, and
/// optionally a melt energy.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CollinsParams {
    /// `sugiura_basalt` ([`Collins::sugiura_basalt`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Y0 (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cohesion: Option<f64>,
    /// μ_i.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intact_friction: Option<f64>,
    /// Y_M (Pa).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<f64>,
    /// μ_d.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damaged_friction: Option<f64>,
    /// Melt energy (J/kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub melt_energy: Option<f64>,
}

impl TryFrom<CollinsParams> for Collins {
    type Error = ParamsError;
    fn try_from(p: CollinsParams) -> Result<Self, ParamsError> {
        let y = match (p.preset.as_deref(), p.cohesion, p.intact_friction, p.limit, p.damaged_friction) {
            (Some("sugiura_basalt"), None, None, None, None) => Collins::sugiura_basalt(),
            (Some(name), None, None, None, None) => {
                return Err(ParamsError::choice("Collins", Some("preset"), format!("{name:?}"), "\"sugiura_basalt\""));
            }
            (None, Some(c), Some(mi), Some(l), Some(md)) => Collins::new(c, mi, l, md)?,
            _ => {
                return Err(ParamsError::choice(
                    "Collins",
                    None,
                    "a partial parameter set",
                    "either preset = \"sugiura_basalt\" or all of cohesion, intact_friction, limit, damaged_friction",
                ));
            }
        };
        Ok(match p.melt_energy {
            Some(u) => y.with_melt_energy(u)?,
            None => y,
        })
    }
}

impl From<Collins> for CollinsParams {
    fn from(c: Collins) -> Self {
        Self {
            preset: None,
            cohesion: Some(c.cohesion),
            intact_friction: Some(c.intact_friction),
            limit: Some(c.limit),
            damaged_friction: Some(c.damaged_friction),
            melt_energy: c.melt_energy.is_finite().then_some(c.melt_energy),
        }
    }
}

/// [`Friction`]: the coefficient μ_d.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// μ_d (≥ 0).
    pub coefficient: f64,
}

impl TryFrom<FrictionParams> for Friction {
    type Error = ParamsError;
    fn try_from(p: FrictionParams) -> Result<Self, ParamsError> {
        Ok(Friction::new(p.coefficient)?)
    }
}

impl From<Friction> for FrictionParams {
    fn from(f: Friction) -> Self {
        Self { coefficient: f.coefficient }
    }
}

/// [`AnyYield`]: the criterion's name under `model` (`none`, `von_mises`,
/// `collins`, `friction`) beside its parameters; `none` by default.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
#[non_exhaustive]
pub enum AnyYieldParams {
    /// [`crate::Unlimited`]: elastic at any stress.
    #[default]
    None,
    /// [`VonMisesParams`].
    VonMises(VonMisesParams),
    /// [`CollinsParams`].
    Collins(CollinsParams),
    /// [`FrictionParams`].
    Friction(FrictionParams),
}

impl TryFrom<AnyYieldParams> for AnyYield {
    type Error = ParamsError;
    fn try_from(p: AnyYieldParams) -> Result<Self, ParamsError> {
        Ok(match p {
            AnyYieldParams::None => AnyYield::Unlimited,
            AnyYieldParams::VonMises(p) => AnyYield::VonMises(p.try_into()?),
            AnyYieldParams::Collins(p) => AnyYield::Collins(p.try_into()?),
            AnyYieldParams::Friction(p) => AnyYield::Friction(p.try_into()?),
        })
    }
}

/// [`Weibull`]: `k` (m⁻³) and `m`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WeibullParams {
    /// k (m⁻³).
    pub k: f64,
    /// m.
    pub m: f64,
}

impl TryFrom<WeibullParams> for Weibull {
    type Error = ParamsError;
    fn try_from(p: WeibullParams) -> Result<Self, ParamsError> {
        Ok(Weibull::new(p.k, p.m)?)
    }
}

impl From<Weibull> for WeibullParams {
    fn from(w: Weibull) -> Self {
        Self { k: w.k, m: w.m }
    }
}

/// The flaws of a fracturing material: the Weibull distribution
/// `n(ε) = weibull_k ε^weibull_m` and the seed of their draw
/// ([`crate::deal_flaws`]).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FlawParams {
    /// Weibull k (m⁻³); basalt 4e35.
    pub weibull_k: f64,
    /// Weibull m; basalt 9.
    pub weibull_m: f64,
    /// Seed of the draw (0 by default).
    #[serde(default)]
    pub seed: u64,
}

impl FlawParams {
    /// The distribution, checked by [`Weibull::new`]; its errors name
    /// `weibull_k` and `weibull_m`.
    pub fn weibull(&self) -> Result<Weibull, ParamsError> {
        Weibull::new(self.weibull_k, self.weibull_m).map_err(|e| {
            ParamsError::from(e).renamed(|n| match n {
                "k" => "weibull_k",
                "m" => "weibull_m",
                other => other,
            })
        })
    }
}

/// A fracture model by name under `model` (`none`, `benz_asphaug`,
/// `crack_volume`) with its flaws; `none` by default.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
#[non_exhaustive]
pub enum FractureParams {
    /// [`crate::NoFracture`].
    #[default]
    None,
    /// [`crate::BenzAsphaug`]: summed crack radii.
    BenzAsphaug(FlawParams),
    /// [`crate::CrackVolume`]: summed crack volumes.
    CrackVolume(FlawParams),
}

impl FractureParams {
    /// The flaws, `None` without fracture.
    pub fn flaws(&self) -> Option<&FlawParams> {
        match self {
            FractureParams::None => None,
            FractureParams::BenzAsphaug(f) | FractureParams::CrackVolume(f) => Some(f),
        }
    }

    /// The model's name as the file gives it.
    pub fn model(&self) -> &'static str {
        match self {
            FractureParams::None => "none",
            FractureParams::BenzAsphaug(_) => "benz_asphaug",
            FractureParams::CrackVolume(_) => "crack_volume",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::YieldCriterion;

    #[test]
    fn the_constructors_check_under_the_files_keys() {
        let e = VonMises::try_from(VonMisesParams { yield_stress: Some(-1.0), ..Default::default() });
        assert!(matches!(e, Err(ParamsError::Value(ref p)) if p.name == "yield_stress"), "{e:?}");
        let e = VonMises::try_from(VonMisesParams::default());
        assert!(matches!(e, Err(ParamsError::Choice { key: None, .. })), "{e:?}");
        let e = Collins::try_from(CollinsParams { preset: Some("granite".into()), ..Default::default() });
        assert!(matches!(e, Err(ParamsError::Choice { key: Some("preset"), .. })), "{e:?}");
        let f = FlawParams { weibull_k: 4e35, weibull_m: 0.0, seed: 1 };
        assert!(matches!(f.weibull(), Err(ParamsError::Value(ref p)) if p.name == "weibull_m"));
        let e: Result<Weibull, _> = serde_json::from_str(r#"{"k": -1, "m": 9}"#);
        assert!(e.unwrap_err().to_string().contains("`k`"));
        let c: Collins = serde_json::from_str(r#"{"preset": "sugiura_basalt", "melt_energy": 1e6}"#).unwrap();
        assert_eq!(c.yield_stress(0.0, 5e5, 0.0), 5e6);
        let back: Collins = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn fracture_models_by_name() {
        let f: FractureParams =
            serde_json::from_str(r#"{"model": "crack_volume", "weibull_k": 4e35, "weibull_m": 9}"#).unwrap();
        assert_eq!(f.model(), "crack_volume");
        assert_eq!(f.flaws().map(|f| f.seed), Some(0));
        assert!(serde_json::from_str::<FractureParams>(r#"{"model": "benz_asphaug", "weibull_k": 1}"#).is_err());
    }
}
