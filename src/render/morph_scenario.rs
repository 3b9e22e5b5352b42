//! Morphing scenario files (`kind = "morph"`): the landscape to draw and a path of
//! (K, W) points the marker travels, as in the paper's SI video 4. Errors name the key
//! and the line.

use super::scenario::{ScenarioError, parse_spec, value_error};
use crate::model::Resolution;
use crate::morph::{Axis, LandscapeSpec, MorphTip, Target};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    kind: String,
    title: Option<String>,
    target: Option<String>,
    tip: Option<String>,
    resolution: Option<toml::Value>,
    params: ParamsSpec,
    landscape: AxesSpec,
    path: PathSpec,
    frame: Option<FrameSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamsSpec {
    #[serde(rename = "G")]
    g: f64,
    #[serde(rename = "Wa")]
    wa: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxesSpec {
    /// [from, to, count]
    #[serde(rename = "K")]
    k: (f64, f64, usize),
    #[serde(rename = "W")]
    w: (f64, f64, usize),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathSpec {
    /// (K, W) corners of the marker's path.
    waypoints: Vec<(f64, f64)>,
    frames: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameSpec {
    width: Option<u32>,
    height: Option<u32>,
    fps: Option<u32>,
}

/// A validated morphing scenario.
#[derive(Debug, Clone)]
pub struct MorphScenario {
    pub title: String,
    pub target: Target,
    pub landscape: LandscapeSpec,
    pub resolution: Resolution,
    /// (K, W) of every frame.
    pub path: Vec<[f64; 2]>,
    pub width: u32,
    pub height: u32,
    pub fps: u32,
}

/// True when the TOML text declares `kind = "morph"`.
pub fn is_morph_scenario(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .ok()
        .and_then(|t| t.get("kind").and_then(|k| k.as_str().map(|k| k == "morph")))
        .unwrap_or(false)
}

impl MorphScenario {
    pub fn parse(file: &str, text: &str) -> Result<Self, ScenarioError> {
        let spec: Spec = parse_spec(file, text)?;
        let bad = value_error(file, text);
        if spec.kind != "morph" {
            return Err(bad(
                "kind",
                format!("must be \"morph\" here, got {:?}", spec.kind),
            ));
        }
        let target = match &spec.target {
            Some(t) => Target::expression(t).map_err(|e| bad("target", e.to_string()))?,
            None => Target::default(),
        };
        let tip: MorphTip = match &spec.tip {
            Some(t) => t
                .parse()
                .map_err(|e: crate::morph::MorphError| bad("tip", e.to_string()))?,
            None => MorphTip::Free,
        };
        let resolution = match &spec.resolution {
            None => Resolution::Auto,
            Some(toml::Value::Integer(n)) => Resolution::Fixed(usize::try_from(*n).unwrap_or(0))
                .validated()
                .map_err(|e| bad("resolution", e.to_string()))?,
            Some(toml::Value::String(s)) => s
                .parse()
                .map_err(|e: crate::model::ParamError| bad("resolution", e.to_string()))?,
            Some(other) => {
                return Err(bad(
                    "resolution",
                    format!("must be an integer or \"auto\", got {other}"),
                ));
            }
        };
        let axis = |key: &'static str, (a, b, n): (f64, f64, usize)| {
            Axis::parse(key, &format!("{a}:{b}:{n}")).map_err(|e| bad(key, e.to_string()))
        };
        let landscape = LandscapeSpec {
            g: spec.params.g,
            k: axis("K", spec.landscape.k)?,
            w: axis("W", spec.landscape.w)?,
            wa: spec.params.wa,
            tip,
        };
        if landscape.w.start < 0.0 || landscape.w.end > 1.0 {
            return Err(bad(
                "W",
                format!(
                    "widths must lie in [0, 1], got [{}, {}]",
                    landscape.w.start, landscape.w.end
                ),
            ));
        }
        if let Some(wa) = landscape.wa.filter(|w| !(0.0..=1.0).contains(w)) {
            return Err(bad("Wa", format!("must lie in [0, 1], got {wa}")));
        }
        landscape.validate().map_err(|e| bad("G", e.to_string()))?;
        let p = &spec.path;
        if p.waypoints.len() < 2 {
            return Err(bad("waypoints", "needs at least two (K, W) points".into()));
        }
        if !(2..=super::MAX_FRAMES).contains(&p.frames) {
            return Err(bad(
                "frames",
                format!(
                    "must be between 2 and {}, got {}",
                    super::MAX_FRAMES,
                    p.frames
                ),
            ));
        }
        for &(k, w) in &p.waypoints {
            if !k.is_finite() || !(0.0..=1.0).contains(&w) {
                return Err(bad(
                    "waypoints",
                    format!("({k}, {w}): K must be finite and W in [0, 1]"),
                ));
            }
        }
        let scale = [
            (landscape.k.end - landscape.k.start).max(1e-12),
            (landscape.w.end - landscape.w.start).max(1e-12),
        ];
        let path = plane_path(&p.waypoints, p.frames, scale)
            .ok_or_else(|| bad("waypoints", "the path has zero length".into()))?;
        let frame = spec.frame.clone();
        let (width, height, fps) = super::scenario::frame_size(
            frame.as_ref().and_then(|f| f.width),
            frame.as_ref().and_then(|f| f.height),
            frame.as_ref().and_then(|f| f.fps),
            &bad,
        )?;
        Ok(Self {
            title: spec
                .title
                .unwrap_or_else(|| format!("Shape morphing at G = {}", landscape.g)),
            target,
            landscape,
            resolution,
            path,
            width,
            height,
            fps,
        })
    }
}

/// `frames` points spaced evenly along the polyline, lengths measured with each axis
/// divided by `scale` (so K and W count alike).
fn plane_path(way: &[(f64, f64)], frames: usize, scale: [f64; 2]) -> Option<Vec<[f64; 2]>> {
    let len = |a: (f64, f64), b: (f64, f64)| ((b.0 - a.0) / scale[0]).hypot((b.1 - a.1) / scale[1]);
    let legs: Vec<f64> = way.windows(2).map(|w| len(w[0], w[1])).collect();
    let total: f64 = legs.iter().sum();
    if total == 0.0 {
        return None;
    }
    Some(
        (0..frames)
            .map(|i| {
                let mut d = total * i as f64 / (frames - 1) as f64;
                let mut leg = 0;
                while leg + 1 < legs.len() && d > legs[leg] {
                    d -= legs[leg];
                    leg += 1;
                }
                let (a, b) = (way[leg], way[leg + 1]);
                let t = if legs[leg] > 0.0 {
                    (d / legs[leg]).min(1.0)
                } else {
                    0.0
                };
                [a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t]
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "kind = \"morph\"\n[params]\nG = 1.0\n[landscape]\nK = [0.5, 2.5, 20]\nW = [0.0, 0.5, 20]\n[path]\nwaypoints = [[0.5, 0.0], [2.5, 0.5]]\nframes = 11\n";

    #[test]
    fn parses_and_spaces_the_path() {
        assert!(is_morph_scenario(OK));
        let s = MorphScenario::parse("m.toml", OK).unwrap();
        assert_eq!(s.path.len(), 11);
        assert_eq!(s.path[0], [0.5, 0.0]);
        assert!((s.path[5][0] - 1.5).abs() < 1e-12 && (s.path[5][1] - 0.25).abs() < 1e-12);
        assert_eq!(s.target, Target::default());
    }

    #[test]
    fn errors_name_key_and_line() {
        let e = MorphScenario::parse(
            "m.toml",
            &OK.replace("W = [0.0, 0.5, 20]", "W = [0.0, 1.5, 20]"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 6") && e.contains("1.5"), "{e}");
        let e = MorphScenario::parse(
            "m.toml",
            &OK.replace("[params]", "target = \"3*(s\"\n[params]"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("target") && e.contains("position"), "{e}");
        let e = MorphScenario::parse("m.toml", &OK.replace("frames = 11", "frames = 1"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 9") && e.contains("frames"), "{e}");
    }
}
