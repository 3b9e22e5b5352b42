//! One morphing problem on one grid for fixed (G, W, W_a, tip, target): everything that
//! does not depend on the gain K, computed once, and Newton for the equilibrium at a K.
//!
//! Sensing κ̃ = K_s κ_t and θ̃ = ∫₀ˢ κ̃. The ideal feedback is the moment that makes the
//! sensed shape an equilibrium with a moment-free tip,
//! F(s) = −∫ₛ¹ G(1 − s′) cos θ̃(s′) ds′ − κ̃(s); the actuators apply m̃_a = K K_a F. The
//! achieved shape solves θ′ + m̃_a + ∫ₛ¹ G(1 − s′) cos θ ds′ = 0 with θ(0) = 0, written
//! here in the second-order form θ″ − G(1 − s) cos θ + m̃_a′ = 0 with the tip row
//! θ′(1) + m̃_a(1) = 0 (free) or θ(1) = θ̃(1) (pinned, for comparison only).

use super::params::{MorphParams, MorphTip};
use crate::model::convolve;
use crate::solver::{AUTO_KERNEL_TOL, AUTO_TAIL_TOL, Crossing, Lu, SAMPLES, can_cross, crossing};
use crate::spectral::{Grid, tail_size};
use faer::Mat;
use serde::Serialize;
use std::sync::Arc;

/// The K-independent part of a morphing problem on one grid.
#[derive(Debug)]
pub struct Column {
    pub grid: Arc<Grid>,
    pub g: f64,
    pub w: f64,
    pub wa: f64,
    pub tip: MorphTip,
    /// Target curvature, angle and centreline at the nodes.
    pub kappa_t: Vec<f64>,
    pub theta_t: Vec<f64>,
    pub x_t: Vec<f64>,
    pub y_t: Vec<f64>,
    /// Sensed curvature κ̃ and angle θ̃.
    pub sensed: Vec<f64>,
    pub theta_sensed: Vec<f64>,
    /// Ideal feedback F and the actuation per unit gain K_a F.
    pub feedback: Vec<f64>,
    pub actuation: Vec<f64>,
    d_actuation: Vec<f64>,
    load: Vec<f64>,
    /// Worst quadrature error of the kernels on constants.
    pub kernel_error: f64,
    /// Worst relative Chebyshev tail of κ_t, κ̃ and K_a F.
    pub tail: f64,
}

/// A factorisation kept between solves of one landscape line (chord iterations).
#[derive(Debug, Default)]
pub struct Workspace {
    lu: Option<Lu>,
    /// Jacobians factored so far.
    pub factorisations: usize,
}

/// The equilibrium reached at one (K, W) and how far it is from the target.
#[derive(Debug, Clone)]
pub struct MorphSolution {
    pub params: MorphParams,
    pub column: Arc<Column>,
    pub theta: Vec<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// m̃_a = K K_a F at the nodes.
    pub moment: Vec<f64>,
    /// Shape error E = ∫₀¹ |r − r_t|² ds.
    pub error: f64,
    pub kappa0: f64,
    pub x1: f64,
    pub y1: f64,
    pub converged: bool,
    pub iterations: usize,
    /// ‖R‖∞ of the collocation equations at the returned θ.
    pub residual: f64,
    /// Worst relative tail of θ and the column's profiles.
    pub tail: f64,
}

/// What `elastica morph --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct MorphSummary {
    #[serde(rename = "G")]
    pub g: f64,
    #[serde(rename = "K")]
    pub k: f64,
    #[serde(rename = "W")]
    pub w: f64,
    #[serde(rename = "Wa")]
    pub wa: f64,
    pub tip: MorphTip,
    #[serde(rename = "E")]
    pub error: f64,
    pub kappa0: f64,
    pub x1: f64,
    pub y1: f64,
    pub converged: bool,
    pub resolved: bool,
    #[serde(rename = "N")]
    pub n: usize,
    pub iterations: usize,
    pub residual: f64,
    pub tail: f64,
    pub kernel_error: f64,
    /// The achieved centreline passes through itself (no contact in this model).
    pub self_intersecting: bool,
}

