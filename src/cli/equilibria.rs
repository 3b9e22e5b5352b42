//! `elastica equilibria`: every distinct equilibrium found at one point, with stability.

use super::ModelArgs;
use crate::continuation::equilibria;
use crate::output::num;
use crate::solver::Solver;
use anyhow::Result;
use clap::Args;

#[derive(Debug, Args)]
pub struct EquilibriaArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &EquilibriaArgs) -> Result<()> {
    let (p, resolution) = args.model.params()?;
    let mut solver = Solver::new(resolution);
    let found = equilibria(&mut solver, &p)?;
    if found.is_empty() {
        anyhow::bail!(
            "no equilibrium found at G = {}, A = {}, Ws = {}, Wa = {} ({} tip): deflated Newton \
             converged from none of its starts (try a larger --N, or follow a branch with sweep)",
            num(p.g),
            num(p.a),
            num(p.ws),
            num(p.wa),
            p.bc
        );
    }
    if args.json {
        let list: Vec<_> = found.iter().map(|e| e.summary()).collect();
        say!("{}", serde_json::to_string(&list)?);
        return Ok(());
    }
    say!(
        "{} {} found at G = {}, A = {}, Ws = {}, Wa = {} ({} tip) by deflated Newton from {} \
         starting shapes: a search, not a proof that no other exists",
        found.len(),
        if found.len() == 1 {
            "equilibrium"
        } else {
            "equilibria"
        },
        num(p.g),
        num(p.a),
        num(p.ws),
        num(p.wa),
        p.bc,
        crate::continuation::STARTING_SHAPES + 1
    );
    say!(
        "{:>14} {:>14} {:>14} {:>10} {:>9}  stability",
        "kappa0",
        "tip_y",
        "tip_x",
        "residual",
        "unstable"
    );
    for e in &found {
        let s = e.summary();
        let (u, label) = match s.unstable {
            Some(0) => ("0".to_string(), "stable"),
            Some(k) => (k.to_string(), "unstable"),
            None => ("?".to_string(), "unknown"),
        };
        say!(
            "{:>14.8} {:>14.8} {:>14.8} {:>10.2e} {:>9}  {label}",
            s.kappa0,
            s.tip_y,
            s.tip_x,
            s.residual,
            u
        );
    }
    Ok(())
}
