//! All equilibria at one parameter point: deflated Newton (Farrell, Birkisson & Funke,
//! SIAM J. Sci. Comput. 2015) from a family of starting shapes. Each root found is divided
//! out of the residual, so Newton from the same start is pushed to a different root.

use crate::model::{Params, Resolution};
use crate::solver::{Lu, Solution, SolveError, Solver, Stability, System};
use serde::Serialize;

/// One equilibrium with its linear stability.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    pub solution: Solution,
    pub stability: Option<Stability>,
}

impl Equilibrium {
    pub fn summary(&self) -> EquilibriumSummary {
        let sol = &self.solution;
        let contact = sol.summary();
        EquilibriumSummary {
            kappa0: sol.kappa0,
            tip_y: sol.tip_y,
            tip_x: sol.tip_x,
            residual: sol.residual,
            n: sol.n,
            unstable: self.stability.map(|s| s.unstable),
            leading: self.stability.map(|s| s.leading),
            resolved: sol.resolved(),
            tail: sol.tail,
            kernel_error: sol.kernel_error,
            contact_checked: sol.n_check.is_some(),
            self_intersecting: contact.self_intersecting,
            touching: sol.touching(),
            penetrating: contact.penetrating,
        }
    }
}

impl EquilibriumSummary {
    /// A touching root of the search, never compared with a finer grid: its resolution
    /// is not known.
    pub fn contact_unchecked(&self) -> bool {
        self.touching && !self.contact_checked
    }

