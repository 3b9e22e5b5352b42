//! `elastica phase`: transition points over a parameter grid (the paper's Fig. 2C / Fig. 3).

use super::values::{AlongArg, BcArg, ConventionArg, PhaseRegimeArg};
use crate::continuation::{PhaseKind, PhaseSpec, Range, phase_csv};
use crate::model::Resolution;
use crate::output::write_atomic;
use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct PhaseArgs {
    /// Which diagram.
    #[arg(long, value_enum, default_value = "mixed")]
    pub regime: PhaseRegimeArg,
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
    /// Axis each line is continued along.
    #[arg(long, value_enum, default_value = "G")]
    pub along: AlongArg,
    /// Tip condition.
    #[arg(long, value_enum, default_value = "paper")]
    pub bc: BcArg,
    /// Chebyshev degree N in [8, 2048], or auto.
    #[arg(long = "N", value_name = "N|auto", default_value = "auto", value_parser = super::values::resolution)]
    pub n: Resolution,
    /// Kernel strength.
    #[arg(long, value_enum, default_value = "stated")]
    pub convention: ConventionArg,
    /// Transition points are written here; the per-line summary beside it (.lines.csv).
    #[arg(long, default_value = "phase.csv")]
    pub out: PathBuf,
}

pub fn spec(args: &PhaseArgs) -> Result<PhaseSpec> {
    let (kind, w, gain) = match args.regime {
        PhaseRegimeArg::Mixed => (
            PhaseKind::Mixed,
            Range::parse("W", &args.w)?,
            Range::parse("AoverW", &args.a_over_w)?,
        ),
        PhaseRegimeArg::Nonlocal => (
            PhaseKind::Nonlocal { ws: args.ws },
            Range::parse("Wa", &args.wa)?,
            Range::parse("AoverWsWa", &args.a_over_wswa)?,
        ),
    };
    let spec = PhaseSpec {
        kind,
        g: Range::parse("G", &args.g)?,
        w,
        gain,
        along: args.along.into(),
        bc: args.bc.into(),
        resolution: args.n,
        convention: args.convention.into(),
    };
    spec.validate()?;
    Ok(spec)
}

pub fn run(args: &PhaseArgs) -> Result<()> {
    let spec = spec(args)?;
    let lines_path = args.out.with_extension("lines.csv");
    // Fail on an unwritable destination before any solving, without touching an
    // earlier result (it is replaced only when the new one is complete).
    check_writable(&args.out)?;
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

/// Whether a file can be created beside `path` (the earlier file, if any, is kept).
fn check_writable(path: &std::path::Path) -> Result<()> {
    if path.is_dir() {
        anyhow::bail!("--out {} is a folder; give a file name", path.display());
    }
    let probe = crate::output::temp_name(path);
    std::fs::write(&probe, b"")
        .map_err(|e| anyhow::anyhow!("cannot write beside {}: {e}", path.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}
