//! Where the rod goes when its equilibrium disappears: pseudo-transient continuation of
//! the overdamped dynamics ∂θ/∂t = R(θ) (backward Euler with a growing time step), from
//! the last shape to the nearest attracting equilibrium, then polished by Newton.
//!
//! The time step is capped: backward Euler with a large step damps unstable modes too
//! (|1/(1 − λΔt)| < 1 once λΔt > 2) and would settle on a saddle; with Δt ≤ 1 any mode
//! growing faster than rate 0 … 2 still grows, so the rod leaves saddles as it should.

use crate::model::Params;
use crate::solver::{Lu, Solution, Solver, System};

const MAX_STEPS: usize = 20_000;
const DT_MAX: f64 = 1.0;
/// Residual (2-norm) below which Newton finishes the job: far above rounding at any N.
const SETTLED: f64 = 1e-7;

/// Relaxes `start` under the parameters `p`; `None` when the dynamics do not settle.
pub fn relax(solver: &mut Solver, p: &Params, start: &Solution) -> Option<Solution> {
    let n = start.n;
    let op = solver.operator(n, p);
    let system = System::new(&op, p);
    let mut theta = start.theta.clone();
    let mut dt = 1e-2;
    let mut r = system.residual(&theta);
    let mut rnorm = norm(&r);
    for _ in 0..MAX_STEPS {
        if !rnorm.is_finite() {
            return None;
        }
        if rnorm < SETTLED {
            break;
        }
        let mut m = system.jacobian(&theta);
        for i in 0..=n {
            for j in 0..=n {
                m[(i, j)] = -m[(i, j)];
            }
            if i != 0 && i != n {
                m[(i, i)] += 1.0 / dt;
            }
        }
        let mut lu = Lu::from_owned(m);
        if lu.is_singular() {
            dt *= 0.5;
            continue;
        }
        let mut delta = r.clone();
        lu.solve_in_place(&mut delta);
        let trial: Vec<f64> = theta.iter().zip(&delta).map(|(t, d)| t + d).collect();
        let r_new = system.residual(&trial);
        let new_norm = norm(&r_new);
        if !new_norm.is_finite() || trial.iter().any(|t| t.abs() > 1e3) {
            dt *= 0.25;
            continue;
        }
        dt = (dt * 1.5).min(DT_MAX);
        theta = trial;
        r = r_new;
        rnorm = new_norm;
    }
    solver.solve_from_theta(n, p, theta).ok()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
