//! The solver façade: grids and operators cached by (N, W_s, W_a), warm starts from any
//! grid, fixed or automatic resolution.

use super::dense::Lu;
use super::error::SolveError;
use super::newton::{NewtonOptions, NewtonRun, System};
use super::operator::Operator;
use super::solution::Solution;
use crate::model::{MAX_N, MIN_N, Params, Resolution};
use crate::spectral::{Grid, lobatto_interpolate};
use faer::Mat;
use std::collections::HashMap;
use std::sync::Arc;

/// Trailing-coefficient tolerance of automatic resolution.
pub const AUTO_TAIL_TOL: f64 = 1e-12;
/// Kernel quadrature tolerance of automatic resolution.
const AUTO_KERNEL_TOL: f64 = 1e-13;
/// Degrees tried by automatic resolution, smallest first.
const AUTO_LADDER: [usize; 16] = [
    24, 32, 48, 64, 96, 128, 160, 192, 256, 320, 384, 448, 512, 640, 768, 1024,
];
const CACHE_OPERATORS: usize = 8;

/// Owns the cached grids and operators; cheap to keep alive across many solves.
#[derive(Debug, Default)]
pub struct Solver {
    grids: HashMap<usize, Arc<Grid>>,
    operators: Vec<Arc<Operator>>,
    pub resolution: Resolution,
    pub newton: NewtonOptions,
    /// LU storage reused by every Newton step on a grid of the same size.
    workspace: Option<Lu>,
}

impl Solver {
    pub fn new(resolution: Resolution) -> Self {
        Self {
            resolution,
            ..Self::default()
        }
    }

    pub fn grid(&mut self, n: usize) -> Arc<Grid> {
        self.grids
            .entry(n)
            .or_insert_with(|| Arc::new(Grid::new(n)))
            .clone()
    }

    /// The cached operator for (N, W_s, W_a), built on first use.
    pub fn operator(&mut self, n: usize, p: &Params) -> Arc<Operator> {
        let (ws, wa) = if p.global { (0.0, 0.0) } else { (p.ws, p.wa) };
        if let Some(pos) = self.operators.iter().position(|o| o.matches(n, ws, wa)) {
            let op = self.operators.remove(pos);
            self.operators.push(op.clone());
            return op;
        }
        let grid = self.grid(n);
        let op = Arc::new(Operator::new(grid, ws, wa));
        if self.operators.len() >= CACHE_OPERATORS {
            self.operators.remove(0);
        }
        self.operators.push(op.clone());
        op
    }

    /// Solves at `params` from `guess` (any grid) or from the straight rod θ = 0.
    pub fn solve(
        &mut self,
        params: &Params,
        guess: Option<&Solution>,
    ) -> Result<Solution, SolveError> {
        params.validate()?;
        match self.resolution.validated()? {
            Resolution::Fixed(n) => self.solve_on(n, params, guess),
            Resolution::Auto => self.solve_auto(params, guess),
        }
    }

    /// Newton on the grid of degree `n`, warm-started from `guess` (interpolated if it
    /// lives on another grid) or from θ = 0.
    pub fn solve_on(
        &mut self,
        n: usize,
        params: &Params,
        guess: Option<&Solution>,
    ) -> Result<Solution, SolveError> {
        if !(MIN_N..=MAX_N).contains(&n) {
            return Err(crate::model::ParamError::NOutOfRange(n).into());
        }
        let theta0 = match guess {
            Some(g) if g.n == n => g.theta.clone(),
            Some(g) => self
                .grid(n)
                .nodes()
                .iter()
                .map(|&t| lobatto_interpolate(&g.s, &g.theta, t))
                .collect(),
            None => vec![0.0; n + 1],
        };
        self.solve_from_theta(n, params, theta0)
    }

    /// Newton from nodal values `theta0` on the grid of degree `n` = `theta0.len() − 1`.
    pub fn solve_from_theta(
        &mut self,
        n: usize,
        params: &Params,
        theta0: Vec<f64>,
    ) -> Result<Solution, SolveError> {
        params.validate()?;
        if !(MIN_N..=MAX_N).contains(&n) || theta0.len() != n + 1 {
            return Err(crate::model::ParamError::NOutOfRange(n).into());
        }
        let op = self.operator(n, params);
        let system = System::new(&op, params);
        let mut lu = match self.workspace.take() {
            Some(lu) if lu.dim() == n + 1 => lu,
            _ => Lu::from_owned(Mat::identity(n + 1, n + 1)),
        };
        let NewtonRun {
            theta,
            iterations,
            history,
            converged,
            det_sign,
        } = system.newton(theta0, &self.newton, &mut lu);
        self.workspace = Some(lu);
        if !converged {
            let residual = history.last().copied().unwrap_or(f64::NAN);
            return Err(SolveError::NotConverged {
                n,
                iterations,
                residual,
            });
        }
        let mut sol = Solution::build(*params, &op, theta, iterations, history);
        sol.det_sign = det_sign;
        Ok(sol)
    }

    /// Wraps nodal values that another method (e.g. a bordered corrector) already
    /// converged into a `Solution`, without further Newton steps.
    pub fn assemble(
        &mut self,
        params: &Params,
        theta: Vec<f64>,
        iterations: usize,
        residual: f64,
    ) -> Solution {
        let n = theta.len() - 1;
        let op = self.operator(n, params);
        Solution::build(*params, &op, theta, iterations, vec![residual])
    }

    /// Grows N along the ladder until the kernels and the solution are resolved.
    fn solve_auto(
        &mut self,
        params: &Params,
        guess: Option<&Solution>,
    ) -> Result<Solution, SolveError> {
        let mut last: Option<Solution> = None;
        let mut last_err = None;
        for &n in &AUTO_LADDER {
            if self.operator(n, params).kernel_error > AUTO_KERNEL_TOL && n < MAX_N {
                continue;
            }
            let start = last.as_ref().or(guess);
            match self.solve_on(n, params, start) {
                Ok(sol) => {
                    if sol.tail <= AUTO_TAIL_TOL {
                        return Ok(sol);
                    }
                    last = Some(sol);
                }
                Err(e) => last_err = Some(e),
            }
        }
        match (last, last_err) {
            (Some(sol), _) => Err(SolveError::Unresolved {
                n: sol.n,
                tail: sol.tail,
                tol: AUTO_TAIL_TOL,
            }),
            (None, Some(e)) => Err(e),
            (None, None) => Err(SolveError::Unresolved {
                n: MAX_N,
                tail: f64::NAN,
                tol: AUTO_TAIL_TOL,
            }),
        }
    }
}
