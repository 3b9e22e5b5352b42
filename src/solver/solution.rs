//! A converged equilibrium and everything derived from it: curvature, the centreline
//! (spectral integration from the clamp), sensing and actuation profiles, observables.

use super::contact::{ContactModel, PENETRATION_TOL, Touch, Zone, samples_for};
use super::operator::Operator;
use crate::model::{Params, Regime};
use crate::spectral::kernels::dot;
use crate::spectral::{Grid, lobatto_interpolate, mat_vec, tail_size};
use serde::Serialize;
use std::sync::{Arc, OnceLock};

/// The most one continuation step (natural continuation, the homotopy ramps of `reach`)
/// may change the shape, relative to 1 + its size (L² norms of θ). A step across a fold
/// lands on another branch, and neither the prediction's error nor one Newton solve back
/// tells that apart (at 21 points from A = 0 to −4 on the hysteresis loop both passed a
/// step from the sagging state at −3.4 onto the coil at −3.6; a linear G ramp to 10⁵
/// landed on a looped rod). A state on another branch is usually farther than this; the
/// exception is the partner branch close to a fold (the two are O(√δ) apart at a distance
/// δ from it), where a step can land on the unstable partner — the determinant's sign
/// flips there and the sweep records a branch point.
pub const MAX_STEP_CHANGE: f64 = 0.02;

/// One equilibrium on a Chebyshev grid of degree `n`.
///
/// What continuation reads at every point (θ, κ0, the tip, the resolution test, the
/// contact) is computed when the solution is made, and so is the moment wherever a
/// kernel enters it and A ≠ 0 (with the sensed curvature where the moment is A times
/// it, without an actuation kernel). Otherwise the sensed curvature and the moment, and
/// always κ, x and y, are built on first use from the same θ (a solution keeps its grid
/// and, where W_s > 0, the sensing matrix), and kept. A solution
/// is a record of one converged state: its θ and `params` must not be changed after it
/// is made (the profiles built later would not match them); the solver itself fills in
/// only `det_sign` and `n_check` afterwards.
#[derive(Debug, Clone)]
pub struct Solution {
    pub params: Params,
    pub n: usize,
    pub theta: Vec<f64>,
    pub kappa0: f64,
    pub tip_x: f64,
    pub tip_y: f64,
    pub iterations: usize,
    pub residual: f64,
    /// ‖R‖∞ before each Newton update and after the last.
    pub residual_history: Vec<f64>,
    /// Largest trailing Chebyshev coefficient (relative) of θ and m_a.
    pub tail: f64,
    /// Quadrature error of the kernels on this grid.
    pub kernel_error: f64,
    /// Sign of the Jacobian's determinant at (nearly) the solution; 0 when unknown.
    pub det_sign: f64,
    /// Where the rod touches itself or the wall (None: nowhere, or contact off).
    pub contact: Option<ContactReport>,
    /// For a touching state: the largest change of κ0, ỹ(1), x̃(1) against the same
    /// state on the next two finer grids of the ladder (None until compared). Contact forces make θ only
    /// finitely smooth, so the coefficient-tail test cannot pass; convergence in N is
    /// the resolution test instead.
    pub n_check: Option<f64>,
    /// The contact penalty acted at some Newton iterate of the run that found this state
    /// (set by the solver; false for states assembled otherwise).
    pub touched_on_the_way: bool,
    /// The grid the solution lives on, and the sensing matrix K_s D where W_s > 0 (for
    /// the sensed curvature on first use; the rest of the operator is not kept).
    grid: GridRef,
    profiles: OnceLock<Profiles>,
    /// S and m_a: m_a set when the solution is made where a kernel enters it and A ≠ 0
    /// (S with it where m_a = A·S), else both on first use.
    sensing: OnceLock<Vec<f64>>,
    moment: OnceLock<Vec<f64>>,
}

/// κ, x and y, built together on first use.
#[derive(Debug, Clone)]
struct Profiles {
    kappa: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
}

/// The grid held by a solution, with the sensing matrix where W_s > 0 (its `Debug` names
/// the grid instead of printing matrices).
#[derive(Clone)]
struct GridRef(Arc<Grid>, Option<Arc<faer::Mat<f64>>>);

impl std::fmt::Debug for GridRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Grid(N = {})", self.0.degree())
    }
}

/// Self-contact at one equilibrium.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactReport {
    /// Thickness h and the penalty stiffness k̂ the solution was found with.
    pub h: f64,
    pub stiffness: f64,
    /// Deepest penetration (h − distance, or h/2 − x at the wall).
    pub penetration: f64,
    /// Penalty energy.
    pub energy: f64,
    /// Penetrating sample pairs and wall samples.
    pub pairs: usize,
    /// The touching stretches with their resultant forces.
    pub zones: Vec<Zone>,
}

