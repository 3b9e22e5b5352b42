//! `elastica phase`: transition points over a parameter grid (the paper's Fig. 2C / Fig. 3).

use super::values::{AlongArg, BcArg, ConventionArg, PhaseRegimeArg};
use crate::continuation::{LineResult, PhaseKind, PhaseSpec, Range, phase_csv};
use crate::model::Resolution;
use crate::output::write_atomic;
use anyhow::{Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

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
    /// Solve only part K of N of the grid lines (every N-th line from line K−1) and write
    /// OUT.part-K-of-N; `elastica merge OUT` then writes what one run would.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<super::shard::Shard>,
}

/// The companion of OUT: the per-line summary.
fn lines_path(out: &Path) -> PathBuf {
    out.with_extension("lines.csv")
}

/// Writes the transitions to `out` and the per-line summary beside it (atomically);
/// the same bytes whether the lines come from one run or from merged parts.
pub fn write_outputs(spec: &PhaseSpec, lines: &[LineResult], out: &Path) -> Result<PathBuf> {
    let (transitions, summary) = phase_csv(spec, lines);
    let head = format!("# kernel convention: {}\n", spec.convention);
    let path = lines_path(out);
    write_atomic(out, (head.clone() + &transitions).as_bytes())?;
    write_atomic(&path, (head + &summary).as_bytes())?;
    Ok(path)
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
    let target = args.shard.map_or(args.out.clone(), |s| s.path(&args.out));
    // Fail on an unwritable destination before any solving, without touching an
    // earlier result (it is replaced only when the new one is complete).
    check_writable(&target)?;
    let shard = args.shard;
    let total = match shard {
        Some(s) => (0..spec.line_count()).filter(|&i| s.owns(i)).count(),
        None => spec.line_count(),
    };
    let bar = ProgressBar::new(total as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} lines, {elapsed} elapsed, eta {eta}",
    )?);
    let started = std::time::Instant::now();
    let keep = |i: usize| shard.is_none_or(|s| s.owns(i));
    let indexed = spec.run_selected(&keep, &|| bar.inc(1))?;
    bar.finish_and_clear();
    if let Some(s) = shard {
        write_atomic(
            &target,
            super::shard::part_text(&spec, s, &indexed)?.as_bytes(),
        )?;
        say!(
            "part {} of {}: {} of {} lines in {:.1} s, written to {}",
            s.k,
            s.n,
            indexed.len(),
            spec.line_count(),
            started.elapsed().as_secs_f64(),
            target.display()
        );
        return Ok(());
    }
    let lines: Vec<LineResult> = indexed.into_iter().map(|(_, l)| l).collect();
    let lines_path = write_outputs(&spec, &lines, &args.out)?;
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

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The --out of the sharded runs (phase or morph-landscape): OUT.part-1-of-N …
    /// OUT.part-N-of-N beside it are joined into the same files, byte for byte, that one
    /// unsharded run writes.
    pub out: PathBuf,
}

pub fn merge(args: &MergeArgs) -> Result<()> {
    let parts = super::shard::find_parts(&args.out)?;
    match parts[0].kind.as_str() {
        "phase" => {}
        "morph-landscape" => return super::morph::merge_landscape(&args.out, &parts),
        other => bail!(
            "{}: parts of an unknown kind of grid {other:?}",
            parts[0].file.display()
        ),
    }
    let (spec, lines) = super::shard::merge_phase(&args.out, &parts)?;
    check_writable(&args.out)?;
    let summary = write_outputs(&spec, &lines, &args.out)?;
    let count: usize = lines.iter().map(|l| l.transitions.len()).sum();
    say!(
        "{} lines merged: {count} transitions\ntransitions: {}\nper line:    {}",
        lines.len(),
        args.out.display(),
        summary.display()
    );
    Ok(())
}
