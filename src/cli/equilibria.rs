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
        "{:>14} {:>14} {:>14} {:>10} {:>5} {:>9}  {:<9} shape",
        "kappa0",
        "tip_y",
        "tip_x",
        "residual",
        "N",
        "unstable",
        "stability"
    );
    let summaries: Vec<_> = found.iter().map(|e| e.summary()).collect();
    for s in &summaries {
        let (u, label) = match s.unstable {
            Some(0) => ("0".to_string(), "stable"),
            Some(k) => (k.to_string(), "unstable"),
            None => ("?".to_string(), "unknown"),
        };
        say!(
            "{:>14.8} {:>14.8} {:>14.8} {:>10.2e} {:>5} {:>9}  {label:<9} {}",
            s.kappa0,
            s.tip_y,
            s.tip_x,
            s.residual,
            s.n,
            u,
            shape_words(s, p.h)
        );
    }
    let unresolved = summaries.iter().filter(|s| s.under_resolved()).count();
    if unresolved > 0 {
        say!(
            "  {unresolved} under-resolved at their N: their digits are not the continuum model's{}",
            if matches!(resolution, crate::model::Resolution::Auto) {
                " (refining them up the ladder did not resolve them)"
            } else {
                "; --N auto refines the ones free of contact"
            }
        );
    }
    if summaries
        .iter()
        .any(|s| s.unstable.is_none() && s.n > crate::solver::ALONE_MAX_N)
    {
        say!(
            "  stability \"unknown\" above N = {}: a full decomposition per state is too slow there",
            crate::solver::ALONE_MAX_N
        );
    }
    if summaries.iter().any(|s| s.contact_unchecked()) {
        say!(
            "  states marked \"not compared with a finer grid\" are the search's own roots on its grid; \
             `solve` or `sweep` near them resolves contact"
        );
    }
    Ok(())
}

/// What the shape is: resolved and free, or each thing that makes it less than a
/// resolved state of a real rod.
fn shape_words(s: &crate::continuation::EquilibriumSummary, h: f64) -> String {
    let mut words = Vec::new();
    if s.penetrating {
        words.push("penetrating (the penalty holds it, not the rod)".to_string());
    } else if s.touching {
        words.push("touching".to_string());
    }
    if s.self_intersecting {
        words.push(if h > 0.0 {
            "passes through itself: not a real rod".to_string()
        } else {
            "passes through itself (contact off): not a real rod".to_string()
        });
    }
    if s.contact_unchecked() {
        words.push("not compared with a finer grid".to_string());
    } else if s.under_resolved() {
        words.push(format!(
            "UNDER-RESOLVED (tail {:.1e}, kernel quadrature {:.1e})",
            s.tail, s.kernel_error
        ));
    }
    if words.is_empty() {
        "resolved, free".to_string()
    } else {
        words.join(", ")
    }
}
