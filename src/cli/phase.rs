//! `elastica phase`: transition points over a parameter grid (the paper's Fig. 2C / Fig. 3).

use crate::continuation::{Along, PhaseKind, PhaseSpec, Range, phase_csv};
use crate::model::{Resolution, TipBc};
use crate::output::write_atomic;
use anyhow::{Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct PhaseArgs {
    /// mixed (axes G, W, A/W) or nonlocal (axes G, Wa, A/(Ws·Wa) at fixed --Ws).
    #[arg(long, default_value = "mixed")]
    pub regime: String,
    /// G range from:to:count.
    #[arg(long = "G", default_value = "0.1:8:50", allow_hyphen_values = true)]
    pub g: String,
    /// Kernel width W range (mixed regime).
    #[arg(long = "W", default_value = "0.01:1:50", allow_hyphen_values = true)]
    pub w: String,
    /// Scaled gain A/W range (mixed regime; negative gains are where this model's transitions are).
    #[arg(long = "AoverW", default_value = "0:5:50", allow_hyphen_values = true)]
    pub a_over_w: String,
    /// Sensing width W_s (nonlocal regime).
    #[arg(long = "Ws", default_value_t = 0.1)]
    pub ws: f64,
    /// Actuation width W_a range (nonlocal regime).
    #[arg(long = "Wa", default_value = "0.01:0.6:50", allow_hyphen_values = true)]
    pub wa: String,
    /// Scaled gain A/(W_s W_a) range (nonlocal regime).
    #[arg(
        long = "AoverWsWa",
        default_value = "0:50:50",
        allow_hyphen_values = true
    )]
    pub a_over_wswa: String,
    /// Axis to continue along: G or gain.
    #[arg(long, default_value = "G")]
    pub along: String,
    #[arg(long, default_value = "paper")]
    pub bc: String,
    /// Chebyshev degree or auto.
    #[arg(long = "N", default_value = "auto")]
    pub n: String,
    /// Kernel strength: stated or paper (every kernel × 2√(2π)W).
    #[arg(long, default_value = "stated")]
    pub convention: String,
    /// Transition points are written here; the per-line summary beside it (.lines.csv).
    #[arg(long, default_value = "phase.csv")]
    pub out: PathBuf,
}

pub fn spec(args: &PhaseArgs) -> Result<PhaseSpec> {
    let (kind, w, gain) = match args.regime.as_str() {
        "mixed" => (
            PhaseKind::Mixed,
            Range::parse("W", &args.w)?,
            Range::parse("AoverW", &args.a_over_w)?,
        ),
        "nonlocal" => (
            PhaseKind::Nonlocal { ws: args.ws },
            Range::parse("Wa", &args.wa)?,
            Range::parse("AoverWsWa", &args.a_over_wswa)?,
        ),
        other => bail!("--regime must be mixed or nonlocal for a phase diagram, got {other:?}"),
    };
    let along = match args.along.as_str() {
        "G" => Along::G,
        "gain" | "AoverW" | "AoverWsWa" => Along::Gain,
        other => bail!("--along must be G or gain, got {other:?}"),
    };
    let bc: TipBc = args.bc.parse()?;
    let resolution: Resolution = args.n.parse()?;
    let spec = PhaseSpec {
        kind,
        g: Range::parse("G", &args.g)?,
        w,
        gain,
        along,
        bc,
        resolution,
        convention: args.convention.parse()?,
    };
    spec.validate()?;
    Ok(spec)
}

pub fn run(args: &PhaseArgs) -> Result<()> {
    let spec = spec(args)?;
    let lines_path = args.out.with_extension("lines.csv");
    // Fail on an unwritable destination before any solving.
    write_atomic(&args.out, b"")?;
    let bar = ProgressBar::new(spec.line_count() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} lines, {elapsed} elapsed, eta {eta}",
    )?);
    let started = std::time::Instant::now();
    let lines = spec.run(&|| bar.inc(1))?;
    bar.finish_and_clear();
    let (transitions, summary) = phase_csv(&spec, &lines);
    let head = format!("# kernel convention: {}\n", spec.convention);
    let (transitions, summary) = (head.clone() + &transitions, head + &summary);
    write_atomic(&args.out, transitions.as_bytes())?;
    write_atomic(&lines_path, summary.as_bytes())?;
    let count: usize = lines.iter().map(|l| l.transitions.len()).sum();
    let failed: usize = lines.iter().map(|l| l.failed).sum();
    say!(
        "{} lines in {:.1} s: {count} transitions, {failed} points not converged",
        lines.len(),
        started.elapsed().as_secs_f64()
    );
    say!(
        "transitions: {}\nper line:    {}",
        args.out.display(),
        lines_path.display()
    );
    Ok(())
}
