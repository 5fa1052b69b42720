//! Everything that can be wrong with a scenario, and the one constructor every check uses
//! for a bad value ([`invalid`]: the key, the value, what is allowed).

use std::fmt::Display;
use std::path::PathBuf;

/// Everything that can be wrong with a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("invalid scenario {origin}: {message}")]
    Parse { origin: String, message: String },
    #[error("`{key}` = {value}: {allowed}")]
    Invalid {
        key: String,
        value: String,
        allowed: String,
    },
    #[error("obstacle file `{path}` (from `obstacles.csv`): {message}")]
    ObstacleCsv { path: PathBuf, message: String },
}

impl ScenarioError {
    /// The scenario key an error is about, where there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Invalid { key, .. } => Some(key),
            ScenarioError::ObstacleCsv { .. } => Some("obstacles.csv"),
            _ => None,
        }
    }
}

/// Invalid input other than a scenario key: a campaign file, analyze arguments (exit
/// status 2, as a bad scenario).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InvalidInput(pub String);

/// `Err(InvalidInput)` with a formatted message.
#[macro_export]
macro_rules! invalid_input {
    ($($arg:tt)*) => {
        return Err($crate::scenario::error::InvalidInput(format!($($arg)*)).into())
    };
}

/// The error for `key` = `value`, with what is allowed.
pub(crate) fn invalid(
    key: impl Into<String>,
    value: impl Display,
    allowed: impl Into<String>,
) -> ScenarioError {
    ScenarioError::Invalid {
        key: key.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// `v`, if finite and > 0.
pub(crate) fn positive(key: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(key, v, "must be a finite number > 0"))
    }
}

/// `v`, if finite.
pub(crate) fn finite(key: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(key, v, "must be a finite number"))
    }
}
