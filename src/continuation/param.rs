//! The parameter a branch is continued in, and parsing of `from:to:count` ranges.

use crate::model::Params;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// A continuation parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SweepParam {
    G,
    A,
    Ws,
    Wa,
    #[serde(rename = "alpha")]
    Alpha,
}

impl SweepParam {
    pub const ALL: [SweepParam; 5] = [
        SweepParam::G,
        SweepParam::A,
        SweepParam::Ws,
        SweepParam::Wa,
        SweepParam::Alpha,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SweepParam::G => "G",
            SweepParam::A => "A",
            SweepParam::Ws => "Ws",
            SweepParam::Wa => "Wa",
            SweepParam::Alpha => "alpha",
        }
    }

    pub fn get(self, p: &Params) -> f64 {
        match self {
            SweepParam::G => p.g,
            SweepParam::A => p.a,
            SweepParam::Ws => p.ws,
            SweepParam::Wa => p.wa,
            SweepParam::Alpha => p.alpha,
        }
    }

    pub fn set(self, p: &Params, v: f64) -> Params {
        let mut q = *p;
        match self {
            SweepParam::G => q.g = v,
            SweepParam::A => q.a = v,
            SweepParam::Ws => q.ws = v,
            SweepParam::Wa => q.wa = v,
            SweepParam::Alpha => q.alpha = v,
        }
        q
    }

    /// Whether the parameter enters the regime of `base`: alpha only the global regime,
    /// and the gain and the widths every regime but that one.
    pub fn check_regime(self, base: &Params) -> Result<(), super::SweepError> {
        let global = base.regime() == crate::model::Regime::Global;
        match self {
            SweepParam::Alpha if !global => Err(super::SweepError::AlphaNeedsGlobal),
            SweepParam::A | SweepParam::Ws | SweepParam::Wa if global => {
                Err(super::SweepError::NotInGlobal(self))
            }
            _ => Ok(()),
        }
    }

    /// True when changing the parameter changes the kernels (operator rebuilds).
    pub fn moves_kernels(self) -> bool {
        matches!(self, SweepParam::Ws | SweepParam::Wa)
    }
}

impl fmt::Display for SweepParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum RangeError {
    #[error("unknown parameter {0:?}; valid: G, A, Ws, Wa, alpha")]
    UnknownParam(String),
    #[error("{field}: expected from:to:count, got {text:?}")]
    Syntax { field: String, text: String },
    #[error("{field}: {what} must be finite, got {value}")]
    NotFinite {
        field: String,
        what: &'static str,
        value: f64,
    },
    #[error("{field}: count must be between 1 and {max}, got {count}")]
    Count {
        field: String,
        count: usize,
        max: usize,
    },
    #[error("{field}: the range {from}:{to} is empty but {count} points were asked for")]
    Empty {
        field: String,
        from: f64,
        to: f64,
        count: usize,
    },
    #[error("steps must be between 2 and 1000000, got {0}")]
    Steps(usize),
    #[error("{field}: {value} is outside the allowed range [{lo}, {hi}]")]
    OutOfBounds {
        field: String,
        value: f64,
        lo: f64,
        hi: f64,
    },
}

impl FromStr for SweepParam {
    type Err = RangeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SweepParam::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| RangeError::UnknownParam(s.to_string()))
    }
}

/// Most points accepted along one axis of a range.
pub const MAX_RANGE_COUNT: usize = 100_000;

/// An inclusive, evenly spaced range `from:to:count`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub from: f64,
    pub to: f64,
    pub count: usize,
}