impl Column {
    /// Builds the column from κ_t at the nodes; the kernels are applied by
    /// [`crate::model::convolve`] (no matrix where Clenshaw–Curtis suffices).
    pub fn new(grid: Arc<Grid>, p: &MorphParams, kappa_t: Vec<f64>) -> Self {
        let s = grid.nodes();
        let load: Vec<f64> = s.iter().map(|s| p.g * (1.0 - s)).collect();
        let theta_t = grid.cumulative(&kappa_t);
        let (x_t, y_t) = centreline(&grid, &theta_t);
        let (mut sensed, err_s) = convolve(&grid, p.w, &[&kappa_t]);
        let sensed = sensed.pop().unwrap_or_default();
        let theta_sensed = grid.cumulative(&sensed);
        let gravity: Vec<f64> = theta_sensed
            .iter()
            .zip(&load)
            .map(|(t, q)| q * libm::cos(*t))
            .collect();
        let to_tip = from_tip(&grid, &gravity);
        let feedback: Vec<f64> = to_tip.iter().zip(&sensed).map(|(a, k)| -a - k).collect();
        let (mut actuation, err_a) = convolve(&grid, p.wa(), &[&feedback]);
        let actuation = actuation.pop().unwrap_or_default();
        let kernel_error = err_s.max(err_a);
        let d_actuation = grid.derivative(&actuation);
        let tail = [&kappa_t, &sensed, &actuation]
            .iter()
            .map(|f| tail_size(&grid.coefficients(f)))
            .fold(0.0, f64::max);
        Self {
            grid,
            g: p.g,
            w: p.w,
            wa: p.wa(),
            tip: p.tip,
            kappa_t,
            theta_t,
            x_t,
            y_t,
            sensed,
            theta_sensed,
            feedback,
            actuation,
            d_actuation,
            load,
            kernel_error,
            tail,
        }
    }

    /// Degree N of the grid.
    pub fn n(&self) -> usize {
        self.grid.degree()
    }

    /// Whether this column's kernels and profiles pass the resolution test.
    pub fn resolved(&self) -> bool {
        self.kernel_error <= AUTO_KERNEL_TOL && self.tail <= AUTO_TAIL_TOL
    }

    /// True when the column was built for these parameters (any K).
    pub fn matches(&self, p: &MorphParams) -> bool {
        self.g.to_bits() == p.g.to_bits()
            && self.w.to_bits() == p.w.to_bits()
            && self.wa.to_bits() == p.wa().to_bits()
            && self.tip == p.tip
    }

    /// R(θ) at gain k, with the clamp and tip rows in place of the end rows.
    pub fn residual(&self, k: f64, theta: &[f64]) -> Vec<f64> {
        let n = theta.len() - 1;
        let mut r = crate::spectral::mat_vec(self.grid.d2(), theta);
        for i in 0..=n {
            r[i] += k * self.d_actuation[i] - self.load[i] * libm::cos(theta[i]);
        }
        r[0] = theta[0];
        r[n] = match self.tip {
            MorphTip::Free => {
                let d = self.grid.d1();
                (0..=n).map(|j| d[(n, j)] * theta[j]).sum::<f64>() + k * self.actuation[n]
            }
            MorphTip::Pinned => theta[n] - self.theta_sensed[n],
        };
        r
    }

    fn jacobian_into(&self, theta: &[f64], j: &mut Mat<f64>) {
        let n = theta.len() - 1;
        j.copy_from(self.grid.d2());
        for i in 0..=n {
            j[(i, i)] += self.load[i] * libm::sin(theta[i]);
        }
        let d = self.grid.d1();
        for c in 0..=n {
            j[(0, c)] = if c == 0 { 1.0 } else { 0.0 };
            j[(n, c)] = match self.tip {
                MorphTip::Free => d[(n, c)],
                MorphTip::Pinned => {
                    if c == n {
                        1.0
                    } else {
                        0.0
                    }
                }
            };
        }
    }

