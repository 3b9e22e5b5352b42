//! The morphing solver: grids, kernels and columns cached and shared between threads,
//! fixed or automatic resolution, warm starts from any grid.

use super::column::{Column, MorphSolution};
use super::params::{MorphError, MorphParams};
use super::target::Target;
use crate::model::Resolution;
use crate::solver::AUTO_LADDER;
use crate::spectral::{Grid, lobatto_interpolate};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

const CACHE_COLUMNS: usize = 8;

/// Solves morphing problems for one target; `Sync`, so a landscape shares it.
///
/// ```
/// use elastica::Resolution;
/// use elastica::morph::{MorphParams, Morpher, Target};
/// let morpher = Morpher::new(Target::default(), Resolution::Auto);
/// // local sensing and actuation at unit gain reproduce the target exactly
/// let exact = MorphParams { k: 1.0, w: 0.0, ..MorphParams::default() };
/// assert!(morpher.solve_converged(&exact, None).unwrap().error < 1e-18);
/// // a kernel of width 0.1 with gain 1.5 does not
/// let blurred = MorphParams { k: 1.5, w: 0.1, ..MorphParams::default() };
/// assert!(morpher.solve_converged(&blurred, None).unwrap().error > 1e-3);
/// ```
#[derive(Debug)]
pub struct Morpher {
    target: Target,
    pub resolution: Resolution,
    grids: Mutex<HashMap<usize, Arc<Grid>>>,
    columns: Mutex<Vec<Arc<Column>>>,
}

impl Morpher {
    pub fn new(target: Target, resolution: Resolution) -> Self {
        Self {
            target,
            resolution,
            grids: Mutex::default(),
            columns: Mutex::default(),
        }
    }

    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The grid of degree `n` (shared).
    pub fn grid(&self, n: usize) -> Arc<Grid> {
        let mut grids = self.grids.lock().unwrap_or_else(|e| e.into_inner());
        grids
            .entry(n)
            .or_insert_with(|| Arc::new(Grid::new(n)))
            .clone()
    }

    /// The column of `p` on the grid of degree `n` (cached for the last few).
    pub fn column(&self, n: usize, p: &MorphParams) -> Result<Arc<Column>, MorphError> {
        p.validate()?;
        {
            let cache = self.columns.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(c) = cache.iter().find(|c| c.n() == n && c.matches(p)) {
                return Ok(c.clone());
            }
        }
        let grid = self.grid(n);
        let kappa_t = self.target.sample(grid.nodes())?;
        let column = Arc::new(Column::new(grid.clone(), p, kappa_t));
        let mut cache = self.columns.lock().unwrap_or_else(|e| e.into_inner());
        if cache.len() >= CACHE_COLUMNS {
            cache.remove(0);
        }
        cache.push(column.clone());
        Ok(column)
    }

    /// The column the resolution asks for: the fixed N, or the smallest ladder degree
    /// ≥ `from` whose kernels and profiles pass the test (the top rung when none does).
    pub fn column_for(&self, p: &MorphParams, from: usize) -> Result<Arc<Column>, MorphError> {
        let ladder: Vec<usize> = match self.resolution {
            Resolution::Fixed(n) => return self.column(n, p),
            Resolution::Auto => AUTO_LADDER.iter().copied().filter(|&n| n >= from).collect(),
        };
        let mut last: Option<Arc<Column>> = None;
        for &n in &ladder {
            // The kernels' boundary layers (width W at each end) need N·√W ≳ 14 on these
            // grids (measured: W = 0.0128 resolves at N = 128–160, W = 0.0063 at 192);
            // rungs below half of that cannot pass and are skipped unbuilt.
            let layer = [p.w, p.wa()]
                .into_iter()
                .filter(|&w| w > 0.0)
                .fold(f64::INFINITY, f64::min);
            if layer.is_finite() && (n as f64) * layer.sqrt() < 7.0 && n != *ladder.last().unwrap()
            {
                continue;
            }
            // far from the tolerance: skip rungs (the cost is in the last ones)
            if let Some(prev) = &last
                && prev.tail > 1e-6
                && n < 2 * prev.n()
                && n != *ladder.last().unwrap()
            {
                continue;
            }
            let c = self.column(n, p)?;
            if c.resolved() {
                return Ok(c);
            }
            last = Some(c);
        }
        match last {
            Some(c) => Ok(c),
            None => self.column(*AUTO_LADDER.last().unwrap(), p),
        }
    }

    /// The equilibrium at `p`, warm-started from `guess` (any grid). Under automatic
    /// resolution N climbs until θ passes the test too. Unconverged results are returned
    /// labelled (`converged == false`), never as values.
    pub fn solve(
        &self,
        p: &MorphParams,
        guess: Option<&MorphSolution>,
    ) -> Result<MorphSolution, MorphError> {
        self.solve_from(p, guess, 0)
    }

    /// [`Morpher::solve`] with automatic resolution starting at degree `from` (a hint
    /// from a neighbouring point; the ladder still climbs from there until resolved).
    pub fn solve_from(
        &self,
        p: &MorphParams,
        guess: Option<&MorphSolution>,
        from: usize,
    ) -> Result<MorphSolution, MorphError> {
        let mut column = self.column_for(p, from)?;
        // each finer rung starts from the coarser rung's answer (the same equilibrium),
        // or from the guess while none has converged
        let mut prev: Option<MorphSolution> = None;
        let mut failures = 0;
        loop {
            let from_sol = prev.as_ref().or(guess);
            let warm = from_sol.map(|g| onto(&g.theta, g.column.grid.nodes(), column.grid.nodes()));
            let sol = column.solve(p.k, warm.as_deref());
            let next = AUTO_LADDER.iter().copied().find(|&m| m > column.n());
            let auto = self.resolution == Resolution::Auto;
            match next {
                Some(m) if auto && sol.converged && !sol.resolved() => {
                    prev = Some(sol);
                    column = self.column(m, p)?;
                }
                // Newton may fail on a grid too coarse for the shape: two finer tries
                Some(m) if auto && !sol.converged && prev.is_none() && failures < 2 => {
                    failures += 1;
                    column = self.column(m, p)?;
                }
                _ => {
                    return Ok(if sol.converged {
                        sol
                    } else {
                        prev.unwrap_or(sol)
                    });
                }
            }
        }
    }

    /// Like [`Morpher::solve`], but an unconverged result is an error.
    pub fn solve_converged(
        &self,
        p: &MorphParams,
        guess: Option<&MorphSolution>,
    ) -> Result<MorphSolution, MorphError> {
        let sol = self.solve(p, guess)?;
        if sol.converged {
            Ok(sol)
        } else {
            Err(MorphError::NotConverged {
                g: p.g,
                k: p.k,
                w: p.w,
                n: sol.n(),
                residual: sol.residual,
            })
        }
    }
}

/// Values `f` on Lobatto nodes `from` interpolated onto `to` (a copy when they agree).
pub(crate) fn onto(f: &[f64], from: &[f64], to: &[f64]) -> Vec<f64> {
    if from.len() == to.len() {
        return f.to_vec();
    }
    to.iter()
        .map(|&t| lobatto_interpolate(from, f, t))
        .collect()
}
