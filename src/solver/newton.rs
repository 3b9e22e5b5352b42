//! Newton's method with the exact Jacobian on one grid: collocation rows
//! L θ − G(1 − s) cos θ = 0, with the clamp row θ(0) = 0 and the tip row replacing the ends.

use super::affine::AffinePoint;
use super::contact::{ContactBasis, ContactModel, Touch, samples_for};
use super::dense::Lu;
use super::interior::Factored;
use super::operator::Operator;
use crate::model::{Params, Regime, TipBc};
use crate::spectral::trig;
use faer::Mat;
use std::cell::RefCell;
use std::sync::Arc;

/// Stopping rules for Newton's method.
#[derive(Debug, Clone, Copy)]
pub struct NewtonOptions {
    pub max_iterations: usize,
    /// Converged when the update is below this, relative to max(1, ‖θ‖∞).
    pub step_tol: f64,
    /// Start with chord steps on the factorisation kept from the previous solve on the
    /// same operator, while they contract by at least `CHORD_RATE` per step.
    pub chord: bool,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            step_tol: 1e-12,
            chord: true,
        }
    }
}

/// A chord step that contracts the update by less than this (step / previous step
/// above it) hands over to Newton with a fresh Jacobian every step.
pub const CHORD_RATE: f64 = 0.2;

/// A kept factorisation's determinant sign is taken for the solution's only when the
/// bound |ΔA|·‖J_ref⁻¹ ∂J/∂A‖∞ + ‖J_ref⁻¹‖∞·max|Δdiag| of ‖J_ref⁻¹ (J − J_ref)‖∞ is below
/// this. ‖J_ref⁻¹ ΔJ‖ < 1 makes det(J) / det(J_ref) = det(I + J_ref⁻¹ ΔJ) positive (every
/// eigenvalue of I + E lies within ‖E‖ of 1); the two norms are estimates (lower bounds
/// within a small factor of the truth, rarely more than 3), hence the margin of 4.
pub const SIGN_MARGIN: f64 = 0.25;

/// A new reference is placed this fraction of the old one's reach (in steps like the
/// last one) ahead of the point where the old one ran out (see `System::refactor_ahead`).
pub const AHEAD: f64 = 0.75;

/// What identifies the Jacobian's structure: a kept factorisation serves another solve
/// only on the same grid, kernels, convention, tip condition and regime.
#[derive(Debug, Clone, Copy, PartialEq)]
struct JacobianKey {
    n: usize,
    ws: u64,
    wa: u64,
    convention: crate::model::Convention,
    bc: TipBc,
    global: bool,
}

/// Where the kept factorisation was made.
#[derive(Debug, Clone)]
struct Reference {
    key: JacobianKey,
    a: f64,
    /// G(1 − s_i) sin θ_i at the reference: the Jacobian's load diagonal there.
    load_diag: Vec<f64>,
    /// est‖J_ref⁻¹‖∞ and est‖J_ref⁻¹ ∂J/∂A‖∞, computed when first needed.
    inv_norm: Option<f64>,
    inv_gain_norm: Option<f64>,
    /// The contact penalty could act there (its Jacobian is then not the chord's).
    touching: bool,
}

/// A converged state (its system's key, G, A and θ): the previous point of a path.
#[derive(Debug, Clone)]
struct Converged {
    key: JacobianKey,
    g: f64,
    a: f64,
    theta: Vec<f64>,
}

/// What the Newton runs of a workspace did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct NewtonCounts {
    pub runs: usize,
    pub chord_only: usize,
    pub factorizations: usize,
    pub linear_solves: usize,
    /// Solves spent on the norm estimates of the determinant-sign bound.
    pub estimate_solves: usize,
    /// Factorisations made ahead of the path and kept, and made ahead but refused (the
    /// solution then factored as well).
    pub ahead_kept: usize,
    pub ahead_refused: usize,
}

/// Newton's storage between solves: the LU and where it was factored.
pub struct NewtonWorkspace {
    lu: Lu,
    reference: Option<Reference>,
    /// The columns the last references' two norm estimates ended on: where the next
    /// reference's estimates start.
    hints: [Option<usize>; 2],
    /// The last converged state: with it and this one, where the next reference is
    /// placed ahead of the path.
    last: Option<Converged>,
    /// How many points past where the reference stands the last one it proved the sign
    /// of lies: 0 where it was made at a solution, −k where it was placed k steps ahead,
    /// and one more for each chord solution it proves the sign of.
    past: isize,
    /// Counts so far (for the benchmarks' reports): Newton runs, runs on the kept
    /// factorisation alone, factorisations, linear solves, norm-estimate solves.
    pub counts: NewtonCounts,
}

impl std::fmt::Debug for NewtonWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NewtonWorkspace({:?})", self.lu)
    }
}

