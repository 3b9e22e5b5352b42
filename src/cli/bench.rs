//! `elastica bench`: the standard timing cases, one JSON line each (median over repeats).

use crate::continuation::{
    Along, ArclengthBounds, PhaseKind, PhaseSpec, Range, SweepOptions, SweepParam, arclength,
    natural,
};
use crate::model::TipBc;
use crate::model::{Params, Resolution};
use crate::solver::{Solution, Solver};
use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Repeats per case (the median is printed).
    #[arg(long, default_value_t = 21)]
    pub repeats: usize,
    /// Run only the cases whose name contains this (only the case of exactly this name
    /// when there is one).
    #[arg(long)]
    pub only: Option<String>,
}

#[derive(Debug, Serialize)]
struct Line {
    case: String,
    #[serde(rename = "N")]
    n: usize,
    solves: usize,
    us_per_solve: f64,
    /// Per point of a sweep: Newton runs, factorisations and linear solves.
    #[serde(skip_serializing_if = "Option::is_none")]
    per_point: Option<serde_json::Value>,
}

/// A sweep of `steps` warm-started solves from `start` to `end` of one parameter.
struct Sweep {
    name: &'static str,
    at: fn(f64) -> Params,
}

const STEPS: usize = 161;

fn cases() -> Vec<Sweep> {
    vec![
        Sweep {
            name: "mixed_A_sweep",
            at: |t| Params::kernel(8.0, 1.6 * t, 0.22, 0.0),
        },
        Sweep {
            name: "nonlocal_G_sweep",
            at: |t| Params::kernel(0.1 + 7.9 * t, 2.0, 0.1, 0.3),
        },
    ]
}

