//! Non-dimensional parameters (G, A, W_s, W_a, α), the regime they define, the tip
//! boundary condition and the grid resolution, with validation that names the field.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Default rod thickness h = d / L (self-contact; 0 turns it off).
pub const DEFAULT_THICKNESS: f64 = 0.02;
/// Largest thickness accepted.
pub const MAX_THICKNESS: f64 = 0.2;
/// Default dimensionless penalty stiffness k̂ of self-contact (k = k̂ / h²).
pub const DEFAULT_STIFFNESS: f64 = 1e6;

/// Checks a thickness: h ∈ [0, MAX_THICKNESS].
pub fn check_thickness(h: f64) -> Result<(), ParamError> {
    if (0.0..=MAX_THICKNESS).contains(&h) {
        Ok(())
    } else {
        Err(ParamError::ThicknessOutOfRange(h))
    }
}

fn default_thickness() -> f64 {
    DEFAULT_THICKNESS
}

fn default_stiffness() -> f64 {
    DEFAULT_STIFFNESS
}

/// Smallest and largest Chebyshev degree accepted.
pub const MIN_N: usize = 8;
pub const MAX_N: usize = 2048;

/// Which limit of the kernels the parameters describe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Regime {
    /// W_s = W_a = 0: the passive rod with G_eff = G / (1 + A).
    Local,
    /// Exactly one of W_s, W_a is zero.
    Mixed,
    /// Both widths positive.
    Nonlocal,
    /// Kernels spanning the whole rod: θ'' = G(1 − s) cos θ with θ'(1) = α.
    Global,
}

impl Regime {
    pub const ALL: [Regime; 4] = [
        Regime::Local,
        Regime::Mixed,
        Regime::Nonlocal,
        Regime::Global,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Regime::Local => "local",
            Regime::Mixed => "mixed",
            Regime::Nonlocal => "nonlocal",
            Regime::Global => "global",
        }
    }
}

impl fmt::Display for Regime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Regime {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Regime::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| ParamError::UnknownRegime(s.to_string()))
    }
}

/// Condition at the free end s = 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TipBc {
    /// θ'(1) = 0, the paper's choice.
    #[default]
    Paper,
    /// Zero total moment at the tip: θ'(1) + m_a(1) = 0.
    Moment,
}

impl TipBc {
    pub fn name(self) -> &'static str {
        match self {
            TipBc::Paper => "paper",
            TipBc::Moment => "moment",
        }
    }
}

impl fmt::Display for TipBc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TipBc {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(TipBc::Paper),
            "moment" => Ok(TipBc::Moment),
            _ => Err(ParamError::UnknownBc(s.to_string())),
        }
    }
}

/// How strong a kernel of width W is. `Stated` is the model as written (the full-line
/// normalised Gaussian, ∫ g_W = 1); `Paper` multiplies every kernel by 2√(2π)·W, the
/// normalisation the published curves were computed with (no 1/(√(2π)W) prefactor, and
/// the Clenshaw–Curtis weights of [−1, 1] used on [0, 1]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    #[default]
    Stated,
    Paper,
}

impl Convention {
    pub fn name(self) -> &'static str {
        match self {
            Convention::Stated => "stated",
            Convention::Paper => "paper",
        }
    }

    /// The factor every kernel of width `w` is multiplied by (1 for the stated model).
    pub fn scale(self, w: f64) -> f64 {
        match self {
            Convention::Stated => 1.0,
            Convention::Paper => 2.0 * (2.0 * std::f64::consts::PI).sqrt() * w,
        }
    }

    /// d(scale)/dw.
    pub fn scale_dw(self) -> f64 {
        match self {
            Convention::Stated => 0.0,
            Convention::Paper => 2.0 * (2.0 * std::f64::consts::PI).sqrt(),
        }
    }
}

impl fmt::Display for Convention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Convention {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "stated" => Ok(Convention::Stated),
            "paper" => Ok(Convention::Paper),
            _ => Err(ParamError::UnknownConvention(s.to_string())),
        }
    }
}

/// Grid resolution: a fixed Chebyshev degree or automatic (grow until resolved).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Resolution {
    Fixed(usize),
    /// Every solution passes the resolution test (the default).
    #[default]
    Auto,
}

impl FromStr for Resolution {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "auto" {
            return Ok(Resolution::Auto);
        }
        let n: usize = s
            .parse()
            .map_err(|_| ParamError::BadResolution(s.to_string()))?;
        Resolution::Fixed(n).validated()
    }
}

impl Resolution {
    /// Checks that a fixed degree lies in [MIN_N, MAX_N].
    pub fn validated(self) -> Result<Self, ParamError> {
        match self {
            Resolution::Fixed(n) if !(MIN_N..=MAX_N).contains(&n) => {
                Err(ParamError::NOutOfRange(n))
            }
            r => Ok(r),
        }
    }
}