impl NewtonWorkspace {
    pub fn new(dim: usize) -> Self {
        Self {
            lu: Lu::from_owned(Mat::identity(dim, dim)),
            reference: None,
            hints: [None; 2],
            last: None,
            past: 0,
            counts: NewtonCounts::default(),
        }
    }

    pub fn dim(&self) -> usize {
        self.lu.dim()
    }
}

/// What one Newton run produced (converged or not).
#[derive(Debug, Clone)]
pub struct NewtonRun {
    pub theta: Vec<f64>,
    pub iterations: usize,
    /// ‖R‖∞ before each update and after the last one.
    pub history: Vec<f64>,
    pub converged: bool,
    /// Sign of det of the last Jacobian factored (+1/−1; 0 if none was).
    pub det_sign: f64,
}

/// The discretised system for one parameter point on one operator.
pub struct System<'a> {
    op: &'a Operator,
    params: Params,
    lin: Arc<Mat<f64>>,
    tip_row: Vec<f64>,
    tip_value: f64,
    load: Vec<f64>,
    /// The gain in the Jacobian (0 in the global regime); G is in `load`.
    a: f64,
    key: JacobianKey,
    /// Self-contact (None when h = 0).
    contact: Option<(ContactModel, Arc<ContactBasis>)>,
    /// The contact found at the last θ the residual saw: Newton asks for the Jacobian
    /// at the same θ next, and the search need not run twice.
    last_touch: RefCell<Option<(Vec<f64>, Arc<Touch>)>>,
    /// The penalty acted at some θ a residual was taken at.
    engaged: std::cell::Cell<bool>,
}

impl<'a> System<'a> {
    pub fn new(op: &'a Operator, p: &Params) -> Self {
        let global = p.regime() == Regime::Global;
        let a = if global { 0.0 } else { p.a };
        let lin = op.linear(a);
        let n = op.grid.degree();
        let d = op.grid.d1();
        let tip_row: Vec<f64> = (0..=n)
            .map(|j| {
                let base = d[(n, j)];
                if !global && p.bc == TipBc::Moment {
                    base + a * op.moment[(n, j)]
                } else {
                    base
                }
            })
            .collect();
        let tip_value = if global { p.alpha } else { 0.0 };
        let load = op.grid.nodes().iter().map(|s| p.g * (1.0 - s)).collect();
        let key = JacobianKey {
            n,
            ws: op.ws.to_bits(),
            wa: op.wa.to_bits(),
            convention: op.convention,
            bc: p.bc,
            global,
        };
        let contact = ContactModel::of(p).map(|m| (m, op.contact_basis(samples_for(m.h))));
        Self {
            op,
            params: *p,
            lin,
            tip_row,
            tip_value,
            load,
            a,
            key,
            contact,
            last_touch: RefCell::new(None),
            engaged: std::cell::Cell::new(false),
        }
    }

    /// The sign det J takes where the interior operator S has no real positive
    /// eigenvalue (every stable state among them): det J = t_N · det S with the clamp row
    /// e₀ and the tip row t, and det S has the sign (−1)^(N−1) when S's real eigenvalues
    /// are all negative (complex ones come in pairs of positive product).
    pub fn det_sign_without_real_growth(&self) -> f64 {
        let n = self.tip_row.len() - 1;
        let interior = if (n - 1).is_multiple_of(2) { 1.0 } else { -1.0 };
        interior * self.tip_row[n].signum()
    }

    /// Whether the contact penalty acted at any θ a residual was taken at so far.
    pub fn engaged(&self) -> bool {
        self.engaged.get()
    }

    /// Whether the contact penalty may act on `theta` (cheap; false without contact).
    pub fn may_touch(&self, theta: &[f64]) -> bool {
        self.contact
            .as_ref()
            .is_some_and(|(m, _)| m.may_touch(theta))
    }

    /// What the contact penalty finds at `theta` (None without contact, or when the
    /// shape cannot touch itself or the wall).
    pub fn touch(&self, theta: &[f64]) -> Option<Touch> {
        let (model, basis) = self.contact.as_ref()?;
        model
            .may_touch(theta)
            .then(|| Touch::find(model, basis, theta))
    }

    /// `touch`, reusing the search of the last call at the same θ.
    fn touch_at(&self, theta: &[f64]) -> Option<(Arc<Touch>, &ContactBasis)> {
        let basis = self.contact_basis()?;
        let mut last = self.last_touch.borrow_mut();
        if let Some((at, t)) = last.as_ref()
            && at.as_slice() == theta
        {
            return Some((t.clone(), basis));
        }
        let t = Arc::new(self.touch(theta)?);
        *last = Some((theta.to_vec(), t.clone()));
        Some((t, basis))
    }