    /// Newton's method at gain k from `theta0` (the sensed shape when None). A
    /// factorisation already in `ws` (same size: same grid, G and tip in a landscape) is
    /// used as a chord while it contracts by at least 0.2 per step; otherwise, and after
    /// a step that grew, the Jacobian is refactored at the current iterate.
    fn newton(
        &self,
        k: f64,
        theta0: Option<&[f64]>,
        ws: &mut Workspace,
    ) -> (Vec<f64>, bool, usize) {
        let dim = self.grid.len();
        let mut theta = theta0.map_or_else(|| self.theta_sensed.clone(), <[f64]>::to_vec);
        theta[0] = 0.0;
        let mut stale = ws.lu.as_ref().is_some_and(|lu| lu.dim() == dim);
        if !stale {
            ws.lu = Some(Lu::from_owned(Mat::identity(dim, dim)));
            ws.factorisations += 1;
            stale = false;
            let lu = ws.lu.as_mut().unwrap();
            lu.refactor_with(|m| self.jacobian_into(&theta, m));
        }
        let lu = ws.lu.as_mut().unwrap();
        let n = dim as f64;
        let floor = (f64::EPSILON * n * n).max(1e-12);
        let mut prev_step = f64::INFINITY;
        let mut iterations = 0;
        while iterations < 60 {
            iterations += 1;
            let mut delta = self.residual(k, &theta);
            lu.solve_in_place(&mut delta);
            let step = crate::solver::inf_norm(&delta);
            let rate = step / prev_step;
            if stale && (!step.is_finite() || (prev_step.is_finite() && rate > 0.2) || step > 1.0) {
                // the old factorisation no longer pays: Newton from here
                lu.refactor_with(|m| self.jacobian_into(&theta, m));
                ws.factorisations += 1;
                stale = false;
                prev_step = f64::INFINITY;
                continue;
            }
            for (t, d) in theta.iter_mut().zip(&delta) {
                *t -= d;
            }
            let size = crate::solver::inf_norm(&theta).max(1.0);
            if !step.is_finite() || size > 1e4 {
                return (theta, false, iterations);
            }
            if step <= 1e-12 * size
                || (prev_step.is_finite() && rate < 0.1 && rate * step <= 1e-12 * size)
                || (step <= floor * size && rate > 0.5)
            {
                return (theta, true, iterations);
            }
            prev_step = step;
            if !stale {
                lu.refactor_with(|m| self.jacobian_into(&theta, m));
                ws.factorisations += 1;
            }
        }
        (theta, false, iterations)
    }

    /// The equilibrium at gain k. Newton from `guess` (or the sensed shape); when that
    /// fails, a continuation in K from 1, where the sensed shape is close to the answer.
    pub fn solve(self: &Arc<Self>, k: f64, guess: Option<&[f64]>) -> MorphSolution {
        self.solve_in(k, guess, &mut Workspace::default())
    }

    /// [`Column::solve`] reusing the factorisation kept in `ws` (see `newton`).
    pub fn solve_in(
        self: &Arc<Self>,
        k: f64,
        guess: Option<&[f64]>,
        ws: &mut Workspace,
    ) -> MorphSolution {
        let (mut theta, mut converged, mut iterations) = self.newton(k, guess, ws);
        if !converged {
            ws.lu = None;
            const STEPS: usize = 16;
            let mut warm = self.theta_sensed.clone();
            let mut ok = true;
            for j in 0..=STEPS {
                let kj = 1.0 + (k - 1.0) * j as f64 / STEPS as f64;
                let (t, c, it) = self.newton(kj, Some(&warm), ws);
                iterations += it;
                if !c {
                    ok = false;
                    break;
                }
                warm = t;
            }
            if ok {
                theta = warm;
                converged = true;
            }
        }
        self.finish(k, theta, converged, iterations)
    }

