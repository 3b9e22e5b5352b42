//! The error landscape E(K, W) on a grid, in parallel over widths (each width's column
//! is built once and its gains are solved in order, warm-started), the optimal width
//! W*(K) refined between grid neighbours, and the power-law fit of W*.

use super::column::{MorphSolution, Workspace};
use super::fit::{PowerLawFit, fit_power_law, minimise_bracketed};
use super::params::{MorphError, MorphParams, MorphTip};
use super::solve::Morpher;
use crate::continuation::CancelToken;
use rayon::prelude::*;
use serde::Serialize;
use std::str::FromStr;

/// Evenly spaced values `start:end:count` (count ≥ 1; one value needs start = end).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Axis {
    pub start: f64,
    pub end: f64,
    pub count: usize,
}

impl Axis {
    pub fn new(start: f64, end: f64, count: usize) -> Self {
        Self { start, end, count }
    }

    pub fn values(&self) -> Vec<f64> {
        crate::continuation::grid(self.start, self.end, self.count)
    }

    /// Parses `start:end:count`; errors name `field`.
    pub fn parse(field: &'static str, text: &str) -> Result<Self, MorphError> {
        let bad = |message: String| MorphError::Axis { field, message };
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 3 {
            return Err(bad(format!("expected start:end:count, got {text:?}")));
        }
        let num = |s: &str| {
            f64::from_str(s.trim())
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("{s:?} is not a finite number (in {text:?})")))
        };
        let (start, end) = (num(parts[0])?, num(parts[1])?);
        let count: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad(format!("count {:?} is not a whole number", parts[2])))?;
        if count == 0 || count > 10_000 {
            return Err(bad(format!("count must lie in [1, 10000], got {count}")));
        }
        if count == 1 && start != end {
            return Err(bad("one value needs start = end".into()));
        }
        if count > 1 && start >= end {
            return Err(bad(format!("start {start} must be below end {end}")));
        }
        Ok(Self { start, end, count })
    }
}

/// What to compute.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LandscapeSpec {
    #[serde(rename = "G")]
    pub g: f64,
    #[serde(rename = "K")]
    pub k: Axis,
    #[serde(rename = "W")]
    pub w: Axis,
    /// Fixed actuation width (None: W_a = W at every point).
    #[serde(rename = "Wa")]
    pub wa: Option<f64>,
    pub tip: MorphTip,
}

/// One grid point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LandscapePoint {
    #[serde(rename = "K")]
    pub k: f64,
    #[serde(rename = "W")]
    pub w: f64,
    /// Shape error; NaN where Newton did not converge (never plotted as a value).
    #[serde(rename = "E")]
    pub error: f64,
    pub converged: bool,
    pub resolved: bool,
    #[serde(rename = "N")]
    pub n: usize,
    /// The achieved centreline passes through itself (no contact in this model).
    pub self_intersecting: bool,
}

/// The optimal width at one gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WStar {
    #[serde(rename = "K")]
    pub k: f64,
    #[serde(rename = "W_star")]
    pub w_star: f64,
    #[serde(rename = "E_min")]
    pub e_min: f64,
    /// The minimum lies at the edge of the W axis (not refined, not fitted).
    pub at_edge: bool,
    /// Refined by Brent between the grid neighbours (false: the grid value, because a
    /// cold solve at the grid minimum found another state than the landscape's).
    pub refined: bool,
}

/// The landscape, its W*(K) line and the fit.
#[derive(Debug, Clone, Serialize)]
pub struct Landscape {
    pub spec: LandscapeSpec,
    /// Row-major by width: `points[iw * k.count + ik]`.
    pub points: Vec<LandscapePoint>,
    pub wstar: Vec<WStar>,
    pub fit: Option<PowerLawFit>,
}

impl LandscapeSpec {
    fn params(&self, k: f64, w: f64) -> MorphParams {
        MorphParams {
            g: self.g,
            k,
            w,
            wa: self.wa,
            tip: self.tip,
        }
    }

    /// Checks every value the landscape will use.
    pub fn validate(&self) -> Result<(), MorphError> {
        let corners = [(self.k.start, self.w.start), (self.k.end, self.w.end)];
        for (k, w) in corners {
            self.params(k, w).validate()?;
        }
        Ok(())
    }
}

/// Solves one width's gains in order, each warm-started from the last converged one.
pub fn width_line(
    morpher: &Morpher,
    spec: &LandscapeSpec,
    w: f64,
    cancel: Option<&CancelToken>,
) -> Result<Vec<LandscapePoint>, MorphError> {
    let ks = spec.k.values();
    let mut column = morpher.column_for(&spec.params(ks[0], w), 0)?;
    let mut last: Option<MorphSolution> = None;
    let mut out = Vec::with_capacity(ks.len());
    let mut ws = Workspace::default();
    for &k in &ks {
        if cancel.is_some_and(CancelToken::is_cancelled) {
            return Err(MorphError::Cancelled);
        }
        let p = spec.params(k, w);
        let warm = last
            .as_ref()
            .filter(|l| l.n() == column.n())
            .map(|l| l.theta.as_slice());
        let mut sol = column.solve_in(k, warm, &mut ws);
        if !sol.converged || !sol.resolved() {
            // a finer grid (auto) or a cold start may still succeed
            let again = morpher.solve(&p, last.as_ref())?;
            if again.converged && (again.resolved() || !sol.converged) {
                column = again.column.clone();
                sol = again;
            }
        }
        out.push(LandscapePoint {
            k,
            w,
            error: if sol.converged { sol.error } else { f64::NAN },
            converged: sol.converged,
            resolved: sol.resolved(),
            n: sol.n(),
            self_intersecting: sol.converged && sol.crossing().is_some(),
        });
        if sol.converged {
            last = Some(sol);
        }
    }
    Ok(out)
}

