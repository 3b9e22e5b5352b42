//! The window's panels: menu bar, status bar, the side panel (normal and classroom) and
//! the central area with the rod and the plots.

use super::*;

impl Explorer {
    pub(super) fn menu_bar(&mut self, ui: &mut Ui) {
        ui.horizontal_wrapped(|ui| {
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
                })
                // a name for assistive technology (and the UI tests' accessibility check)
                .response
                .on_hover_text("presets: the paper's cases, loaded into the sliders");
            if let Some(name) = chosen {
                self.load_preset(&name);
            }
            let save_to = ui.label("save to")
                .on_hover_text("the folder Save PNG, Export and Save scenario write to; files get new names, nothing is overwritten");
            ui.add(egui::TextEdit::singleline(&mut self.settings.export_dir).desired_width(120.0))
                .labelled_by(save_to.id);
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

    /// The parameters of the state on screen (else of the sliders), for the status bar.
    pub(super) fn params_text(&self) -> String {
        let p = self
            .shape
            .as_ref()
            .map_or_else(|| self.settings.params(), |s| s.params);
        // six significant digits, written the short way (a played slider's values are long)
        let n = |x: f64| crate::output::num(format!("{x:.5e}").parse().unwrap_or(x));
        let mut text = format!(
            "G = {} · A = {} · Ws = {} · Wa = {}",
            n(p.g),
            n(p.a),
            n(p.ws),
            n(p.wa)
        );
        if p.global {
            text += &format!(" · α = {}", n(p.alpha));
        }
        text + &format!(" · {} tip", p.bc)
    }

    pub(super) fn status_bar(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            if self.mode == Mode::SelfWeight {
                ui.label(self.params_text());
                ui.separator();
            }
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
                    if let Some(c) = &s.contact {
                        ui.separator();
                        let text = format!(
                            "touching · force {:.4} · penetration {:.2} % of h",
                            c.force(),
                            100.0 * c.penetration / c.h
                        );
                        if c.penetrating() {
                            ui.colored_label(red, format!("PENETRATING · {text}"));
                        } else {
                            ui.label(text);
                        }
                    }
                    if !s.resolved {
                        ui.separator();
                        let why = match s.grid_change {
                            // a touching state: its finer grids disagree by that much
                            Some(d) => format!("Δ {d:.1e}"),
                            // a touching state not compared (the ladder's top, or a finer
                            // solve that failed): auto cannot help it
                            None if s.contact.is_some() => "not compared with finer grids".into(),
                            None => "use auto".into(),
                        };
                        let label = ui.colored_label(red, format!("UNDER-RESOLVED at N = {} ({why})", s.n));
                        if let Some(d) = s.grid_change {
                            label.on_hover_text(format!(
                                "κ0 and the tip change by {d:.1e} on the next {} finer grids (tolerance {:.0e})",
                                crate::solver::CONTACT_RUNGS,
                                crate::solver::CONTACT_N_TOL
                            ));
                        }
                    }
                    if let Some(c) = s.crossing {
                        ui.separator();
                        ui.colored_label(
                            red,
                            format!(
                                "passes through itself at s = {:.2} / {:.2} — {}",
                                c.s1,
                                c.s2,
                                if s.params.h > 0.0 {
                                    "through the contact penalty"
                                } else {
                                    "contact is off (h = 0)"
                                }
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

    /// The classroom side panel: presets as large buttons, then only the sliders the
    /// current lesson uses (its x-axis, G and the gain), in large type.
    pub(super) fn classroom_controls(&mut self, ui: &mut Ui) {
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
            // the large name above the slider is also its accessible name (an empty
            // label gave the slider and its value box none, which egui_kittest's
            // accessibility check caught in one CI run of the classroom test)
            let name = ui.label(RichText::new(p.name()).size(20.0).strong());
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

    pub(super) fn controls(&mut self, ui: &mut Ui) {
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
                let range = ui.label("   range");
                ui.add(egui::DragValue::new(&mut s.ranges[i].min).speed(0.05))
                    .labelled_by(range.id)
                    .on_hover_text("the slider's lower end");
                ui.add(egui::DragValue::new(&mut s.ranges[i].max).speed(0.05))
                    .labelled_by(range.id)
                    .on_hover_text("the slider's upper end");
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
            ui.label("thickness h");
            ui.add(
                egui::DragValue::new(&mut s.thickness)
                    .range(0.0..=crate::model::MAX_THICKNESS)
                    .speed(0.001)
                    .max_decimals(4),
            )
            .on_hover_text(
                "self-contact: points far apart along the rod stay h apart (0: off, the model as stated, where the centreline may pass through itself)",
            );
            ui.add_enabled(s.thickness > 0.0, egui::Checkbox::new(&mut s.wall, "wall"))
                .on_hover_text("the clamp's wall x = 0 is solid");
        });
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
                        s.x_axis = p;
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
        ui.separator();
        ui.heading("Dynamics");
        ui.checkbox(&mut s.dynamics, "move in time")
            .on_hover_text("a slider change sets the rod moving from its current shape under θ_t = R(θ) instead of jumping to the new equilibrium; time in units of τ = ηL²/B_p (η: rotational drag per unit length)");
        if s.dynamics {
            ui.add(
                egui::Slider::new(&mut s.time_scale, 0.05..=50.0)
                    .logarithmic(true)
                    .text("τ per second"),
            );
            let mut kick = false;
            ui.horizontal(|ui| {
                kick = ui
                    .button("kick")
                    .on_hover_text("perturb the shape along the slowest mode of its linearisation")
                    .clicked();
                if let Some(last) = self.trajectory.last() {
                    ui.label(format!("t = {:.2} τ", last.t));
                    if !last.resolved() {
                        ui.colored_label(
                            egui::Color32::from_rgb(200, 40, 40),
                            "UNDER-RESOLVED at this N",
                        );
                    }
                }
            });
            // Play with dynamics on is the ramp mode: the slider moves at a rate the rod
            // may not keep up with
            let x = s.x_param();
            let r = s.range(x);
            let rate = s.play_speed * (r.max - r.min) / s.time_scale;
            let short = |v: f64| crate::output::num(format!("{v:.2e}").parse().unwrap_or(v));
            // what the rod really got: the motion can fall behind the screen
            let recent = &self.trajectory[self.trajectory.len().saturating_sub(30)..];
            let got = match (recent.first(), recent.last()) {
                (Some(a), Some(b)) if self.playing && b.t > a.t => {
                    format!(
                        "; measured {}",
                        short((b.value - a.value).abs() / (b.t - a.t))
                    )
                }
                _ => String::new(),
            };
            ui.label(
                RichText::new(format!(
                    "Play ramps {} at ε = d{}/dt = {} per τ{got}; the branch plots show the moving rod over the branch",
                    x.name(),
                    x.name(),
                    short(rate)
                ))
                .small(),
            );
            if let Some(note) = &self.motion_note {
                ui.label(RichText::new(note).small());
            }
            if kick {
                self.kick();
            }
        }
    }

    pub(super) fn central(&mut self, ui: &mut Ui) {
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
        let shown = if self.settings.dynamics && self.moving_shape.is_some() {
            self.moving_shape.as_ref()
        } else {
            self.shape.as_ref()
        };
        draw_rod_with(
            ui,
            Some(egui::vec2(total.x, rod_h)),
            shown,
            if self.settings.dynamics {
                None
            } else {
                self.ghost.as_ref()
            },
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
            ui.selectable_value(&mut self.tab, Tab::Time, "κ0, y(1), E against t");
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
                        // with dynamics on, the moving rod's path (it lags behind the
                        // branch while a slider plays: the ramp mode)
                        // (only samples under this branch's other parameters, placed at
                        // their own value of the axis shown)
                        let base = x.set(&self.settings.params(), 0.0);
                        let moving: Vec<[f64; 2]> = if self.settings.dynamics {
                            self.trajectory
                                .iter()
                                .zip(&self.trajectory_params)
                                .filter(|(_, p)| x.set(p, 0.0) == base)
                                .map(|(s, p)| {
                                    [
                                        x.get(p),
                                        if obs == Observable::Kappa0 {
                                            s.kappa0
                                        } else {
                                            s.tip_y
                                        },
                                    ]
                                })
                                .collect()
                        } else {
                            Vec::new()
                        };
                        let plot = BranchPlot {
                            id,
                            points: &self.branch,
                            observable: obs,
                            x_label: x.name(),
                            current,
                            reference: (!moving.is_empty()).then_some(("the moving rod", moving)),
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
            Tab::Time => {
                if self.trajectory.is_empty() {
                    ui.label("Switch dynamics on (Play panel) and move a slider: the rod then moves in time, and κ0, y(1) and (where the flow has one) E are plotted here.");
                } else {
                    let plots = if self.trajectory.iter().any(|s| s.energy.is_some()) {
                        3.0
                    } else {
                        2.0
                    };
                    let w = ui.available_width() / plots - 8.0;
                    if plots < 3.0 {
                        ui.label(
                            RichText::new("no energy here: the flow is a gradient flow only with the moment-free tip and one kernel (or equal widths)")
                                .small()
                                .weak(),
                        );
                    }
                    let h = ui.available_height().max(60.0);
                    ui.horizontal(|ui| {
                        crate::view::time_plots(
                            ui,
                            "window_time",
                            &self.trajectory,
                            Some(self.trajectory.len() - 1),
                            w.max(100.0),
                            h,
                            Palette::default(),
                        );
                    });
                }
            }
        }
    }
}
