//! The target curvature κ_t(s) of shape morphing: a typed expression in s (parsed by
//! `exmex`, with errors that name their position) or a table of samples interpolated by
//! Floater–Hormann rational interpolation of degree 3 (smooth, so the spectral grid
//! resolves it; exact for cubics).

use super::MorphError;
use exmex::{Express, FlatEx};
use std::fmt;
use std::path::Path;

/// The paper's target, κ_t(s) = 3(s+1)³ − (2s−3)² (arXiv:2509.17572, Fig. 4).
pub const DEFAULT_TARGET: &str = "3*(s+1)^3 - (2*s-3)^2";

/// Functions and constants the expression may use (besides the variable `s`).
const FUNCTIONS: [&str; 22] = [
    "abs", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "asinh", "acosh",
    "atanh", "exp", "sqrt", "cbrt", "ln", "log", "floor", "ceil", "min", "max",
];
const CONSTANTS: [&str; 4] = ["PI", "π", "E", "TAU"];

/// A target curvature profile on s ∈ [0, 1].
#[derive(Clone)]
pub enum Target {
    /// κ_t as an expression in `s`.
    Expression {
        text: String,
        expr: Box<FlatEx<f64>>,
    },
    /// κ_t from samples (s ascending, covering [0, 1]).
    Samples { s: Vec<f64>, kappa: Vec<f64> },
}

impl fmt::Debug for Target {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Target({self})")
    }
}

impl fmt::Display for Target {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Target::Expression { text, .. } => f.write_str(text),
            Target::Samples { s, .. } => write!(f, "{} samples", s.len()),
        }
    }
}

impl Default for Target {
    fn default() -> Self {
        Target::expression(DEFAULT_TARGET).expect("the default target parses")
    }
}

impl PartialEq for Target {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Target::Expression { text: a, .. }, Target::Expression { text: b, .. }) => a == b,
            (Target::Samples { s: a, kappa: p }, Target::Samples { s: b, kappa: q }) => {
                a == b && p == q
            }
            _ => false,
        }
    }
}

impl Target {
    /// Parses κ_t(s); an error names the position (0-based character) of the problem.
    pub fn expression(text: &str) -> Result<Self, MorphError> {
        let normalised = check_syntax(text)?;
        let expr = exmex::parse::<f64>(&normalised).map_err(|e| MorphError::Target {
            position: None,
            message: e.msg().to_string(),
            text: text.to_string(),
        })?;
        if let Some(v) = expr.var_names().iter().find(|v| v.as_str() != "s") {
            return Err(MorphError::Target {
                position: text.find(v.as_str()),
                message: format!("unknown name {v:?} (the variable is s)"),
                text: text.to_string(),
            });
        }
        Ok(Target::Expression {
            text: text.to_string(),
            expr: Box::new(expr),
        })
    }

    /// Samples (s, κ): at least 4, s strictly increasing and covering [0, 1], all finite.
    pub fn samples(s: Vec<f64>, kappa: Vec<f64>) -> Result<Self, MorphError> {
        let bad = |message: String| Err(MorphError::Samples(message));
        if s.len() != kappa.len() {
            return bad(format!("{} values of s but {} of κ", s.len(), kappa.len()));
        }
        if s.len() < 4 {
            return bad(format!("need at least 4 rows (s, κ), got {}", s.len()));
        }
        for (i, (&a, &k)) in s.iter().zip(&kappa).enumerate() {
            if !a.is_finite() || !k.is_finite() {
                return bad(format!("row {}: s = {a}, κ = {k} is not finite", i + 1));
            }
        }
        if let Some(i) = s.windows(2).position(|w| w[1] <= w[0]) {
            return bad(format!(
                "s must increase strictly: row {} has s = {} after s = {}",
                i + 2,
                s[i + 1],
                s[i]
            ));
        }
        const SLACK: f64 = 1e-9;
        if s[0] > SLACK || *s.last().unwrap() < 1.0 - SLACK {
            return bad(format!(
                "the samples must cover s ∈ [0, 1], they span [{}, {}]",
                s[0],
                s.last().unwrap()
            ));
        }
        Ok(Target::Samples { s, kappa })
    }

