//! Scenario files (TOML): regime, fixed parameters, the swept parameter and its path,
//! tip condition, resolution, frame size and what to show. Errors name the key and line.

use crate::continuation::SweepParam;
use crate::model::{Params, Regime, Resolution, TipBc};
use crate::view::ColorBy;
use serde::Deserialize;
use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum ScenarioError {
    #[error("{file}: {message}")]
    Io { file: String, message: String },
    #[error("{file}: line {line}: {message}")]
    Syntax {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: line {line}: `{key}` {message}")]
    Value {
        file: String,
        line: usize,
        key: String,
        message: String,
    },
}

/// Resolution given as an integer N or the string "auto".
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum ResolutionSpec {
    Degree(usize),
    Word(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamsSpec {
    #[serde(rename = "G", default = "one")]
    g: f64,
    #[serde(rename = "A", default)]
    a: f64,
    #[serde(rename = "Ws", default)]
    ws: f64,
    #[serde(rename = "Wa", default)]
    wa: f64,
    #[serde(default)]
    alpha: f64,
    /// Rod thickness for self-contact (0: off).
    #[serde(default = "thickness")]
    h: f64,
    /// The clamp's wall is solid.
    #[serde(default)]
    wall: bool,
}

fn one() -> f64 {
    1.0
}

pub(crate) fn thickness() -> f64 {
    crate::model::DEFAULT_THICKNESS
}

/// Checks a scenario's thickness: the message for `h` outside [0, MAX_THICKNESS].
pub(crate) fn check_thickness(h: f64) -> Result<(), String> {
    crate::model::check_thickness(h).map_err(|e| e.to_string())
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    param: String,
    from: Option<f64>,
    to: Option<f64>,
    /// A path through several values (e.g. [0, -4, 0] for a hysteresis loop).
    waypoints: Option<Vec<f64>>,
    frames: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameSpec {
    width: Option<u32>,
    height: Option<u32>,
    fps: Option<u32>,
    color_by: Option<ColorBy>,
    /// "linear": draw the small-angle prediction of ỹ(1) dashed (local regime).
    reference: Option<String>,
    /// Axis label for the swept parameter (e.g. "G_eff").
    label: Option<String>,
    /// "whole" (default: the whole branch from the first frame, a marker travelling along
    /// it, fixed axes) or "progressive" (the curve grows frame by frame).
    plot: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioSpec {
    /// "branch" (the default); morphing scenarios say "morph" and are read elsewhere.
    kind: Option<String>,
    /// "stated" (default) or "paper": the kernel strength convention.
    convention: Option<String>,
    title: Option<String>,
    regime: Option<String>,
    bc: Option<String>,
    resolution: Option<ResolutionSpec>,
    params: ParamsSpec,
    sweep: SweepSpec,
    frame: Option<FrameSpec>,
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub title: String,
    pub base: Params,
    pub param: SweepParam,
    /// The parameter value of every frame.
    pub values: Vec<f64>,
    pub resolution: Resolution,
    pub width: u32,
    pub height: u32,
    pub fps: u32,
    pub color_by: ColorBy,
    pub linear_reference: bool,
    pub label: String,
    /// Draw the whole branch from the first frame (else it grows frame by frame).
    pub whole_branch: bool,
}

/// Most frames a scenario may ask for.
pub const MAX_FRAMES: usize = 100_000;

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            file: file.clone(),
            message: if e.kind() == std::io::ErrorKind::NotFound {
                "not found".to_string()
            } else {
                format!("cannot read: {e}")
            },
        })?;
        Self::parse(&file, &text)
    }

    /// Parses scenario text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self, ScenarioError> {
        let spec: ScenarioSpec = parse_spec(file, text)?;
        let bad = value_error(file, text);
        if let Some(kind) = spec.kind.as_deref().filter(|k| *k != "branch") {
            return Err(bad(
                "kind",
                format!("must be \"branch\" or \"morph\", got {kind:?}"),
            ));
        }
        let bc: TipBc = match spec.bc.as_deref() {
            None => TipBc::Paper,
            Some(s) => s
                .parse()
                .map_err(|e: crate::model::ParamError| bad("bc", e.to_string()))?,
        };
        let p = &spec.params;
        let regime: Option<Regime> = spec
            .regime
            .as_deref()
            .map(|r| {
                r.parse()
                    .map_err(|e: crate::model::ParamError| bad("regime", e.to_string()))
            })
            .transpose()?;
        let base = Params {
            g: p.g,
            a: p.a,
            ws: p.ws,
            wa: p.wa,
            alpha: p.alpha,
            global: regime == Some(Regime::Global),
            bc,
            convention: match spec.convention.as_deref() {
                None => crate::model::Convention::Stated,
                Some(c) => c
                    .parse()
                    .map_err(|e: crate::model::ParamError| bad("convention", e.to_string()))?,
            },
            h: p.h,
            wall: p.wall,
            ..Params::default()
        };
        check_thickness(p.h).map_err(|m| bad("h", m))?;
        for (key, v) in [
            ("G", p.g),
            ("A", p.a),
            ("Ws", p.ws),
            ("Wa", p.wa),
            ("alpha", p.alpha),
        ] {
            if !v.is_finite() {
                return Err(bad(key, format!("must be finite, got {v}")));
            }
        }
        for (key, v) in [("Ws", p.ws), ("Wa", p.wa)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(key, format!("must lie in [0, 1], got {v}")));
            }
        }
        if let Err(e @ crate::model::ParamError::IgnoredByGlobal { field, .. }) =
            base.check_global_inputs()
        {
            return Err(bad(field, e.to_string()));
        }
        if let Some(r) = regime
            && r != Regime::Global
        {
            base.check_regime(r)
                .map_err(|e| bad("regime", e.to_string()))?;
        }
        let param: SweepParam = spec
            .sweep
            .param
            .parse()
            .map_err(|e: crate::continuation::RangeError| bad("param", e.to_string()))?;
        let s = &spec.sweep;
        if s.frames < 2 || s.frames > MAX_FRAMES {
            return Err(bad(
                "frames",
                format!("must be between 2 and {MAX_FRAMES}, got {}", s.frames),
            ));
        }
        let waypoints = match (&s.waypoints, s.from, s.to) {
            (Some(w), None, None) if w.len() >= 2 => w.clone(),
            (Some(_), None, None) => {
                return Err(bad("waypoints", "needs at least two values".into()));
            }
            (None, Some(a), Some(b)) => vec![a, b],
            (Some(_), _, _) => {
                return Err(bad(
                    "waypoints",
                    "give either waypoints or from/to, not both".into(),
                ));
            }
            (None, _, _) => return Err(bad("sweep", "needs from and to (or waypoints)".into())),
        };
        if let Some(v) = waypoints.iter().find(|v| !v.is_finite()) {
            return Err(bad("waypoints", format!("must be finite, got {v}")));
        }
        if param.moves_kernels()
            && let Some(v) = waypoints.iter().find(|v| !(0.0..=1.0).contains(*v))
        {
            return Err(bad(
                if s.waypoints.is_some() {
                    "waypoints"
                } else {
                    "from"
                },
                format!("a width must lie in [0, 1], got {v}"),
            ));
        }
        if let Err(e @ crate::continuation::SweepError::NotInGlobal(_)) = param.check_regime(&base)
        {
            return Err(bad("param", e.to_string()));
        }
        if param == SweepParam::Alpha && !base.global {
            return Err(bad(
                "param",
                "alpha can only be swept with regime = \"global\"".into(),
            ));
        }
        let values = path(&waypoints, s.frames)
            .ok_or_else(|| bad("waypoints", "the path has zero length".into()))?;
        let resolution = match &spec.resolution {
            None => Resolution::Auto,
            Some(ResolutionSpec::Degree(n)) => Resolution::Fixed(*n)
                .validated()
                .map_err(|e| bad("resolution", e.to_string()))?,
            Some(ResolutionSpec::Word(w)) => w
                .parse()
                .map_err(|e: crate::model::ParamError| bad("resolution", e.to_string()))?,
        };
        let frame = spec.frame.clone();
        let (width, height, fps) = frame_size(
            frame.as_ref().and_then(|f| f.width),
            frame.as_ref().and_then(|f| f.height),
            frame.as_ref().and_then(|f| f.fps),
            &bad,
        )?;
        let linear_reference = match frame.as_ref().and_then(|f| f.reference.as_deref()) {
            None => false,
            Some("linear") => true,
            Some(other) => {
                return Err(bad(
                    "reference",
                    format!("must be \"linear\", got {other:?}"),
                ));
            }
        };
        let whole_branch = match frame.as_ref().and_then(|f| f.plot.as_deref()) {
            None | Some("whole") => true,
            Some("progressive") => false,
            Some(other) => {
                return Err(bad(
                    "plot",
                    format!("must be \"whole\" or \"progressive\", got {other:?}"),
                ));
            }
        };
        Ok(Self {
            whole_branch,
            title: spec
                .title
                .unwrap_or_else(|| format!("{} sweep in {}", base.regime(), param)),
            base,
            param,
            values,
            resolution,
            width,
            height,
            fps,
            color_by: frame.as_ref().and_then(|f| f.color_by).unwrap_or_default(),
            linear_reference,
            label: frame
                .and_then(|f| f.label)
                .unwrap_or_else(|| param.name().to_string()),
        })
    }

    /// ỹ(1) of the linear local solution along the path, for the dashed reference.
    pub fn linear_tip(&self) -> Vec<[f64; 2]> {
        self.values
            .iter()
            .map(|&v| {
                let p = self.param.set(&self.base, v);
                [v, crate::model::linear::local_tip_y(p.g, p.a)]
            })
            .collect()
    }
}