impl fmt::Display for Resolution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Resolution::Fixed(n) => write!(f, "{n}"),
            Resolution::Auto => f.write_str("auto"),
        }
    }
}

/// Bad input, always naming the field and the value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    #[error("parameter {field} must be finite, got {value}")]
    NotFinite { field: &'static str, value: f64 },
    #[error("kernel width {field} must lie in [0, 1], got {value}")]
    WidthOutOfRange { field: &'static str, value: f64 },
    #[error("thickness h must lie in [0, {MAX_THICKNESS}] (0 turns contact off), got {0}")]
    ThicknessOutOfRange(f64),
    #[error("contact stiffness must be positive, got {0}")]
    StiffnessNotPositive(f64),
    #[error("resolution N must lie in [{MIN_N}, {MAX_N}], got {0}")]
    NOutOfRange(usize),
    #[error("resolution must be an integer N or \"auto\", got {0:?}")]
    BadResolution(String),
    #[error("A = -1 makes the local regime singular (effective stiffness 1 + A = 0)")]
    SingularLocalGain,
    #[error(
        "alpha = {0} is the prescribed tip curvature of the global regime only; choose that regime (--regime global) or leave alpha at 0"
    )]
    AlphaWithoutGlobal(f64),
    #[error(
        "{field} = {value} does not enter the global regime (its uniform moment is set by alpha alone); leave {field} at 0 or choose another regime"
    )]
    IgnoredByGlobal { field: &'static str, value: f64 },
    #[error("unknown regime {0:?}; valid: local, mixed, nonlocal, global")]
    UnknownRegime(String),
    #[error("unknown kernel convention {0:?}; valid: stated, paper")]
    UnknownConvention(String),
    #[error("unknown tip boundary condition {0:?}; valid: paper, moment")]
    UnknownBc(String),
    #[error(
        "regime {requested} does not match the widths W_s = {ws}, W_a = {wa} (they give {implied})"
    )]
    RegimeMismatch {
        requested: Regime,
        implied: Regime,
        ws: f64,
        wa: f64,
    },
}

/// A full parameter point of the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Gravito-bending number G = ρ g L³ / B_p (may be negative).
    #[serde(rename = "G")]
    pub g: f64,
    /// Feedback gain A = k_s k_a / B_p (negative: destabilising feedback).
    #[serde(rename = "A")]
    pub a: f64,
    /// Sensing kernel width W_s = σ / L.
    #[serde(rename = "Ws")]
    pub ws: f64,
    /// Actuation kernel width W_a = γ / L.
    #[serde(rename = "Wa")]
    pub wa: f64,
    /// Prescribed tip curvature α (global regime only).
    pub alpha: f64,
    /// Use the global limit instead of Gaussian kernels.
    pub global: bool,
    /// Tip boundary condition (ignored in the global regime, which has θ'(1) = α).
    pub bc: TipBc,
    /// Kernel strength convention (stated model or the published computation's).
    #[serde(default)]
    pub convention: Convention,
    /// Rod thickness h = d / L: points far apart along the rod stay h apart (0: no
    /// contact, the model as stated).
    #[serde(default = "default_thickness")]
    pub h: f64,
    /// The clamp's wall x = 0 is solid (the rod may not pass behind it).
    #[serde(default)]
    pub wall: bool,
    /// Dimensionless penalty stiffness k̂ of contact (the solver raises it until the
    /// penetration is below tolerance).
    #[serde(default = "default_stiffness")]
    pub stiffness: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            g: 1.0,
            a: 0.0,
            ws: 0.0,
            wa: 0.0,
            alpha: 0.0,
            global: false,
            bc: TipBc::Paper,
            convention: Convention::Stated,
            h: DEFAULT_THICKNESS,
            wall: false,
            stiffness: DEFAULT_STIFFNESS,
        }
    }
}

impl Params {
    /// Kernel feedback with the given G, A, W_s, W_a and the paper's tip condition.
    pub fn kernel(g: f64, a: f64, ws: f64, wa: f64) -> Self {
        Self {
            g,
            a,
            ws,
            wa,
            ..Self::default()
        }
    }

    /// The global regime: θ'' = G(1 − s) cos θ, θ'(1) = α.
    pub fn global(g: f64, alpha: f64) -> Self {
        Self {
            g,
            alpha,
            global: true,
            ..Self::default()
        }
    }

    pub fn with_bc(mut self, bc: TipBc) -> Self {
        self.bc = bc;
        self
    }

    pub fn with_convention(mut self, c: Convention) -> Self {
        self.convention = c;
        self
    }

