//! `elastica render`: a scenario turned into PNG frames (and data.csv, optionally a GIF).
//! The branch is continued on a worker thread a few frames ahead of the drawing; the
//! files are written by `sink` (locked folder, frames renamed into place, data.csv rows
//! as they go, a streamed GIF), and Ctrl-C stops both threads between frames.

use super::offscreen::Offscreen;
use super::scenario::Scenario;
use super::sink::{ClaimedDir, FrameWriter, QUEUE_FRAMES, check_gif, claim_dir};
use crate::continuation::{BranchPoint, CancelToken, SweepOptions, natural};
use crate::output::num;
use crate::solver::{Solution, Solver};
use crate::view::{RodStyle, ShapeView, VideoFrame, video_frame};
use anyhow::Result;
use image::RgbaImage;
use std::path::PathBuf;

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
    /// Most rendered frames held in memory at once (bounded by the writer's queue).
    pub peak_frames_held: usize,
}

/// The start of every render: the GIF path checked (a bad one must not cost an earlier
/// render its frames), the folder claimed, the offscreen target made.
pub(super) fn open_output(settings: &RenderSettings) -> Result<(ClaimedDir, Offscreen)> {
    if let Some(gif) = &settings.gif {
        check_gif(gif, &settings.out, settings.force)?;
    }
    let claim = claim_dir(&settings.out, settings.force)?;
    let target = Offscreen::new(settings.width, settings.height)?;
    Ok((claim, target))
}

/// What the solver thread streams: the whole branch first (whole-branch mode), then
/// one item per frame.
enum Msg {
    Branch(Vec<BranchPoint>),
    Frame(Box<(BranchPoint, Option<ShapeView>)>),
}