/// `frames` values spaced evenly by length along the piecewise-linear path.
fn path(waypoints: &[f64], frames: usize) -> Option<Vec<f64>> {
    let lengths: Vec<f64> = waypoints.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let total: f64 = lengths.iter().sum();
    if total == 0.0 {
        return None;
    }
    let mut out = Vec::with_capacity(frames);
    for i in 0..frames {
        let mut d = total * i as f64 / (frames - 1) as f64;
        let mut leg = 0;
        while leg + 1 < lengths.len() && d > lengths[leg] {
            d -= lengths[leg];
            leg += 1;
        }
        let (a, b) = (waypoints[leg], waypoints[leg + 1]);
        let t = if lengths[leg] > 0.0 {
            (d / lengths[leg]).min(1.0)
        } else {
            0.0
        };
        out.push(a + (b - a) * t);
    }
    Some(out)
}

/// Frame width, height (default 1800 × 900, each in [64, 8192]) and fps (default 20, in
/// [1, 240]); errors through `bad(key, message)`.
pub(crate) fn frame_size(
    width: Option<u32>,
    height: Option<u32>,
    fps: Option<u32>,
    bad: &dyn Fn(&str, String) -> ScenarioError,
) -> Result<(u32, u32, u32), ScenarioError> {
    let (width, height) = (width.unwrap_or(1800), height.unwrap_or(900));
    for (key, v) in [("width", width), ("height", height)] {
        if !(64..=8192).contains(&v) {
            return Err(bad(
                key,
                format!("must be between 64 and 8192 pixels, got {v}"),
            ));
        }
    }
    let fps = fps.unwrap_or(20);
    if !(1..=240).contains(&fps) {
        return Err(bad("fps", format!("must be between 1 and 240, got {fps}")));
    }
    Ok((width, height, fps))
}

