//! `elastica replay`: the published fixed-point iteration replayed along a sweep, beside
//! the true equilibria (replay.csv and replay.png).

use crate::continuation::{Range, SweepParam};
use crate::model::Params;
use crate::output::write_atomic;
use crate::replay::{ReplayOptions, replay, replay_csv, replay_figure};
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Gravito-bending number G.
    #[arg(long = "G", default_value_t = 8.0, allow_negative_numbers = true)]
    pub g: f64,
    /// Sensing width W_s.
    #[arg(long = "W", default_value_t = 0.22)]
    pub w: f64,
    /// Actuation width W_a.
    #[arg(long = "Wa", default_value_t = 0.0)]
    pub wa: f64,
    /// The gain path from:to:count.
    #[arg(long = "A", default_value = "0:1.6:33", allow_hyphen_values = true)]
    pub a: String,
    /// Fixed-point iterations per point at most.
    #[arg(long, default_value_t = 1000)]
    pub iterations: usize,
    /// Degree of the replay grid.
    #[arg(long = "N", default_value_t = 32)]
    pub n: usize,
    /// Kernel strength (the published iteration used paper).
    #[arg(long, value_enum, default_value = "paper")]
    pub convention: super::values::ConventionArg,
    /// Output folder for replay.csv and replay.png.
    #[arg(long, default_value = "replay")]
    pub out: PathBuf,
    /// Write the CSV only (no GPU adapter needed).
    #[arg(long)]
    pub no_png: bool,
}

pub fn run(args: &ReplayArgs) -> Result<()> {
    let range = Range::parse("A", &args.a)?;
    if !(8..=512).contains(&args.n) {
        anyhow::bail!("--N must lie in [8, 512], got {}", args.n);
    }
    if args.iterations == 0 || args.iterations > 1_000_000 {
        anyhow::bail!(
            "--iterations must lie in [1, 1000000], got {}",
            args.iterations
        );
    }
    let base =
        Params::kernel(args.g, range.from, args.w, args.wa).with_convention(args.convention.into());
    base.validate()?;
    let opts = ReplayOptions {
        iterations: args.iterations,
        n: args.n,
        ..ReplayOptions::default()
    };
    let points = replay(&base, SweepParam::A, &range.values(), &opts);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    write_atomic(
        &args.out.join("replay.csv"),
        replay_csv(&base, SweepParam::A, &opts, &points).as_bytes(),
    )?;
    if !args.no_png {
        let fig = replay_figure(&base, SweepParam::A, &opts, &points);
        write_atomic(
            &args.out.join("replay.png"),
            &crate::render::figure_png(&fig, 1800, 700)?,
        )?;
    }
    let stuck = points.iter().filter(|p| !p.converged).count();
    say!(
        "{} points: the iteration converged at {}, not at {} (those replayed states are not equilibria); wrote {}",
        points.len(),
        points.len() - stuck,
        stuck,
        args.out.display()
    );
    Ok(())
}
