//! The explorer's settings: what the sliders hold, persisted between runs and loadable
//! from preset files. Plain data; converts to model `Params`.

use crate::continuation::SweepParam;
use crate::model::{Convention, Params, Regime, Resolution, TipBc};
use crate::view::ColorBy;
use serde::{Deserialize, Serialize};

/// Slider ranges (editable ends) for one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SliderRange {
    pub min: f64,
    pub max: f64,
}

/// Everything the window lets the user set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub regime: Regime,
    #[serde(rename = "G")]
    pub g: f64,
    #[serde(rename = "A")]
    pub a: f64,
    #[serde(rename = "Ws")]
    pub ws: f64,
    #[serde(rename = "Wa")]
    pub wa: f64,
    pub alpha: f64,
    pub bc: TipBc,
    pub auto_n: bool,
    #[serde(rename = "N")]
    pub n: usize,
    /// The parameter the branch plots run over.
    pub x_axis: SweepParam,
    pub ranges: [SliderRange; 5],
    pub color_by: ColorBy,
    pub dark: bool,
    pub play_speed: f64,
    pub branch_steps: usize,
    /// The morphing mode's sliders.
    pub morph: super::morph_panel::MorphSettings,
    /// Kernel strength: the stated model or the published computation's convention.
    pub convention: Convention,
    /// Overlay the replayed published iteration on the branch plots.
    pub show_replay: bool,
    /// Rod view: zoom to the shape, and axes in units of L.
    pub rod_fit: bool,
    pub rod_axes: bool,
    /// Classroom mode: larger text, presets as buttons, only the sliders in use.
    pub classroom: bool,
    /// The folder Save PNG, Export and Save scenario write to (new names, never over a file).
    pub export_dir: String,
    /// Dynamics: a slider change moves the rod in time instead of jumping to the new
    /// equilibrium.
    pub dynamics: bool,
    /// Simulated time per second of screen time (τ/s).
    pub time_scale: f64,
    /// Rod thickness h for self-contact (0: off, the model as stated).
    pub thickness: f64,
    /// The clamp's wall is solid.
    pub wall: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            regime: Regime::Mixed,
            g: 8.0,
            a: 1.5,
            ws: 0.22,
            wa: 0.0,
            alpha: 0.0,
            bc: TipBc::Paper,
            auto_n: false,
            n: 64,
            x_axis: SweepParam::G,
            ranges: [
                SliderRange {
                    min: -10.0,
                    max: 50.0,
                },
                SliderRange {
                    min: -5.0,
                    max: 60.0,
                },
                SliderRange { min: 0.0, max: 1.0 },
                SliderRange { min: 0.0, max: 1.0 },
                SliderRange {
                    min: -10.0,
                    max: 10.0,
                },
            ],
            color_by: ColorBy::Curvature,
            dark: false,
            play_speed: 0.2,
            branch_steps: 121,
            morph: Default::default(),
            convention: Convention::Stated,
            show_replay: false,
            rod_fit: true,
            rod_axes: true,
            classroom: false,
            export_dir: ".".into(),
            dynamics: false,
            time_scale: 1.0,
            thickness: crate::model::DEFAULT_THICKNESS,
            wall: false,
        }
    }
}

impl Settings {
    /// Index of a parameter in `ranges`.
    pub fn range_index(p: SweepParam) -> usize {
        match p {
            SweepParam::G => 0,
            SweepParam::A => 1,
            SweepParam::Ws => 2,
            SweepParam::Wa => 3,
            SweepParam::Alpha => 4,
        }
    }

    pub fn range(&self, p: SweepParam) -> SliderRange {
        self.ranges[Self::range_index(p)]
    }

    pub fn x_param(&self) -> SweepParam {
        self.x_axis
    }

    pub fn get(&self, p: SweepParam) -> f64 {
        p.get(&self.params())
    }

