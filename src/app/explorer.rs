//! The explorer's window: side panel of controls, the rod, κ0/ỹ(1) branch plots over a
//! chosen slider, the profiles tab, a status bar, play mode, shortcuts, export.

use super::state::{Preset, Settings, builtin_presets};
use super::worker::{Reply, Request, Worker};
use crate::continuation::{BranchPoint, SweepParam};
use crate::model::{Convention, Params, Regime, Resolution, TipBc};
use crate::output::write_atomic;
use crate::view::{
    BranchPlot, ColorBy, Observable, Palette, RodStyle, ShapeView, VideoFrame, branch_plot,
    draw_rod_with, profiles_plot, video_frame,
};
use egui::{Key, RichText, Ui};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Instant;

/// Which problem the window shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// The rod under its own weight with proportional feedback (Figs. 2–3).
    #[default]
    SelfWeight,
    /// Morphing into a target shape (Fig. 4).
    Morphing,
}

/// Which plots the lower part of the window shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tab {
    Branch,
    Profiles,
}

/// Scripted behaviour for tests and screenshots: after `frames` frames with a solution
/// on screen, optionally save a screenshot, then close.
#[derive(Debug, Clone)]
pub struct Autopilot {
    pub frames: usize,
    pub screenshot: Option<PathBuf>,
}

