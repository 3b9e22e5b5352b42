//! `elastica bench`: the standard timing cases, one JSON line each (median over repeats).

use crate::continuation::{SweepOptions, SweepParam, natural};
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
    /// Run only the cases whose name contains this.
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

pub fn run(args: &BenchArgs) -> Result<()> {
    let repeats = args.repeats.max(1);
    for case in cases() {
        for n in [64, 128] {
            let name = if n == 64 {
                case.name.to_string()
            } else {
                format!("{}_N{n}", case.name)
            };
            if args
                .only
                .as_ref()
                .is_some_and(|o| !name.contains(o.as_str()))
            {
                continue;
            }
            let mut solver = Solver::new(Resolution::Fixed(n));
            let start = solver
                .reach(&(case.at)(0.0))
                .with_context(|| format!("{name}: start"))?
                .0;
            // builds and caches the operators, and lets the CPU settle for ≥ 0.3 s
            let warm = Instant::now();
            while warm.elapsed().as_secs_f64() < 0.3 {
                sweep(&mut solver, &case, &start)?;
            }
            let mut times = Vec::with_capacity(repeats);
            let mut solves = 0;
            for _ in 0..repeats {
                let t = Instant::now();
                solves = sweep(&mut solver, &case, &start)?;
                times.push(t.elapsed().as_secs_f64() * 1e6 / solves as f64);
            }
            let line = Line {
                case: name,
                n,
                solves,
                us_per_solve: median(times),
            };
            println!("{}", serde_json::to_string(&line)?);
        }
    }
    Ok(())
}