    /// Reads a CSV of (s, κ) rows; lines starting with `#` and a header row are skipped.
    pub fn from_csv(path: &Path) -> Result<Self, MorphError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| MorphError::Samples(format!("cannot read {}: {e}", path.display())))?;
        Self::parse_csv(&text)
    }

    /// [`Target::from_csv`] on text already read.
    pub fn parse_csv(text: &str) -> Result<Self, MorphError> {
        let (mut s, mut kappa) = (Vec::new(), Vec::new());
        for (line_no, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let parsed: Option<Vec<f64>> = fields.iter().map(|f| f.parse().ok()).collect();
            match parsed {
                Some(v) if v.len() == 2 => {
                    s.push(v[0]);
                    kappa.push(v[1]);
                }
                None if s.is_empty() && fields.len() == 2 => {} // header
                _ => {
                    return Err(MorphError::Samples(format!(
                        "line {}: expected two numbers \"s,kappa\", got {line:?}",
                        line_no + 1
                    )));
                }
            }
        }
        Self::samples(s, kappa)
    }

    /// κ_t at `s`; an error for a value that is not finite (e.g. 1/s at s = 0).
    pub fn eval(&self, s: f64) -> Result<f64, MorphError> {
        let v = match self {
            Target::Expression { expr, text } => {
                // a constant (no s in it) takes no variables
                let vars: &[f64] = if expr.var_names().is_empty() {
                    &[]
                } else {
                    &[s]
                };
                expr.eval(vars).map_err(|e| MorphError::Target {
                    position: None,
                    message: e.msg().to_string(),
                    text: text.clone(),
                })?
            }
            Target::Samples { s: xs, kappa } => floater_hormann(xs, kappa, 3, s),
        };
        if v.is_finite() {
            Ok(v)
        } else {
            Err(MorphError::TargetNotFinite { s, value: v })
        }
    }

    /// κ_t at every point of `nodes`.
    pub fn sample(&self, nodes: &[f64]) -> Result<Vec<f64>, MorphError> {
        nodes.iter().map(|&s| self.eval(s)).collect()
    }
}

/// Floater–Hormann rational interpolation of degree `d` through (x, f) at `t`: no poles
/// on the real line, infinitely smooth, and exact for polynomials of degree ≤ d.
fn floater_hormann(x: &[f64], f: &[f64], d: usize, t: f64) -> f64 {
    let n = x.len() - 1;
    let d = d.min(n);
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..=n {
        let diff = t - x[k];
        if diff == 0.0 {
            return f[k];
        }
        let mut w = 0.0;
        for i in k.saturating_sub(d)..=k.min(n - d) {
            let mut prod = 1.0;
            for j in i..=i + d {
                if j != k {
                    prod /= (x[k] - x[j]).abs();
                }
            }
            w += prod;
        }
        if (k + d) % 2 == 1 {
            w = -w;
        }
        let c = w / diff;
        num += c * f[k];
        den += c;
    }
    num / den
}

/// Token-level check with positions, so that a typo is reported where it is (exmex's own
/// messages do not say where). Accepts what exmex parses with the functions above, and
/// returns the text with numbers written out in plain decimals (exmex reads no exponents).
fn check_syntax(text: &str) -> Result<String, MorphError> {
    let err = |position: usize, message: String| MorphError::Target {
        position: Some(position),
        message,
        text: text.to_string(),
    };
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut open: Vec<usize> = Vec::new();
    let mut want_operand = true;
    let mut i = 0;
    while i < chars.len() {
        let (start, c) = (i, chars[i]);
        i += 1;
        if c.is_whitespace() {
            continue;
        }
        if !want_operand {
            match c {
                '+' | '-' | '*' | '/' | '^' => want_operand = true,
                ',' if !open.is_empty() => want_operand = true,
                ')' if open.pop().is_some() => {}
                ')' => return Err(err(start, "')' without a matching '('".into())),
                _ => return Err(err(start, format!("expected an operator or ')' at {c:?}"))),
            }
            out.push(c);
        } else if c.is_ascii_digit() || c == '.' {
            i = scan_number(&chars, start);
            let token: String = chars[start..i].iter().collect();
            let value: f64 = token
                .parse()
                .map_err(|_| err(start, format!("{token:?} is not a number")))?;
            out.push_str(&format!("{value}"));
            want_operand = false;
        } else if c.is_alphabetic() || c == '_' {
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            let name: String = chars[start..i].iter().collect();
            if FUNCTIONS.contains(&name.as_str()) {
                if chars[i..].iter().find(|c| !c.is_whitespace()) != Some(&'(') {
                    return Err(err(start, format!("function {name} needs (…)")));
                }
            } else if name == "s" || CONSTANTS.contains(&name.as_str()) {
                want_operand = false;
            } else {
                return Err(err(
                    start,
                    format!(
                        "unknown name {name:?} (the variable is s; functions: {})",
                        FUNCTIONS.join(", ")
                    ),
                ));
            }
            out.push_str(&name);
        } else if c == '(' || c == '-' || c == '+' {
            if c == '(' {
                open.push(start);
            }
            out.push(c);
        } else {
            return Err(err(
                start,
                format!("expected a number, s, a function or '(' at {c:?}"),
            ));
        }
    }
    if want_operand {
        let message = if text.trim().is_empty() {
            "the expression is empty"
        } else {
            "the expression ends where a value is expected"
        };
        return Err(err(chars.len(), message.into()));
    }
    if let Some(&at) = open.last() {
        return Err(err(at, "'(' is never closed".into()));
    }
    Ok(out)
}