/// Renders every frame of `scenario` into `settings.out`.
///
/// The solver runs on its own thread, ahead of the drawing by at most a few frames
/// (a bounded queue); PNG encoding, data.csv rows and the GIF are written on a third.
/// In whole-branch mode the branch is continued twice (deterministically): once for
/// the curves, once streaming the shapes, so no frame's shape waits in memory.
/// `stop` (Ctrl-C) ends the render between frames and stops the solver; it is also set
/// when the render ends early for another reason. Every file left behind is complete.
pub fn render(
    scenario: &Scenario,
    settings: &RenderSettings,
    stop: Option<CancelToken>,
) -> Result<RenderReport> {
    let (mut claim, mut target) = open_output(settings)?;
    let started = std::time::Instant::now();
    let stop = stop.unwrap_or_default();
    let worker = spawn_solver(scenario, stop.clone());
    let gif = settings.gif.as_deref().map(|g| (g, settings.fps));
    claim.remove_stale()?;
    let writer = FrameWriter::start(&settings.out, &data_header(scenario), gif)?;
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
    let mut whole: Vec<BranchPoint> = Vec::new();
    let mut y_ranges = None;
    let mut last_shape: Option<ShapeView> = None;
    let mut ghost: Option<(ShapeView, usize)> = None;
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
    let mut failure: Option<anyhow::Error> = None;
    for msg in worker.rx.iter() {
        if stop.is_cancelled() {
            break;
        }
        let (pt, shape) = match msg {
            Msg::Branch(branch) => {
                y_ranges = Some(fixed_ranges(&branch));
                whole = branch;
                continue;
            }
            Msg::Frame(item) => *item,
        };
        let index = points.len();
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
        let row = data_row(index, &pt);
        points.push(pt);
        let frame = VideoFrame {
            title: &scenario.title,
            param: &scenario.label,
            points: if scenario.whole_branch {
                &whole
            } else {
                &points
            },
            current: points.last(),
            shape: last_shape.as_ref(),
            ghost: ghost.as_ref().map(|(g, _)| g),
            tip_reference: reference.clone(),
            x_range,
            y_ranges,
            rod: RodStyle { greyed, ..style },
        };
        let pushed = target
            .render(|ui| video_frame(ui, &frame))
            .map_err(anyhow::Error::from)
            .and_then(|image: RgbaImage| writer.push(index, image, row));
        if let Err(e) = pushed {
            failure = Some(e);
            break;
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    let interrupted = stop.is_cancelled() && failure.is_none();
    if failure.is_some() {
        // ends the solver thread promptly (a normal end has no solver left to stop, and
        // a Ctrl-C after it must still mean "stop", not "quit at once")
        stop.cancel();
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let solved = worker.join();
    let keep_gif = failure.is_none() && (interrupted || solved.is_ok());
    let written = writer.finish(keep_gif);
    drop(claim);
    if let Some(e) = failure {
        // the writer's own error says more than "the frame writer stopped"
        return Err(written.err().unwrap_or(e));
    }
    let stats = written?;
    if !interrupted {
        solved?;
    }
    debug_assert_eq!(stats.frames, points.len());
    Ok(RenderReport {
        frames: points.len(),
        interrupted,
        points,
        adapter: target.adapter.clone(),
        seconds: started.elapsed().as_secs_f64(),
        peak_frames_held: stats.peak_frames_held,
    })
}

/// The solver thread of a render and the bounded queue it fills.
struct SolverThread {
    rx: crossbeam_channel::Receiver<Msg>,
    handle: std::thread::JoinHandle<Result<()>>,
}

impl SolverThread {
    /// Closes the queue and waits for the thread (prompt: its next send fails).
    fn join(self) -> Result<()> {
        drop(self.rx);
        self.handle
            .join()
            .map_err(|_| anyhow::anyhow!("solver thread panicked"))?
    }
}

/// Starts the natural continuation of `scenario`; it stops when `cancel` is set or when
/// nobody reads the queue any more.
fn spawn_solver(scenario: &Scenario, cancel: CancelToken) -> SolverThread {
    let (tx, rx) = crossbeam_channel::bounded::<Msg>(QUEUE_FRAMES);
    let sc = scenario.clone();
    let handle = std::thread::spawn(move || -> Result<()> {
        let opts = SweepOptions {
            cancel: Some(cancel.clone()),
            ..SweepOptions::default()
        };
        let run = |on_point: &mut dyn FnMut(&BranchPoint, Option<&Solution>)| {
            let mut solver = Solver::new(sc.resolution);
            natural(
                &mut solver,
                &sc.base,
                sc.param,
                &sc.values,
                None,
                &opts,
                on_point,
            )
        };
        if sc.whole_branch {
            let branch = run(&mut |_, _| {})?;
            if tx.send(Msg::Branch(branch.points)).is_err() {
                return Ok(());
            }
        }
        run(&mut |pt, sol| {
            let stable = pt.stability.map(|s| s.unstable == 0);
            let shape = sol.map(|s| ShapeView::from_solution(s, 400, stable));
            if tx.send(Msg::Frame(Box::new((pt.clone(), shape)))).is_err() {
                // the drawing stopped: stop solving too
                cancel.cancel();
            }
        })?;
        Ok(())
    });
    SolverThread { rx, handle }
}

/// Fixed y-ranges of the two branch plots from the converged points, padded by 5 %.
fn fixed_ranges(points: &[BranchPoint]) -> [(f64, f64); 2] {
    let range = |f: fn(&BranchPoint) -> f64| {
        let (lo, hi) = points
            .iter()
            .filter(|p| p.converged)
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let pad = 0.05 * (hi - lo).max(1e-9);
        (lo - pad, hi + pad)
    };
    [range(|p| p.kappa0), range(|p| p.tip_y)]
}

/// PNG bytes with fast compression (deterministic for the same pixels). The Paeth
/// filter on every row, rather than the best of five chosen row by row, halves the
/// encoding time for 1–5 % larger files (measured on si-video-3 at 1280 × 720: 3.8 → 2.0
/// ms and 81 → 82 KB a frame; si-video-4 at 1800 × 900: 7.3 → 4.0 ms, 212 → 222 KB).
pub fn encode_png(image: &RgbaImage) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut bytes,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Paeth,
    )
    .write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgba8,
    )?;
    Ok(bytes)
}

/// The head of data.csv: the kernel convention, then the column names.
pub fn data_header(scenario: &Scenario) -> String {
    format!(
        "# kernel convention: {}\nframe,{},kappa0,tip_y,tip_x,converged,jump,unstable,kind,N,resolved,self_intersecting,touching,penetrating,contact_force,grid_change,stiffness\n",
        scenario.base.convention, scenario.label
    )
}

/// One data.csv row: the swept value and what the solver found there (numbers in
/// shortest round-trip form).
pub fn data_row(index: usize, p: &BranchPoint) -> String {
    let unstable = p
        .stability
        .map(|s| s.unstable.to_string())
        .unwrap_or_default();
    format!(
        "{index},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
        num(p.value),
        num(p.kappa0),
        num(p.tip_y),
        num(p.tip_x),
        p.converged,
        p.jump,
        unstable,
        p.kind.name(),
        p.n,
        p.resolved,
        p.self_intersecting,
        p.touching,
        p.penetrating,
        crate::continuation::contact_cells(p)
    )
}

/// The whole data.csv for `points` (what a render leaves in its folder).
pub fn data_csv(scenario: &Scenario, points: &[BranchPoint]) -> String {
    let mut out = data_header(scenario);
    for (i, p) in points.iter().enumerate() {
        out += &data_row(i, p);
    }
    out
}
