//! Parameters of one morphing problem and the errors bad input gets.

use crate::model::MAX_N;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// How the tip is held while the rod morphs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MorphTip {
    /// Moment-free tip: θ′(1) + m̃_a(1) = 0, a free rod (the default).
    #[default]
    Free,
    /// For comparison only: θ(1) = θ̃(1), held by an external tip moment.
    Pinned,
}

impl FromStr for MorphTip {
    type Err = MorphError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "free" => Ok(MorphTip::Free),
            "pinned" => Ok(MorphTip::Pinned),
            other => Err(MorphError::UnknownTip(other.to_string())),
        }
    }
}

impl fmt::Display for MorphTip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MorphTip::Free => "free",
            MorphTip::Pinned => "pinned (external tip moment, not a free rod)",
        })
    }
}

/// One point of the morphing problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MorphParams {
    /// Gravito-bending number G.
    #[serde(rename = "G")]
    pub g: f64,
    /// Actuation gain K (1 with W = 0 reproduces the target exactly).
    #[serde(rename = "K")]
    pub k: f64,
    /// Sensing kernel width W = σ/L.
    #[serde(rename = "W")]
    pub w: f64,
    /// Actuation kernel width W_a (None: equal to W).
    #[serde(rename = "Wa")]
    pub wa: Option<f64>,
    pub tip: MorphTip,
}

impl Default for MorphParams {
    fn default() -> Self {
        Self {
            g: 1.0,
            k: 1.5,
            w: 0.1,
            wa: None,
            tip: MorphTip::Free,
        }
    }
}

impl MorphParams {
    /// The actuation width in use.
    pub fn wa(&self) -> f64 {
        self.wa.unwrap_or(self.w)
    }

    /// Finite values and widths in [0, 1]; errors name the field and the value.
    pub fn validate(&self) -> Result<(), MorphError> {
        for (field, value) in [
            ("G", self.g),
            ("K", self.k),
            ("W", self.w),
            ("Wa", self.wa()),
        ] {
            if !value.is_finite() {
                return Err(MorphError::NotFinite { field, value });
            }
        }
        for (field, value) in [("W", self.w), ("Wa", self.wa())] {
            if !(0.0..=1.0).contains(&value) {
                return Err(MorphError::WidthOutOfRange { field, value });
            }
        }
        Ok(())
    }
}

/// Bad morphing input or a failed solve, always naming what and where.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MorphError {
    #[error("parameter {field} must be finite, got {value}")]
    NotFinite { field: &'static str, value: f64 },
    #[error("kernel width {field} must lie in [0, 1], got {value}")]
    WidthOutOfRange { field: &'static str, value: f64 },
    #[error("target {text:?}: {message}{}", position.map(|p| format!(" (at position {p})")).unwrap_or_default())]
    Target {
        position: Option<usize>,
        message: String,
        text: String,
    },
    #[error("target κ_t(s) is not finite at s = {s}: {value}")]
    TargetNotFinite { s: f64, value: f64 },
    #[error("target samples: {0}")]
    Samples(String),
    #[error("unknown tip condition {0:?}; valid: free, pinned")]
    UnknownTip(String),
    #[error("axis {field}: {message}")]
    Axis {
        field: &'static str,
        message: String,
    },
    #[error(
        "Newton did not converge at G = {g}, K = {k}, W = {w} (N = {n}, residual {residual:.2e})"
    )]
    NotConverged {
        g: f64,
        k: f64,
        w: f64,
        n: usize,
        residual: f64,
    },
    #[error("resolution N must lie in [8, {MAX_N}], got {0}")]
    BadResolution(usize),
    #[error("cancelled")]
    Cancelled,
}