    /// Known to fail the resolution test at its N.
    pub fn under_resolved(&self) -> bool {
        !self.resolved && !self.contact_unchecked()
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct EquilibriumSummary {
    pub kappa0: f64,
    pub tip_y: f64,
    pub tip_x: f64,
    pub residual: f64,
    #[serde(rename = "N")]
    pub n: usize,
    pub unstable: Option<usize>,
    pub leading: Option<f64>,
    /// Passed the resolution test at N (a touching state only once compared with a finer
    /// grid, which the search does not do).
    pub resolved: bool,
    /// Trailing Chebyshev coefficients relative to the largest.
    pub tail: f64,
    /// Quadrature error of the kernels on this grid.
    pub kernel_error: f64,
    /// A touching state was compared with finer grids (then `resolved` says how it
    /// fared); the search's own roots are not.
    pub contact_checked: bool,
    /// The centreline crosses itself: a root of the equations, not a state of a real rod.
    pub self_intersecting: bool,
    /// The rod rests on itself or the wall (contact on).
    pub touching: bool,
    /// Deeper than 1 % of h into itself: the penalty, not the rod, holds it.
    pub penetrating: bool,
}

const POWER: f64 = 2.0;
const SHIFT: f64 = 1.0;
const MAX_ITERATIONS: usize = 80;
const ROOTS_PER_START: usize = 6;
/// Two equilibria closer than this (CC-weighted L² norm of θ) are the same.
const DISTINCT: f64 = 1e-6;

/// Every distinct equilibrium found at `p`, sorted by κ0. The search runs on the solver's
/// fixed N, or under `auto` on the N chosen for the continuation solution; under `auto`
/// each root free of contact that fails the resolution test there is then moved up the
/// ladder (`Solver::refine`), so its digits are the continuum model's. A touching root is
/// left on the search grid (comparing it with finer grids can take minutes where the
/// penalty holds it), and `Solution::resolved` says so.
pub fn equilibria(solver: &mut Solver, p: &Params) -> Result<Vec<Equilibrium>, SolveError> {
    p.validate()?;
    let first = solver.reach(p).ok().map(|(s, _)| s);
    let n = match (&first, solver.resolution) {
        (Some(s), _) => s.n,
        (None, Resolution::Fixed(n)) => n,
        (None, Resolution::Auto) => 64,
    };
    let mut found: Vec<Solution> = Vec::new();
    if let Some(s) = first {
        found.push(s);
    }
    let nodes = solver.grid(n).nodes().to_vec();
    for start in starting_shapes(&nodes) {
        for _ in 0..ROOTS_PER_START {
            let Some(theta) = deflated_newton(solver, p, start.clone(), &found) else {
                break;
            };
            match solver.solve_from_theta(n, p, theta) {
                Ok(sol) if found.iter().all(|f| distance(f, &sol.theta) > DISTINCT) => {
                    found.push(sol)
                }
                _ => break,
            }
        }
    }
    if solver.resolution == Resolution::Auto {
        let mut settled: Vec<Solution> = Vec::with_capacity(found.len());
        for sol in found {
            let sol = if sol.touching() || sol.resolved() {
                sol
            } else {
                // a finer grid that finds the root touching leaves it on the search grid
                // (labelled under-resolved): the climb under contact is the slow one
                let fine = solver.refine(sol.clone());
                if fine.touching() { sol } else { fine }
            };
            // two roots of the search grid may be one state on a finer one
            if settled.iter().all(|f| !same_state(f, &sol)) {
                settled.push(sol);
            }
        }
        found = settled;
    }
    found.sort_by(|a, b| a.kappa0.total_cmp(&b.kappa0));
    Ok(found
        .into_iter()
        .map(|solution| {
            // a full decomposition per state, O(N³): none above `ALONE_MAX_N`
            let stability = (solution.n <= crate::solver::ALONE_MAX_N)
                .then(|| solver.stability_alone(&solution))
                .flatten();
            Equilibrium {
                solution,
                stability,
            }
        })
        .collect())
}

/// How many starting shapes deflation tries (besides the state `reach` finds).
pub const STARTING_SHAPES: usize = 37;

/// Straight, sagging and curled shapes of several sizes, the first few free modes, and
/// shapes turned over near the clamp (`STARTING_SHAPES` in all).
fn starting_shapes(s: &[f64]) -> Vec<Vec<f64>> {
    let mut shapes = vec![vec![0.0; s.len()]];
    for c in [-20.0, -8.0, -3.0, 3.0, 8.0, 20.0] {
        shapes.push(
            s.iter()
                .map(|&t| c * (t * t / 2.0 - t * t * t / 6.0 - t / 2.0))
                .collect(),
        );
    }
    for k in 0..3 {
        let kk = (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2;
        for a in [-2.0, -1.0, 1.0, 2.0] {
            shapes.push(s.iter().map(|&t| a * libm::sin(kk * t)).collect());
        }
    }
    for a in [-5.0, 5.0] {
        shapes.push(s.iter().map(|&t| a * t).collect());
    }
    // turned over near the clamp by a quarter to a full turn and then hanging on, the
    // shapes a strong feedback bends over the top (at G = 40, A = −1, W_s = 0.05 with
    // the moment-free tip a stable one, κ0 = 7.447, was missed without them)
    for turn in [0.5, 0.75, 1.0, 1.5] {
        for sign in [-1.0, 1.0] {
            let a = sign * turn * std::f64::consts::TAU;
            for power in [2, 4] {
                shapes.push(
                    s.iter()
                        .map(|&t| a * (1.0 - (1.0 - t).powi(power)))
                        .collect(),
                );
            }
        }
    }
    debug_assert_eq!(shapes.len(), STARTING_SHAPES);
    shapes
}

/// One state: within `DISTINCT` on a common grid, or κ0, ỹ(1) and x̃(1) within it on two.
fn same_state(a: &Solution, b: &Solution) -> bool {
    if a.n == b.n {
        return distance(a, &b.theta) <= DISTINCT;
    }
    crate::solver::observable_change(a, b) <= DISTINCT
}

fn distance(sol: &Solution, theta: &[f64]) -> f64 {
    sol.weights()
        .iter()
        .zip(&sol.theta)
        .zip(theta)
        .map(|((w, a), b)| w * (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// Newton on M(θ)·R(θ) with M = Π (‖θ − r‖⁻ᵖ + σ). The step is the undeflated Newton step
/// scaled by 1 / (1 − ∇log M · δ), which is exact for this M.
fn deflated_newton(
    solver: &mut Solver,
    p: &Params,
    mut theta: Vec<f64>,
    roots: &[Solution],
) -> Option<Vec<f64>> {
    let n = theta.len() - 1;
    let op = solver.operator(n, p);
    let system = System::new(&op, p);
    let w = op.grid.weights().to_vec();
    let mut lu = Lu::from_owned(faer::Mat::identity(n + 1, n + 1));
    for _ in 0..MAX_ITERATIONS {
        let r = system.residual(&theta);
        let rnorm = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !rnorm.is_finite() {
            return None;
        }
        lu.refactor_with(|m| system.jacobian_into(&theta, m));
        if lu.is_singular() {
            return None;
        }
        let mut delta = r;
        lu.solve_in_place(&mut delta);
        delta.iter_mut().for_each(|d| *d = -*d);
        // ∇log M · δ = Σ_i −p ‖e_i‖^(−p−2) ⟨e_i, δ⟩_W / (‖e_i‖^(−p) + σ)
        let mut g_dot = 0.0;
        for root in roots {
            let e: Vec<f64> = theta.iter().zip(&root.theta).map(|(a, b)| a - b).collect();
            let e2: f64 = w.iter().zip(&e).map(|(w, e)| w * e * e).sum();
            if e2 == 0.0 {
                return None;
            }
            let en = e2.sqrt();
            let m = en.powf(-POWER) + SHIFT;
            let ed: f64 = w
                .iter()
                .zip(&e)
                .zip(&delta)
                .map(|((w, e), d)| w * e * d)
                .sum();
            g_dot += -POWER * en.powf(-POWER - 2.0) * ed / m;
        }
        let tau = 1.0 / (1.0 - g_dot);
        if !tau.is_finite() {
            return None;
        }
        let mut step: Vec<f64> = delta.iter().map(|d| tau * d).collect();
        let big = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if big > 2.0 {
            step.iter_mut().for_each(|v| *v *= 2.0 / big);
        }
        for (t, d) in theta.iter_mut().zip(&step) {
            *t += d;
        }
        if theta.iter().any(|t| t.abs() > 50.0) {
            return None;
        }
        if big < 1e-10 && rnorm < 1e-6 {
            return Some(theta);
        }
        if rnorm < 1e-9 {
            return Some(theta);
        }
    }
    None
}
