//! Heat-map helpers shared by the morphing landscape and the figures: the viridis
//! colour map, a colour bar with linear or decade ticks, and textures cached per content.

use egui::{
    Align2, Color32, ColorImage, FontId, Sense, TextureHandle, TextureOptions, Ui, Vec2, pos2,
};

/// Viridis through five of its anchor colours, t in [0, 1] (clamped).
pub fn viridis(t: f64) -> Color32 {
    const ANCHORS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = (t.clamp(0.0, 1.0) * 4.0) as f32;
    let i = (t.floor() as usize).min(3);
    let u = t - i as f32;
    let c = |j: usize| (ANCHORS[i][j] + (ANCHORS[i + 1][j] - ANCHORS[i][j]) * u).round() as u8;
    Color32::from_rgb(c(0), c(1), c(2))
}

/// A vertical colour bar for values in `range` (log10 values when `log`), labelled.
pub fn colour_bar(ui: &mut Ui, label: &str, range: Option<(f64, f64)>, log: bool, size: Vec2) {
    let (response, painter) = ui.allocate_painter(size, Sense::hover());
    let rect = response.rect;
    let bar = egui::Rect::from_min_max(
        pos2(rect.min.x + 6.0, rect.min.y + 24.0),
        pos2(rect.min.x + 20.0, rect.max.y - 40.0),
    );
    let text = ui.visuals().text_color();
    painter.text(
        pos2(rect.min.x + 4.0, rect.min.y + 4.0),
        Align2::LEFT_TOP,
        label,
        FontId::proportional(14.0),
        text,
    );
    let Some((lo, hi)) = range.filter(|(lo, hi)| hi > lo) else {
        painter.text(
            bar.center(),
            Align2::CENTER_CENTER,
            "…",
            FontId::proportional(14.0),
            text,
        );
        return;
    };
    let steps = 64;
    for i in 0..steps {
        let t0 = i as f32 / steps as f32;
        let t1 = (i + 1) as f32 / steps as f32;
        let cell = egui::Rect::from_min_max(
            pos2(bar.min.x, bar.max.y - t1 * bar.height()),
            pos2(bar.max.x, bar.max.y - t0 * bar.height()),
        );
        painter.rect_filled(cell, 0.0, viridis((t0 + t1) as f64 / 2.0));
    }
    let y_of = |v: f64| bar.max.y - ((v - lo) / (hi - lo)) as f32 * bar.height();
    let ticks: Vec<(f64, String)> = if log {
        (lo.ceil() as i32..=hi.floor() as i32)
            .map(|d| (d as f64, format!("1e{d}")))
            .collect()
    } else {
        let step = nice_step((hi - lo) / 5.0);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last)
            .map(|i| (i as f64 * step, format!("{:.3}", i as f64 * step)))
            .collect()
    };
    for (v, t) in ticks {
        let y = y_of(v);
        painter.line_segment([pos2(bar.max.x, y), pos2(bar.max.x + 4.0, y)], (1.0, text));
        painter.text(
            pos2(bar.max.x + 6.0, y),
            Align2::LEFT_CENTER,
            t,
            FontId::proportional(11.0),
            text,
        );
    }
}

/// 1, 2 or 5 times a power of ten, near `x`.
fn nice_step(x: f64) -> f64 {
    let p = 10f64.powf(x.abs().max(1e-300).log10().floor());
    let m = x / p;
    p * if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }
}

#[derive(Clone)]
struct Cached(u64, TextureHandle);

/// The texture for `key`, rebuilt by `make` only when `version` changes.
pub fn cached_texture(
    ctx: &egui::Context,
    key: &str,
    version: u64,
    make: impl FnOnce() -> ColorImage,
) -> TextureHandle {
    let id = egui::Id::unique(("heat_texture", key));
    match ctx.data(|d| d.get_temp::<Cached>(id)) {
        Some(Cached(v, t)) if v == version => t,
        _ => {
            let t = ctx.load_texture(key, make(), TextureOptions::NEAREST);
            ctx.data_mut(|d| d.insert_temp(id, Cached(version, t.clone())));
            t
        }
    }
}