    /// The contact samples (None without contact).
    pub fn contact_basis(&self) -> Option<&ContactBasis> {
        self.contact.as_ref().map(|(_, b)| b.as_ref())
    }

    /// R(θ) with the boundary rows in place of the end rows.
    pub fn residual(&self, theta: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; theta.len()];
        self.residual_into(theta, &mut r);
        r
    }

    /// `residual` written into `r` (θ's length).
    pub fn residual_into(&self, theta: &[f64], r: &mut [f64]) {
        crate::spectral::kernels::mat_vec_into(&self.lin, theta, r);
        trig::sub_scaled_cos(r, &self.load, theta);
        if let Some((t, basis)) = self.touch_at(theta) {
            self.engaged.set(self.engaged.get() || t.active());
            t.add_residual(basis, theta, r);
        }
        let n = theta.len() - 1;
        r[0] = theta[0];
        r[n] = self
            .tip_row
            .iter()
            .zip(theta)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            - self.tip_value;
    }

    /// Makes `theta` satisfy the (linear) boundary rows: θ(0) = 0, and the tip row solved
    /// for θ(1) with the other values kept.
    pub fn impose_boundary(&self, theta: &mut [f64]) {
        let n = theta.len() - 1;
        theta[0] = 0.0;
        let row: f64 = self
            .tip_row
            .iter()
            .zip(theta.iter())
            .map(|(a, b)| a * b)
            .sum();
        theta[n] -= (row - self.tip_value) / self.tip_row[n];
    }

    /// ∂R/∂θ with the boundary rows.
    pub fn jacobian(&self, theta: &[f64]) -> Mat<f64> {
        let mut j = Mat::zeros(theta.len(), theta.len());
        self.jacobian_into(theta, &mut j);
        j
    }

    /// G(1 − s_i) sin θ_i: the load's part of the Jacobian's diagonal.
    fn load_diagonal(&self, theta: &[f64]) -> Vec<f64> {
        let mut d = vec![0.0; theta.len()];
        trig::sin_into(theta, &mut d);
        d.iter_mut().zip(&self.load).for_each(|(v, q)| *v *= q);
        d
    }

    /// Writes ∂R/∂θ into `j` (same size), allocating only the load's diagonal.
    pub fn jacobian_into(&self, theta: &[f64], j: &mut Mat<f64>) {
        self.jacobian_with_diagonal(theta, &self.load_diagonal(theta), j)
    }

    /// `jacobian_into` with the load's diagonal (`load_diagonal`) given.
    fn jacobian_with_diagonal(&self, theta: &[f64], diag: &[f64], j: &mut Mat<f64>) {
        let n = theta.len() - 1;
        j.copy_from(self.lin.as_ref());
        for (i, &d) in diag.iter().enumerate() {
            j[(i, i)] += d;
        }
        if let Some((t, basis)) = self.touch_at(theta) {
            t.add_jacobian(basis, theta, j);
        }
        for c in 0..=n {
            j[(0, c)] = if c == 0 { 1.0 } else { 0.0 };
            j[(n, c)] = self.tip_row[c];
        }
    }

    /// Writes the interior operator S of the Jacobian at `theta` (the boundary values
    /// eliminated, as `stability::constrained` defines it) into `s` ((N − 1) × (N − 1)),
    /// without forming the Jacobian; false when J_BB is singular or a value is not
    /// finite. The clamp row is e₀ and the tip row t, so J_BB⁻¹ J_BI is zero in its first
    /// row and t_c / t_N in its second, and S = L_II + diag(q sin θ) − L_I,N t_I / t_N:
    /// the same operations as the general elimination, hence the same values (a zero's
    /// sign aside). Where the contact penalty may act (the shape could reach itself or
    /// the wall), the general elimination of the full Jacobian runs.
    pub fn interior_operator_into(&self, theta: &[f64], s: &mut Mat<f64>) -> bool {
        self.interior_operator_and_point(theta, s).0
    }

    /// `interior_operator_into`, and the written S's affine form (`AffinePoint`) where it
    /// has one: with the paper's tip condition (or in the global regime, where the gain is
    /// 0) and no contact acting.
    pub fn interior_operator_and_point(
        &self,
        theta: &[f64],
        s: &mut Mat<f64>,
    ) -> (bool, Option<AffinePoint>) {
        let n = theta.len() - 1;
        assert!(
            n >= 3 && s.nrows() == n - 1 && s.ncols() == n - 1,
            "interior operator of a {}×{} buffer for N = {n}",
            s.nrows(),
            s.ncols()
        );
        if self.touch_at(theta).is_some() {
            let written = match super::stability::constrained(&self.jacobian(theta)) {
                Some(c) => {
                    s.copy_from(c.as_ref());
                    true
                }
                None => false,
            };
            return (written, None);
        }
        let Some(form) = self.factors(theta) else {
            return (false, None);
        };
        let written = form.write_into(s);
        let point = (written && self.affine())
            .then(|| AffinePoint::new(self.op.affine_shape(), self.key.global, self.a, form.diag));
        (written, point)
    }

    /// S at `theta` in factored form (`Factored`, products without the matrix) with its
    /// affine form, where it has both: the paper's tip condition or the global regime, no
    /// contact acting and J_BB regular. `None` otherwise, and then
    /// `interior_operator_and_point` writes S (or finds that it cannot).
    pub fn interior_factored(&self, theta: &[f64]) -> Option<(Factored<'_>, AffinePoint)> {
        assert_eq!(
            theta.len(),
            self.tip_row.len(),
            "θ of {} nodes for a system on {}",
            theta.len(),
            self.tip_row.len()
        );
        if theta.len() < 4 || !self.affine() || self.touch_at(theta).is_some() {
            return None;
        }
        let form = self.factors(theta)?;
        let shape = self.op.affine_shape();
        let point = AffinePoint::new(shape, self.key.global, self.a, form.diag.clone());
        Some((form, point))
    }

    /// Whether S has an affine form (`AffinePoint`): with the paper's tip condition, or in
    /// the global regime, where the gain is 0.
    fn affine(&self) -> bool {
        self.key.global || self.key.bc == TipBc::Paper
    }

    /// S's factors without contact: L, the tip row, 1/t_N and the load's diagonal;
    /// `None` where J_BB = [[1, 0], [t_0, t_N]] is singular or its determinant (as the
    /// general elimination forms it) is not finite.
    fn factors(&self, theta: &[f64]) -> Option<Factored<'_>> {
        let n = theta.len() - 1;
        let det = self.tip_row[n] - 0.0 * self.tip_row[0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        Some(Factored {
            lin: &self.lin,
            tip_row: &self.tip_row,
            inv: 1.0 / det,
            diag: self.load_diagonal(theta),
        })
    }

    /// Derivative of the residual with respect to G (zero in the boundary rows).
    pub fn d_residual_d_g(&self, theta: &[f64]) -> Vec<f64> {
        let n = theta.len() - 1;
        let s = self.op.grid.nodes();
        let mut v = vec![0.0; theta.len()];
        trig::cos_into(theta, &mut v);
        v.iter_mut().zip(s).for_each(|(c, s)| *c *= -(1.0 - s));
        v[0] = 0.0;
        v[n] = 0.0;
        v
    }

    /// Derivative of the residual with respect to A (interior rows and, with the
    /// zero-moment tip condition, the tip row); zero in the global regime.
    pub fn d_residual_d_a(&self, theta: &[f64], p: &Params) -> Vec<f64> {
        let n = theta.len() - 1;
        if p.regime() == Regime::Global {
            return vec![0.0; n + 1];
        }
        let mut v = crate::spectral::mat_vec(&self.op.feedback, theta);
        v[0] = 0.0;
        v[n] = if p.bc == TipBc::Moment {
            (0..=n).map(|j| self.op.moment[(n, j)] * theta[j]).sum()
        } else {
            0.0
        };
        v
    }

    /// Derivative of the residual with respect to α (the tip row of the global regime).
    pub fn d_residual_d_alpha(&self, theta: &[f64], p: &Params) -> Vec<f64> {
        let n = theta.len() - 1;
        let mut v = vec![0.0; n + 1];
        if p.regime() == Regime::Global {
            v[n] = -1.0;
        }
        v
    }

    /// x ← (∂J/∂A) x, or its transpose: the feedback rows in the interior, the tip
    /// row's gain part with the moment tip, nothing in the clamp row.
    fn apply_gain_derivative(&self, x: &mut [f64], transpose: bool) {
        let n = x.len() - 1;
        let moment_tip = !self.key.global && self.key.bc == TipBc::Moment;
        let f = &self.op.feedback;
        let mut y = vec![0.0; n + 1];
        if transpose {
            let w_tip = x[n];
            x[0] = 0.0;
            x[n] = 0.0;
            crate::spectral::kernels::mat_t_vec_into(f, x, &mut y);
            if moment_tip {
                for (j, yj) in y.iter_mut().enumerate() {
                    *yj += self.op.moment[(n, j)] * w_tip;
                }
            }
            x.copy_from_slice(&y);
        } else {
            crate::spectral::kernels::mat_vec_into(f, x, &mut y);
            y[0] = 0.0;
            y[n] = if moment_tip {
                (0..=n).map(|j| self.op.moment[(n, j)] * x[j]).sum()
            } else {
                0.0
            };
            x.copy_from_slice(&y);
        }
    }

    /// A bound (from norm estimates) of ‖J_ref⁻¹ (J(θ) − J_ref)‖∞ for the kept
    /// factorisation: the gain's change acts through ∂J/∂A, the load's through the
    /// diagonal.
    fn relative_change(&self, theta: &[f64], ws: &mut NewtonWorkspace) -> f64 {
        let n = theta.len() - 1;
        let NewtonWorkspace {
            lu,
            reference,
            hints,
            counts,
            ..
        } = ws;
        let Some(r) = reference.as_mut() else {
            return f64::INFINITY;
        };
        let now = self.load_diagonal(theta);
        let diag = (1..n)
            .map(|i| (now[i] - r.load_diag[i]).abs())
            .fold(0.0f64, f64::max);
        let before = lu.solves();
        let inv = *r.inv_norm.get_or_insert_with(|| {
            let (est, end) = lu.inv_norm_inf_estimate_from(hints[0]);
            hints[0] = end;
            est
        });
        let da = (self.a - r.a).abs();
        let gain = if da > 0.0 {
            *r.inv_gain_norm.get_or_insert_with(|| {
                // the 1-norm of (J⁻¹ ∂J/∂A)ᵀ, which is the ∞-norm of J⁻¹ ∂J/∂A
                let (est, end) =
                    super::dense::norm1_estimate_from(n + 1, hints[1], |x, transpose| {
                        if !transpose {
                            lu.solve_transpose_in_place(x);
                            self.apply_gain_derivative(x, true);
                        } else {
                            self.apply_gain_derivative(x, false);
                            lu.solve_in_place(x);
                        }
                    });
                hints[1] = end;
                est
            })
        } else {
            0.0
        };
        counts.estimate_solves += lu.solves() - before;
        da * gain + inv * diag
    }

    fn factor_at(&self, theta: &[f64], ws: &mut NewtonWorkspace) {
        let load_diag = self.load_diagonal(theta);
        ws.lu
            .refactor_with(|m| self.jacobian_with_diagonal(theta, &load_diag, m));
        ws.counts.factorizations += 1;
        ws.past = 0;
        ws.reference = Some(Reference {
            key: self.key,
            a: self.a,
            load_diag,
            inv_norm: None,
            inv_gain_norm: None,
            touching: self.may_touch(theta),
        });
    }

    /// Runs Newton from `theta0` in `ws` (storage of the right size).
    ///
    /// With `opts.chord` and a factorisation kept from an earlier solve on the same
    /// operator, the iteration first reuses it (chord steps, two triangular solves each).
    /// When a chord step contracts the update by less than `CHORD_RATE`, or the steps blow
    /// up, Newton restarts from `theta0` with a fresh Jacobian every step — exactly the
    /// path taken without a kept factorisation, so a slow or wandering chord never picks
    /// a different root. The determinant sign
    /// reported is that of a Jacobian factored in this run, or the kept one's when the
    /// perturbation bound (`SIGN_MARGIN`) proves the sign unchanged; otherwise that of
    /// one factored ahead of the path where the bound proves the sign against it
    /// (`refactor_ahead`), else of the Jacobian factored at the solution.
    pub fn newton(
        &self,
        theta0: Vec<f64>,
        opts: &NewtonOptions,
        ws: &mut NewtonWorkspace,
    ) -> NewtonRun {
        // chord steps only away from contact: the perturbation bound knows G and A alone
        let reusable = opts.chord
            && ws
                .reference
                .as_ref()
                .is_some_and(|r| r.key == self.key && !r.touching)
            && !self.may_touch(&theta0);
        ws.counts.runs += 1;
        let mut run = self.iterate(theta0.clone(), opts, ws, reusable);
        if reusable && !run.out.converged {
            // the kept factorisation led astray: the ordinary Newton path
            let mut again = self.iterate(theta0, opts, ws, false);
            again.out.iterations += run.out.iterations;
            run = again;
        }
        let mut out = run.out;
        if out.converged && run.chord_only {
            ws.counts.chord_only += 1;
            if self.relative_change(&out.theta, ws) < SIGN_MARGIN {
                ws.past += 1;
            } else if !self.refactor_ahead(&out.theta, ws) {
                self.factor_at(&out.theta, ws);
            }
            out.det_sign = ws.lu.det_sign_log().0;
        }
        // the last converged state, in the storage of the one before (no allocation per
        // solve along a path)
        match (&mut ws.last, out.converged) {
            (Some(last), true) => {
                (last.key, last.g, last.a) = (self.key, self.params.g, self.params.a);
                last.theta.clone_from(&out.theta);
            }
            (slot, converged) => {
                *slot = converged.then(|| Converged {
                    key: self.key,
                    g: self.params.g,
                    a: self.params.a,
                    theta: out.theta.clone(),
                });
            }
        }
        out
    }

    /// Where the kept factorisation no longer proves the sign at the solution `theta`:
    /// factors the Jacobian at the state (θ, G, A) extrapolated k = ⌊`AHEAD` × reach⌋
    /// last steps further along the path (from the previous converged point through
    /// this one; the reach is how far from where it stands the old reference proved the
    /// sign, in points), so that the new reference serves the points on both sides of
    /// it, and keeps it when the same bound proves the sign at `theta` against it.
    /// False — the caller then factors at `theta` — without a previous point on this
    /// system, with k < 1, where the extrapolated state is not finite or may touch
    /// (the bound does not know the contact terms), and where the bound fails (the
    /// factorisation made ahead is then replaced).
    fn refactor_ahead(&self, theta: &[f64], ws: &mut NewtonWorkspace) -> bool {
        // the farthest the old reference proved the sign at, in steps
        let reach = ws.past.max(0);
        let k = (AHEAD * reach as f64).floor();
        let Some(prev) = ws.last.as_ref().filter(|l| l.key == self.key && k >= 1.0) else {
            return false;
        };
        let p = Params {
            g: self.params.g + k * (self.params.g - prev.g),
            a: self.params.a + k * (self.params.a - prev.a),
            ..self.params
        };
        let theta_p: Vec<f64> = theta
            .iter()
            .zip(&prev.theta)
            .map(|(t, q)| t + k * (t - q))
            .collect();
        if !(p.g.is_finite() && p.a.is_finite() && theta_p.iter().all(|v| v.is_finite())) {
            return false;
        }
        let ahead = System::new(self.op, &p);
        // the same operator, tip condition and regime: the same Jacobian structure
        debug_assert!(ahead.key == self.key);
        if ahead.may_touch(&theta_p) {
            return false;
        }
        ahead.factor_at(&theta_p, ws);
        ws.past = -(k as isize);
        let kept = self.relative_change(theta, ws) < SIGN_MARGIN;
        if kept {
            ws.counts.ahead_kept += 1;
        } else {
            ws.counts.ahead_refused += 1;
        }
        kept
    }

    /// The iteration itself: chord steps first when `reuse`, else Newton throughout.
    fn iterate(
        &self,
        theta0: Vec<f64>,
        opts: &NewtonOptions,
        ws: &mut NewtonWorkspace,
        reuse: bool,
    ) -> Iterated {
        let mut theta = theta0;
        let mut history = Vec::with_capacity(8);
        let mut converged = false;
        let mut iterations = 0;
        let mut r = self.residual(&theta);
        let mut prev_step = f64::INFINITY;
        // the slowest contraction the chord steps have shown so far
        let mut slowest = 0.0f64;
        let mut det_sign = 0.0;
        let chord = reuse;
        let mut chord_only = reuse;
        let n = theta.len() as f64;
        let rounding_floor = (f64::EPSILON * n * n).max(opts.step_tol);
        let mut delta = vec![0.0; theta.len()];
        for _ in 0..opts.max_iterations {
            let rnorm = inf_norm(&r);
            history.push(rnorm);
            if !rnorm.is_finite() {
                break;
            }
            if !chord {
                self.factor_at(&theta, ws);
                det_sign = ws.lu.det_sign_log().0;
                chord_only = false;
            }
            delta.copy_from_slice(&r);
            ws.lu.solve_in_place(&mut delta);
            ws.counts.linear_solves += 1;
            iterations += 1;
            let mut step = 0.0f64;
            for (t, d) in theta.iter_mut().zip(&delta) {
                *t -= d;
                step = step.max(d.abs());
            }
            self.residual_into(&theta, &mut r);
            if chord && self.may_touch(&theta) {
                // the step reached where contact may act: plain Newton from the start
                break;
            }
            let size = inf_norm(&theta).max(1.0);
            if !step.is_finite() || !size.is_finite() || size > 1e4 {
                break;
            }
            let rate = step / prev_step;
            if prev_step.is_finite() {
                slowest = slowest.max(rate);
            }
            let done = if chord {
                // linear convergence at `rate`: the error left is about step·rate/(1 − rate).
                // The rate wanders from step to step (0.02 after 0.09 was seen on the coil
                // branch), so the slowest one seen stands for it: the last alone let an
                // error of 2e-10 in κ0 pass.
                step <= opts.step_tol * size
                    || (prev_step.is_finite()
                        && slowest < 0.5
                        && step * slowest / (1.0 - slowest) <= opts.step_tol * size)
            } else {
                // Stop when the update, or the error left after it (estimated from the
                // observed contraction step/prev_step), is below tolerance. Stagnation at
                // a tiny step is the rounding floor of a large grid, not a failure.
                // Measured at a converged point, the steps Newton still takes are
                // rounding noise of ≈ 1e-14 (N ≤ 64), 3e-12 (N = 512), 3e-11
                // (N = 2048); ε·N² lies 10–40× above that and far below any real error.
                step <= opts.step_tol * size
                    || (prev_step.is_finite() && rate < 0.1 && rate * step <= opts.step_tol * size)
                    || (step <= rounding_floor * size && rate > 0.5)
            };
            if done {
                converged = true;
                break;
            }
            if chord && prev_step.is_finite() && rate > CHORD_RATE {
                // too slow: give up the kept factorisation (the caller restarts Newton
                // from the start, so the root found is the one plain Newton finds)
                break;
            }
            prev_step = step;
        }
        history.push(inf_norm(&r));
        if !history.last().is_some_and(|v| v.is_finite()) {
            converged = false;
        }
        Iterated {
            out: NewtonRun {
                theta,
                iterations,
                history,
                converged,
                det_sign,
            },
            chord_only,
        }
    }
}