impl ContactReport {
    /// Deeper than the accepted tolerance (PENETRATION_TOL·h): not a contact state of
    /// the rod, only of the penalty.
    pub fn penetrating(&self) -> bool {
        self.penetration > PENETRATION_TOL * self.h
    }

    /// Total force pressing the rod onto itself (half the sum of the zone resultants'
    /// magnitudes: each contact pushes two stretches) plus the wall's.
    pub fn force(&self) -> f64 {
        self.zones
            .iter()
            .map(|z| {
                let f = z.fx.hypot(z.fy);
                if z.wall { f } else { 0.5 * f }
            })
            .sum()
    }
}

/// A point of the centreline at arbitrary s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShapePoint {
    pub s: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub kappa: f64,
    pub moment: f64,
}

/// The scalar results of a solve, for printing and JSON.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub regime: String,
    pub bc: String,
    /// Kernel strength convention: "stated" (the model as written) or "paper".
    pub convention: String,
    #[serde(rename = "G")]
    pub g: f64,
    #[serde(rename = "A")]
    pub a: f64,
    #[serde(rename = "Ws")]
    pub ws: f64,
    #[serde(rename = "Wa")]
    pub wa: f64,
    pub alpha: f64,
    pub kappa0: f64,
    pub tip_y: f64,
    pub tip_x: f64,
    pub iterations: usize,
    pub residual: f64,
    #[serde(rename = "N")]
    pub n: usize,
    pub tail: f64,
    /// Quadrature error of the kernels on this grid.
    pub kernel_error: f64,
    pub converged: bool,
    /// Passed the resolution test (coefficient tail and kernel quadrature).
    pub resolved: bool,
    /// The centreline crosses itself (not physical: the model has no contact).
    pub self_intersecting: bool,
    pub crossing: Option<super::geometry::Crossing>,
    /// Smallest distance between points at least 0.1 apart along the rod.
    pub min_gap: f64,
    /// Rod thickness (0: contact off).
    pub h: f64,
    /// Where the rod touches itself or the wall, and how hard.
    pub contact: Option<ContactReport>,
    /// Touching deeper than 1 % of h: the penalty, not the rod, holds it.
    pub penetrating: bool,
    /// A touching state's largest change in κ0 and the tip to the next finer grids, what
    /// `resolved` judges against 1e-4 (none when free, or not compared).
    pub grid_change: Option<f64>,
}

impl Solution {
    pub(crate) fn build(
        params: Params,
        op: &Arc<Operator>,
        theta: Vec<f64>,
        iterations: usize,
        history: Vec<f64>,
    ) -> Self {
        let grid = &op.grid;
        let n = grid.degree();
        let (kappa0, tip_x, tip_y) = end_values(grid, &theta);
        let mut tail = tail_size(&grid.coefficients(&theta));
        let (sensing, moment) = (OnceLock::new(), OnceLock::new());
        let global = params.regime() == Regime::Global;
        debug_assert!(
            global || op.matches(n, params.ws, params.wa),
            "a solution's operator has its own parameters' widths"
        );
        if !global && (op.ws > 0.0 || op.wa > 0.0) && params.a != 0.0 {
            let m = if op.ws > 0.0 && op.wa == 0.0 {
                // no actuation kernel: `Operator::moment` is the sensing matrix itself,
                // and the sensed curvature is kept too
                let s = mat_vec(&op.sensing, &theta);
                let m = s.clone();
                let _ = sensing.set(s);
                m
            } else {
                mat_vec(&op.moment, &theta)
            };
            let _ = moment.set(scaled(m, params.a));
        }
        if params.a != 0.0 && params.regime() != Regime::Local && !global {
            // the moment's tail is part of the resolution test
            let m = moment.get().expect("set above: a kernel enters the moment");
            tail = tail.max(tail_size(&grid.coefficients(m)));
        }
        let residual = *history.last().unwrap_or(&f64::NAN);
        let contact = contact_report(&params, op, &theta);
        Self {
            params,
            n,
            kappa0,
            tip_x,
            tip_y,
            theta,
            iterations,
            residual,
            residual_history: history,
            tail,
            kernel_error: op.kernel_error,
            det_sign: 0.0,
            contact,
            n_check: None,
            touched_on_the_way: false,
            grid: GridRef(
                grid.clone(),
                (!global && op.ws > 0.0).then(|| op.sensing.clone()),
            ),
            profiles: OnceLock::new(),
            sensing,
            moment,
        }
    }

    fn profiles(&self) -> &Profiles {
        self.profiles.get_or_init(|| {
            Profiles::of(
                &self.grid.0,
                &self.theta,
                self.kappa0,
                self.tip_x,
                self.tip_y,
            )
        })
    }