    /// The same point with thickness `h` (0: no contact).
    pub fn with_thickness(mut self, h: f64) -> Self {
        self.h = h;
        self
    }

    /// The same point without self-contact: the model as stated.
    pub fn without_contact(self) -> Self {
        self.with_thickness(0.0)
    }

    /// The regime these parameters describe.
    pub fn regime(&self) -> Regime {
        if self.global {
            Regime::Global
        } else {
            match (self.ws > 0.0, self.wa > 0.0) {
                (false, false) => Regime::Local,
                (true, true) => Regime::Nonlocal,
                _ => Regime::Mixed,
            }
        }
    }

    /// In the global regime, the gain and the widths must be left at 0: they do not
    /// enter its equation, and a value given would be silently ignored.
    pub fn check_global_inputs(&self) -> Result<(), ParamError> {
        if !self.global {
            return Ok(());
        }
        match [("A", self.a), ("Ws", self.ws), ("Wa", self.wa)]
            .into_iter()
            .find(|&(_, v)| v != 0.0)
        {
            Some((field, value)) => Err(ParamError::IgnoredByGlobal { field, value }),
            None => Ok(()),
        }
    }

    /// Checks a requested regime name against the widths.
    pub fn check_regime(&self, requested: Regime) -> Result<(), ParamError> {
        let implied = self.regime();
        if requested == implied {
            Ok(())
        } else {
            Err(ParamError::RegimeMismatch {
                requested,
                implied,
                ws: self.ws,
                wa: self.wa,
            })
        }
    }

    /// Validates every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in [
            ("G", self.g),
            ("A", self.a),
            ("Ws", self.ws),
            ("Wa", self.wa),
            ("alpha", self.alpha),
            ("h", self.h),
            ("stiffness", self.stiffness),
        ] {
            if !value.is_finite() {
                return Err(ParamError::NotFinite { field, value });
            }
        }
        for (field, value) in [("Ws", self.ws), ("Wa", self.wa)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(ParamError::WidthOutOfRange { field, value });
            }
        }
        check_thickness(self.h)?;
        if self.stiffness <= 0.0 {
            return Err(ParamError::StiffnessNotPositive(self.stiffness));
        }
        if self.regime() == Regime::Local && self.a == -1.0 {
            return Err(ParamError::SingularLocalGain);
        }
        Ok(())
    }

    /// G_eff = G / (1 + A), the single parameter of the local regime.
    pub fn g_eff(&self) -> f64 {
        self.g / (1.0 + self.a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regimes_from_widths() {
        assert_eq!(Params::kernel(1.0, 1.0, 0.0, 0.0).regime(), Regime::Local);
        assert_eq!(Params::kernel(1.0, 1.0, 0.2, 0.0).regime(), Regime::Mixed);
        assert_eq!(Params::kernel(1.0, 1.0, 0.0, 0.2).regime(), Regime::Mixed);
        assert_eq!(
            Params::kernel(1.0, 1.0, 0.2, 0.1).regime(),
            Regime::Nonlocal
        );
        assert_eq!(Params::global(1.0, 0.5).regime(), Regime::Global);
    }

    #[test]
    fn errors_name_the_field() {
        let e = Params::kernel(f64::NAN, 0.0, 0.0, 0.0)
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("G"), "{e}");
        let e = Params::kernel(1.0, 0.0, -0.1, 0.0).validate().unwrap_err();
        assert!(
            e.to_string().contains("Ws") && e.to_string().contains("-0.1"),
            "{e}"
        );
        let e = Params::kernel(1.0, 0.0, 0.0, f64::INFINITY)
            .validate()
            .unwrap_err();
        assert!(
            e.to_string().contains("Wa") && e.to_string().contains("inf"),
            "{e}"
        );
        assert_eq!(
            Params::kernel(1.0, -1.0, 0.0, 0.0).validate(),
            Err(ParamError::SingularLocalGain)
        );
        assert!(Params::kernel(1.0, -1.0, 0.2, 0.0).validate().is_ok());
        assert!(
            "loca"
                .parse::<Regime>()
                .unwrap_err()
                .to_string()
                .contains("loca")
        );
        assert!(
            "free"
                .parse::<TipBc>()
                .unwrap_err()
                .to_string()
                .contains("free")
        );
        assert_eq!("4".parse::<Resolution>(), Err(ParamError::NOutOfRange(4)));
        assert_eq!(
            "3000".parse::<Resolution>(),
            Err(ParamError::NOutOfRange(3000))
        );
        assert_eq!("auto".parse::<Resolution>(), Ok(Resolution::Auto));
        assert!("x".parse::<Resolution>().is_err());
    }
}
