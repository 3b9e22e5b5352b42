//! A figure as plain data: panels of labelled series (with what each means), optional
//! heat maps and notes, written as long-format CSV and drawn by `view::figure`.

use serde::Serialize;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Style {
    Solid,
    Dashed,
    Dotted,
    Markers,
}

/// One curve (or set of markers).
#[derive(Debug, Clone, Serialize)]
pub struct Series {
    pub label: String,
    /// What the numbers are (a CSV header comment).
    pub meaning: String,
    pub points: Vec<[f64; 2]>,
    pub style: Style,
    pub colour: [u8; 3],
}

/// A scalar field on a grid, drawn as a heat map with a colour bar and contour lines.
#[derive(Debug, Clone, Serialize)]
pub struct Heat {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `z[iy * x.len() + ix]`; NaN where there is no value.
    pub z: Vec<f64>,
    /// Contour lines as polylines, with their level.
    pub contours: Vec<(f64, Vec<[f64; 2]>)>,
}

/// One plot of a figure.
#[derive(Debug, Clone, Serialize)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub heat: Option<Heat>,
    /// log10 axes (the data stay linear; the view transforms them).
    pub log_x: bool,
    pub log_y: bool,
    pub equal_aspect: bool,
}

impl Panel {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            heat: None,
            log_x: false,
            log_y: false,
            equal_aspect: false,
        }
    }

    pub fn add(
        &mut self,
        label: impl Into<String>,
        meaning: impl Into<String>,
        points: Vec<[f64; 2]>,
        style: Style,
        colour: [u8; 3],
    ) {
        self.series.push(Series {
            label: label.into(),
            meaning: meaning.into(),
            points,
            style,
            colour,
        });
    }
}

/// A whole figure.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    pub name: String,
    pub title: String,
    /// Parameters chosen where the paper's caption leaves them open, the convention, …
    pub notes: Vec<String>,
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
}

impl Figure {
    /// Long-format CSV: panel, series, x, y, z (z only for heat maps), with a header
    /// comment per series saying what it means.
    pub fn csv(&self) -> String {
        let mut out = format!("# figure {}: {}\n", self.name, self.title);
        for n in &self.notes {
            out += &format!("# {n}\n");
        }
        for (i, p) in self.panels.iter().enumerate() {
            out += &format!(
                "# panel {i}: {} (x: {}, y: {})\n",
                p.title, p.x_label, p.y_label
            );
            for s in &p.series {
                out += &format!("#   series {:?}: {}\n", s.label, s.meaning);
            }
            if let Some(h) = &p.heat {
                out += &format!("#   heat map {:?} (z)\n", h.label);
            }
        }
        out += "panel,series,x,y,z\n";
        for (i, p) in self.panels.iter().enumerate() {
            for s in &p.series {
                let label = csv_field(&s.label);
                for [x, y] in &s.points {
                    out += &format!("{i},{label},{x:e},{y:e},\n");
                }
            }
            if let Some(h) = &p.heat {
                let label = csv_field(&h.label);
                for (iy, y) in h.y.iter().enumerate() {
                    for (ix, x) in h.x.iter().enumerate() {
                        let z = h.z[iy * h.x.len() + ix];
                        let z = if z.is_finite() {
                            format!("{z:e}")
                        } else {
                            String::new()
                        };
                        out += &format!("{i},{label},{x:e},{y:e},{z}\n");
                    }
                }
            }
        }
        out
    }
}

fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Colours for up to eight series of a family (matplotlib's tab10).
pub const COLOURS: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];
pub const BLACK: [u8; 3] = [20, 20, 20];

/// The window's branch colours (`view::Palette` is built from these): stable,
/// unstable, a jump, a fold.
pub const BRANCH_RGB: [u8; 3] = [31, 119, 180];
pub const UNSTABLE_RGB: [u8; 3] = [214, 39, 40];
pub const JUMP_RGB: [u8; 3] = [127, 127, 127];
pub const FOLD_RGB: [u8; 3] = [255, 127, 14];

/// Contour lines of z on the grid (x, y) at `levels` evenly spaced values between its
/// extremes, by marching squares (the `contour` crate), as (level, polyline) pairs.
pub fn contours(x: &[f64], y: &[f64], z: &[f64], levels: usize) -> Vec<(f64, Vec<[f64; 2]>)> {
    let finite: Vec<f64> = z.iter().copied().filter(|v| v.is_finite()).collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if x.len() < 2 || y.len() < 2 || hi <= lo || finite.len() != z.len() {
        return Vec::new();
    }
    let (dx, dy) = (x[1] - x[0], y[1] - y[0]);
    // the crate puts value i at the centre of cell [i, i + 1]
    let builder = contour::ContourBuilder::new(x.len(), y.len(), true)
        .x_origin(x[0] - 0.5 * dx)
        .y_origin(y[0] - 0.5 * dy)
        .x_step(dx)
        .y_step(dy);
    let thresholds: Vec<f64> = (1..=levels)
        .map(|i| lo + (hi - lo) * i as f64 / (levels + 1) as f64)
        .collect();
    let Ok(lines) = builder.lines(z, &thresholds) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for line in lines {
        let level = line.threshold();
        for ls in line.geometry().0.iter() {
            let pts: Vec<[f64; 2]> = ls.0.iter().map(|c| [c.x, c.y]).collect();
            if pts.len() >= 2 {
                out.push((level, pts));
            }
        }
    }
    out
}