/// The application state.
pub struct Explorer {
    pub settings: Settings,
    worker: Worker,
    pub mode: Mode,
    pub morph: super::morph_panel::MorphPanel,
    next_id: u64,
    sent_solve: Option<(Params, Resolution)>,
    sent_branch: Option<(Params, SweepParam, f64, f64, usize, Resolution)>,
    branch_id: u64,
    pub shape: Option<ShapeView>,
    pub ghost: Option<ShapeView>,
    /// The last snap, while the rod stays where it snapped to.
    pub snap: Option<String>,
    /// Set when the latest solve failed (the last good shape stays, greyed).
    pub failure: Option<String>,
    pub branch: Vec<BranchPoint>,
    /// The replayed published iteration along the branch's path (when shown).
    pub replay: Vec<crate::replay::ReplayPoint>,
    replay_id: u64,
    sent_replay: Option<(Params, SweepParam, f64, f64, usize)>,
    pub branch_param: SweepParam,
    /// The branch is complete (every point computed).
    pub branch_done: bool,
    /// The worker has finished with the branch (complete, failed or cancelled).
    pub branch_finished: bool,
    pub solve_micros: f64,
    pub playing: bool,
    play_dir: f64,
    pub presets: Vec<Preset>,
    pub note: Option<String>,
    pub tab: Tab,
    frame_times: VecDeque<Instant>,
    last_frame: Option<Instant>,
    autopilot: Option<Autopilot>,
    frames_with_shape: usize,
    screenshot_requested: bool,
    screenshot_done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl Explorer {
    /// A new explorer; `waker` is called by the solver thread after every answer.
    pub fn new(settings: Settings, waker: impl Fn() + Send + Sync + Clone + 'static) -> Self {
        let mut settings = settings;
        settings.enforce_regime();
        Self {
            settings,
            mode: Mode::SelfWeight,
            morph: super::morph_panel::MorphPanel::new(waker.clone()),
            worker: Worker::spawn(waker),
            next_id: 1,
            sent_solve: None,
            sent_branch: None,
            branch_id: 0,
            shape: None,
            ghost: None,
            snap: None,
            failure: None,
            branch: Vec::new(),
            replay: Vec::new(),
            replay_id: 0,
            sent_replay: None,
            branch_param: SweepParam::G,
            branch_done: false,
            branch_finished: false,
            solve_micros: 0.0,
            playing: false,
            play_dir: 1.0,
            presets: builtin_presets(),
            note: None,
            tab: Tab::Branch,
            frame_times: VecDeque::new(),
            last_frame: None,
            autopilot: None,
            frames_with_shape: 0,
            screenshot_requested: false,
            screenshot_done: Default::default(),
        }
    }

    pub fn with_autopilot(mut self, a: Option<Autopilot>) -> Self {
        self.autopilot = a;
        self
    }

    /// Loads a preset by name; returns false if there is none.
    pub fn load_preset(&mut self, name: &str) -> bool {
        let Some(p) = self.presets.iter().find(|p| p.name == name).cloned() else {
            return false;
        };
        self.settings = p.settings;
        self.settings.enforce_regime();
        self.note = Some(format!("preset: {}", p.name));
        true
    }

    /// Sends the requests the current settings need (only when they changed).
    pub fn sync(&mut self) {
        let p = self.settings.params();
        let res = self.settings.resolution();
        if self.sent_solve != Some((p, res)) {
            self.sent_solve = Some((p, res));
            let id = self.bump();
            self.worker.send(Request::Solve {
                id,
                params: p,
                resolution: res,
            });
        }
        let x = self.settings.x_param();
        let r = self.settings.range(x);
        let steps = self.settings.branch_steps.clamp(2, 2000);
        // the branch does not depend on the x-axis value itself
        let key_params = x.set(&p, r.min);
        let key = (key_params, x, r.min, r.max, steps, res);
        if self.sent_branch != Some(key) && r.max > r.min {
            self.sent_branch = Some(key);
            let id = self.bump();
            self.branch_id = id;
            self.branch.clear();
            self.branch_done = false;
            self.branch_finished = false;
            self.branch_param = x;
            self.worker.send(Request::Branch {
                id,
                base: key_params,
                param: x,
                from: r.min,
                to: r.max,
                steps,
                resolution: res,
            });
        }
        let replay_key = (key_params, x, r.min, r.max, steps);
        if self.settings.show_replay && r.max > r.min && self.sent_replay != Some(replay_key) {
            self.sent_replay = Some(replay_key);
            self.replay.clear();
            self.replay_id = self.bump();
            let values = (0..steps)
                .map(|i| r.min + (r.max - r.min) * i as f64 / (steps - 1) as f64)
                .collect();
            self.worker.send(Request::Replay {
                id: self.replay_id,
                base: key_params,
                param: x,
                values,
            });
        }
        if !self.settings.show_replay {
            self.sent_replay = None;
            self.replay.clear();
        }
    }

    fn bump(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id
    }

    /// Applies every reply waiting from the worker (never blocks).
    pub fn poll(&mut self) {
        while let Some(r) = self.worker.try_recv() {
            self.apply(r);
        }
    }

    /// Waits until the worker has answered everything sent so far (tests, screenshots).
    pub fn settle(&mut self, timeout: std::time::Duration) -> bool {
        let end = Instant::now() + timeout;
        loop {
            self.poll();
            let solve_done = self.sent_solve.is_some_and(|(p, _)| {
                self.shape.as_ref().is_some_and(|s| s.params == p) || self.failure.is_some()
            });
            if solve_done && self.branch_finished {
                return true;
            }
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            if let Some(r) = self
                .worker
                .recv_timeout(left.min(std::time::Duration::from_millis(50)))
            {
                self.apply(r);
            }
        }
    }

    fn apply(&mut self, r: Reply) {
        match r {
            Reply::Solved {
                shape,
                micros,
                snap,
                ..
            } => {
                // The worker says when the rod snapped (its branch ended on the way): the old
                // shape stays as a ghost, with the note, until the parameters move on.
                let moved = self
                    .shape
                    .as_ref()
                    .is_none_or(|old| old.params != shape.params);
                if let Some(snap) = snap {
                    self.ghost = self.shape.take();
                    self.snap = Some(format!(
                        "snapped at {} = {:.4}: {}",
                        snap.param, snap.at, snap.note
                    ));
                } else if moved {
                    self.ghost = None;
                    self.snap = None;
                }
                self.failure = None;
                self.solve_micros = micros;
                self.shape = Some(*shape);
            }
            Reply::Failed {
                message, params, ..
            } => {
                if self.sent_solve.is_some_and(|(p, _)| p == params) {
                    self.failure = Some(message);
                } else {
                    self.note = Some(format!("branch: {message}"));
                }
            }
            Reply::BranchStarted { id, param } if id == self.branch_id => {
                self.branch.clear();
                self.branch_param = param;
                self.branch_done = false;
                self.branch_finished = false;
            }
            Reply::BranchPoint { id, point } if id == self.branch_id => self.branch.push(point),
            Reply::BranchDone { id, partial } if id == self.branch_id => {
                self.branch_done = !partial;
                self.branch_finished = true;
            }
            Reply::Replayed { id, points } if id == self.replay_id => self.replay = points,
            _ => {}
        }
    }

    /// The whole window's content; called by eframe each frame (and by tests directly).
    pub fn draw(&mut self, ui: &mut Ui) {
        self.poll();
        let now = Instant::now();
        let dt = self
            .last_frame
            .map_or(0.0, |t| (now - t).as_secs_f64())
            .min(0.1);
        self.last_frame = Some(now);
        self.frame_times.push_back(now);
        while self.frame_times.len() > 60 {
            self.frame_times.pop_front();
        }
        let zoom = if self.settings.classroom { 1.3 } else { 1.0 };
        if ui.ctx().zoom_factor() != zoom {
            ui.ctx().set_zoom_factor(zoom);
        }
        ui.ctx().set_visuals(if self.settings.dark {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        });
        self.shortcuts(ui);
        if self.playing {
            self.advance_play(dt);
            ui.ctx().request_repaint();
        }
        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        if self.mode == Mode::Morphing {
            self.morph.poll();
            egui::Panel::bottom("status").show(ui, |ui| {
                ui.horizontal(|ui| self.morph.status(ui));
            });
            egui::Panel::left("controls")
                .resizable(false)
                .default_size(300.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical()
                        .show(ui, |ui| self.morph.controls(ui, &mut self.settings.morph));
                });
            egui::CentralPanel::default_margins()
                .show(ui, |ui| self.morph.central(ui, &mut self.settings.morph));
            self.morph.sync(&self.settings.morph);
            self.run_autopilot(ui);
            return;
        }
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("controls")
            .resizable(false)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::CentralPanel::default_margins().show(ui, |ui| self.central(ui));
        self.sync();
        self.run_autopilot(ui);
    }

