//! Play mode, keyboard shortcuts and the scripted autopilot used by tests and screenshots.

use super::*;

impl Explorer {
    pub(super) fn shortcuts(&mut self, ui: &mut Ui) {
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

    pub(super) fn advance_play(&mut self, dt: f64) {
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

    pub(super) fn run_autopilot(&mut self, ui: &mut Ui) {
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
        if a.outcome.lock().is_ok_and(|o| o.is_some()) {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if self.frames_with_shape < a.frames {
            return;
        }
        match a.screenshot {
            Some(path) if !self.screenshot_requested => {
                self.screenshot_requested = true;
                if self.mode == Mode::SelfWeight {
                    crate::output::emit_err(format_args!("status bar: {}", self.params_text()));
                }
                let done = a.outcome.clone();
                let ctx = ui.ctx().clone();
                let callback = egui::ScreenshotCallback::new(move |img| {
                    let [w, h] = img.size;
                    let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    let written = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
                        .ok_or_else(|| anyhow::anyhow!("bad screenshot size"))
                        .and_then(|buf| crate::render::encode_png(&buf))
                        .and_then(|b| write_atomic(&path, &b));
                    if written.is_ok() {
                        crate::output::emit_err(format_args!(
                            "screenshot written to {}",
                            path.display()
                        ));
                    }
                    if let Ok(mut o) = done.lock() {
                        *o = Some(written.map_err(|e| format!("{e:#}")));
                    }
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
