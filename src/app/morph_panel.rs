//! The window's morphing mode: sliders for G, K, W (and W_a on request), the target
//! field, the achieved and target shapes, and the landscape E(K, W) filled in line by
//! line by the worker; a click or drag on the heat map moves (K, W). Never solves.

use super::morph_worker::{MorphReply, MorphRequest, MorphWorker};
use crate::morph::{Axis, LandscapeSpec, MorphParams, MorphTip, Target};
use crate::view::{HeatMap, LandscapeView, MorphView, Palette, heat_map, morph_shapes};
use egui::{RichText, Ui};
use serde::{Deserialize, Serialize};

/// What the morphing sliders hold (persisted with the window's settings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MorphSettings {
    #[serde(rename = "G")]
    pub g: f64,
    #[serde(rename = "K")]
    pub k: f64,
    #[serde(rename = "W")]
    pub w: f64,
    /// W_a = W unless unlinked.
    pub link_wa: bool,
    #[serde(rename = "Wa")]
    pub wa: f64,
    pub pinned: bool,
    pub target: String,
    /// Landscape grid points per axis.
    pub grid: usize,
}

impl Default for MorphSettings {
    fn default() -> Self {
        Self {
            g: 1.0,
            k: 1.5,
            w: 0.05,
            link_wa: true,
            wa: 0.05,
            pinned: false,
            target: crate::morph::DEFAULT_TARGET.to_string(),
            grid: 40,
        }
    }
}

/// Slider (and landscape) ranges.
pub const K_RANGE: (f64, f64) = (0.5, 2.5);
pub const W_RANGE: (f64, f64) = (0.0, 0.5);
pub const G_RANGE: (f64, f64) = (0.0, 10.0);

impl MorphSettings {
    pub fn tip(&self) -> MorphTip {
        if self.pinned {
            MorphTip::Pinned
        } else {
            MorphTip::Free
        }
    }

    pub fn params(&self) -> MorphParams {
        MorphParams {
            g: self.g,
            k: self.k,
            w: self.w,
            wa: (!self.link_wa).then_some(self.wa),
            tip: self.tip(),
        }
    }

    pub fn landscape_spec(&self) -> LandscapeSpec {
        let n = self.grid.clamp(4, 200);
        LandscapeSpec {
            g: self.g,
            k: Axis::new(K_RANGE.0, K_RANGE.1, n),
            w: Axis::new(W_RANGE.0, W_RANGE.1, n),
            wa: (!self.link_wa).then_some(self.wa),
            tip: self.tip(),
        }
    }
}

/// State of the morphing mode.
pub struct MorphPanel {
    worker: MorphWorker,
    next_id: u64,
    solve_id: u64,
    landscape_id: u64,
    sent_solve: Option<(MorphParams, String)>,
    sent_landscape: Option<(LandscapeSpec, String)>,
    pub view: Option<MorphView>,
    pub failure: Option<String>,
    /// Bad slider values or a failed landscape (not a failed solve).
    pub notice: Option<String>,
    pub target_error: Option<String>,
    pub landscape: LandscapeView,
    pub landscape_done: bool,
    pub solve_micros: f64,
}

impl MorphPanel {
    pub fn new(waker: impl Fn() + Send + Sync + 'static) -> Self {
        let spec = MorphSettings::default().landscape_spec();
        Self {
            worker: MorphWorker::spawn(waker),
            next_id: 1,
            solve_id: 0,
            landscape_id: 0,
            sent_solve: None,
            sent_landscape: None,
            view: None,
            failure: None,
            notice: None,
            target_error: None,
            landscape: LandscapeView::empty(spec.k.values(), spec.w.values()),
            landscape_done: false,
            solve_micros: 0.0,
        }
    }

    /// Sends what the settings need (only when they changed); a bad target is reported
    /// and nothing is sent for it.
    pub fn sync(&mut self, s: &MorphSettings) {
        let target = match Target::expression(&s.target) {
            Ok(t) => {
                self.target_error = None;
                t
            }
            Err(e) => {
                self.target_error = Some(e.to_string());
                return;
            }
        };
        let params = s.params();
        if let Err(e) = params.validate() {
            self.notice = Some(e.to_string());
            return;
        }
        if self
            .notice
            .as_deref()
            .is_some_and(|n| !n.starts_with("landscape"))
        {
            self.notice = None;
        }
        if self.sent_solve.as_ref() != Some(&(params, s.target.clone())) {
            self.solve_id = self.next_id;
            self.next_id += 1;
            self.worker.send(MorphRequest::Solve {
                id: self.solve_id,
                params,
                target: target.clone(),
            });
            self.sent_solve = Some((params, s.target.clone()));
        }
        let spec = s.landscape_spec();
        if self.sent_landscape.as_ref() != Some(&(spec, s.target.clone())) {
            self.landscape_id = self.next_id;
            self.next_id += 1;
            self.landscape = LandscapeView::empty(spec.k.values(), spec.w.values());
            self.landscape_done = false;
            self.worker.send(MorphRequest::Landscape {
                id: self.landscape_id,
                spec,
                target,
            });
            self.sent_landscape = Some((spec, s.target.clone()));
        }
    }

    /// Takes every waiting answer (never blocks).
    pub fn poll(&mut self) {
        while let Some(r) = self.worker.try_recv() {
            self.absorb(r);
        }
    }