impl Range {
    /// Parses `from:to:count` (or a single value, meaning count 1); errors name `field`.
    pub fn parse(field: &str, text: &str) -> Result<Self, RangeError> {
        let syntax = || RangeError::Syntax {
            field: field.to_string(),
            text: text.to_string(),
        };
        let parts: Vec<&str> = text.split(':').collect();
        let num = |s: &str, what: &'static str| -> Result<f64, RangeError> {
            let v: f64 = s.trim().parse().map_err(|_| syntax())?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(RangeError::NotFinite {
                    field: field.to_string(),
                    what,
                    value: v,
                })
            }
        };
        let (from, to, count) = match parts.as_slice() {
            [v] => {
                let v = num(v, "value")?;
                (v, v, 1)
            }
            [a, b, c] => {
                let count: usize = c.trim().parse().map_err(|_| syntax())?;
                (num(a, "from")?, num(b, "to")?, count)
            }
            _ => return Err(syntax()),
        };
        if count == 0 || count > MAX_RANGE_COUNT {
            return Err(RangeError::Count {
                field: field.to_string(),
                count,
                max: MAX_RANGE_COUNT,
            });
        }
        if count > 1 && from == to {
            return Err(RangeError::Empty {
                field: field.to_string(),
                from,
                to,
                count,
            });
        }
        Ok(Self { from, to, count })
    }

    pub fn values(&self) -> Vec<f64> {
        grid(self.from, self.to, self.count)
    }
}

/// `count` evenly spaced values from `from` to `to`, both ends exact. Where a decimal of
/// at most 12 significant digits lies within the rounding error of the computed value
/// (a few ulps of the range's scale), the value is that decimal — −0.4, not
/// −0.40000000000000036 — so grids print and compare the way they were typed; other
/// values (1/3) stay as computed.
pub fn grid(from: f64, to: f64, count: usize) -> Vec<f64> {
    if count <= 1 {
        return vec![from];
    }
    let tol = 4.0 * f64::EPSILON * from.abs().max(to.abs());
    (0..count)
        .map(|i| {
            if i == 0 {
                return from;
            }
            if i == count - 1 {
                return to;
            }
            let v = from + (to - from) * (i as f64 / (count - 1) as f64);
            if v.abs() <= tol {
                return 0.0;
            }
            (1..=12)
                .filter_map(|digits| format!("{:.*e}", digits - 1, v).parse::<f64>().ok())
                .find(|x| (x - v).abs() <= tol)
                .unwrap_or(v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_hit_typed_decimals_and_ends() {
        let g = grid(-4.5, 0.0, 46);
        assert_eq!(g[41], -0.4);
        assert_eq!(g[45], 0.0);
        assert_eq!(grid(-0.3, 0.3, 7)[1], -0.2);
        assert_eq!(grid(0.1, 0.7, 7), vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        // a value that is no short decimal stays the nearest double of the true one
        let thirds = grid(0.0, 1.0, 4);
        assert_eq!(thirds[1], 1.0 / 3.0);
        assert_eq!(thirds[2], 2.0 / 3.0);
        assert_eq!(grid(2.0, 5.0, 1), vec![2.0]);
        // both ends exactly as given, even where they are no short decimal
        let g = grid(1e-17, 1.0, 5);
        assert_eq!((g[0], g[4]), (1e-17, 1.0));
        let g = grid(0.1 + 0.2, 1.0, 3);
        assert_eq!(g[0], 0.1 + 0.2);
        // spacing stays even to rounding
        let g = grid(0.01, 1.0, 50);
        for w in g.windows(2) {
            assert!(((w[1] - w[0]) - 0.99 / 49.0).abs() < 2e-15);
        }
    }

    #[test]
    fn parses_ranges_and_names_errors() {
        let r = Range::parse("G", "0.1:8:50").unwrap();
        assert_eq!(r.values().len(), 50);
        assert_eq!(r.values()[49], 8.0);
        assert_eq!(Range::parse("W", "0.3").unwrap().values(), vec![0.3]);
        for bad in ["1:2", "a:2:3", "1:2:0", "1:1:5", "1:nan:4", "1:2:1000001"] {
            let e = Range::parse("AoverW", bad).unwrap_err();
            assert!(e.to_string().contains("AoverW"), "{bad}: {e}");
        }
        let e = "Q".parse::<SweepParam>().unwrap_err().to_string();
        assert!(e.contains("valid: G, A, Ws, Wa, alpha"), "{e}");
        assert_eq!("ws".parse::<SweepParam>(), Ok(SweepParam::Ws));
    }
}
