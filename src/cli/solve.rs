//! `elastica solve`: one parameter point, reached from the straight rod by continuation
//! when needed.

use super::ModelArgs;
use crate::output::write_atomic;
use crate::solver::Solver;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SolveArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the nodal profiles s, x, y, θ, κ, S, m_a to this CSV file.
    #[arg(long)]
    pub shape: Option<PathBuf>,
}

pub fn run(args: &SolveArgs) -> Result<()> {
    let (params, resolution) = args.model.params()?;
    let mut solver = Solver::new(resolution);
    let (sol, report) = solver.reach(&params).with_context(|| {
        format!(
            "no equilibrium found at G = {}, A = {}, Ws = {}, Wa = {}",
            params.g, params.a, params.ws, params.wa
        )
    })?;
    if let Some(path) = &args.shape {
        write_atomic(path, sol.shape_csv().as_bytes())?;
    }
    let summary = sol.summary();
    if args.json {
        let value = serde_json::json!({ "solution": summary, "continuation": report });
        say!("{value}");
    } else {
        say!("regime      {} (tip: {})", summary.regime, summary.bc);
        say!("kappa0      {:.12}", summary.kappa0);
        say!("tip_y       {:.12}", summary.tip_y);
        say!("tip_x       {:.12}", summary.tip_x);
        say!("iterations  {}", summary.iterations);
        say!("residual    {:.3e}", summary.residual);
        say!(
            "N           {} (trailing coefficients {:.1e})",
            summary.n,
            summary.tail
        );
        if !report.direct {
            say!(
                "reached by continuation: {} G steps, {} gain steps, {} rejected",
                report.g_steps,
                report.gain_steps,
                report.rejected
            );
        }
        if let Some(path) = &args.shape {
            say!("shape       {}", path.display());
        }
    }
    Ok(())
}
