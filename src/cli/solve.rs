//! `elastica solve`: one parameter point, reached from the straight rod by continuation
//! when needed.

use super::ModelArgs;
use crate::output::{num, write_atomic};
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
    /// Exit 0 even when the solution fails the resolution test (it is still labelled).
    #[arg(long)]
    pub accept_under_resolved: bool,
}

/// The largest N at which `solve` classifies the stability of what it prints.
const STABILITY_MAX_N: usize = crate::solver::ALONE_MAX_N;

pub fn run(args: &SolveArgs) -> Result<()> {
    let (params, resolution) = args.model.params()?;
    let mut solver = Solver::new(resolution);
    let (sol, report) = solver.reach(&params).map_err(|e| {
        // the ramp from rest failing does not mean no equilibrium exists there
        let hint = match e {
            crate::solver::SolveError::ContinuationFailed { .. } => {
                " (`elastica equilibria` with the same arguments searches from other \
                 starting shapes, for states not connected to rest)"
            }
            _ => "",
        };
        anyhow::anyhow!(
            "no equilibrium reached at G = {}, A = {}, Ws = {}, Wa = {}: {e}{hint}",
            num(params.g),
            num(params.a),
            num(params.ws),
            num(params.wa)
        )
    })?;
    if let Some(path) = &args.shape {
        write_atomic(path, sol.shape_csv().as_bytes())?;
    }
    let summary = sol.summary();
    // the linear stability of what is printed: a full decomposition, O(N³), so only up
    // to STABILITY_MAX_N (about 1 s there)
    let stability = (sol.n <= STABILITY_MAX_N)
        .then(|| solver.stability_alone(&sol))
        .flatten();
    let followed = (!report.direct).then(|| match report.left_branch {
        None => "reached from the straight rod by ramping G with the feedback off, then the \
                 gain: this is the equilibrium connected to rest along that path; others may \
                 exist (elastica equilibria lists them, elastica sweep follows a branch)"
            .to_string(),
        Some((name, at)) => format!(
            "ramped from the straight rod (G with the feedback off, then the gain), but the \
             ramp's branch ended at {name} = {at:.10} (a fold: no step beyond it, down to 2^-30 \
             of the ramp, kept Newton on the branch and the shape within {} %), and this is \
             the equilibrium Newton found beyond it, on another branch, not one connected to \
             rest; elastica sweep shows where the rod goes",
            100.0 * crate::solver::MAX_STEP_CHANGE
        ),
    });
    if args.json {
        let value = serde_json::json!({
            "solution": summary,
            "continuation": report,
            "stability": stability,
            "branch": followed.as_deref().unwrap_or("Newton from the straight rod, every iteration reducing the residual, landing free of contact and self-crossing, with no saddle's determinant sign"),
        });
        say!("{value}");
    } else {
        say!("regime      {} (tip: {})", summary.regime, summary.bc);
        say!("kappa0      {:.12}", summary.kappa0);
        say!("tip_y       {:.12}", summary.tip_y);
        say!("tip_x       {:.12}", summary.tip_x);
        say!(
            "stability   {}",
            match stability {
                Some(st) if st.unstable == 0 =>
                    format!("stable (leading growth rate {:.6e})", st.leading),
                Some(st) => format!(
                    "UNSTABLE: {} growing mode{} (leading growth rate {:.6e})",
                    st.unstable,
                    if st.unstable == 1 { "" } else { "s" },
                    st.leading
                ),
                None if sol.n > STABILITY_MAX_N => format!(
                    "not classified at N = {} (a full decomposition above N = {STABILITY_MAX_N} \
                     is too slow for one point; `elastica sweep` classifies along a branch)",
                    sol.n
                ),
                None => "not classified (the eigenvalue solver failed or the boundary rows \
                         are degenerate)"
                    .to_string(),
            }
        );
        say!("iterations  {}", summary.iterations);
        say!("residual    {:.3e}", summary.residual);
        let test = match (sol.touching(), sol.n_check) {
            (true, Some(d)) => format!(
                "touching: κ0, tip change by at most {d:.1e} on the next {} finer grids (tolerance {:.0e})",
                crate::solver::CONTACT_RUNGS,
                crate::solver::CONTACT_N_TOL
            ),
            (true, None) => "touching: not compared with a finer grid".to_string(),
            (false, _) => format!("trailing coefficients {:.1e}", summary.tail),
        };
        say!(
            "N           {} ({test}, kernel quadrature {:.1e}): {}",
            summary.n,
            summary.kernel_error,
            if summary.resolved {
                "resolved"
            } else {
                "UNDER-RESOLVED"
            }
        );
        match (&summary.contact, summary.crossing) {
            (_, Some(c)) => say!(
                "shape       PASSES THROUGH ITSELF at s = {:.4} and s = {:.4} ({}: not a physical state)",
                c.s1,
                c.s2,
                if params.h > 0.0 {
                    "through the contact penalty"
                } else {
                    "contact off, h = 0"
                }
            ),
            (Some(c), None) => {
                say!(
                    "contact     {} at h = {} (penalty k̂ = {:e}, deepest penetration {:.2e} = {:.2} % of h{}), total force {:.6}",
                    if c.penetrating() {
                        "PENETRATING"
                    } else {
                        "rests on itself"
                    },
                    c.h,
                    c.stiffness,
                    c.penetration,
                    100.0 * c.penetration / c.h,
                    if c.penetrating() {
                        ", above the 1 % tolerance"
                    } else {
                        ""
                    },
                    c.force()
                );
                for z in &c.zones {
                    say!(
                        "  {} s ∈ [{:.4}, {:.4}] at ({:.4}, {:.4}), force ({:.6}, {:.6})",
                        if z.wall { "wall " } else { "touch" },
                        z.s_from,
                        z.s_to,
                        z.x,
                        z.y,
                        z.fx,
                        z.fy
                    );
                }
            }
            (None, None) => say!(
                "shape       free of self-contact (smallest gap {:.4}{})",
                summary.min_gap,
                if params.h > 0.0 {
                    format!(", thickness h = {}", params.h)
                } else {
                    ", contact off".to_string()
                }
            ),
        }
        if let Some(text) = followed {
            say!(
                "reached by continuation ({} G steps, {} gain steps, {} rejected): {text}",
                report.g_steps,
                report.gain_steps,
                report.rejected
            );
        }
        if let Some(path) = &args.shape {
            say!("profiles    {}", path.display());
        }
    }
    if !summary.resolved && !args.accept_under_resolved {
        return Err(crate::solver::SolveError::Unresolved {
            n: summary.n,
            tail: summary.tail,
            tol: crate::solver::AUTO_TAIL_TOL,
        })
        .context(format!(
            "the solution is under-resolved (kernel quadrature error {:.1e}, tolerance {:.0e}); use --N auto or a larger N, or --accept-under-resolved to keep it",
            summary.kernel_error,
            crate::solver::AUTO_KERNEL_TOL
        ));
    }
    Ok(())
}
