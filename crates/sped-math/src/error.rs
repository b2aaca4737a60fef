//! The error every model returns for a parameter it cannot accept.

/// A model parameter outside its valid range, found at construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{model}: parameter `{name}` = {value} is invalid ({expected})")]
#[non_exhaustive]
pub struct ParameterError {
    /// The model (e.g. "Tillotson").
    pub model: &'static str,
    /// The parameter name.
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// What was expected (e.g. "finite and > 0").
    pub expected: &'static str,
}

impl ParameterError {
    /// A new parameter error.
    pub fn new(model: &'static str, name: &'static str, value: f64, expected: &'static str) -> Self {
        Self { model, name, value, expected }
    }
}

/// Check that `value` is finite and strictly positive.
pub fn require_positive(model: &'static str, name: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::new(model, name, value, "finite and > 0"))
    }
}

/// Check that `value` is finite and not negative.
pub fn require_non_negative(model: &'static str, name: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::new(model, name, value, "finite and >= 0"))
    }
}

/// Check that `value` is finite.
pub fn require_finite(model: &'static str, name: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() { Ok(value) } else { Err(ParameterError::new(model, name, value, "finite")) }
}

/// Why a model's parameter set (as read from a file) gives no model: a value
/// its constructor rejects, or a name or combination of keys it does not
/// have (an unknown preset, two keys that exclude each other). The keys are
/// those of the parameter set, so a front end can prefix the place it read
/// them from (`materials[0].eos`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// A value out of range; `name` is the parameter set's key.
    #[error(transparent)]
    Value(#[from] ParameterError),
    /// A name or a combination of keys the model does not accept.
    #[error("{model}: {}{found}: expected {expected}", key.map(|k| format!("`{k}` = ")).unwrap_or_default())]
    Choice {
        /// The model (e.g. "Tillotson").
        model: &'static str,
        /// The key, or `None` for the parameter set as a whole.
        key: Option<&'static str>,
        /// What was found (a name in quotes, or the keys given).
        found: String,
        /// What was expected.
        expected: String,
    },
}

impl ParamsError {
    /// A [`ParamsError::Choice`].
    pub fn choice(
        model: &'static str,
        key: Option<&'static str>,
        found: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        Self::Choice { model, key, found: found.into(), expected: expected.into() }
    }

    /// The same error with a [`ParamsError::Value`]'s parameter renamed by
    /// `rename` (from the model's name to the parameter set's key).
    pub fn renamed(self, rename: impl Fn(&'static str) -> &'static str) -> Self {
        match self {
            Self::Value(mut e) => {
                e.name = rename(e.name);
                Self::Value(e)
            }
            other => other,
        }
    }
}