    pub fn set(&mut self, p: SweepParam, v: f64) {
        match p {
            SweepParam::G => self.g = v,
            SweepParam::A => self.a = v,
            SweepParam::Ws => self.ws = v,
            SweepParam::Wa => self.wa = v,
            SweepParam::Alpha => self.alpha = v,
        }
    }

    /// Makes the widths agree with the chosen regime (local: both 0; mixed: only W_s;
    /// nonlocal: both positive).
    pub fn enforce_regime(&mut self) {
        match self.regime {
            Regime::Local => {
                self.ws = 0.0;
                self.wa = 0.0;
            }
            Regime::Mixed => {
                if self.ws <= 0.0 {
                    self.ws = 0.2;
                }
                self.wa = 0.0;
            }
            Regime::Nonlocal => {
                if self.ws <= 0.0 {
                    self.ws = 0.1;
                }
                if self.wa <= 0.0 {
                    self.wa = 0.3;
                }
            }
            Regime::Global => {}
        }
        let allowed = self.allowed_axes();
        if !allowed.contains(&self.x_param()) {
            self.x_axis = SweepParam::G;
        }
    }

    /// Parameters a slider (and the branch plot) can vary in this regime.
    pub fn allowed_axes(&self) -> Vec<SweepParam> {
        match self.regime {
            Regime::Local => vec![SweepParam::G, SweepParam::A],
            Regime::Mixed => vec![SweepParam::G, SweepParam::A, SweepParam::Ws],
            Regime::Nonlocal => vec![SweepParam::G, SweepParam::A, SweepParam::Ws, SweepParam::Wa],
            Regime::Global => vec![SweepParam::G, SweepParam::Alpha],
        }
    }

    pub fn params(&self) -> Params {
        // the global regime's moment is set by alpha alone: the gain and the widths are
        // not part of its parameters (the sliders keep their values for the way back)
        let global = self.regime == Regime::Global;
        Params {
            g: self.g,
            a: if global { 0.0 } else { self.a },
            ws: if matches!(self.regime, Regime::Local | Regime::Global) {
                0.0
            } else {
                self.ws
            },
            wa: if matches!(self.regime, Regime::Local | Regime::Mixed | Regime::Global) {
                0.0
            } else {
                self.wa
            },
            alpha: self.alpha,
            global: self.regime == Regime::Global,
            bc: self.bc,
            convention: self.convention,
            h: self.thickness,
            wall: self.wall,
            ..Params::default()
        }
    }

    pub fn resolution(&self) -> Resolution {
        if self.auto_n {
            Resolution::Auto
        } else {
            Resolution::Fixed(self.n.clamp(crate::model::MIN_N, crate::model::MAX_N))
        }
    }
}

