//! The landscape's result files: landscape.csv, wstar.csv and fit.json, as text.

use super::landscape::Landscape;
use super::target::Target;

fn header(target: &Target, l: &Landscape) -> String {
    format!(
        "# shape error E = ∫|r − r_t|² ds of the rod morphed towards κ_t(s) = {target} \
         (tip {}); E is empty where Newton did not converge\n",
        l.spec.tip
    )
}

/// G, K, W, E, converged, resolved, N for every grid point of every landscape.
pub fn landscape_csv(target: &Target, results: &[Landscape]) -> String {
    let Some(first) = results.first() else {
        return String::new();
    };
    let mut out = header(target, first) + "G,K,W,E,converged,resolved,N,self_intersecting\n";
    for l in results {
        for p in &l.points {
            let e = if p.converged {
                format!("{:e}", p.error)
            } else {
                String::new()
            };
            out += &format!(
                "{},{},{},{e},{},{},{},{}\n",
                l.spec.g, p.k, p.w, p.converged, p.resolved, p.n, p.self_intersecting
            );
        }
    }
    out
}

/// G, K, W*, E_min, at_edge for every gain of every landscape.
pub fn wstar_csv(target: &Target, results: &[Landscape]) -> String {
    let Some(first) = results.first() else {
        return String::new();
    };
    let mut out = header(target, first)
        + "# W* = argmin_W E at each K, refined by Brent between grid neighbours; \
           at_edge: the minimum is at an end of the W axis (not refined, not fitted); \
           refined: false where the grid value is kept\n\
           G,K,W_star,E_min,at_edge,refined\n";
    for l in results {
        for w in &l.wstar {
            out += &format!(
                "{},{},{:e},{:e},{},{}\n",
                l.spec.g, w.k, w.w_star, w.e_min, w.at_edge, w.refined
            );
        }
    }
    out
}

/// The fits as JSON: one object, or an array of them when there are several G.
pub fn fit_json(results: &[Landscape]) -> serde_json::Value {
    let mut fits: Vec<serde_json::Value> = results
        .iter()
        .map(|l| {
            serde_json::json!({
                "G": l.spec.g,
                "model": "W* = c (K - K_star)^zeta, least squares in log W* with K_star free",
                "fit": l.fit,
            })
        })
        .collect();
    if fits.len() == 1 {
        fits.pop().unwrap()
    } else {
        serde_json::Value::Array(fits)
    }
}