/// Line number (1-based) of the first line assigning `key`, or 0.
/// The TOML of any scenario kind, deserialised; a syntax or type error names its line.
pub(crate) fn parse_spec<T: serde::de::DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<T, ScenarioError> {
    toml::from_str(text).map_err(|e| ScenarioError::Syntax {
        file: file.to_string(),
        line: e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
            .unwrap_or(0),
        message: e.message().to_string(),
    })
}

/// The error for a bad value of `key`, at the line where the key is written.
pub(crate) fn value_error<'a>(
    file: &'a str,
    text: &'a str,
) -> impl Fn(&str, String) -> ScenarioError + 'a {
    move |key, message| ScenarioError::Value {
        file: file.to_string(),
        line: line_of(text, key),
        key: key.to_string(),
        message,
    }
}

pub(crate) fn line_of(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map_or(0, |i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "title = \"t\"\nregime = \"mixed\"\n[params]\nG = 8.0\nWs = 0.22\n[sweep]\nparam = \"A\"\nfrom = 0.0\nto = 1.6\nframes = 33\n";

    #[test]
    fn parses_and_builds_the_path() {
        let s = Scenario::parse("ok.toml", OK).unwrap();
        assert_eq!(s.values.len(), 33);
        assert_eq!(s.values[32], 1.6);
        assert_eq!(s.param, SweepParam::A);
        let loop_path = path(&[0.0, -4.0, 0.0], 9).unwrap();
        assert_eq!(
            loop_path,
            vec![0.0, -1.0, -2.0, -3.0, -4.0, -3.0, -2.0, -1.0, 0.0]
        );
    }

    #[test]
    fn errors_name_key_and_line() {
        let e = Scenario::parse("s.toml", &OK.replace("Ws = 0.22", "Ws = 1.5"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 5") && e.contains("Ws") && e.contains("1.5"),
            "{e}"
        );
        let e = Scenario::parse("s.toml", &OK.replace("G = 8.0", "G = 8.0\nGee = 1"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 5") && e.contains("Gee"), "{e}");
        let e = Scenario::parse("s.toml", &OK.replace("frames = 33", "frames = \"many\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 10"), "{e}");
        let e = Scenario::parse("s.toml", &OK.replace("param = \"A\"", "param = \"B\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 7") && e.contains("param"), "{e}");
    }
}