/// The whole landscape; `progress(iw, line)` is called as each width finishes (in any
/// order); the result is the same whatever the thread count.
pub fn landscape(
    morpher: &Morpher,
    spec: &LandscapeSpec,
    progress: &(dyn Fn(usize, &[LandscapePoint]) + Sync),
    cancel: Option<&CancelToken>,
) -> Result<Landscape, MorphError> {
    spec.validate()?;
    let ws = spec.w.values();
    let lines: Vec<Vec<LandscapePoint>> = ws
        .par_iter()
        .enumerate()
        .map(|(iw, &w)| {
            let line = width_line(morpher, spec, w, cancel)?;
            progress(iw, &line);
            Ok(line)
        })
        .collect::<Result<_, MorphError>>()?;
    let points: Vec<LandscapePoint> = lines.into_iter().flatten().collect();
    finish(morpher, spec, points, cancel)
}

/// The landscape from all its points (row-major by width, as `width_line` makes them,
/// possibly on other machines): W*(K) refined and fitted.
pub fn finish(
    morpher: &Morpher,
    spec: &LandscapeSpec,
    points: Vec<LandscapePoint>,
    cancel: Option<&CancelToken>,
) -> Result<Landscape, MorphError> {
    spec.validate()?;
    let wstar = optimal_widths(morpher, spec, &points, cancel)?;
    let (kk, ww): (Vec<f64>, Vec<f64>) = wstar
        .iter()
        .filter(|w| !w.at_edge)
        .map(|w| (w.k, w.w_star))
        .unzip();
    Ok(Landscape {
        spec: *spec,
        points,
        fit: fit_power_law(&kk, &ww),
        wstar,
    })
}

/// W*(K) for every gain with a converged minimum: the grid argmin, refined by Brent
/// between its neighbours when it is interior.
pub fn optimal_widths(
    morpher: &Morpher,
    spec: &LandscapeSpec,
    points: &[LandscapePoint],
    cancel: Option<&CancelToken>,
) -> Result<Vec<WStar>, MorphError> {
    let (nk, nw) = (spec.k.count, spec.w.count);
    let ws = spec.w.values();
    let rows: Vec<Option<WStar>> = (0..nk)
        .into_par_iter()
        .map(|ik| {
            if cancel.is_some_and(CancelToken::is_cancelled) {
                return Err(MorphError::Cancelled);
            }
            let row: Vec<&LandscapePoint> = (0..nw).map(|iw| &points[iw * nk + ik]).collect();
            let Some(best) = (0..nw)
                .filter(|&i| row[i].converged && row[i].resolved)
                .min_by(|&a, &b| row[a].error.total_cmp(&row[b].error))
            else {
                return Ok(None);
            };
            let k = row[best].k;
            let ok = |i: usize| row[i].converged && row[i].resolved;
            let interior = best > 0 && best + 1 < nw && ok(best - 1) && ok(best + 1);
            let grid_value = |at_edge: bool| WStar {
                k,
                w_star: ws[best],
                e_min: row[best].error,
                at_edge,
                refined: false,
            };
            if !interior {
                return Ok(Some(grid_value(true)));
            }
            // every width in the bracket is resolved from the smallest neighbour's N up;
            // the best grid point's shape and factorisation start each solve (chord)
            let from = (best - 1..=best + 1).map(|i| row[i].n).min().unwrap_or(0);
            let base = morpher.solve_from(&spec.params(k, ws[best]), None, from)?;
            // the same state up to the resolution of E (another branch differs by far more)
            let same = (base.error - row[best].error).abs() <= 1e-8 * row[best].error + 1e-12;
            if !base.converged || !base.resolved() || !same {
                return Ok(Some(grid_value(false)));
            }
            let mut work = Workspace::default();
            let e = |w: f64| {
                let p = spec.params(k, w);
                let sol = match morpher.column_for(&p, from) {
                    Ok(c) if c.n() == base.n() => Ok(c.solve_in(k, Some(&base.theta), &mut work)),
                    Ok(_) => morpher.solve_from(&p, Some(&base), from),
                    Err(e) => Err(e),
                };
                match sol {
                    Ok(s) if s.converged && s.resolved() => s.error,
                    _ => f64::INFINITY,
                }
            };
            let tol = 1e-4 * (ws[best + 1] - ws[best - 1]);
            let (w_star, e_min) = minimise_bracketed(e, ws[best - 1], ws[best + 1], tol);
            if e_min > row[best].error {
                return Ok(Some(grid_value(false)));
            }
            Ok(Some(WStar {
                k,
                w_star,
                e_min,
                at_edge: false,
                refined: true,
            }))
        })
        .collect::<Result<_, MorphError>>()?;
    Ok(rows.into_iter().flatten().collect())
}