/// End of the number starting at `i`: digits, one '.', an optional exponent.
fn scan_number(chars: &[char], mut i: usize) -> usize {
    while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
        i += 1;
    }
    if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
        let mut j = i + 1;
        if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
            j += 1;
        }
        if j < chars.len() && chars[j].is_ascii_digit() {
            while j < chars.len() && chars[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_target_values() {
        let t = Target::default();
        for s in [0.0, 0.3, 1.0] {
            let exact = 3.0 * (s + 1.0f64).powi(3) - (2.0 * s - 3.0f64).powi(2);
            assert!((t.eval(s).unwrap() - exact).abs() < 1e-13);
        }
    }

    #[test]
    fn a_constant_target_is_a_constant() {
        // (exmex refused a constant with "expression contains 0 vars …")
        for (text, value) in [("2", 2.0), ("-3.5", -3.5), ("1/4", 0.25)] {
            let t = Target::expression(text).unwrap();
            for s in [0.0, 0.5, 1.0] {
                assert_eq!(t.eval(s).unwrap(), value, "{text} at {s}");
            }
        }
    }

    #[test]
    fn errors_name_the_position() {
        let pos = |text: &str| match Target::expression(text) {
            Err(MorphError::Target { position, .. }) => position,
            other => panic!("{text}: expected an error, got {other:?}"),
        };
        assert_eq!(pos("3*(s+1"), Some(2));
        assert_eq!(pos("3*x"), Some(2));
        assert_eq!(pos("2s"), Some(1));
        assert_eq!(pos("s+"), Some(2));
        assert_eq!(pos("s)"), Some(1));
        assert_eq!(pos(""), Some(0));
        assert_eq!(pos("sin s"), Some(0));
        assert!(Target::expression("sin(2*PI*s) + 1.5e-1*s^2 - exp(-s)").is_ok());
        assert!(Target::expression("-s*-2").is_ok());
    }

    #[test]
    fn not_finite_target_is_an_error() {
        let t = Target::expression("1/s").unwrap();
        assert!(matches!(
            t.eval(0.0),
            Err(MorphError::TargetNotFinite { .. })
        ));
    }

    #[test]
    fn samples_reproduce_cubics_and_reject_bad_tables() {
        let s: Vec<f64> = (0..=12).map(|i| (i as f64 / 12.0).powf(1.3)).collect();
        let f = |x: f64| 2.0 - x + 3.0 * x * x - 0.5 * x * x * x;
        let t = Target::samples(s.clone(), s.iter().map(|&x| f(x)).collect()).unwrap();
        for x in [0.0, 0.013, 0.5, 0.77, 1.0] {
            assert!((t.eval(x).unwrap() - f(x)).abs() < 1e-12, "{x}");
        }
        assert!(Target::samples(vec![0.0, 0.5, 1.0], vec![1.0; 3]).is_err());
        assert!(Target::samples(vec![0.0, 0.6, 0.5, 1.0], vec![1.0; 4]).is_err());
        assert!(Target::samples(vec![0.1, 0.4, 0.6, 1.0], vec![1.0; 4]).is_err());
        assert!(Target::parse_csv("s,kappa\n0,1\n0.3,2\n0.7,1\n1,0\n").is_ok());
        assert!(Target::parse_csv("0,1\n0.3,x\n").is_err());
    }
}
