//! Writing what the window shows: CSV/JSON export, scenario files and the PNG view.

use super::*;

/// `dir/stem.ext`, or `dir/stem-1.ext`, `-2`, … when that exists: nothing is overwritten.
pub(crate) fn fresh_path(dir: &str, stem: &str, ext: &str) -> PathBuf {
    let dir = std::path::Path::new(if dir.trim().is_empty() {
        "."
    } else {
        dir.trim()
    });
    let first = dir.join(format!("{stem}.{ext}"));
    if !first.exists() {
        return first;
    }
    (1..)
        .map(|i| dir.join(format!("{stem}-{i}.{ext}")))
        .find(|p| !p.exists())
        .expect("some free name")
}

impl Explorer {
    /// The folder the window writes to, created if needed.
    fn export_dir(&self) -> anyhow::Result<&str> {
        let dir = self.settings.export_dir.trim();
        let dir = if dir.is_empty() { "." } else { dir };
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot use the folder {dir:?}: {e}"))?;
        Ok(dir)
    }

    pub(super) fn export(&self) -> anyhow::Result<String> {
        let shape = self
            .shape
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no solution yet"))?;
        let dir = self.export_dir()?;
        let head = format!("# kernel convention: {}\n", shape.params.convention);
        let (a, b, c) = (
            fresh_path(dir, "elastica-shape", "csv"),
            fresh_path(dir, "elastica-branch", "csv"),
            fresh_path(dir, "elastica-state", "json"),
        );
        write_atomic(&a, (head.clone() + &shape.to_csv()).as_bytes())?;
        let branch = crate::continuation::points_csv(self.branch_param, &self.branch);
        write_atomic(&b, (head + &branch).as_bytes())?;
        let json = serde_json::json!({ "settings": self.settings, "solution": shape, "branch": self.branch });
        write_atomic(&c, serde_json::to_string_pretty(&json)?.as_bytes())?;
        Ok(format!("{}, {}, {}", a.display(), b.display(), c.display()))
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
            "title = \"{} regime: {} from {} to {}\"\nregime = \"{}\"\nbc = \"{}\"\nconvention = \"{}\"\nresolution = {res}\n\n[params]\nG = {:?}\nA = {:?}\nWs = {:?}\nWa = {:?}\nalpha = {:?}\nh = {:?}\nwall = {}\n\n[sweep]\nparam = \"{}\"\nfrom = {:?}\nto = {:?}\nframes = 100\n\n[frame]\ncolor_by = \"{}\"\n",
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
            p.h,
            p.wall,
            x,
            r.min,
            r.max,
            match s.color_by {
                ColorBy::Curvature => "curvature",
                ColorBy::Moment => "moment",
            }
        )
    }

    pub(super) fn save_scenario(&self) -> anyhow::Result<String> {
        let path = fresh_path(self.export_dir()?, "elastica-scenario", "toml");
        write_atomic(&path, self.scenario_toml().as_bytes())?;
        Ok(path.display().to_string())
    }

    /// Renders the current state in the video layout (same code as `elastica render`) on a
    /// background thread and writes elastica-view.png.
    pub(super) fn save_png(&mut self) {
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
        let path = match self.export_dir() {
            Ok(dir) => fresh_path(dir, "elastica-view", "png"),
            Err(e) => {
                self.note = Some(format!("save failed: {e:#}"));
                return;
            }
        };
        let shown = path.display().to_string();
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
                .and_then(|bytes| write_atomic(&path, &bytes));
            match result {
                Ok(()) => crate::output::emit_err(format_args!("wrote {}", path.display())),
                Err(e) => crate::output::emit_err(format_args!("Save PNG failed: {e:#}")),
            }
        });
        self.note = Some(format!(
            "rendering {shown} (a new name: nothing is overwritten)…"
        ));
    }
}