    fn shortcuts(&mut self, ui: &mut Ui) {
        let typing = ui.ctx().egui_wants_keyboard_input();
        let (space, reset, full) = ui.input(|i| {
            (
                i.key_pressed(Key::Space),
                i.key_pressed(Key::R),
                i.key_pressed(Key::F),
            )
        });
        if typing {
            return;
        }
        if space {
            self.playing = !self.playing;
        }
        if reset {
            self.settings = Settings::default();
            self.playing = false;
            self.note = Some("reset".into());
        }
        if full {
            let on = ui.ctx().input(|i| i.viewport().fullscreen.unwrap_or(false));
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::Fullscreen(!on));
        }
    }

    fn advance_play(&mut self, dt: f64) {
        let x = self.settings.x_param();
        let r = self.settings.range(x);
        let span = r.max - r.min;
        let mut v = self.settings.get(x) + self.play_dir * self.settings.play_speed * span * dt;
        if v >= r.max {
            v = r.max;
            self.play_dir = -1.0;
        } else if v <= r.min {
            v = r.min;
            self.play_dir = 1.0;
        }
        self.settings.set(x, v);
    }

    fn menu_bar(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.strong("elastica explorer");
            ui.separator();
            ui.selectable_value(&mut self.mode, Mode::SelfWeight, "Self-weight")
                .on_hover_text("the sagging rod with proportional feedback (paper Figs. 2–3)");
            ui.selectable_value(&mut self.mode, Mode::Morphing, "Morphing")
                .on_hover_text("morphing into a target shape (paper Fig. 4)");
            ui.separator();
            let mut chosen = None;
            egui::ComboBox::from_id_salt("presets")
                .selected_text("Presets")
                .show_ui(ui, |ui| {
                    for p in &self.presets {
                        if ui
                            .selectable_label(false, &p.name)
                            .on_hover_text(&p.description)
                            .clicked()
                        {
                            chosen = Some(p.name.clone());
                        }
                    }
                });
            if let Some(name) = chosen {
                self.load_preset(&name);
            }
            if ui.button("Save PNG").clicked() {
                self.save_png();
            }
            if ui.button("Export CSV/JSON").clicked() {
                self.note = Some(match self.export() {
                    Ok(files) => format!("wrote {files}"),
                    Err(e) => format!("export failed: {e:#}"),
                });
            }
            if ui.button("Save scenario").clicked() {
                self.note = Some(match self.save_scenario() {
                    Ok(f) => format!("wrote {f} (replay: elastica render {f} --out frames)"),
                    Err(e) => format!("save failed: {e:#}"),
                });
            }
            ui.separator();
            let theme = if self.settings.dark {
                "Light theme"
            } else {
                "Dark theme"
            };
            if ui.button(theme).clicked() {
                self.settings.dark = !self.settings.dark;
            }
            if ui
                .selectable_label(self.settings.classroom, "Classroom")
                .on_hover_text(
                    "fullscreen, larger text, lessons as buttons, only the sliders in use",
                )
                .clicked()
            {
                self.settings.classroom = !self.settings.classroom;
                ui.ctx()
                    .send_viewport_cmd(egui::ViewportCommand::Fullscreen(self.settings.classroom));
            }
        });
    }

    fn status_bar(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            match (&self.failure, &self.shape) {
                (Some(msg), _) => {
                    ui.colored_label(egui::Color32::from_rgb(200, 40, 40), format!("NOT CONVERGED: {msg}"));
                }
                (None, Some(s)) => {
                    let red = egui::Color32::from_rgb(200, 40, 40);
                    let stab = match s.stable {
                        Some(true) => "stable",
                        Some(false) => "UNSTABLE",
                        None => "stability not computed",
                    };
                    let text = format!(
                        "converged · residual {:.1e} · {} Newton iterations · N = {} · {:.2} ms · {stab} · kernels: {}",
                        s.residual,
                        s.iterations,
                        s.n,
                        self.solve_micros / 1e3,
                        s.params.convention
                    );
                    if s.stable == Some(false) {
                        ui.colored_label(red, text);
                    } else {
                        ui.label(text);
                    }
                    if !s.resolved {
                        ui.separator();
                        ui.colored_label(red, format!("UNDER-RESOLVED at N = {} (use auto)", s.n));
                    }
                    if let Some(c) = s.crossing {
                        ui.separator();
                        ui.colored_label(
                            red,
                            format!(
                                "passes through itself at s = {:.2} / {:.2} — no contact in this model",
                                c.s1, c.s2
                            ),
                        );
                    }
                    if let Some(snap) = &self.snap {
                        ui.separator();
                        ui.colored_label(egui::Color32::from_rgb(220, 130, 0), snap);
                    }
                }
                (None, None) => {
                    ui.label("solving…");
                }
            }
            if self.settings.show_replay {
                let v = self.settings.get(self.branch_param);
                let near = self
                    .replay
                    .iter()
                    .min_by(|a, b| (a.value - v).abs().total_cmp(&(b.value - v).abs()));
                ui.separator();
                match near {
                    Some(r) if r.converged => {
                        ui.label(format!("published iteration at {:.3}: converged (= equilibrium)", r.value));
                    }
                    Some(r) => {
                        ui.colored_label(
                            egui::Color32::from_rgb(200, 40, 40),
                            format!(
                                "published iteration at {:.3}: residual {:.1e}, NOT an equilibrium (κ0 {:.3} vs {:.3})",
                                r.value, r.residual, r.kappa0, r.newton_kappa0
                            ),
                        );
                    }
                    None => {
                        ui.label("published iteration: computing…");
                    }
                }
            }
            ui.separator();
            ui.label(format!("{:.0} fps", self.fps()));
            if let Some(n) = &self.note {
                ui.separator();
                ui.label(n);
            }
        });
    }

    fn fps(&self) -> f64 {
        match (self.frame_times.front(), self.frame_times.back()) {
            (Some(a), Some(b)) if self.frame_times.len() > 1 => {
                (self.frame_times.len() - 1) as f64 / (*b - *a).as_secs_f64().max(1e-9)
            }
            _ => 0.0,
        }
    }

    /// The classroom side panel: presets as large buttons, then only the sliders the
    /// current lesson uses (its x-axis, G and the gain), in large type.
    fn classroom_controls(&mut self, ui: &mut Ui) {
        ui.heading("Lessons");
        let mut chosen = None;
        for p in &self.presets {
            let button = egui::Button::new(RichText::new(&p.name).size(17.0))
                .min_size(egui::vec2(ui.available_width(), 38.0));
            if ui.add(button).on_hover_text(&p.description).clicked() {
                chosen = Some(p.name.clone());
            }
        }
        if let Some(name) = chosen {
            self.load_preset(&name);
            self.settings.classroom = true;
        }
        ui.separator();
        let s = &mut self.settings;
        let x = s.x_param();
        let allowed = s.allowed_axes();
        let mut used = vec![x];
        for p in [SweepParam::G, SweepParam::A] {
            if !used.contains(&p) && allowed.contains(&p) {
                used.push(p);
            }
        }
        for p in used {
            let r = s.ranges[Settings::range_index(p)];
            let mut v = s.get(p);
            ui.label(RichText::new(p.name()).size(20.0).strong());
            let name = ui.label("");
            ui.add(egui::Slider::new(&mut v, r.min..=r.max).text(""))
                .labelled_by(name.id);
            if matches!(p, SweepParam::Ws | SweepParam::Wa) {
                v = v.clamp(0.0, 1.0);
            }
            s.set(p, v);
        }
        ui.separator();
        if ui
            .button(RichText::new("leave classroom mode").size(15.0))
            .clicked()
        {
            s.classroom = false;
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::Fullscreen(false));
        }
    }

    fn controls(&mut self, ui: &mut Ui) {
        if self.settings.classroom {
            self.classroom_controls(ui);
            return;
        }
        let s = &mut self.settings;
        ui.heading("Model");
        let before = s.regime;
        egui::ComboBox::from_label("regime")
            .selected_text(s.regime.name())
            .show_ui(ui, |ui| {
                for r in Regime::ALL {
                    ui.selectable_value(&mut s.regime, r, r.name());
                }
            });
        if s.regime != before {
            s.enforce_regime();
        }
        let axes = s.allowed_axes();
        for p in axes.iter().copied() {
            let i = Settings::range_index(p);
            let (label, hint) = match p {
                SweepParam::G => ("G", "gravito-bending number ρgL³/B_p"),
                SweepParam::A => ("A", "feedback gain (negative: destabilising)"),
                SweepParam::Ws => ("Ws", "sensing kernel width σ/L"),
                SweepParam::Wa => ("Wa", "actuation kernel width γ/L"),
                SweepParam::Alpha => ("α", "tip curvature θ'(1) (global regime)"),
            };
            let mut v = s.get(p);
            let range = s.ranges[i];
            let failed = self.failure.is_some();
            ui.horizontal(|ui| {
                let text = if failed {
                    RichText::new(label).color(egui::Color32::from_rgb(200, 40, 40))
                } else {
                    RichText::new(label)
                };
                let name = ui.label(text).on_hover_text(hint);
                let slider = egui::Slider::new(&mut v, range.min..=range.max)
                    .clamping(egui::SliderClamping::Never);
                // labelled for assistive technology (and for the UI tests)
                ui.add(slider).labelled_by(name.id).on_hover_text(hint);
            });
            ui.horizontal(|ui| {
                ui.label("   range");
                ui.add(egui::DragValue::new(&mut s.ranges[i].min).speed(0.05));
                ui.add(egui::DragValue::new(&mut s.ranges[i].max).speed(0.05));
            });
            if matches!(p, SweepParam::Ws | SweepParam::Wa) {
                v = v.clamp(0.0, 1.0);
            }
            if v != s.get(p) {
                s.set(p, v);
            }
        }
        if self.failure.is_some() {
            ui.colored_label(
                egui::Color32::from_rgb(200, 40, 40),
                "no equilibrium at these values — last good shape shown",
            );
        }
        ui.separator();
        if s.regime != Regime::Global {
            ui.horizontal(|ui| {
                ui.label("tip");
                ui.radio_value(&mut s.bc, TipBc::Paper, "θ'(1) = 0")
                    .on_hover_text("the paper's condition");
                ui.radio_value(&mut s.bc, TipBc::Moment, "moment-free")
                    .on_hover_text("θ'(1) + m_a(1) = 0");
            });
            ui.horizontal(|ui| {
                ui.label("kernels");
                ui.radio_value(&mut s.convention, Convention::Stated, "stated")
                    .on_hover_text("the model as written: each Gaussian integrates to 1");
                ui.radio_value(&mut s.convention, Convention::Paper, "paper ×2√(2π)W")
                    .on_hover_text(
                        "the normalisation the published curves were computed with: every kernel 2√(2π)·W times stronger",
                    );
            });
        }
        ui.horizontal(|ui| {
            ui.checkbox(&mut s.auto_n, "auto N");
            ui.add_enabled(
                !s.auto_n,
                egui::DragValue::new(&mut s.n)
                    .range(8..=2048)
                    .prefix("N = "),
            );
        });
        ui.separator();
        ui.heading("Plots");
        let x = s.x_param();
        egui::ComboBox::from_label("x-axis")
            .selected_text(x.name())
            .show_ui(ui, |ui| {
                for p in axes {
                    if ui.selectable_label(p == x, p.name()).clicked() {
                        s.x_axis = p.name().to_string();
                    }
                }
            });
        ui.add(egui::Slider::new(&mut s.branch_steps, 11..=601).text("branch points"));
        ui.checkbox(&mut s.show_replay, "show the published iteration")
            .on_hover_text(
                "the fixed-point iteration the published curves appear to come from (Jacobian D² and the boundary rows, 1000 iterations, N = 32, paper kernel convention whatever the switch above says): red crosses where it does not converge — those states are not equilibria",
            );
        ui.horizontal(|ui| {
            ui.label("colour");
            ui.radio_value(&mut s.color_by, ColorBy::Curvature, "curvature");
            ui.radio_value(&mut s.color_by, ColorBy::Moment, "moment");
        });
        ui.horizontal(|ui| {
            ui.checkbox(&mut s.rod_fit, "zoom to the rod");
            ui.checkbox(&mut s.rod_axes, "axes in L");
        });
        ui.separator();
        ui.heading("Play");
        ui.horizontal(|ui| {
            let label = if self.playing { "Pause" } else { "Play" };
            if ui.button(label).on_hover_text("space").clicked() {
                self.playing = !self.playing;
            }
            ui.add(
                egui::Slider::new(&mut s.play_speed, 0.02..=1.0)
                    .text("speed")
                    .logarithmic(true),
            );
        });
        ui.label(
            RichText::new("space play · arrows nudge · R reset · F fullscreen · Ctrl ± zoom")
                .small()
                .weak(),
        );
    }

    fn central(&mut self, ui: &mut Ui) {
        let total = ui.available_size();
        let rod_h = (total.y * 0.55).max(120.0);
        let style = RodStyle {
            color_by: self.settings.color_by,
            greyed: self.failure.is_some(),
            fit: self.settings.rod_fit,
            axes: self.settings.rod_axes,
            ..RodStyle::default()
        };
        // the replayed published state at the current value, where it is not an equilibrium
        let v = self.settings.get(self.branch_param);
        let replayed = self
            .settings
            .show_replay
            .then(|| {
                self.replay
                    .iter()
                    .min_by(|a, b| (a.value - v).abs().total_cmp(&(b.value - v).abs()))
            })
            .flatten()
            .filter(|r| !r.converged && r.residual.is_finite());
        let label = replayed.map(|r| {
            format!(
                "published iteration: not an equilibrium (residual {:.1e})",
                r.residual
            )
        });
        let rod_top = ui.cursor().min;
        draw_rod_with(
            ui,
            Some(egui::vec2(total.x, rod_h)),
            self.shape.as_ref(),
            self.ghost.as_ref(),
            replayed
                .zip(label.as_deref())
                .map(|(r, l)| (r.shape.as_slice(), l)),
            &style,
        );
        if self.settings.classroom
            && let Some(sh) = &self.shape
        {
            // the current values in large type beside the rod
            let x = self.settings.x_param();
            let text = format!(
                "{} = {:.3}\nκ0 = {:.3}\ny(1) = {:.3}",
                x.name(),
                self.settings.get(x),
                sh.kappa0,
                sh.tip_y
            );
            // top right, clear of the clamp, the gravity arrow and the colour bar
            ui.painter().text(
                rod_top + egui::vec2(total.x - 80.0, 12.0),
                egui::Align2::RIGHT_TOP,
                text,
                egui::FontId::proportional(30.0),
                ui.visuals().text_color(),
            );
        }
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tab, Tab::Branch, "κ0, y(1) against the x-axis");
            ui.selectable_value(&mut self.tab, Tab::Profiles, "θ, κ, S, m_a against s");
            if !self.branch_done {
                ui.spinner();
                ui.label(format!("branch: {} points", self.branch.len()));
            }
        });
        let h = ui.available_height().max(80.0);
        match self.tab {
            Tab::Branch => {
                let x = self.branch_param;
                let current_value = self.settings.get(x);
                let w = (ui.available_width() / 2.0 - 8.0).max(100.0);
                let mut clicked = None;
                ui.horizontal(|ui| {
                    for (id, obs) in [
                        ("plot_kappa0", Observable::Kappa0),
                        ("plot_tip_y", Observable::TipY),
                    ] {
                        let current = self.shape.as_ref().map(|s| {
                            [
                                current_value,
                                if obs == Observable::Kappa0 {
                                    s.kappa0
                                } else {
                                    s.tip_y
                                },
                            ]
                        });
                        let stuck: Vec<[f64; 2]> = self
                            .replay
                            .iter()
                            .filter(|p| !p.converged && p.residual.is_finite())
                            .map(|p| {
                                [
                                    p.value,
                                    if obs == Observable::Kappa0 {
                                        p.kappa0
                                    } else {
                                        p.tip_y
                                    },
                                ]
                            })
                            .collect();
                        let plot = BranchPlot {
                            id,
                            points: &self.branch,
                            observable: obs,
                            x_label: x.name(),
                            current,
                            reference: None,
                            not_equilibria: self
                                .settings
                                .show_replay
                                .then_some(("published iteration: NOT equilibria", stuck)),
                            x_range: None,
                            y_range: None,
                            size: Some(egui::vec2(w, h)),
                            interactive: true,
                            palette: Palette::default(),
                        };
                        if let Some(v) = branch_plot(ui, &plot) {
                            clicked = Some(v);
                        }
                    }
                });
                if let Some(v) = clicked {
                    let r = self.settings.range(x);
                    self.settings.set(x, v.clamp(r.min, r.max));
                }
            }
            Tab::Profiles => {
                if let Some(s) = &self.shape {
                    profiles_plot(ui, s, Some(egui::vec2(ui.available_width(), h)));
                }
            }
        }
    }

    fn export(&self) -> anyhow::Result<String> {
        let shape = self
            .shape
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no solution yet"))?;
        write_atomic(
            std::path::Path::new("elastica-shape.csv"),
            shape.to_csv().as_bytes(),
        )?;
        let b = crate::continuation::points_csv(self.branch_param, &self.branch);
        write_atomic(std::path::Path::new("elastica-branch.csv"), b.as_bytes())?;
        let json = serde_json::json!({ "settings": self.settings, "solution": shape, "branch": self.branch });
        write_atomic(
            std::path::Path::new("elastica-state.json"),
            serde_json::to_string_pretty(&json)?.as_bytes(),
        )?;
        Ok("elastica-shape.csv, elastica-branch.csv, elastica-state.json".into())
    }

    /// A scenario that replays the current branch plot with `elastica render`.
    pub fn scenario_toml(&self) -> String {
        let s = &self.settings;
        let x = s.x_param();
        let r = s.range(x);
        let p = s.params();
        let res = if s.auto_n {
            "\"auto\"".to_string()
        } else {
            s.n.to_string()
        };
        format!(
            "title = \"{} regime: {} from {} to {}\"\nregime = \"{}\"\nbc = \"{}\"\nconvention = \"{}\"\nresolution = {res}\n\n[params]\nG = {:?}\nA = {:?}\nWs = {:?}\nWa = {:?}\nalpha = {:?}\n\n[sweep]\nparam = \"{}\"\nfrom = {:?}\nto = {:?}\nframes = 100\n\n[frame]\ncolor_by = \"{}\"\n",
            s.regime,
            x,
            r.min,
            r.max,
            s.regime,
            s.bc,
            s.convention,
            p.g,
            p.a,
            p.ws,
            p.wa,
            p.alpha,
            x,
            r.min,
            r.max,
            match s.color_by {
                ColorBy::Curvature => "curvature",
                ColorBy::Moment => "moment",
            }
        )
    }

    fn save_scenario(&self) -> anyhow::Result<String> {
        let name = "elastica-scenario.toml";
        write_atomic(std::path::Path::new(name), self.scenario_toml().as_bytes())?;
        Ok(name.into())
    }

    /// Renders the current state in the video layout (same code as `elastica render`) on a
    /// background thread and writes elastica-view.png.
    fn save_png(&mut self) {
        let (Some(shape), branch) = (self.shape.clone(), self.branch.clone()) else {
            self.note = Some("no solution to save yet".into());
            return;
        };
        let x = self.branch_param;
        let r = self.settings.range(x);
        let style = RodStyle {
            color_by: self.settings.color_by,
            ..RodStyle::default()
        };
        let value = x.get(&shape.params);
        std::thread::spawn(move || {
            let current = shape.as_point(value);
            let title = format!("{} regime", shape.params.regime());
            let frame = VideoFrame {
                title: &title,
                param: x.name(),
                points: &branch,
                current: Some(&current),
                shape: Some(&shape),
                ghost: None,
                tip_reference: None,
                x_range: (r.min, r.max),
                y_ranges: None,
                rod: style,
            };
            let result = crate::render::Offscreen::new(1600, 900)
                .map_err(anyhow::Error::from)
                .and_then(|mut t| Ok(t.render(|ui| video_frame(ui, &frame))?))
                .and_then(|img| crate::render::encode_png(&img))
                .and_then(|bytes| write_atomic(std::path::Path::new("elastica-view.png"), &bytes));
            match result {
                Ok(()) => eprintln!("wrote elastica-view.png"),
                Err(e) => eprintln!("Save PNG failed: {e:#}"),
            }
        });
        self.note = Some("rendering elastica-view.png…".into());
    }

    fn run_autopilot(&mut self, ui: &mut Ui) {
        let Some(a) = self.autopilot.clone() else {
            return;
        };
        ui.ctx().request_repaint();
        let ready = match self.mode {
            Mode::SelfWeight => self.shape.is_some() && self.branch_finished,
            Mode::Morphing => self.morph.view.is_some() && self.morph.landscape_done,
        };
        if ready {
            self.frames_with_shape += 1;
        }
        if self
            .screenshot_done
            .load(std::sync::atomic::Ordering::Relaxed)
        {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if self.frames_with_shape < a.frames {
            return;
        }
        match a.screenshot {
            Some(path) if !self.screenshot_requested => {
                self.screenshot_requested = true;
                let done = self.screenshot_done.clone();
                let ctx = ui.ctx().clone();
                let callback = egui::ScreenshotCallback::new(move |img| {
                    let [w, h] = img.size;
                    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    let written = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
                        .ok_or_else(|| anyhow::anyhow!("bad screenshot size"))
                        .and_then(|buf| crate::render::encode_png(&buf))
                        .and_then(|b| write_atomic(&path, &b));
                    match written {
                        Ok(()) => eprintln!("screenshot written to {}", path.display()),
                        Err(e) => eprintln!("screenshot failed: {e:#}"),
                    }
                    done.store(true, std::sync::atomic::Ordering::Relaxed);
                    ctx.request_repaint();
                });
                ui.ctx()
                    .send_viewport_cmd(egui::ViewportCommand::Screenshot(callback));
            }
            Some(_) => {}
            None => ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close),
        }
    }
}

struct App(Explorer);

impl eframe::App for App {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.0.draw(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.0.settings);
    }
}

/// Opens the window (blocks until it closes).
pub fn run_window(
    autopilot: Option<Autopilot>,
    fresh: bool,
    mode: Mode,
    initial: Option<Settings>,
    classroom: bool,
) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 880.0])
            .with_min_inner_size([800.0, 520.0])
            .with_title("elastica explorer")
            .with_fullscreen(classroom && autopilot.is_none()),
        persist_window: autopilot.is_none(),
        ..Default::default()
    };
    eframe::run_native(
        "elastica",
        options,
        Box::new(move |cc| {
            let settings = if let Some(s) = initial {
                s
            } else if fresh || autopilot.is_some() {
                Settings::default()
            } else {
                cc.storage.and_then(|s| eframe::get_value(s, eframe::APP_KEY)).unwrap_or_default()
            };
            let ctx = cc.egui_ctx.clone();
            let mut explorer = Explorer::new(settings, move || ctx.request_repaint()).with_autopilot(autopilot);
            explorer.mode = mode;
            explorer.settings.classroom |= classroom;
            Ok(Box::new(App(explorer)))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}. Without a display, use the subcommands (elastica --help) or run under xvfb-run."))
}