/// One pass of the iteration, and whether it used only the kept factorisation.
struct Iterated {
    out: NewtonRun,
    chord_only: bool,
}

pub(crate) fn inf_norm(v: &[f64]) -> f64 {
    // four lanes of maxima (the same value as one running maximum: max is exact), and
    // whether a NaN was seen, which `f64::max` alone would drop
    let (mut lanes, mut nan) = ([0.0f64; 4], [false; 4]);
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            let a = c[k].abs();
            lanes[k] = if a > lanes[k] { a } else { lanes[k] };
            nan[k] |= a.is_nan();
        }
    }
    for &x in chunks.remainder() {
        lanes[0] = lanes[0].max(x.abs());
        nan[0] |= x.is_nan();
    }
    if nan.iter().any(|&b| b) {
        f64::NAN
    } else {
        lanes.iter().fold(0.0f64, |m, &x| m.max(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::Grid;

    /// The first entry where two matrices of one size differ.
    fn first_difference(a: &Mat<f64>, b: &Mat<f64>) -> Option<(usize, usize)> {
        (0..a.ncols())
            .flat_map(|c| (0..a.nrows()).map(move |r| (r, c)))
            .find(|&(r, c)| a[(r, c)] != b[(r, c)])
    }

    /// A reference placed ahead is kept only where the bound proves the sign at the
    /// point it was made for, and then has that point's sign: from the previous point
    /// on the path it is kept; from a previous state that throws θ far off the path, or
    /// A far back, it is refused (the caller then factors at the solution); an
    /// extrapolated state that may touch is refused before anything is factored.
    #[test]
    fn a_reference_ahead_is_kept_only_where_it_proves_the_sign_at_the_point() {
        let n = 32;
        let op = Operator::new(std::sync::Arc::new(Grid::new(n)), 0.22, 0.0);
        let at = |a: f64| Params::kernel(8.0, a, 0.22, 0.0).without_contact();
        let opts = NewtonOptions::default();
        let mut ws = NewtonWorkspace::new(n + 1);
        let before = System::new(&op, &at(0.5));
        let prev = before.newton(vec![0.0; n + 1], &opts, &mut ws);
        assert!(prev.converged);
        let sys = System::new(&op, &at(0.51));
        let here = sys.newton(prev.theta.clone(), &opts, &mut ws);
        assert!(here.converged);
        let truth = sys.jacobian(&here.theta).as_ref().determinant().signum();
        // (offset of the previous θ, previous A, kept): on the path; θ thrown off it;
        // θ on it but A far back, so that only the gain's part of the bound refuses
        for (far, a, kept) in [(0.0, 0.5, true), (1.0, 0.5, false), (0.0, 0.3, false)] {
            ws.last = Some(Converged {
                key: before.key,
                g: 8.0,
                a,
                theta: prev.theta.iter().map(|t| t - far).collect(),
            });
            ws.past = 5;
            let made = ws.counts.factorizations;
            let got = sys.refactor_ahead(&here.theta, &mut ws);
            assert_eq!(got, kept, "offset {far}, A {a}");
            assert_eq!(ws.counts.factorizations, made + 1);
            let r = ws.reference.as_ref().unwrap();
            let placed = 0.51 + 3.0 * (0.51 - a);
            assert!((r.a - placed).abs() < 1e-12, "placed at A = {}", r.a);
            if kept {
                assert_eq!(ws.lu.det_sign_log().0, truth);
            }
        }
        // with contact on, an extrapolated state that may touch (its turning grown by
        // 9 rad) is refused before anything is factored: the bound does not know the
        // contact terms
        let touching = System::new(&op, &Params::kernel(8.0, 0.51, 0.22, 0.0));
        assert!(!touching.may_touch(&here.theta));
        let nodes = op.grid.nodes();
        ws.last = Some(Converged {
            key: touching.key,
            g: 8.0,
            a: 0.5,
            theta: here
                .theta
                .iter()
                .zip(nodes)
                .map(|(t, s)| t - 3.0 * s)
                .collect(),
        });
        ws.past = 5;
        let made = ws.counts.factorizations;
        assert!(!touching.refactor_ahead(&here.theta, &mut ws));
        assert_eq!(ws.counts.factorizations, made);
    }

    /// The ∞-norm in lanes is the running maximum of |x| (the same value: max is
    /// exact), and NaN wherever an entry is NaN, for every length and place.
    #[test]
    fn the_infinity_norm_in_lanes_is_the_running_maximum_and_keeps_nan() {
        let plain = |v: &[f64]| {
            v.iter().fold(0.0f64, |m, x| {
                if m.is_nan() || x.is_nan() {
                    f64::NAN
                } else {
                    m.max(x.abs())
                }
            })
        };
        for len in 0..20 {
            let v: Vec<f64> = (0..len)
                .map(|i| ((i * 7 % 5) as f64 - 2.2) * 1.5f64.powi(i as i32))
                .collect();
            assert_eq!(inf_norm(&v).to_bits(), plain(&v).to_bits(), "length {len}");
            for at in 0..len {
                for special in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0] {
                    let mut w = v.clone();
                    w[at] = special;
                    let (a, b) = (inf_norm(&w), plain(&w));
                    assert!(
                        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                        "{w:?}: {a} against {b}"
                    );
                }
            }
        }
    }

    /// The interior operator written straight from L, the load and the tip row is the
    /// general elimination of the full Jacobian (the same values, a zero's sign aside) in
    /// every regime and tip condition; a value that is not finite is refused; where the
    /// penalty acts, the general elimination is what runs.
    #[test]
    fn the_direct_interior_operator_is_the_elimination_of_the_jacobian() {
        let cases = [
            Params::kernel(8.0, 1.2, 0.22, 0.0),
            Params::kernel(4.0, 2.0, 0.1, 0.3),
            Params::kernel(4.0, -1.5, 0.1, 0.3),
            Params::kernel(6.0, 0.0, 0.0, 0.0),
            Params::kernel(5.0, 1.0, 0.0, 0.2).with_bc(TipBc::Moment),
            Params::global(3.0, 0.5),
            Params::kernel(8.0, 1.2, 0.22, 0.0).without_contact(),
        ];
        for n in [16, 33] {
            let grid = std::sync::Arc::new(Grid::new(n));
            for p in cases {
                let (ws, wa) = if p.global { (0.0, 0.0) } else { (p.ws, p.wa) };
                let op = Operator::new(grid.clone(), ws, wa);
                let sys = System::new(&op, &p);
                let theta: Vec<f64> = grid
                    .nodes()
                    .iter()
                    .map(|s| 0.7 * (3.0 * s).sin() + 0.2 * s)
                    .collect();
                let general = super::super::stability::constrained(&sys.jacobian(&theta)).unwrap();
                let mut direct = Mat::zeros(n - 1, n - 1);
                assert!(sys.interior_operator_into(&theta, &mut direct));
                let at = first_difference(&direct, &general);
                assert!(at.is_none(), "{p:?}, N = {n}: differs at {at:?}");
                let mut bad = theta.clone();
                bad[n / 2] = f64::NAN;
                assert!(
                    !sys.interior_operator_into(&bad, &mut direct),
                    "{p:?}: NaN accepted"
                );
            }
        }
        // a closed loop (θ = 2πs: the tip comes back to the clamp) with contact on: the
        // penalty acts, the general elimination runs, and S is not the contact-free one
        let n = 33;
        let grid = std::sync::Arc::new(Grid::new(n));
        let op = Operator::new(grid.clone(), 0.22, 0.0);
        let loop_theta: Vec<f64> = grid
            .nodes()
            .iter()
            .map(|s| 2.0 * std::f64::consts::PI * s)
            .collect();
        let p = Params::kernel(8.0, 1.2, 0.22, 0.0);
        let touching = System::new(&op, &p);
        assert!(touching.touch_at(&loop_theta).is_some());
        let general =
            super::super::stability::constrained(&touching.jacobian(&loop_theta)).unwrap();
        let mut direct = Mat::zeros(n - 1, n - 1);
        assert!(touching.interior_operator_into(&loop_theta, &mut direct));
        let free = System::new(&op, &p.without_contact());
        let mut without = Mat::zeros(n - 1, n - 1);
        assert!(free.interior_operator_into(&loop_theta, &mut without));
        let at = first_difference(&direct, &general);
        assert!(
            at.is_none(),
            "the contact Jacobian's elimination differs at {at:?}"
        );
        let moved = (&direct - &without).norm_max();
        assert!(moved > 1.0, "the penalty did not enter S: {moved}");
    }
}