impl Settings {
    /// Settings read back from storage, checked field by field: a non-finite number, a
    /// width outside [0, 1], an N outside its range or a slider range whose ends are
    /// not finite and increasing falls back to its default, with a note saying which.
    pub fn sanitized(mut self) -> (Self, Vec<String>) {
        let d = Settings::default();
        let mut notes = Vec::new();
        let finite = |x: f64| x.is_finite();
        let width = |w: f64| (0.0..=1.0).contains(&w);
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let mut fix = |name: &str, v: &mut f64, ok: &dyn Fn(f64) -> bool, default: f64| {
            if !ok(*v) {
                notes.push(format!("{name} = {v} replaced by {default}"));
                *v = default;
            }
        };
        fix("G", &mut self.g, &finite, d.g);
        fix("A", &mut self.a, &finite, d.a);
        fix("Ws", &mut self.ws, &width, d.ws);
        fix("Wa", &mut self.wa, &width, d.wa);
        fix("alpha", &mut self.alpha, &finite, d.alpha);
        fix("play speed", &mut self.play_speed, &positive, d.play_speed);
        fix("time scale", &mut self.time_scale, &positive, d.time_scale);
        let thickness = |v: f64| crate::model::check_thickness(v).is_ok();
        fix("thickness", &mut self.thickness, &thickness, d.thickness);
        let m = &mut self.morph;
        let md = &d.morph;
        fix("morphing G", &mut m.g, &finite, md.g);
        fix("morphing K", &mut m.k, &finite, md.k);
        fix("morphing W", &mut m.w, &width, md.w);
        fix("morphing Wa", &mut m.wa, &width, md.wa);
        for (i, r) in self.ranges.iter_mut().enumerate() {
            if !(r.min.is_finite() && r.max.is_finite() && r.min < r.max) {
                notes.push(format!(
                    "slider range {} [{}, {}] replaced by [{}, {}]",
                    SweepParam::ALL[i],
                    r.min,
                    r.max,
                    d.ranges[i].min,
                    d.ranges[i].max
                ));
                *r = d.ranges[i];
            }
        }
        if !(crate::model::MIN_N..=crate::model::MAX_N).contains(&self.n) {
            notes.push(format!("N = {} replaced by {}", self.n, d.n));
            self.n = d.n;
        }
        if !(11..=601).contains(&self.branch_steps) {
            notes.push(format!(
                "branch points = {} replaced by {}",
                self.branch_steps, d.branch_steps
            ));
            self.branch_steps = d.branch_steps;
        }
        if !(4..=200).contains(&self.morph.grid) {
            notes.push(format!(
                "landscape grid = {} replaced by {}",
                self.morph.grid, d.morph.grid
            ));
            self.morph.grid = d.morph.grid;
        }
        self.enforce_regime();
        (self, notes)
    }
}

impl Settings {
    /// The window's settings for a branch scenario: its regime, parameters, tip, kernel
    /// convention and resolution, with the swept parameter on the x-axis over its path.
    pub fn from_scenario(sc: &crate::render::Scenario) -> Self {
        let p = &sc.base;
        let mut s = Settings {
            regime: p.regime(),
            g: p.g,
            a: p.a,
            ws: p.ws,
            wa: p.wa,
            alpha: p.alpha,
            bc: p.bc,
            convention: p.convention,
            thickness: p.h,
            wall: p.wall,
            x_axis: sc.param,
            color_by: sc.color_by,
            ..Settings::default()
        };
        match sc.resolution {
            Resolution::Auto => s.auto_n = true,
            Resolution::Fixed(n) => {
                s.auto_n = false;
                s.n = n;
            }
        }
        let (lo, hi) = sc
            .values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let i = Self::range_index(sc.param);
        if hi > lo {
            s.ranges[i] = SliderRange { min: lo, max: hi };
        }
        s.set(sc.param, sc.values[0]);
        s.enforce_regime();
        s
    }
}

/// A named starting point from `assets/presets/*.toml`.
#[derive(Debug, Clone, Deserialize)]
pub struct Preset {
    /// The file stem, what `elastica --preset` takes (e.g. `snap-and-hysteresis`).
    #[serde(skip)]
    pub id: String,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub settings: Settings,
}

/// The presets shipped with the program (the files are compiled in, so the binary works
/// from any folder).
pub fn builtin_presets() -> Vec<Preset> {
    macro_rules! preset {
        ($stem:literal) => {
            (
                $stem,
                include_str!(concat!("../../assets/presets/", $stem, ".toml")),
            )
        };
    }
    let files = [
        preset!("passive-sag"),
        preset!("straightened"),
        preset!("curled-up"),
        preset!("snap-and-hysteresis"),
        preset!("contact-hysteresis"),
        preset!("fig2a"),
        preset!("fig2b"),
        preset!("si-video-1"),
        preset!("si-video-2"),
        preset!("si-video-3"),
    ];
    files
        .iter()
        .filter_map(|(stem, t)| {
            toml::from_str::<Preset>(t).ok().map(|mut p| {
                p.id = stem.to_string();
                p
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_is_valid() {
        let presets = builtin_presets();
        assert_eq!(presets.len(), 10);
        for p in presets {
            let mut s = p.settings.clone();
            s.enforce_regime();
            assert_eq!(s.params().regime(), p.settings.regime, "{}", p.name);
            s.params()
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
    }
}
