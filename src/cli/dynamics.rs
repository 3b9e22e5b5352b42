//! `elastica dynamics`: the rod in time under θ_t = R(θ), from rest or from an
//! equilibrium, as t, κ0, ỹ(1), x̃(1), E, ‖R‖ and how it ended.

use super::ModelArgs;
use crate::dynamics::{
    DynamicsOptions, End, Start, has_energy, integrate, start_shape, trajectory_csv,
};
use crate::model::Resolution;
use crate::output::{num, write_atomic};
use crate::solver::Solver;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Where the motion starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum From {
    /// the straight rod, θ = 0.
    Rest,
    /// the equilibrium `solve` finds at --from-G/--from-A (default: the run's own).
    Equilibrium,
}

#[derive(Debug, Args)]
pub struct DynamicsArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Time window and outputs, from:to:count, in units of τ = ηL²/B_p.
    #[arg(long = "t", default_value = "0:20:401")]
    pub t: String,
    /// Initial shape.
    #[arg(long, value_enum, default_value = "rest")]
    pub from: From,
    /// G of the starting equilibrium (with --from equilibrium).
    #[arg(long = "from-G", allow_negative_numbers = true)]
    pub from_g: Option<f64>,
    /// A of the starting equilibrium (with --from equilibrium).
    #[arg(long = "from-A", allow_negative_numbers = true)]
    pub from_a: Option<f64>,
    /// Add ε·s² to the initial shape (a smooth kick of size ε).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub kick: f64,
    /// Local error per step (relative to 1 + ‖θ‖∞).
    #[arg(long, default_value_t = 1e-8)]
    pub tol: f64,
    /// Ramp a parameter at a constant rate during the run, PARAM:RATE (G, A or alpha per
    /// τ; e.g. A:-0.001), starting from its value given above.
    #[arg(long, value_name = "PARAM:RATE", allow_hyphen_values = true)]
    pub ramp: Option<String>,
    /// Keep integrating after the centreline first passes through itself.
    #[arg(long)]
    pub through_contact: bool,
    /// Write the samples here (else to stdout).
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

pub fn run(args: &DynamicsArgs) -> Result<()> {
    let (p, resolution) = args.model.params()?;
    let window = crate::continuation::Range::parse("t", &args.t)?;
    if window.to <= window.from || window.count < 2 {
        bail!(
            "--t must be from:to:count, running forward with at least 2 outputs (e.g. 0:20:401), got {:?}",
            args.t
        );
    }
    if !(args.tol > 1e-14 && args.tol < 1e-2) {
        bail!("--tol must lie in (1e-14, 1e-2), got {}", args.tol);
    }
    if !args.kick.is_finite() {
        bail!("--kick must be finite, got {}", args.kick);
    }
    let mut solver = Solver::new(resolution);
    let start = match args.from {
        From::Rest => Start::Rest(match resolution {
            Resolution::Fixed(n) => n,
            Resolution::Auto => solver.reach(&p).map(|(s, _)| s.n).unwrap_or(64),
        }),
        From::Equilibrium => {
            let mut q = p;
            q.g = args.from_g.unwrap_or(q.g);
            q.a = args.from_a.unwrap_or(q.a);
            q.validate()?;
            Start::Equilibrium(q)
        }
    };
    let theta0 = start_shape(&mut solver, start, args.kick)
        .with_context(|| format!("no equilibrium to start from ({start:?})"))?;
    let n = theta0.len() - 1;
    let ramp = match &args.ramp {
        None => None,
        Some(text) => {
            let (name, rate) = text
                .split_once(':')
                .with_context(|| format!("--ramp must be PARAM:RATE, got {text:?}"))?;
            let param: crate::continuation::SweepParam = name.parse()?;
            let rate: f64 = rate
                .parse()
                .ok()
                .filter(|r: &f64| r.is_finite())
                .with_context(|| format!("--ramp rate must be a finite number, got {rate:?}"))?;
            if matches!(
                param,
                crate::continuation::SweepParam::Ws | crate::continuation::SweepParam::Wa
            ) {
                bail!(
                    "--ramp {name}: a kernel width cannot be ramped (it changes the operator); ramp G, A or alpha"
                );
            }
            if let Err(e) = param.check_regime(&p) {
                bail!("--ramp {name}: {e}");
            }
            Some((param, rate))
        }
    };
    let opts = DynamicsOptions {
        ramp,
        t_start: window.from,
        t_end: window.to,
        samples: window.count,
        tol: args.tol,
        stop_at_contact: !args.through_contact,
        ..DynamicsOptions::default()
    };
    let started = std::time::Instant::now();
    let tr = integrate(&mut solver, &p, theta0, &opts, None, &mut |_, _| {});
    let csv = trajectory_csv(&tr);
    match &args.csv {
        Some(path) => write_atomic(path, csv.as_bytes())?,
        None => say_raw!("{csv}"),
    }
    let why = match &tr.end {
        End::Finished { time } => format!("reached t = {} τ", num(*time)),
        End::SelfContact { time } => format!(
            "stopped at t = {} τ: the centreline passes through itself ({}; --through-contact integrates on)",
            num(*time),
            crate::dynamics::crossing_cause(&p)
        ),
        End::Settled { time } => format!("settled at t = {} τ", num(*time)),
        End::Diverged { time, reason } => format!("diverged at t = {} τ: {reason}", num(*time)),
        End::Cancelled { time } => format!("cancelled at t = {} τ", num(*time)),
    };
    say_err!(
        "{why}; {} steps ({} rejected) at N = {n} in {:.2} s{}",
        tr.steps,
        tr.rejected,
        started.elapsed().as_secs_f64(),
        if has_energy(&p) {
            ", a gradient flow: E is the energy"
        } else {
            "; no energy: the flow is not a gradient flow here (paper tip with feedback, or unequal widths)"
        }
    );
    let unresolved = tr.samples.iter().filter(|s| !s.resolved()).count();
    if unresolved > 0 {
        say_err!(
            "WARNING: {unresolved} of {} samples are under-resolved at N = {n} (column resolved = false); a larger --N resolves them",
            tr.samples.len()
        );
    }
    if let Some(path) = &args.csv {
        say!("samples written to {}", path.display());
    }
    Ok(())
}