    /// Nodes s_j, clamp first.
    pub fn s(&self) -> &[f64] {
        self.grid.0.nodes()
    }

    /// Clenshaw–Curtis weights of the nodes (for integrals and norms).
    pub fn weights(&self) -> &[f64] {
        self.grid.0.weights()
    }

    /// ‖θ − θ_other‖ in the Clenshaw–Curtis L² norm on this solution's grid (the other θ
    /// interpolated onto its nodes when the grids differ).
    pub fn distance_to(&self, other: &Solution) -> f64 {
        let weighted = |other_at: &dyn Fn(usize) -> f64| {
            self.theta
                .iter()
                .zip(self.weights())
                .enumerate()
                .map(|(j, (x, w))| w * (x - other_at(j)).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        if other.n == self.n {
            weighted(&|j| other.theta[j])
        } else {
            let nodes = self.s();
            weighted(&|j| lobatto_interpolate(other.s(), &other.theta, nodes[j]))
        }
    }

    /// Whether `next` is more than `MAX_STEP_CHANGE` of 1 + ‖θ‖ away from this state:
    /// farther than one step along a branch may go (`MAX_STEP_CHANGE`).
    pub fn moved_far(&self, next: &Solution) -> bool {
        let d = self.distance_to(next);
        d.is_nan() || d > MAX_STEP_CHANGE * (1.0 + self.theta_norm())
    }

    /// ‖θ‖ in the Clenshaw–Curtis L² norm.
    pub fn theta_norm(&self) -> f64 {
        self.theta
            .iter()
            .zip(self.weights())
            .map(|(x, w)| w * x * x)
            .sum::<f64>()
            .sqrt()
    }

    /// Curvature θ′ at the nodes.
    pub fn kappa(&self) -> &[f64] {
        &self.profiles().kappa
    }

    /// The centreline x̃(s) (clamp at the origin).
    pub fn x(&self) -> &[f64] {
        &self.profiles().x
    }

    /// The centreline ỹ(s).
    pub fn y(&self) -> &[f64] {
        &self.profiles().y
    }

    /// Sensed curvature S = K_s θ′.
    pub fn sensing(&self) -> &[f64] {
        self.sensing.get_or_init(|| {
            if self.params.regime() == Regime::Global {
                // the σ, γ → L limit senses the total turning
                vec![self.theta[self.n] - self.theta[0]; self.n + 1]
            } else if let Some(sensing) = &self.grid.1 {
                mat_vec(sensing, &self.theta)
            } else {
                // no sensing kernel (K_0 is the identity): the curvature itself
                self.kappa().to_vec()
            }
        })
    }

    /// Actuation moment m_a = A K_a K_s θ′.
    pub fn moment(&self) -> &[f64] {
        self.moment.get_or_init(|| {
            if self.params.regime() == Regime::Global {
                // the gain does not enter: the uniform moment is whatever makes the
                // tip free, −α
                vec![-self.params.alpha; self.n + 1]
            } else if self.params.a == 0.0 {
                vec![0.0; self.n + 1]
            } else {
                // no kernel (else the moment was made with the solution): A θ′
                // (`Operator::moment` is D itself here)
                scaled(self.grid.0.derivative(&self.theta), self.params.a)
            }
        })
    }

    /// Touches itself or the wall.
    pub fn touching(&self) -> bool {
        self.contact.is_some()
    }

    /// Passes the resolution test of automatic resolution: the kernels integrate
    /// constants to `AUTO_KERNEL_TOL` and the trailing tenth of the Chebyshev
    /// coefficients of θ (and m_a) is below `AUTO_TAIL_TOL` of the largest.
    pub fn resolved(&self) -> bool {
        let shape = if self.touching() {
            self.n_check
                .is_some_and(|d| d <= super::solve::CONTACT_N_TOL)
        } else {
            self.tail <= super::solve::AUTO_TAIL_TOL
        };
        shape && self.kernel_error <= super::solve::AUTO_KERNEL_TOL
    }

    /// Self-intersection and smallest gap of the centreline (sampled at equal steps).
    pub fn self_check(&self) -> super::geometry::SelfCheck {
        let (s, x, y, theta) = self.centreline_samples();
        super::geometry::self_check(&s, &x, &y, &theta)
    }

    /// Where the centreline first crosses itself; cheap (no sampling) when the nodal θ
    /// spans less than π, where no crossing is possible.
    pub fn crossing(&self) -> Option<super::geometry::Crossing> {
        if !super::geometry::can_cross(&self.theta) {
            return None;
        }
        let (s, x, y, theta) = self.centreline_samples();
        super::geometry::crossing(&s, &x, &y, &theta)
    }

    /// s, x, y, θ at `geometry::SAMPLES` equal steps.
    fn centreline_samples(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let m = super::geometry::SAMPLES;
        let s: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let f = |v: &[f64]| -> Vec<f64> {
            s.iter()
                .map(|&t| lobatto_interpolate(self.s(), v, t))
                .collect()
        };
        let (x, y, theta) = (f(self.x()), f(self.y()), f(&self.theta));
        (s, x, y, theta)
    }

    /// The shape at arbitrary s ∈ [0, 1] (barycentric interpolation).
    pub fn eval(&self, s: f64) -> ShapePoint {
        let t = s.clamp(0.0, 1.0);
        let f = |v: &[f64]| lobatto_interpolate(self.s(), v, t);
        ShapePoint {
            s: t,
            x: f(self.x()),
            y: f(self.y()),
            theta: f(&self.theta),
            kappa: f(self.kappa()),
            moment: f(self.moment()),
        }
    }

    /// `count` equally spaced points from clamp to tip, for drawing.
    pub fn sample(&self, count: usize) -> Vec<ShapePoint> {
        let m = count.max(2);
        (0..m)
            .map(|i| self.eval(i as f64 / (m - 1) as f64))
            .collect()
    }

    pub fn summary(&self) -> Summary {
        let p = &self.params;
        let check = self.self_check();
        Summary {
            regime: p.regime().to_string(),
            convention: p.convention.to_string(),
            bc: if p.regime() == Regime::Global {
                "alpha".into()
            } else {
                p.bc.to_string()
            },
            g: p.g,
            a: p.a,
            ws: p.ws,
            wa: p.wa,
            alpha: p.alpha,
            kappa0: self.kappa0,
            tip_y: self.tip_y,
            tip_x: self.tip_x,
            iterations: self.iterations,
            residual: self.residual,
            n: self.n,
            tail: self.tail,
            kernel_error: self.kernel_error,
            converged: true,
            resolved: self.resolved(),
            self_intersecting: check.intersects(),
            crossing: check.crossing,
            min_gap: check.min_gap,
            h: p.h,
            penetrating: self.contact.as_ref().is_some_and(|c| c.penetrating()),
            contact: self.contact.clone(),
            grid_change: self.n_check,
        }
    }

    /// CSV of the nodal profiles: s, x, y, θ, κ, S, m_a.
    pub fn shape_csv(&self) -> String {
        crate::output::profiles_csv([
            self.s(),
            self.x(),
            self.y(),
            &self.theta,
            self.kappa(),
            self.sensing(),
            self.moment(),
        ])
    }
}

impl Profiles {
    /// κ, x, y of `theta`, with the values already computed (κ0 and the tip) put in
    /// place so that both agree to the last bit.
    fn of(grid: &Grid, theta: &[f64], kappa0: f64, tip_x: f64, tip_y: f64) -> Self {
        let n = grid.degree();
        let mut kappa = grid.derivative(theta);
        kappa[0] = kappa0;
        let (cos, sin) = crate::spectral::trig::cos_sin(theta);
        let (mut x, mut y) = (grid.cumulative(&cos), grid.cumulative(&sin));
        // The clamp is the origin by definition; remove the rounding of the integral there.
        (x[0], y[0], x[n], y[n]) = (0.0, 0.0, tip_x, tip_y);
        Self { kappa, x, y }
    }
}

/// κ0 = θ′(0) and the tip (x̃(1), ỹ(1)) of nodal values θ: one row of D and one of the
/// cumulative integral, without the whole profiles (the profiles, when built, carry
/// these same numbers).
pub fn end_values(grid: &Grid, theta: &[f64]) -> (f64, f64, f64) {
    let q = grid.cumulative_last_row();
    let (cos, sin) = crate::spectral::trig::cos_sin(theta);
    let (mut tip_x, mut tip_y) = (0.0, 0.0);
    for ((&w, c), s) in q.iter().zip(cos).zip(sin) {
        tip_x += w * c;
        tip_y += w * s;
    }
    (dot(grid.d1_first_row(), theta), tip_x, tip_y)
}

/// `v` times `a`.
fn scaled(mut v: Vec<f64>, a: f64) -> Vec<f64> {
    v.iter_mut().for_each(|x| *x *= a);
    v
}

/// The contact of `theta` under the model of `params` (None when nothing touches).
fn contact_report(params: &Params, op: &Operator, theta: &[f64]) -> Option<ContactReport> {
    let model = ContactModel::of(params)?;
    if !model.may_touch(theta) {
        return None;
    }
    let basis = op.contact_basis(samples_for(model.h));
    let touch = Touch::find(&model, &basis, theta);
    touch.active().then(|| ContactReport {
        h: model.h,
        stiffness: model.stiffness,
        penetration: touch.penetration,
        energy: touch.energy,
        pairs: touch.pair_count(),
        zones: touch.zones(&basis.sigma),
    })
}
