//! The gravity models as read from and written to files (feature `serde`).
//!
//! Self-gravity is softened with the SPH kernel, so a model is built for a
//! kernel type: [`AnyGravityParams::build`] is the conversion, and the
//! models' own constructors check the values; the errors name the keys of
//! the parameter set (`constant`, `reuse_fraction`, …).
//!
//! ```
//! use sped_gravity::{AnyGravityParams, Gravity};
//! use sped_kernels::CubicSpline;
//! let p: AnyGravityParams = serde_json::from_str(r#"{"model": "tree", "theta": 0.7}"#).unwrap();
//! assert!(p.build::<CubicSpline>()?.is_self_gravity());
//! # Ok::<(), sped_math::ParamsError>(())
//! ```

use crate::{AnyGravity, BarnesHut, DirectSum, GRAVITATIONAL_CONSTANT, UniformGravity, UpdatePolicy};
use serde::{Deserialize, Serialize};
use sped_kernels::Kernel;
use sped_math::{DVec3, ParamsError};

/// A gravity model by name under `model` (`none`, `uniform`, `direct`,
/// `tree`) with its parameters; `none` by default.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum AnyGravityParams {
    /// No gravity.
    #[default]
    None,
    /// [`UniformGravity`].
    Uniform {
        /// m/s².
        acceleration: [f64; 3],
    },
    /// [`DirectSum`].
    Direct {
        /// G (SI by default).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        constant: Option<f64>,
    },
    /// [`BarnesHut`].
    Tree {
        /// Opening angle (0.5).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        theta: Option<f64>,
        /// G (SI by default).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        constant: Option<f64>,
        /// Reuse the field while particles move less than this × h_min
        /// ([`UpdatePolicy::Displacement`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reuse_fraction: Option<f64>,
        /// Longest run of reuses (20); needs `reuse_fraction`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_reuse: Option<u32>,
    },
}

/// The models' names of their parameters as the keys of the set.
fn key(name: &'static str) -> &'static str {
    match name {
        "gravitational_constant" => "constant",
        "fraction" => "reuse_fraction",
        "g.x" | "g.y" | "g.z" => "acceleration",
        other => other,
    }
}

impl AnyGravityParams {
    /// The model, softened with kernel `K` where it is self-gravity.
    pub fn build<K: Kernel>(&self) -> Result<AnyGravity, ParamsError> {
        let renamed = |e| ParamsError::from(e).renamed(key);
        Ok(match *self {
            AnyGravityParams::None => AnyGravity::None,
            AnyGravityParams::Uniform { acceleration } => {
                AnyGravity::Uniform(UniformGravity::new(DVec3::from_array(acceleration)).map_err(renamed)?)
            }
            AnyGravityParams::Direct { constant } => {
                let mut d = DirectSum::new::<K>();
                if let Some(c) = constant {
                    d = d.with_constant(c).map_err(renamed)?;
                }
                AnyGravity::Direct(d)
            }
            AnyGravityParams::Tree { theta, constant, reuse_fraction, max_reuse } => {
                let mut t = BarnesHut::new::<K>(theta.unwrap_or(0.5)).map_err(renamed)?;
                if let Some(c) = constant {
                    t = t.with_constant(c).map_err(renamed)?;
                }
                match (reuse_fraction, max_reuse) {
                    (Some(fraction), n) => {
                        let policy = UpdatePolicy::Displacement { fraction, max_reuse: n.unwrap_or(20) };
                        t = t.with_update(policy).map_err(renamed)?;
                    }
                    (None, Some(n)) => {
                        return Err(ParamsError::choice(
                            "BarnesHut",
                            Some("max_reuse"),
                            n.to_string(),
                            "reuse_fraction to be set as well",
                        ));
                    }
                    (None, None) => {}
                }
                AnyGravity::Tree(Box::new(t))
            }
        })
    }

    /// True for the self-gravity models (`direct`, `tree`).
    pub fn is_self_gravity(&self) -> bool {
        matches!(self, AnyGravityParams::Direct { .. } | AnyGravityParams::Tree { .. })
    }

    /// The gravitational constant of a self-gravity model (SI when the set
    /// gives none), `None` for the others.
    pub fn constant(&self) -> Option<f64> {
        match *self {
            AnyGravityParams::Direct { constant } | AnyGravityParams::Tree { constant, .. } => {
                Some(constant.unwrap_or(GRAVITATIONAL_CONSTANT))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sped_kernels::CubicSpline;

    #[test]
    fn errors_name_the_keys_of_the_set() {
        let bad = |p: AnyGravityParams| p.build::<CubicSpline>().unwrap_err();
        let e = bad(AnyGravityParams::Direct { constant: Some(-1.0) });
        assert!(matches!(e, ParamsError::Value(ref p) if p.name == "constant"), "{e:?}");
        let e =
            bad(AnyGravityParams::Tree { theta: None, constant: None, reuse_fraction: Some(-0.1), max_reuse: None });
        assert!(matches!(e, ParamsError::Value(ref p) if p.name == "reuse_fraction"), "{e:?}");
        let e = bad(AnyGravityParams::Tree { theta: Some(2.0), constant: None, reuse_fraction: None, max_reuse: None });
        assert!(matches!(e, ParamsError::Value(ref p) if p.name == "theta"), "{e:?}");
        let e = bad(AnyGravityParams::Tree { theta: None, constant: None, reuse_fraction: None, max_reuse: Some(3) });
        assert!(matches!(e, ParamsError::Choice { key: Some("max_reuse"), .. }), "{e:?}");
        let e = bad(AnyGravityParams::Uniform { acceleration: [0.0, f64::NAN, 0.0] });
        assert!(matches!(e, ParamsError::Value(ref p) if p.name == "acceleration"), "{e:?}");
        let p: AnyGravityParams = serde_json::from_str(r#"{"model": "direct"}"#).unwrap();
        assert_eq!(p.constant(), Some(GRAVITATIONAL_CONSTANT));
        assert!(serde_json::from_str::<AnyGravityParams>(r#"{"model": "direct", "theta": 1}"#).is_err());
    }
}
