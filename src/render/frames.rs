//! `elastica render`: a scenario turned into PNG frames (and data.csv, optionally a GIF).
//! The branch is continued on a worker thread that runs ahead of drawing; every file is
//! written to a temporary name and renamed, and Ctrl-C stops between frames.

use super::offscreen::Offscreen;
use super::scenario::Scenario;
use crate::continuation::{BranchPoint, SweepOptions, natural};
use crate::output::write_atomic;
use crate::solver::Solver;
use crate::view::{RodStyle, ShapeView, VideoFrame, video_frame};
use anyhow::{Context, Result, bail};
use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Output settings of a render.
#[derive(Debug, Clone)]
pub struct RenderSettings {
    pub out: PathBuf,
    pub width: u32,
    pub height: u32,
    pub fps: u32,
    pub gif: Option<PathBuf>,
    pub force: bool,
    pub progress: bool,
}

/// What a render produced.
#[derive(Debug, Clone)]
pub struct RenderReport {
    pub frames: usize,
    pub interrupted: bool,
    pub points: Vec<BranchPoint>,
    pub adapter: String,
    pub seconds: f64,
}

/// One computed frame: the branch point and the sampled shape.
type Item = (BranchPoint, Option<ShapeView>);

/// Checks DIR before any work: created if missing, empty unless `force`, writable.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let busy = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read output folder {}", dir.display()))?
        .next()
        .is_some();
    if busy && !force {
        bail!(
            "output folder {} is not empty (use --force to overwrite its frames)",
            dir.display()
        );
    }
    let probe = dir.join(format!(".elastica-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .with_context(|| format!("output folder {} is not writable", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Renders every frame of `scenario` into `settings.out`.
pub fn render(
    scenario: &Scenario,
    settings: &RenderSettings,
    stop: Option<Arc<AtomicBool>>,
) -> Result<RenderReport> {
    prepare_dir(&settings.out, settings.force)?;
    if let Some(gif) = &settings.gif
        && let Some(parent) = gif.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        bail!("folder of --gif {} does not exist", gif.display());
    }
    let mut target = Offscreen::new(settings.width, settings.height)?;
    let started = std::time::Instant::now();
    let (tx, rx) = crossbeam_channel::unbounded::<Item>();
    let sc = scenario.clone();
    let worker = std::thread::spawn(move || -> Result<()> {
        let mut solver = Solver::new(sc.resolution);
        let opts = SweepOptions::default();
        natural(
            &mut solver,
            &sc.base,
            sc.param,
            &sc.values,
            None,
            &opts,
            &mut |pt, sol| {
                let stable = pt.stability.map(|s| s.unstable == 0);
                let _ = tx.send((
                    pt.clone(),
                    sol.map(|s| ShapeView::from_solution(s, 400, stable)),
                ));
            },
        )?;
        Ok(())
    });
    let bar = settings.progress.then(|| {
        let b = indicatif::ProgressBar::new(scenario.values.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames, {per_sec}, eta {eta}",
        ) {
            b.set_style(style);
        }
        b
    });
    let mut points: Vec<BranchPoint> = Vec::with_capacity(scenario.values.len());
    let mut last_shape: Option<ShapeView> = None;
    let mut ghost: Option<(ShapeView, usize)> = None;
    let mut gif_frames: Vec<RgbaImage> = Vec::new();
    let reference = scenario.linear_reference.then(|| scenario.linear_tip());
    let x_range = scenario
        .values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let style = RodStyle {
        color_by: scenario.color_by,
        ..RodStyle::default()
    };
    let mut interrupted = false;
    // whole-branch mode: the branch first (the worker streams it), then the frames with a
    // marker travelling along it on fixed axes
    let all: Option<Vec<Item>> = scenario.whole_branch.then(|| rx.iter().collect());
    let y_ranges = all.as_ref().map(|items| {
        let range = |f: fn(&BranchPoint) -> f64| {
            let (lo, hi) = items
                .iter()
                .filter(|(p, _)| p.converged)
                .map(|(p, _)| f(p))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            let pad = 0.05 * (hi - lo).max(1e-9);
            (lo - pad, hi + pad)
        };
        [range(|p| p.kappa0), range(|p| p.tip_y)]
    });
    let whole: Vec<BranchPoint> = all
        .as_ref()
        .map(|items| items.iter().map(|(p, _)| p.clone()).collect())
        .unwrap_or_default();
    let stream: Box<dyn Iterator<Item = Item>> = match all {
        Some(items) => Box::new(items.into_iter()),
        None => Box::new(rx.iter()),
    };
    for (index, (pt, shape)) in stream.enumerate() {
        if stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)) {
            interrupted = true;
            break;
        }
        // the shape before a jump stays as a ghost for half a second of video
        if pt.jump {
            ghost = last_shape.clone().map(|g| (g, index));
        }
        if ghost
            .as_ref()
            .is_some_and(|(_, at)| index > at + (settings.fps as usize / 2).max(3))
        {
            ghost = None;
        }
        let greyed = shape.is_none();
        if let Some(s) = shape {
            last_shape = Some(s);
        }
        points.push(pt);
        let shown: &[BranchPoint] = if scenario.whole_branch {
            &whole
        } else {
            &points
        };
        let frame = VideoFrame {
            title: &scenario.title,
            param: &scenario.label,
            points: shown,
            current: points.last(),
            shape: last_shape.as_ref(),
            ghost: ghost.as_ref().map(|(g, _)| g),
            tip_reference: reference.clone(),
            x_range,
            y_ranges,
            rod: RodStyle { greyed, ..style },
        };
        let image = target.render(|ui| video_frame(ui, &frame))?;
        write_atomic(
            &settings.out.join(format!("frame_{index:05}.png")),
            &encode_png(&image)?,
        )?;
        if settings.gif.is_some() {
            gif_frames.push(image);
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    drop(rx);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if !interrupted {
        worker
            .join()
            .map_err(|_| anyhow::anyhow!("solver thread panicked"))??;
    }
    write_atomic(
        &settings.out.join("data.csv"),
        data_csv(scenario, &points).as_bytes(),
    )?;
    if let Some(gif) = &settings.gif {
        write_atomic(gif, &encode_gif(&gif_frames, settings.fps)?)?;
    }
    Ok(RenderReport {
        frames: points.len(),
        interrupted,
        points,
        adapter: target.adapter.clone(),
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// PNG bytes with fast compression (deterministic for the same pixels).
pub fn encode_png(image: &RgbaImage) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut bytes,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgba8,
    )?;
    Ok(bytes)
}

pub(crate) fn encode_gif(frames: &[RgbaImage], fps: u32) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    {
        let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut bytes, 10);
        enc.set_repeat(image::codecs::gif::Repeat::Infinite)?;
        let delay = image::Delay::from_numer_denom_ms(1000, fps.max(1));
        for f in frames {
            enc.encode_frame(image::Frame::from_parts(f.clone(), 0, 0, delay))?;
        }
    }
    Ok(bytes)
}

/// One row per frame: the swept value and what the solver found there.
pub fn data_csv(scenario: &Scenario, points: &[BranchPoint]) -> String {
    let mut out = format!(
        "# kernel convention: {}\nframe,{},kappa0,tip_y,tip_x,converged,jump,unstable,kind,N,resolved,self_intersecting\n",
        scenario.base.convention, scenario.label
    );
    for (i, p) in points.iter().enumerate() {
        let unstable = p
            .stability
            .map(|s| s.unstable.to_string())
            .unwrap_or_default();
        out.push_str(&format!(
            "{i},{:.12},{:.12},{:.12},{:.12},{},{},{},{},{},{},{}\n",
            p.value,
            p.kappa0,
            p.tip_y,
            p.tip_x,
            p.converged,
            p.jump,
            unstable,
            p.kind.name(),
            p.n,
            p.resolved,
            p.self_intersecting
        ));
    }
    out
}
