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

mod export;
mod panels;
mod play;
mod sync;

/// What a branch (or its replay) was computed for: the parameters with the x-axis value
/// at the start of its range, the axis, the range, the steps and the resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BranchKey {
    base: Params,
    param: SweepParam,
    from: f64,
    to: f64,
    steps: usize,
    resolution: Resolution,
}

/// What the live solve was last asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SolveKey {
    params: Params,
    resolution: Resolution,
}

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
    /// κ0, ỹ(1) and E against time (dynamics).
    Time,
}

/// Scripted behaviour for tests and screenshots: after `frames` frames with a solution
/// on screen, optionally save a screenshot, then close.
#[derive(Debug, Clone, Default)]
pub struct Autopilot {
    pub frames: usize,
    pub screenshot: Option<PathBuf>,
    /// Set when the screenshot was written (or failed); read after the window closes.
    pub outcome: std::sync::Arc<std::sync::Mutex<Option<Result<(), String>>>>,
}

impl Autopilot {
    pub fn new(frames: usize, screenshot: Option<PathBuf>) -> Self {
        Self {
            frames,
            screenshot,
            outcome: Default::default(),
        }
    }

    /// After the window closed: an error unless the screenshot asked for was written.
    pub fn result(&self) -> anyhow::Result<()> {
        let Some(path) = &self.screenshot else {
            return Ok(());
        };
        match self.outcome.lock().map(|o| o.clone()) {
            Ok(Some(Ok(()))) => Ok(()),
            Ok(Some(Err(e))) => anyhow::bail!("screenshot {} failed: {e}", path.display()),
            _ => anyhow::bail!(
                "the window closed before the screenshot {} was taken",
                path.display()
            ),
        }
    }
}

/// The application state.
pub struct Explorer {
    pub settings: Settings,
    worker: Worker,
    pub mode: Mode,
    pub morph: super::morph_panel::MorphPanel,
    next_id: u64,
    sent_solve: Option<SolveKey>,
    sent_branch: Option<BranchKey>,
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
    sent_replay: Option<BranchKey>,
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
    motion_worker: super::motion_worker::MotionWorker,
    motion_id: u64,
    /// The id of the last fresh start of the motion.
    motion_epoch: u64,
    sent_motion: Option<Params>,
    sent_scale: f64,
    /// The motion so far (dynamics on): samples in time and the moving shape.
    pub trajectory: Vec<crate::dynamics::Sample>,
    /// The parameters of each sample (a played slider changes them frame by frame).
    pub trajectory_params: Vec<Params>,
    pub moving_shape: Option<ShapeView>,
    /// Why the motion stopped, while it stays stopped.
    pub motion_note: Option<String>,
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
            motion_worker: super::motion_worker::MotionWorker::spawn(waker.clone()),
            motion_id: 0,
            motion_epoch: 0,
            sent_motion: None,
            sent_scale: f64::NAN,
            trajectory: Vec::new(),
            trajectory_params: Vec::new(),
            moving_shape: None,
            motion_note: None,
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

    fn fps(&self) -> f64 {
        match (self.frame_times.front(), self.frame_times.back()) {
            (Some(a), Some(b)) if self.frame_times.len() > 1 => {
                (self.frame_times.len() - 1) as f64 / (*b - *a).as_secs_f64().max(1e-9)
            }
            _ => 0.0,
        }
    }
}

/// The eframe application: the explorer, and whether its settings are saved on exit
/// (not for scripted runs, which must leave the user's saved settings alone).
struct App {
    explorer: Explorer,
    persist: bool,
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.explorer.draw(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.persist {
            eframe::set_value(storage, eframe::APP_KEY, &self.explorer.settings);
        }
    }

    fn persist_egui_memory(&self) -> bool {
        self.persist
    }
}

/// Opens the window (blocks until it closes). With an autopilot nothing is saved, and
/// an asked-for screenshot that was not written is an error.
pub fn run_window(
    autopilot: Option<Autopilot>,
    fresh: bool,
    mode: Mode,
    initial: Option<Settings>,
    classroom: bool,
) -> anyhow::Result<()> {
    let scripted = autopilot.is_some();
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 880.0])
            .with_min_inner_size([800.0, 520.0])
            .with_title("elastica explorer")
            .with_fullscreen(classroom && !scripted),
        persist_window: !scripted,
        ..Default::default()
    };
    let outcome = autopilot.clone();
    eframe::run_native(
        "elastica",
        options,
        Box::new(move |cc| {
            let mut notes = Vec::new();
            let settings = if let Some(s) = initial {
                s
            } else if fresh || scripted {
                Settings::default()
            } else {
                let saved: Option<Settings> = cc.storage.and_then(|s| eframe::get_value(s, eframe::APP_KEY));
                let (s, n) = saved.unwrap_or_default().sanitized();
                notes = n;
                s
            };
            for n in &notes {
                crate::output::emit_err(format_args!("saved settings: {n}"));
            }
            let ctx = cc.egui_ctx.clone();
            let mut explorer = Explorer::new(settings, move || ctx.request_repaint()).with_autopilot(autopilot);
            explorer.mode = mode;
            explorer.settings.classroom |= classroom;
            if !notes.is_empty() {
                explorer.note = Some(format!("saved settings repaired: {}", notes.join("; ")));
            }
            Ok(Box::new(App { explorer, persist: !scripted }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}. Without a display, use the subcommands (elastica --help) or run under xvfb-run."))?;
    outcome.map_or(Ok(()), |a| a.result())
}