    fn finish(
        self: &Arc<Self>,
        k: f64,
        theta: Vec<f64>,
        converged: bool,
        iterations: usize,
    ) -> MorphSolution {
        let grid = &self.grid;
        let residual = crate::solver::inf_norm(&self.residual(k, &theta));
        let (x, y) = centreline(grid, &theta);
        let gap: Vec<f64> = (0..x.len())
            .map(|i| {
                let (dx, dy) = (x[i] - self.x_t[i], y[i] - self.y_t[i]);
                dx * dx + dy * dy
            })
            .collect();
        let error = grid.integrate(&gap);
        let kappa0 = grid.derivative(&theta)[0];
        let tail = tail_size(&grid.coefficients(&theta)).max(self.tail);
        let n = x.len() - 1;
        let params = MorphParams {
            g: self.g,
            k,
            w: self.w,
            wa: (self.wa != self.w).then_some(self.wa),
            tip: self.tip,
        };
        MorphSolution {
            params,
            column: self.clone(),
            moment: self.actuation.iter().map(|a| k * a).collect(),
            error,
            kappa0,
            x1: x[n],
            y1: y[n],
            x,
            y,
            theta,
            converged: converged && residual.is_finite(),
            iterations,
            residual,
            tail,
        }
    }
}

impl MorphSolution {
    /// Degree N of the grid it was solved on.
    pub fn n(&self) -> usize {
        self.column.n()
    }

    /// Converged, and the kernels and every profile pass the resolution test.
    pub fn resolved(&self) -> bool {
        self.converged && self.column.kernel_error <= AUTO_KERNEL_TOL && self.tail <= AUTO_TAIL_TOL
    }

    pub fn summary(&self) -> MorphSummary {
        MorphSummary {
            g: self.params.g,
            k: self.params.k,
            w: self.params.w,
            wa: self.params.wa(),
            tip: self.params.tip,
            error: self.error,
            kappa0: self.kappa0,
            x1: self.x1,
            y1: self.y1,
            converged: self.converged,
            resolved: self.resolved(),
            n: self.n(),
            iterations: self.iterations,
            residual: self.residual,
            tail: self.tail,
            kernel_error: self.column.kernel_error,
            self_intersecting: self.crossing().is_some(),
        }
    }

    /// Where the achieved centreline first crosses itself (this model has no contact, so
    /// such a shape is not physical); cheap when θ spans less than π.
    pub fn crossing(&self) -> Option<Crossing> {
        if !can_cross(&self.theta) {
            return None;
        }
        let m = SAMPLES;
        let grid = &self.column.grid;
        let s: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let at = |v: &[f64]| -> Vec<f64> { s.iter().map(|&t| grid.interpolate(v, t)).collect() };
        crossing(&s, &at(&self.x), &at(&self.y), &at(&self.theta))
    }

    /// CSV of the nodal profiles: s, x, y, x_t, y_t, θ, θ_t, m_a.
    pub fn shape_csv(&self) -> String {
        let c = &self.column;
        let mut out = String::from("s,x,y,x_t,y_t,theta,theta_t,m_a\n");
        for (i, s) in c.grid.nodes().iter().enumerate() {
            let row = [
                *s,
                self.x[i],
                self.y[i],
                c.x_t[i],
                c.y_t[i],
                self.theta[i],
                c.theta_t[i],
                self.moment[i],
            ];
            let row: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    /// The achieved and target centrelines at `count` equally spaced s (for drawing).
    pub fn curves(&self, count: usize) -> ([Vec<[f64; 2]>; 2], f64) {
        let grid = &self.column.grid;
        let at = |xs: &[f64], ys: &[f64]| -> Vec<[f64; 2]> {
            (0..count)
                .map(|i| {
                    let s = i as f64 / (count - 1) as f64;
                    [grid.interpolate(xs, s), grid.interpolate(ys, s)]
                })
                .collect()
        };
        (
            [at(&self.x, &self.y), at(&self.column.x_t, &self.column.y_t)],
            self.error,
        )
    }
}

/// x, y from θ: ∫₀ˢ (cos θ, sin θ) from the clamp at the origin.
fn centreline(grid: &Grid, theta: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (c, s) = crate::spectral::trig::cos_sin(theta);
    (grid.cumulative(&c), grid.cumulative(&s))
}

/// ∫ₛ¹ f ds′ at every node.
fn from_tip(grid: &Grid, f: &[f64]) -> Vec<f64> {
    let total = grid.integrate(f);
    grid.cumulative(f).iter().map(|c| total - c).collect()
}
