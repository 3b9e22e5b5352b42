//! Dynamics scenario files (`kind = "dynamics"` or `dynamics = true`): the parameters, where the motion
//! starts, the time window with the frames' time step and an optional ramp, and the
//! frame size. Errors name the key and its line.

use super::scenario::{ScenarioError, frame_size, parse_spec, value_error};
use crate::continuation::SweepParam;
use crate::model::{Params, TipBc};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamsSpec {
    #[serde(rename = "G", default)]
    g: f64,
    #[serde(rename = "A", default)]
    a: f64,
    #[serde(rename = "Ws", default)]
    ws: f64,
    #[serde(rename = "Wa", default)]
    wa: f64,
    /// Rod thickness for self-contact (0: off).
    #[serde(default = "super::scenario::thickness")]
    h: f64,
    /// The clamp's wall is solid.
    #[serde(default)]
    wall: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartSpec {
    /// "rest" or "equilibrium".
    from: String,
    #[serde(rename = "G")]
    g: Option<f64>,
    #[serde(rename = "A")]
    a: Option<f64>,
    kick: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TimeSpec {
    duration: f64,
    /// Simulated time between frames (τ).
    frame_dt: f64,
    /// "A:-0.01": a parameter ramped at this rate (per τ).
    ramp: Option<String>,
    tol: Option<f64>,
    /// Keep integrating after the first self-contact.
    through_contact: Option<bool>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameSpec {
    width: Option<u32>,
    height: Option<u32>,
    fps: Option<u32>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    /// `kind = "dynamics"`, or equivalently `dynamics = true`.
    kind: Option<String>,
    dynamics: Option<bool>,
    title: Option<String>,
    bc: Option<String>,
    convention: Option<String>,
    resolution: Option<usize>,
    params: ParamsSpec,
    start: StartSpec,
    time: TimeSpec,
    frame: Option<FrameSpec>,
}

/// A validated dynamics scenario.
#[derive(Debug, Clone)]
pub struct MotionScenario {
    pub title: String,
    pub params: Params,
    /// The grid degree of the run.
    pub n: usize,
    /// None: from rest; Some(p): from the equilibrium at p.
    pub start: Option<Params>,
    pub kick: f64,
    pub duration: f64,
    pub frame_dt: f64,
    pub ramp: Option<(SweepParam, f64)>,
    pub tol: f64,
    pub through_contact: bool,
    pub width: u32,
    pub height: u32,
    pub fps: u32,
}

/// Whether a scenario text says `kind = "dynamics"` or `dynamics = true`.
pub fn is_motion_scenario(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).ok().is_some_and(|t| {
        t.get("kind").and_then(|k| k.as_str()) == Some("dynamics")
            || t.get("dynamics").and_then(|d| d.as_bool()) == Some(true)
    })
}

impl MotionScenario {
    pub fn parse(file: &str, text: &str) -> Result<Self, ScenarioError> {
        let spec: Spec = parse_spec(file, text)?;
        let bad = value_error(file, text);
        let by_kind = spec.kind.as_deref() == Some("dynamics");
        if !(by_kind || spec.dynamics == Some(true)) {
            return Err(bad(
                "kind",
                format!(
                    "must be \"dynamics\" (or dynamics = true) here, got {:?}",
                    spec.kind
                ),
            ));
        }
        let bc: TipBc = match &spec.bc {
            Some(b) => b
                .parse()
                .map_err(|e: crate::model::ParamError| bad("bc", e.to_string()))?,
            None => TipBc::Paper,
        };
        let convention = match &spec.convention {
            Some(c) => c
                .parse()
                .map_err(|e: crate::model::ParamError| bad("convention", e.to_string()))?,
            None => crate::model::Convention::Stated,
        };
        let n = spec.resolution.unwrap_or(64);
        if !(crate::model::MIN_N..=crate::model::MAX_N).contains(&n) {
            return Err(bad(
                "resolution",
                format!(
                    "must be an integer N in [{}, {}] (dynamics run on one grid), got {n}",
                    crate::model::MIN_N,
                    crate::model::MAX_N
                ),
            ));
        }
        let mut params =
            Params::kernel(spec.params.g, spec.params.a, spec.params.ws, spec.params.wa);
        params.bc = bc;
        params.convention = convention;
        super::scenario::check_thickness(spec.params.h).map_err(|m| bad("h", m))?;
        params.h = spec.params.h;
        params.wall = spec.params.wall;
        params
            .validate()
            .map_err(|e| bad("params", e.to_string()))?;
        let start = match spec.start.from.as_str() {
            "rest" => None,
            "equilibrium" => {
                let mut q = params;
                q.g = spec.start.g.unwrap_or(q.g);
                q.a = spec.start.a.unwrap_or(q.a);
                q.validate().map_err(|e| bad("start", e.to_string()))?;
                Some(q)
            }
            other => {
                return Err(bad(
                    "from",
                    format!("must be \"rest\" or \"equilibrium\", got {other:?}"),
                ));
            }
        };
        let kick = spec.start.kick.unwrap_or(0.0);
        if !kick.is_finite() {
            return Err(bad("kick", format!("must be finite, got {kick}")));
        }
        let t = &spec.time;
        if !(t.duration.is_finite() && t.duration > 0.0) {
            return Err(bad(
                "duration",
                format!("must be positive, got {}", t.duration),
            ));
        }
        if !(t.frame_dt.is_finite() && t.frame_dt > 0.0) {
            return Err(bad(
                "frame_dt",
                format!("must be positive, got {}", t.frame_dt),
            ));
        }
        let frames = (t.duration / t.frame_dt).round() as usize + 1;
        if frames > super::MAX_FRAMES {
            return Err(bad(
                "frame_dt",
                format!(
                    "gives {frames} frames; at most {} (a larger frame_dt or a shorter duration)",
                    super::MAX_FRAMES
                ),
            ));
        }
        let tol = t.tol.unwrap_or(1e-8);
        if !(tol > 1e-14 && tol < 1e-2) {
            return Err(bad("tol", format!("must lie in (1e-14, 1e-2), got {tol}")));
        }
        let ramp = match &t.ramp {
            None => None,
            Some(r) => {
                let (name, rate) = r
                    .split_once(':')
                    .ok_or_else(|| bad("ramp", format!("must be \"PARAM:RATE\", got {r:?}")))?;
                let param: SweepParam = name
                    .parse()
                    .map_err(|e: crate::continuation::RangeError| bad("ramp", e.to_string()))?;
                if matches!(param, SweepParam::Ws | SweepParam::Wa) {
                    return Err(bad(
                        "ramp",
                        "a kernel width cannot be ramped; ramp G, A or alpha".into(),
                    ));
                }
                let rate: f64 = rate
                    .trim()
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        bad(
                            "ramp",
                            format!("rate must be a finite number, got {rate:?}"),
                        )
                    })?;
                Some((param, rate))
            }
        };
        let f = spec.frame.clone();
        let (width, height, fps) = frame_size(
            f.as_ref().and_then(|f| f.width),
            f.as_ref().and_then(|f| f.height),
            f.as_ref().and_then(|f| f.fps),
            &bad,
        )?;
        Ok(Self {
            title: spec.title.unwrap_or_else(|| "The rod in time".into()),
            params,
            n,
            start,
            kick,
            duration: t.duration,
            frame_dt: t.frame_dt,
            ramp,
            tol,
            through_contact: t.through_contact.unwrap_or(false),
            width,
            height,
            fps,
        })
    }

    /// Number of frames (one per frame_dt of simulated time, both ends included).
    pub fn frames(&self) -> usize {
        (self.duration / self.frame_dt).round() as usize + 1
    }
}
