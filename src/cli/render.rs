//! `elastica render`: PNG frames (and data.csv, optionally a GIF) from a scenario file.

use crate::continuation::CancelToken;
use crate::render::{
    MorphScenario, RenderSettings, Scenario, is_morph_scenario, render, render_morph,
};
use anyhow::{Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scenario file (see assets/scenarios/).
    pub scenario: PathBuf,
    /// Output folder for frame_00000.png … and data.csv (must be empty unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Frame width in pixels (default: the scenario's).
    #[arg(long)]
    pub width: Option<u32>,
    /// Frame height in pixels (default: the scenario's).
    #[arg(long)]
    pub height: Option<u32>,
    /// Frames per second of the GIF and of the printed ffmpeg line (default: the scenario's).
    #[arg(long)]
    pub fps: Option<u32>,
    /// Also write an animated GIF here (streamed: memory stays bounded).
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Render into a non-empty folder: an earlier render's frames, data.csv and
    /// landscape.csv there are removed first (other files are kept); replace an existing GIF.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("cannot read {}", args.scenario.display()))?;
    if is_morph_scenario(&text) {
        return run_morph(args, &text);
    }
    if crate::render::is_motion_scenario(&text) {
        return run_motion(args, &text);
    }
    let scenario = Scenario::load(&args.scenario)?;
    let settings = settings_for(args, (scenario.width, scenario.height, scenario.fps))?;
    let report = render(&scenario, &settings, Some(stop_flag()))?;
    say!(
        "{} frames written to {} in {:.1} s ({:.1} frames/s, {})",
        report.frames,
        settings.out.display(),
        report.seconds,
        report.frames as f64 / report.seconds.max(1e-9),
        report.adapter,
    );
    finish(&settings, report.interrupted, report.frames)
}

/// The closing lines of a render; an interrupted one ends with an error (exit 130).
fn finish(settings: &RenderSettings, interrupted: bool, frames: usize) -> Result<()> {
    if let Some(gif) = &settings.gif {
        say!("GIF: {}", gif.display());
    }
    say!(
        "MP4: ffmpeg -framerate {} -i {}/frame_%05d.png -c:v libx264 -pix_fmt yuv420p out.mp4",
        settings.fps,
        settings.out.display()
    );
    if interrupted {
        return Err(super::Interrupted(format!(
            "render interrupted after {frames} frames; the frames, data.csv and GIF written so far are complete"
        ))
        .into());
    }
    Ok(())
}

/// The output settings: the flags where given, else the scenario's (width, height, fps).
fn settings_for(
    args: &RenderArgs,
    (width, height, fps): (u32, u32, u32),
) -> Result<RenderSettings> {
    let settings = RenderSettings {
        out: args.out.clone(),
        width: args.width.unwrap_or(width),
        height: args.height.unwrap_or(height),
        fps: args.fps.unwrap_or(fps),
        gif: args.gif.clone(),
        force: args.force,
        progress: true,
    };
    if !(1..=240).contains(&settings.fps) {
        anyhow::bail!("--fps must be between 1 and 240, got {}", settings.fps);
    }
    if let Some(gif) = &settings.gif
        && same_file(gif, &args.scenario)
    {
        anyhow::bail!(
            "--gif {} is the scenario file itself; write the GIF elsewhere",
            gif.display()
        );
    }
    Ok(settings)
}

/// Whether two paths name one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// A Ctrl-C flag: the first Ctrl-C stops the render between frames (and its solver
/// thread); a second one ends the process at once. A second handler cannot be installed
/// in one process; then Ctrl-C just kills, which still leaves only complete frames
/// (each is renamed into place).
fn stop_flag() -> CancelToken {
    let stop = CancelToken::new();
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.is_cancelled() {
            std::process::exit(130);
        }
        say_err!("\nstopping after this frame (Ctrl-C again to quit at once)");
        flag.cancel();
    });
    stop
}

/// A morphing scenario (`kind = "morph"`): the landscape, then one frame per path point.
fn run_morph(args: &RenderArgs, text: &str) -> Result<()> {
    let scenario = MorphScenario::parse(&args.scenario.display().to_string(), text)?;
    let settings = settings_for(args, (scenario.width, scenario.height, scenario.fps))?;
    let report = render_morph(&scenario, &settings, Some(stop_flag()))?;
    say!(
        "{} frames written to {} in {:.1} s ({})",
        report.frames,
        settings.out.display(),
        report.seconds,
        report.adapter,
    );
    finish(&settings, report.interrupted, report.frames)
}

/// A dynamics scenario (`kind = "dynamics"`): the trajectory, then one frame per sample.
fn run_motion(args: &RenderArgs, text: &str) -> Result<()> {
    let scenario =
        crate::render::MotionScenario::parse(&args.scenario.display().to_string(), text)?;
    let settings = settings_for(args, (scenario.width, scenario.height, scenario.fps))?;
    let report = crate::render::render_motion(&scenario, &settings, Some(stop_flag()))?;
    say!(
        "{} frames written to {} in {:.1} s ({}); the rod {} ({} steps)",
        report.frames,
        settings.out.display(),
        report.seconds,
        report.adapter,
        crate::render::describe_end(&report.end, &scenario.params),
        report.steps
    );
    finish(&settings, report.interrupted, report.frames)
}
