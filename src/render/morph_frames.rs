//! Frames of a morphing scenario (the paper's SI video 4): the landscape is computed
//! first, then a worker thread solves each marker position (warm-started along the
//! path) while frames are drawn and written. Also the landscape picture of
//! `elastica morph-landscape`.

use super::frames::{RenderSettings, encode_png, open_output};
use super::morph_scenario::MorphScenario;
use super::offscreen::{Offscreen, RenderError};
use super::sink::{FrameWriter, QUEUE_FRAMES};
use crate::continuation::CancelToken;
use crate::morph::{Landscape, MorphParams, MorphSolution, Morpher, landscape};
use crate::output::{num, write_atomic};
use crate::view::{HeatMap, LandscapeView, MorphFrame, MorphView, Palette, heat_map, morph_frame};
use anyhow::{Context, Result};
use std::sync::Arc;

/// What a morphing render produced.
#[derive(Debug, Clone)]
pub struct MorphReport {
    pub frames: usize,
    pub interrupted: bool,
    pub adapter: String,
    pub seconds: f64,
    /// (K, W, E, converged) of every frame written.
    pub points: Vec<(f64, f64, f64, bool)>,
}

/// Renders every frame of a morphing scenario into `settings.out`.
pub fn render_morph(
    scenario: &MorphScenario,
    settings: &RenderSettings,
    stop: Option<CancelToken>,
) -> Result<MorphReport> {
    let (mut claim, mut target) = open_output(settings)?;
    let stop = stop.unwrap_or_default();
    let started = std::time::Instant::now();
    let morpher = Arc::new(Morpher::new(scenario.target.clone(), scenario.resolution));
    let bar = settings.progress.then(|| {
        let b = indicatif::ProgressBar::new(scenario.landscape.w.count as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("landscape {bar:40} {pos}/{len} widths")
        {
            b.set_style(style);
        }
        b
    });
    let land = landscape(
        &morpher,
        &scenario.landscape,
        &|_, _| {
            if let Some(b) = &bar {
                b.inc(1);
            }
        },
        None,
    )?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    claim.remove_stale()?;
    write_atomic(
        &settings.out.join("landscape.csv"),
        crate::morph::landscape_csv(&scenario.target, std::slice::from_ref(&land)).as_bytes(),
    )?;
    let view = LandscapeView::from_landscape(&land);
    let (tx, rx) = crossbeam_channel::bounded::<([f64; 2], MorphView)>(QUEUE_FRAMES);
    let sc = scenario.clone();
    let m = morpher.clone();
    let cancel = stop.clone();
    let worker = std::thread::spawn(move || -> Result<()> {
        let mut last: Option<MorphSolution> = None;
        for &[k, w] in &sc.path {
            if cancel.is_cancelled() {
                break;
            }
            let p = MorphParams {
                g: sc.landscape.g,
                k,
                w,
                wa: sc.landscape.wa,
                tip: sc.landscape.tip,
            };
            let sol = m.solve(&p, last.as_ref())?;
            let shape = MorphView::from_solution(&sol, 400);
            if sol.converged {
                last = Some(sol);
            }
            if tx.send(([k, w], shape)).is_err() {
                break;
            }
        }
        Ok(())
    });
    let bar = settings.progress.then(|| {
        let b = indicatif::ProgressBar::new(scenario.path.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames, {per_sec}, eta {eta}",
        ) {
            b.set_style(style);
        }
        b
    });
    let gif = settings.gif.as_deref().map(|g| (g, settings.fps));
    let writer = FrameWriter::start(
        &settings.out,
        "frame,K,W,E,converged,resolved,N,self_intersecting\n",
        gif,
    )?;
    let mut points = Vec::new();
    let mut failure: Option<anyhow::Error> = None;
    for (index, (at, shape)) in rx.iter().enumerate() {
        if stop.is_cancelled() {
            break;
        }
        let frame = MorphFrame {
            title: &scenario.title,
            landscape: &view,
            marker: Some(at),
            path: &scenario.path[..=index],
            shape: Some(&shape),
            palette: Palette::default(),
        };
        let v = &shape;
        let e_text = if v.converged {
            num(v.error)
        } else {
            String::new()
        };
        let row = format!(
            "{index},{},{},{e_text},{},{},{},{}\n",
            num(at[0]),
            num(at[1]),
            v.converged,
            v.resolved,
            v.n,
            v.self_intersecting
        );
        let pushed = target
            .render(|ui| morph_frame(ui, &frame))
            .map_err(anyhow::Error::from)
            .and_then(|image| writer.push(index, image, row));
        if let Err(e) = pushed {
            failure = Some(e);
            break;
        }
        points.push((at[0], at[1], v.error, v.converged));
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    let interrupted = stop.is_cancelled() && failure.is_none();
    if failure.is_some() {
        stop.cancel();
    }
    drop(rx);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let solved = worker
        .join()
        .map_err(|_| anyhow::anyhow!("solver thread panicked"))?;
    let keep_gif = failure.is_none() && (interrupted || solved.is_ok());
    let written = writer.finish(keep_gif);
    drop(claim);
    if let Some(e) = failure {
        return Err(written.err().unwrap_or(e));
    }
    written?;
    if !interrupted {
        solved?;
    }
    Ok(MorphReport {
        frames: points.len(),
        interrupted,
        adapter: target.adapter.clone(),
        seconds: started.elapsed().as_secs_f64(),
        points,
    })
}

/// The landscape as a PNG (heat map, colour bar, W*(K)), drawn offscreen.
pub fn landscape_png(
    l: &Landscape,
    subtitle: &str,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, anyhow::Error> {
    let mut target = Offscreen::new(width, height).map_err(|e: RenderError| anyhow::anyhow!(e))?;
    let view = LandscapeView::from_landscape(l);
    let title = format!(
        "Shape error E(K, W) at G = {}, tip {}",
        l.spec.g, l.spec.tip
    );
    let image = target.render(|ui| {
        ui.label(egui::RichText::new(&title).strong());
        ui.label(subtitle);
        if let Some(fit) = &view.fit {
            ui.label(fit.as_str());
        }
        let size = ui.available_size();
        heat_map(
            ui,
            &HeatMap {
                id: "landscape_png",
                view: &view,
                marker: None,
                path: &[],
                size,
                interactive: false,
                palette: Palette::default(),
            },
        );
    })?;
    encode_png(&image).context("encoding the landscape PNG")
}

/// A figure as a PNG, drawn offscreen by `view::draw_figure`.
pub fn figure_png(
    fig: &crate::figures::Figure,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, anyhow::Error> {
    let mut target = Offscreen::new(width, height).map_err(|e: RenderError| anyhow::anyhow!(e))?;
    let image = target.render(|ui| crate::view::draw_figure(ui, fig))?;
    encode_png(&image).context("encoding the figure PNG")
}
