//! Frames of a dynamics scenario: the trajectory is integrated first (its samples are
//! the frames' times), then each frame shows κ0(t), ỹ(1)(t), E(t) with a marker and the
//! rod at that time; data.csv holds the samples.

use super::frames::{RenderSettings, open_output};
use super::motion_scenario::MotionScenario;
use super::sink::FrameWriter;
use crate::continuation::CancelToken;
use crate::dynamics::{
    DynamicsOptions, End, Start, crossing_cause, integrate, start_shape, trajectory_csv,
};
use crate::model::Params;
use crate::model::Resolution;
use crate::solver::Solver;
use crate::view::{MotionFrame, RodStyle, ShapeView, motion_frame};
use anyhow::{Context, Result};

/// What a dynamics render produced.
#[derive(Debug, Clone)]
pub struct MotionReport {
    pub frames: usize,
    pub interrupted: bool,
    pub end: End,
    pub steps: usize,
    pub adapter: String,
    pub seconds: f64,
}

/// One line for people: how the run at `p` ended.
pub fn describe_end(end: &End, p: &Params) -> String {
    match end {
        End::Finished { time } => format!("t = {time:.2} τ"),
        End::SelfContact { time } => format!(
            "passes through itself at t = {time:.2} τ:\nstopped ({})",
            crossing_cause(p)
        ),
        End::Settled { time } => format!("settled at t = {time:.2} τ"),
        End::Diverged { time, reason } => format!("diverged at t = {time:.2} τ:\n{reason}"),
        End::Cancelled { time } => format!("cancelled at t = {time:.2} τ"),
    }
}

/// Renders a dynamics scenario into `settings.out`.
pub fn render_motion(
    scenario: &MotionScenario,
    settings: &RenderSettings,
    stop: Option<CancelToken>,
) -> Result<MotionReport> {
    let (mut claim, mut target) = open_output(settings)?;
    let stop = stop.unwrap_or_default();
    let started = std::time::Instant::now();
    let mut solver = Solver::new(Resolution::Fixed(scenario.n));
    let start = scenario
        .start
        .map_or(Start::Rest(scenario.n), Start::Equilibrium);
    let theta0 = start_shape(&mut solver, start, scenario.kick)
        .with_context(|| format!("no equilibrium to start from ({start:?})"))?;
    let opts = DynamicsOptions {
        t_end: scenario.duration,
        samples: scenario.frames(),
        tol: scenario.tol,
        stop_at_contact: !scenario.through_contact,
        ramp: scenario.ramp,
        ..DynamicsOptions::default()
    };
    let mut shapes: Vec<Vec<f64>> = Vec::with_capacity(scenario.frames());
    let tr = integrate(
        &mut solver,
        &scenario.params,
        theta0,
        &opts,
        Some(&stop),
        &mut |_, th| shapes.push(th.to_vec()),
    );
    let csv = trajectory_csv(&tr);
    let mut lines = csv.lines();
    let header: String = lines.by_ref().take(2).map(|l| format!("{l}\n")).collect();
    let rows: Vec<String> = lines.map(|l| format!("{l}\n")).collect();
    let gif = settings.gif.as_deref().map(|g| (g, settings.fps));
    claim.remove_stale()?;
    let writer = FrameWriter::start(&settings.out, &header, gif)?;
    let status_end = describe_end(&tr.end, &scenario.params);
    let ramp_name = scenario.ramp.map(|(p, _)| p.name());
    let mut failure = None;
    let mut written = 0;
    for (i, (theta, row)) in shapes.iter().zip(rows).enumerate() {
        if stop.is_cancelled() {
            break;
        }
        let sample = &tr.samples[i];
        let mut p = scenario.params;
        if let (Some((param, _)), false) = (scenario.ramp, sample.value.is_nan()) {
            p = param.set(&p, sample.value);
        }
        let sol = solver.assemble(&p, theta.clone(), 0, sample.residual);
        let shape = ShapeView::from_solution(&sol, 400, None);
        let last = i + 1 == tr.samples.len();
        let crossing = tr.contact_time.filter(|&tc| sample.t >= tc).map(|tc| {
            format!(
                "passes through itself\nsince t = {tc:.2} τ\n({})",
                crossing_cause(&scenario.params)
            )
        });
        let status = match (last, &crossing) {
            (true, _) => status_end.clone(),
            (false, Some(c)) => c.clone(),
            (false, None) => String::new(),
        };
        let frame = MotionFrame {
            title: &scenario.title,
            samples: &tr.samples,
            current: i,
            shape: Some(&shape),
            status: &status,
            ramp: ramp_name,
            rod: RodStyle {
                fit: true,
                axes: true,
                ..RodStyle::default()
            },
        };
        let pushed = target
            .render(|ui| motion_frame(ui, &frame))
            .map_err(anyhow::Error::from)
            .and_then(|image| writer.push(i, image, row));
        if let Err(e) = pushed {
            failure = Some(e);
            break;
        }
        written += 1;
    }
    let interrupted = stop.is_cancelled() && failure.is_none();
    let done = writer.finish(failure.is_none());
    drop(claim);
    if let Some(e) = failure {
        return Err(done.err().unwrap_or(e));
    }
    done?;
    Ok(MotionReport {
        frames: written,
        interrupted,
        end: tr.end.clone(),
        steps: tr.steps,
        adapter: target.adapter.clone(),
        seconds: started.elapsed().as_secs_f64(),
    })
}