    fn absorb(&mut self, r: MorphReply) {
        match r {
            MorphReply::Solved { id, view, micros } if id == self.solve_id => {
                self.failure = (!view.converged).then(|| view.caption());
                self.view = Some(*view);
                self.solve_micros = micros;
            }
            MorphReply::Failed { id, message } if id == self.solve_id => {
                self.failure = Some(message);
            }
            MorphReply::Line { id, iw, points } if id == self.landscape_id => {
                self.landscape.set_line(iw, &points);
            }
            MorphReply::LandscapeDone { id, landscape } if id == self.landscape_id => {
                self.landscape.set_wstar(&landscape);
                self.landscape_done = true;
            }
            MorphReply::LandscapeFailed { id, message } if id == self.landscape_id => {
                self.notice = Some(format!("landscape: {message}"));
                self.landscape_done = true;
            }
            _ => {}
        }
    }

    /// Waits until the live solve and the landscape are answered (tests, screenshots).
    pub fn settle(&mut self, timeout: std::time::Duration) -> bool {
        let end = std::time::Instant::now() + timeout;
        loop {
            let solved = self.view.as_ref().is_some_and(|v| {
                self.sent_solve
                    .as_ref()
                    .is_some_and(|(p, _)| p.k == v.k && p.w == v.w && p.g == v.g)
            }) || self.failure.is_some();
            if solved && self.landscape_done {
                return true;
            }
            let left = end.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return false;
            }
            match self
                .worker
                .recv_timeout(left.min(std::time::Duration::from_millis(50)))
            {
                Some(r) => self.absorb(r),
                None => continue,
            }
        }
    }

    /// The side panel's controls.
    pub fn controls(&mut self, ui: &mut Ui, s: &mut MorphSettings) {
        ui.heading("Shape morphing");
        ui.label(
            RichText::new(
                "The rod senses a target curvature through a kernel of width W, computes the \
                 moment that would hold the sensed shape against gravity, and applies it \
                 through a kernel of width W_a with gain K (arXiv:2509.17572, Fig. 4).",
            )
            .small(),
        );
        ui.add_space(6.0);
        ui.add(egui::Slider::new(&mut s.g, G_RANGE.0..=G_RANGE.1).text("G (gravity)"));
        ui.add(egui::Slider::new(&mut s.k, K_RANGE.0..=K_RANGE.1).text("K (gain)"));
        ui.add(egui::Slider::new(&mut s.w, W_RANGE.0..=W_RANGE.1).text("W (sensing width)"));
        ui.checkbox(&mut s.link_wa, "W_a = W");
        if !s.link_wa {
            ui.add(
                egui::Slider::new(&mut s.wa, W_RANGE.0..=W_RANGE.1).text("W_a (actuation width)"),
            );
        }
        ui.checkbox(
            &mut s.pinned,
            "pin the tip angle (external moment; comparison only)",
        );
        ui.add_space(6.0);
        let target = ui.label("target curvature κ_t(s):");
        ui.add(egui::TextEdit::singleline(&mut s.target).desired_width(f32::INFINITY))
            .labelled_by(target.id);
        if let Some(e) = &self.target_error {
            ui.colored_label(egui::Color32::from_rgb(200, 40, 40), e);
        }
        if ui.button("paper's target").clicked() {
            s.target = crate::morph::DEFAULT_TARGET.to_string();
        }
        ui.add_space(6.0);
        ui.horizontal(|ui| {
            let grid = ui.label("landscape grid");
            ui.add(egui::DragValue::new(&mut s.grid).range(4..=200))
                .labelled_by(grid.id);
        });
        if let Some(fit) = &self.landscape.fit {
            ui.label(RichText::new(fit).small());
        }
    }

    /// The central area: shapes on the left, the landscape on the right.
    pub fn central(&mut self, ui: &mut Ui, s: &mut MorphSettings) {
        let full = ui.available_size();
        let left = (full.x * 0.45).floor();
        ui.horizontal_top(|ui| {
            ui.vertical(|ui| {
                ui.set_width(left);
                morph_shapes(
                    ui,
                    "morph_shapes",
                    self.view.as_ref(),
                    egui::vec2(left, full.y),
                    Palette::default(),
                );
            });
            ui.vertical(|ui| {
                let progress = self.landscape.progress();
                let head = if self.landscape_done {
                    "E(K, W): click or drag to move (K, W)".to_string()
                } else {
                    format!("E(K, W): computing… {:.0} %", 100.0 * progress)
                };
                ui.label(head);
                let size = ui.available_size();
                if let Some([k, w]) = heat_map(
                    ui,
                    &HeatMap {
                        id: "morph_landscape",
                        view: &self.landscape,
                        marker: Some([s.k, s.w]),
                        path: &[],
                        size: egui::vec2(size.x, size.y - 4.0),
                        interactive: true,
                        palette: Palette::default(),
                    },
                ) {
                    s.k = k;
                    s.w = w;
                }
            });
        });
    }

    /// The status bar's text.
    pub fn status(&self, ui: &mut Ui) {
        let red = egui::Color32::from_rgb(200, 40, 40);
        if let Some(n) = &self.notice {
            ui.colored_label(egui::Color32::from_rgb(220, 130, 0), n);
            ui.separator();
        }
        match (&self.failure, &self.view) {
            (Some(msg), _) => {
                ui.colored_label(red, format!("NOT CONVERGED: {msg}"));
            }
            (None, Some(v)) => {
                let text = format!(
                    "{} · N = {} · {:.2} ms",
                    v.caption(),
                    v.n,
                    self.solve_micros / 1e3
                );
                if v.resolved && !v.self_intersecting {
                    ui.label(text);
                } else {
                    ui.colored_label(red, text);
                }
            }
            (None, None) => {
                ui.label("solving…");
            }
        }
    }
}