/// Natural continuation (secant predictor, no stability) along the case's path;
/// returns the number of points solved.
fn sweep(solver: &mut Solver, case: &Sweep, start: &Solution) -> Result<usize> {
    let values: Vec<f64> = (0..STEPS).map(|i| i as f64 / (STEPS - 1) as f64).collect();
    let base = (case.at)(0.0);
    let end = (case.at)(1.0);
    let param = if base.g != end.g {
        SweepParam::G
    } else {
        SweepParam::A
    };
    let path: Vec<f64> = values.iter().map(|&t| param.get(&(case.at)(t))).collect();
    let opts = SweepOptions {
        stability: false,
        ..SweepOptions::default()
    };
    let branch = natural(
        solver,
        &base,
        param,
        &path,
        Some(start.clone()),
        &opts,
        &mut |_, _| {},
    )?;
    if branch.failed_count() > 0 {
        anyhow::bail!(
            "{}: {} points did not converge",
            case.name,
            branch.failed_count()
        );
    }
    Ok(branch.points.len())
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Times `f` (which returns its number of solves) `repeats` times after a 0.3 s warm-up
/// and prints the median per-solve time.
fn timed(name: &str, n: usize, repeats: usize, f: impl FnMut() -> Result<usize>) -> Result<()> {
    timed_with(name, n, repeats, f, None)
}

/// `timed` with extra facts in the line.
fn timed_with(
    name: &str,
    n: usize,
    repeats: usize,
    mut f: impl FnMut() -> Result<usize>,
    per_point: Option<serde_json::Value>,
) -> Result<()> {
    let warm = Instant::now();
    while warm.elapsed().as_secs_f64() < 0.3 {
        f()?;
    }
    let mut times = Vec::with_capacity(repeats);
    let mut solves = 0;
    for _ in 0..repeats {
        let t = Instant::now();
        solves = f()?;
        times.push(t.elapsed().as_secs_f64() * 1e6 / solves as f64);
    }
    let line = Line {
        case: name.to_string(),
        n,
        solves,
        us_per_solve: median(times),
        per_point,
    };
    say!("{}", serde_json::to_string(&line)?);
    Ok(())
}

fn wanted(args: &BenchArgs, name: &str) -> bool {
    args.only.as_ref().is_none_or(|o| {
        if case_names().iter().any(|c| c == o) {
            name == o
        } else {
            name.contains(o.as_str())
        }
    })
}

/// Request→answer latency of the explorer's worker for a drag of 120 slider positions
/// (nonlocal regime, N = 128), one request per 60 Hz frame.
fn ui_roundtrip() -> Result<()> {
    use crate::app::{Reply, Request, Worker};
    let worker = Worker::spawn(|| {});
    let mut latencies = Vec::with_capacity(120);
    for i in 0..120 {
        let g = 2.0 + 6.0 * i as f64 / 119.0;
        let params = Params::kernel(g, 2.0, 0.1, 0.3);
        let sent = Instant::now();
        worker.send(Request::Solve {
            id: i,
            params,
            resolution: Resolution::Fixed(128),
        });
        loop {
            match worker.recv_timeout(std::time::Duration::from_secs(10)) {
                Some(Reply::Solved { id, .. }) if id == i => break,
                Some(Reply::Failed { message, .. }) => anyhow::bail!("ui_roundtrip: {message}"),
                Some(_) => {}
                None => anyhow::bail!("ui_roundtrip: no answer within 10 s"),
            }
        }
        latencies.push(sent.elapsed().as_secs_f64() * 1e6);
    }
    let max = latencies.iter().cloned().fold(0.0, f64::max);
    let within = latencies.iter().filter(|&&l| l <= 16_667.0).count();
    let line = serde_json::json!({
        "case": "ui_roundtrip", "N": 128, "solves": 120,
        "us_per_solve": median(latencies), "max_us": max, "within_one_60hz_frame": within,
    });
    say!("{line}");
    Ok(())
}

/// The mixed_A_sweep path at 1601 points (ΔA = 0.001) with and without the stability
/// classification, at N = 64 and 128: the classification's cost as a ratio, and how
/// many points the tracker decomposed in full.
fn stability_sweep(args: &BenchArgs, repeats: usize) -> Result<()> {
    let base = Params::kernel(8.0, 0.0, 0.22, 0.0);
    let values: Vec<f64> = (0..=1600).map(|i| 1.6 * i as f64 / 1600.0).collect();
    for n in [64, 128] {
        let name = if n == 64 {
            "stability_sweep".to_string()
        } else {
            format!("stability_sweep_N{n}")
        };
        if !wanted(args, &name) {
            continue;
        }
        let mut solver = Solver::new(Resolution::Fixed(n));
        let start = solver.reach(&base)?.0;
        // one sweep's time per point; with and without are interleaved so that the
        // machine's slow spells fall on both
        let once = |solver: &mut Solver, stability: bool| -> Result<f64> {
            let opts = SweepOptions {
                stability,
                ..SweepOptions::default()
            };
            let t = Instant::now();
            let b = natural(
                solver,
                &base,
                SweepParam::A,
                &values,
                Some(start.clone()),
                &opts,
                &mut |_, _| {},
            )?;
            if b.failed_count() > 0 {
                anyhow::bail!("{name}: {} points did not converge", b.failed_count());
            }
            Ok(t.elapsed().as_secs_f64() * 1e6 / values.len() as f64)
        };
        once(&mut solver, true)?;
        let before = solver.tracker.counts;
        let (mut with, mut without) = (Vec::new(), Vec::new());
        for _ in 0..repeats {
            without.push(once(&mut solver, false)?);
            with.push(once(&mut solver, true)?);
        }
        let after = solver.tracker.counts;
        let (with, without) = (median(with), median(without));
        let per = |a: usize, b: usize| {
            ((a - b) as f64 / (repeats * values.len()) as f64 * 1e3).round() / 1e3
        };
        let line = serde_json::json!({
            "case": name, "N": n, "solves": values.len(),
            "us_per_solve": with, "us_per_solve_without_stability": without,
            "ratio": (with / without * 100.0).round() / 100.0,
            "per_point": { "full_decompositions": per(after.full, before.full),
                           "followed": per(after.followed, before.followed),
                           "by_subspace_iteration": per(after.by_subspace_iteration, before.by_subspace_iteration),
                           "by_history": per(after.by_history, before.by_history),
                           "by_correction": per(after.by_correction, before.by_correction),
                           "anchors": per(after.anchors, before.anchors),
                           "written": per(after.written, before.written) },
        });
        say!("{line}");
    }
    Ok(())
}

/// Frames per second of `elastica render` for si-video-3 at 1280×720, solver included.
fn render_frames() -> Result<()> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/si-video-3.toml");
    let scenario = crate::render::Scenario::load(&path)?;
    let dir = std::env::temp_dir().join(format!("elastica-bench-frames-{}", std::process::id()));
    let settings = crate::render::RenderSettings {
        out: dir.clone(),
        width: 1280,
        height: 720,
        fps: 20,
        gif: None,
        force: true,
        progress: false,
    };
    crate::render::render(&scenario, &settings, None)?; // warm-up: device, shaders, fonts
    let mut fps = Vec::new();
    for _ in 0..3 {
        let r = crate::render::render(&scenario, &settings, None)?;
        fps.push(r.frames as f64 / r.seconds);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let f = median(fps);
    let line = serde_json::json!({ "case": "render_frames", "N": 64, "solves": scenario.values.len(), "us_per_solve": 1e6 / f, "fps": f, "size": "1280x720" });
    say!("{line}");
    Ok(())
}

/// One warm-started morphing point at N = 64: a line of 161 gains at W = 0.1, G = 1,
/// each started from the last shape and factorisation (as a landscape line runs).
fn morph_point(repeats: usize) -> Result<()> {
    use crate::morph::{MorphParams, Morpher, Target, Workspace};
    let morpher = Morpher::new(Target::default(), Resolution::Fixed(64));
    let p = MorphParams {
        g: 1.0,
        k: 0.5,
        w: 0.1,
        ..MorphParams::default()
    };
    let column = morpher.column(64, &p)?;
    timed("morph_point", 64, repeats, || {
        let mut ws = Workspace::default();
        let mut warm: Option<Vec<f64>> = None;
        for i in 0..STEPS {
            let k = 0.5 + 2.0 * i as f64 / (STEPS - 1) as f64;
            let sol = column.solve_in(k, warm.as_deref(), &mut ws);
            anyhow::ensure!(sol.converged, "morph_point: K = {k} did not converge");
            warm = Some(sol.theta);
        }
        Ok(STEPS)
    })
}

/// The morphing landscape of the paper's Fig. 4 at 40 × 40: G = 1, K ∈ [0.5, 2.5],
/// W ∈ [0, 0.5], automatic N, W*(K) refined and fitted, on all cores.
fn morph_landscape(repeats: usize) -> Result<()> {
    use crate::morph::{Axis, LandscapeSpec, MorphTip, Morpher, Target, landscape};
    let spec = LandscapeSpec {
        g: 1.0,
        k: Axis::new(0.5, 2.5, 40),
        w: Axis::new(0.0, 0.5, 40),
        wa: None,
        tip: MorphTip::Free,
    };
    let mut totals = Vec::new();
    for _ in 0..repeats.min(7) {
        // a fresh solver each time: nothing cached between repeats
        let morpher = Morpher::new(Target::default(), Resolution::Auto);
        let t = Instant::now();
        let l = landscape(&morpher, &spec, &|_, _| {}, None)?;
        totals.push(t.elapsed().as_secs_f64());
        anyhow::ensure!(
            l.points.iter().all(|p| p.converged),
            "morph_landscape: a point failed"
        );
    }
    let total = median(totals);
    let line = serde_json::json!({
        "case": "morph_landscape", "N": "auto", "solves": 1600,
        "us_per_solve": total * 1e6 / 1600.0, "seconds": total, "grid": "40x40",
    });
    say!("{line}");
    Ok(())
}

/// Every figure of `elastica figure all`: computed in parallel, then drawn to PNG at
/// 1600 × 900 on one offscreen target (one run: it takes seconds).
fn figure_all() -> Result<()> {
    use rayon::prelude::*;
    let opts = crate::figures::FigureOptions {
        convention: crate::model::Convention::Stated,
    };
    let t = Instant::now();
    let figs: Vec<_> = crate::figures::names()
        .par_iter()
        .map(|n| crate::figures::build(n, &opts))
        .collect::<Result<_, _>>()?;
    let computed = t.elapsed().as_secs_f64();
    for f in &figs {
        crate::render::figure_png(f, 1600, 900)?;
    }
    let total = t.elapsed().as_secs_f64();
    let line = serde_json::json!({
        "case": "figure_all", "N": "auto", "solves": figs.len(),
        "us_per_solve": total * 1e6 / figs.len() as f64, "seconds": total, "compute_seconds": computed,
    });
    say!("{line}");
    Ok(())
}

/// Every case `elastica bench` knows, in the order it runs them.
fn case_names() -> Vec<String> {
    let mut names: Vec<String> = cases()
        .iter()
        .flat_map(|c| [c.name.to_string(), format!("{}_N128", c.name)])
        .collect();
    names.extend(
        [
            "mixed_A_sweep_arclength",
            "stability_sweep",
            "stability_sweep_N128",
            "morph_point",
            "ui_roundtrip",
            "render_frames",
            "morph_landscape",
            "figure_all",
            "dynamics_snap",
            "phase_small",
            "contact_solve",
            "contact_reach",
        ]
        .map(String::from),
    );
    names
}

pub fn run(args: &BenchArgs) -> Result<()> {
    let repeats = args.repeats.max(1);
    if let Some(only) = &args.only
        && !case_names().iter().any(|n| n.contains(only.as_str()))
    {
        anyhow::bail!(
            "--only {only:?} matches no case; the cases are: {}",
            case_names().join(", ")
        );
    }
    // The solver cases first, in a quiet process: rayon's pool (phase_small) and the
    // software renderer's threads (render_frames) measurably slow later cases.
    for case in cases() {
        for n in [64, 128] {
            let name = if n == 64 {
                case.name.to_string()
            } else {
                format!("{}_N{n}", case.name)
            };
            if !wanted(args, &name) {
                continue;
            }
            let mut solver = Solver::new(Resolution::Fixed(n));
            let start = solver
                .reach(&(case.at)(0.0))
                .with_context(|| format!("{name}: start"))?
                .0;
            let before = solver.newton_counts();
            let points = sweep(&mut solver, &case, &start)? as f64;
            let after = solver.newton_counts();
            let per = |a: usize, b: usize| ((a - b) as f64 / points * 100.0).round() / 100.0;
            let counts = serde_json::json!({
                "newton_runs": per(after.runs, before.runs),
                "factorizations": per(after.factorizations, before.factorizations),
                "linear_solves": per(after.linear_solves, before.linear_solves),
                "estimate_solves": per(after.estimate_solves, before.estimate_solves),
                "factorizations_ahead": per(after.ahead_kept, before.ahead_kept),
            });
            timed_with(
                &name,
                n,
                repeats,
                || sweep(&mut solver, &case, &start),
                Some(counts),
            )?;
        }
    }
    if wanted(args, "mixed_A_sweep_arclength") {
        // The mixed_A_sweep path (G = 8, W_s = 0.22, A: 0 → 1.6) by pseudo-arclength.
        let mut solver = Solver::new(Resolution::Fixed(64));
        let base = Params::kernel(8.0, 0.0, 0.22, 0.0);
        let start = solver.reach(&base)?.0;
        let opts = SweepOptions {
            stability: false,
            // the same work in every session's timing
            stop_at_accumulating_folds: false,
            ..SweepOptions::default()
        };
        let bounds = ArclengthBounds {
            from: 0.0,
            to: 1.6,
            steps: STEPS,
            max_points: 50 * STEPS,
        };
        timed("mixed_A_sweep_arclength", 64, repeats, || {
            let b = arclength(
                &mut solver,
                &base,
                SweepParam::A,
                bounds,
                Some(start.clone()),
                &opts,
                &mut |_, _| {},
            )?;
            Ok(b.points.len())
        })?;
    }
    stability_sweep(args, repeats.min(5))?;
    if wanted(args, "morph_point") {
        morph_point(repeats)?;
    }
    if wanted(args, "ui_roundtrip") {
        ui_roundtrip()?;
    }
    if wanted(args, "render_frames") {
        render_frames()?;
    }
    if wanted(args, "morph_landscape") {
        morph_landscape(repeats)?;
    }
    if wanted(args, "figure_all") {
        figure_all()?;
    }
    if wanted(args, "dynamics_snap") {
        dynamics_snap()?;
    }
    if wanted(args, "contact_solve") {
        contact_solve(repeats)?;
    }
    if wanted(args, "contact_reach") {
        contact_reach(repeats)?;
    }
    if wanted(args, "phase_small") {
        // Mixed regime, 20 × 20 lines of 50 G steps, on all cores.
        let spec = PhaseSpec {
            kind: PhaseKind::Mixed,
            g: Range {
                from: 0.1,
                to: 8.0,
                count: 50,
            },
            w: Range {
                from: 0.05,
                to: 1.0,
                count: 20,
            },
            gain: Range {
                from: -5.0,
                to: 5.0,
                count: 20,
            },
            along: Along::G,
            bc: TipBc::Paper,
            resolution: Resolution::Auto,
            convention: crate::model::Convention::Stated,
        };
        timed("phase_small", 0, repeats.min(5), || {
            let lines = spec.run(&|| {})?;
            Ok(lines.iter().map(|l| l.points).sum())
        })?;
    }
    Ok(())
}

/// One warm solve at N = 64 of a touching state (G = 30, W_s = 0.3, paper tip, h = 0.02:
/// the coil resting on itself at A = −4.0, from the one at A = −3.99) against the same
/// solve of a state that touches nothing (the sagging branch at A = −3.8 from −3.79).
/// Each includes the penetration check and the contact report; the factorisation kept
/// between solves is dropped, so both are plain Newton.
fn contact_solve(repeats: usize) -> Result<()> {
    let n = 64;
    let mut solver = Solver::new(Resolution::Fixed(n));
    let base = Params::kernel(30.0, 0.0, 0.3, 0.0);
    let opts = SweepOptions {
        stability: false,
        keep_solutions: true,
        ..SweepOptions::default()
    };
    let values = crate::continuation::grid(-3.79, -3.99, 21);
    let b = natural(
        &mut solver,
        &Params { a: -3.79, ..base },
        SweepParam::A,
        &values,
        None,
        &opts,
        &mut |_, _| {},
    )?;
    let sag = b
        .solutions
        .first()
        .cloned()
        .flatten()
        .context("contact_solve: no sag")?;
    let coil = b
        .solutions
        .last()
        .cloned()
        .flatten()
        .context("contact_solve: no coil")?;
    if sag.touching() || !coil.touching() {
        anyhow::bail!("contact_solve: the states are not the ones named");
    }
    for (name, at, from) in [
        ("contact_solve", -4.0, &coil),
        ("contact_free_solve", -3.8, &sag),
    ] {
        let p = Params { a: at, ..base };
        timed(name, n, repeats, || {
            solver.forget_factorization();
            let s = solver.solve_from_theta(n, &p, from.theta.clone())?;
            if s.touching() != from.touching() {
                anyhow::bail!("{name}: the solve left its branch");
            }
            Ok(1)
        })?;
    }
    Ok(())
}

/// `elastica solve --G 20 --A -3.2 --Ws 0.3` as a user types it: the continuation from
/// the straight rod in automatic resolution, with contact on (h = 0.02). The state it
/// reaches touches nothing, but trial steps of the gain ramp overlap the rod with itself
/// by nearly h along much of its length, tens of thousands of penalty pairs, so this
/// times the contact Jacobian at its heaviest. One line per reach (`solves` is 1).
fn contact_reach(repeats: usize) -> Result<()> {
    let p = Params::kernel(20.0, -3.2, 0.3, 0.0);
    let reach = || -> Result<Solution> {
        let (s, _) = Solver::new(Resolution::Auto).reach(&p)?;
        if s.touching() || !s.resolved() || (s.kappa0 + 3.7085).abs() > 1e-3 {
            anyhow::bail!("contact_reach: not the free, resolved state at κ0 = −3.7085");
        }
        Ok(s)
    };
    // the line's N is the grid the reached state is resolved on
    let n = reach()?.n;
    timed("contact_reach", n, repeats, || reach().map(|_| 1))
}

/// A snap through the hysteresis fold (G = 30, W_s = 0.3, paper tip, N = 64): from the
/// sagging equilibrium at A = −3.89, just before the fold near −3.898, with A set to
/// −3.95, integrated (tolerance 1e-8) until the rod settles or touches itself.
fn dynamics_snap() -> Result<()> {
    use crate::dynamics::{DynamicsOptions, integrate};
    let mut solver = Solver::new(Resolution::Fixed(64));
    let mut before = Params::kernel(30.0, 0.0, 0.3, 0.0);
    let mut path = Vec::new();
    // follow the sagging branch down to just before the fold
    let values = crate::continuation::grid(0.0, -3.89, 79);
    let opts = SweepOptions {
        stability: false,
        keep_solutions: true,
        ..SweepOptions::default()
    };
    let b = natural(
        &mut solver,
        &before,
        SweepParam::A,
        &values,
        None,
        &opts,
        &mut |_, _| {},
    )?;
    if let Some(Some(s)) = b.solutions.last() {
        path.push(s.clone());
    }
    let start = path
        .pop()
        .context("dynamics_snap: no start on the sagging branch")?;
    before.a = -3.95;
    let opts = DynamicsOptions {
        t_end: 200.0,
        samples: 2001,
        stop_at_contact: false,
        ..DynamicsOptions::default()
    };
    let t = Instant::now();
    let tr = integrate(
        &mut solver,
        &before,
        start.theta.clone(),
        &opts,
        None,
        &mut |_, _| {},
    );
    let seconds = t.elapsed().as_secs_f64();
    let line = serde_json::json!({
        "case": "dynamics_snap",
        "N": 64,
        "seconds": seconds,
        "steps": tr.steps,
        "rejected": tr.rejected,
        "end": tr.end.name(),
        "t_end": tr.end.time(),
        "us_per_step": seconds * 1e6 / tr.steps.max(1) as f64,
    });
    say!("{line}");
    Ok(())
}
