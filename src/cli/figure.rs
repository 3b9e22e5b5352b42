//! `elastica figure <name|all> --out DIR`: the paper's figures from this model's solvers,
//! each as DIR/<name>.png (the project's renderer) and DIR/<name>.csv (every number plotted).

use crate::figures::{FIGURES, FigureOptions, build, names};
use crate::output::write_atomic;
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct FigureArgs {
    /// A figure name (fig1a … sifig1), `all`, or `list`.
    pub name: String,
    /// Output folder for <name>.png and <name>.csv.
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
    /// PNG width in pixels.
    #[arg(long, default_value_t = 1600)]
    pub width: u32,
    /// PNG height in pixels.
    #[arg(long, default_value_t = 900)]
    pub height: u32,
    /// Kernel strength.
    #[arg(long, value_enum, default_value = "stated")]
    pub convention: super::values::ConventionArg,
    /// Write the CSV only (no GPU adapter needed).
    #[arg(long)]
    pub no_png: bool,
}

pub fn run(args: &FigureArgs) -> Result<()> {
    if args.name == "list" {
        for (n, what) in FIGURES {
            say!("{n}\t{what}");
        }
        return Ok(());
    }
    let opts = FigureOptions {
        convention: args.convention.into(),
    };
    let wanted: Vec<&str> = if args.name == "all" {
        names()
    } else {
        vec![args.name.as_str()]
    };
    // an unknown name fails before any work
    for n in &wanted {
        if !names().contains(n) {
            build(n, &opts)?;
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let bar = ProgressBar::new(wanted.len() as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} figures {elapsed} {msg}")
            .expect("valid template"),
    );
    let started = std::time::Instant::now();
    let figures: Vec<_> = wanted
        .par_iter()
        .map(|n| {
            let t = std::time::Instant::now();
            let f = build(n, &opts);
            bar.inc(1);
            bar.set_message(n.to_string());
            f.map(|f| (f, t.elapsed().as_secs_f64()))
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    for (fig, secs) in &figures {
        write_atomic(
            &args.out.join(format!("{}.csv", fig.name)),
            fig.csv().as_bytes(),
        )?;
        if !args.no_png {
            let png =
                crate::render::figure_png(fig, args.width, args.height).with_context(|| {
                    format!("drawing {} (use --no-png without a GPU adapter)", fig.name)
                })?;
            write_atomic(&args.out.join(format!("{}.png", fig.name)), &png)?;
        }
        say!("{}: {:.1} s — {}", fig.name, secs, fig.title);
    }
    say!(
        "wrote {} figure(s) to {} in {:.1} s",
        figures.len(),
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
