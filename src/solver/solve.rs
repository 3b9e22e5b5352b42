//! The solver façade: grids and operators cached by (N, W_s, W_a), warm starts from any
//! grid, fixed or automatic resolution.

use super::contact::ContactModel;
use super::error::SolveError;
use super::newton::{NewtonOptions, NewtonRun, NewtonWorkspace, System};
use super::operator::Operator;
use super::solution::Solution;
use crate::model::{MAX_N, MIN_N, Params, Resolution};
use crate::spectral::{Grid, lobatto_interpolate};
use std::collections::HashMap;
use std::sync::Arc;

/// The largest grid on which a single state is classified by a full decomposition
/// (`Solver::stability_alone`, about 1 s there); `solve` and `equilibria` leave larger
/// ones unclassified and say so.
pub const ALONE_MAX_N: usize = 512;

/// Trailing-coefficient tolerance of automatic resolution.
pub const AUTO_TAIL_TOL: f64 = 1e-12;
/// A touching state is resolved when κ0, ỹ(1) and x̃(1) change by at most this on each
/// of the next `CONTACT_RUNGS` finer grids of the ladder.
pub const CONTACT_N_TOL: f64 = 1e-4;
/// How many finer rungs of the ladder a touching state is compared with.
pub const CONTACT_RUNGS: usize = 2;
/// Rungs in a row on which a touching state's change may fail to shrink before the
/// climb up the ladder stops.
const CONTACT_STALLS: usize = 2;
/// A climb that stalls hands back its best-resolved rung instead of the state it was
/// given when that rung's change is below this fraction of the given state's (the grids
/// did converge, only not to `CONTACT_N_TOL`).
const CONTACT_PROGRESS: f64 = 0.1;
/// Stiffness raises by √10 allowed per solve (k̂ up to 10⁴ times the start).
const STIFFNESS_RAISES: usize = 8;
/// The soft start of the stiffness ladder when Newton fails at full stiffness.
const SOFT_START: f64 = 1e-4;
/// Kernel quadrature tolerance of automatic resolution.
pub const AUTO_KERNEL_TOL: f64 = 1e-13;
/// A resolved solution may move down the ladder when the coefficients beyond the smaller
/// grid's trailing tenth are below this fraction of the tail tolerance.
const COARSEN_MARGIN: f64 = 1e-2;
/// Degrees tried by automatic resolution, smallest first.
pub const AUTO_LADDER: [usize; 19] = [
    24, 32, 48, 64, 96, 128, 160, 192, 256, 320, 384, 448, 512, 640, 768, 1024, 1280, 1536, 2048,
];
const CACHE_OPERATORS: usize = 8;

/// Owns the cached grids and operators; cheap to keep alive across many solves.
///
/// ```
/// use elastica::{Params, Resolution, Solver};
/// // the passive rod at G = 1 (no feedback): the small-angle value is −G/2 = −0.5
/// let (sol, _) = Solver::new(Resolution::Auto).reach(&Params::kernel(1.0, 0.0, 0.0, 0.0)).unwrap();
/// assert!(sol.resolved());
/// assert!((sol.kappa0 + 0.5).abs() < 0.02);
/// ```
#[derive(Debug, Default)]
pub struct Solver {
    grids: HashMap<usize, Arc<Grid>>,
    operators: Vec<Arc<Operator>>,
    /// Kernel quadrature errors by (N, width bits): what the ladder reads, without
    /// building whole operators.
    kernel_errors: HashMap<(usize, u64), f64>,
    pub resolution: Resolution,
    pub newton: NewtonOptions,
    /// Newton's LU, reused by every solve on a grid of the same size (and kept as the
    /// chord steps' Jacobian for the next solve on the same operator).
    workspace: Option<NewtonWorkspace>,
    /// Stability classifications in the order they are asked for (a branch's points
    /// follow the eigenvalues near the axis instead of decomposing each Jacobian).
    pub tracker: super::tracking::StabilityTracker,
    /// The largest grid Newton has run on (what a search cost, in the one number that
    /// sets it: a run at N costs O(N³)).
    largest_grid: usize,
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
        let conv = p.convention;
        if let Some(pos) = self
            .operators
            .iter()
            .position(|o| o.matches(n, ws, wa) && o.convention == conv)
        {
            let op = self.operators.remove(pos);
            self.operators.push(op.clone());
            return op;
        }
        let grid = self.grid(n);
        let op = Arc::new(Operator::with_convention(grid, ws, wa, conv));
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
        let first = self.first_run(params, guess, true)?;
        Ok(self.settle(first))
    }

    /// A first converged run moved where the resolution asks: along the ladder in
    /// automatic resolution, and a touching state compared with finer grids.
    pub fn settle(&mut self, first: Solution) -> Solution {
        match self.resolution {
            Resolution::Auto => self.refine(first),
            Resolution::Fixed(_) => self.check_contact(first),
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
            Some(g) => self.interpolate_to(n, g),
            None => vec![0.0; n + 1],
        };
        self.solve_from_theta(n, params, theta0)
    }

    /// `g`'s θ at the nodes of the grid of degree `n` (its own when it lives there).
    fn interpolate_to(&mut self, n: usize, g: &Solution) -> Vec<f64> {
        if g.n == n {
            return g.theta.clone();
        }
        self.grid(n)
            .nodes()
            .iter()
            .map(|&t| lobatto_interpolate(g.s(), &g.theta, t))
            .collect()
    }

    /// Newton from nodal values `theta0` on the grid of degree `n` = `theta0.len() − 1`.
    pub fn solve_from_theta(
        &mut self,
        n: usize,
        params: &Params,
        theta0: Vec<f64>,
    ) -> Result<Solution, SolveError> {
        let mut unbounded = f64::INFINITY;
        self.solve_below(n, params, theta0, &mut unbounded)
    }

    /// Newton from `theta0` at `params`' own stiffness, never raised: a step of
    /// continuation along a branch of touching states at the stiffness of the state it
    /// starts from. (Raised from the user's k̂ on every step, as `solve_from_theta` does,
    /// neighbouring steps of a tight coil stopped at stiffnesses 10⁶ to 10⁹, so their
    /// states differed by more than the step did and every step looked like a jump.)
    pub fn solve_at_stiffness(
        &mut self,
        n: usize,
        params: &Params,
        theta0: Vec<f64>,
    ) -> Result<Solution, SolveError> {
        let mut ceiling = params.stiffness;
        self.solve_below(n, params, theta0, &mut ceiling)
    }

    /// `sol` at the least stiffness of the ladder k̂·√10^j (k̂ = `floor`, j ≤ 8) at which
    /// it penetrates less than 1 % of h: lowered by √10 a step while it is still the same
    /// state within 1 %, raised as `solve_from_theta` raises while it is not. The least
    /// such stiffness belongs to the state, not to the stiffness a continuation reached,
    /// so a sweep down and one back give the same points. It need not be what a lone
    /// solve gives: on the coil at G = 30, W_s = 0.05, A = −1.45 Newton from k̂ fails, and
    /// a raise from 3.2·10⁸ is refused at 10⁹. A state no stiffness holds within 1 %
    /// stays as the raises leave it, labelled penetrating.
    pub fn settle_stiffness(&mut self, mut sol: Solution, floor: f64) -> Solution {
        let Some(c) = sol.contact.as_ref() else {
            // nothing touches: the penalty does not act, and the state is the user's
            // (a step from a touching state ran at that state's stiffness)
            sol.params.stiffness = floor;
            return sol;
        };
        let op = self.operator(sol.n, &sol.params);
        let mut p = sol.params;
        if c.penetrating() {
            // bounded as one solve's raises from k̂ are
            let mut ceiling = floor * 10f64.sqrt().powi(STIFFNESS_RAISES as i32 + 1);
            return self.raise(&op, p, sol, &mut ceiling);
        }
        while p.stiffness > floor * (1.0 + 1e-9) {
            // (down the ladder to k̂ itself, not a rounding below it)
            let softer = p.stiffness / 10f64.sqrt();
            p.stiffness = if softer < floor * (1.0 + 1e-9) {
                floor
            } else {
                softer
            };
            match self.newton_at(&op, &p, sol.theta.clone()) {
                // still the same touching state, within 1 % of h
                Ok(softer)
                    if softer.contact.as_ref().is_some_and(|c| !c.penetrating())
                        && !sol.moved_far(&softer)
                        && no_new_crossing(&sol, &softer) =>
                {
                    sol = softer
                }
                _ => break,
            }
        }
        sol
    }

    /// `solve_from_theta`, raising the stiffness only while it stays below `ceiling`; a
    /// raise that is refused lowers `ceiling` to the stiffness it tried (so a climb up the
    /// ladder does not try it again on every rung).
    fn solve_below(
        &mut self,
        n: usize,
        params: &Params,
        theta0: Vec<f64>,
        ceiling: &mut f64,
    ) -> Result<Solution, SolveError> {
        params.validate()?;
        if !(MIN_N..=MAX_N).contains(&n) || theta0.len() != n + 1 {
            return Err(crate::model::ParamError::NOutOfRange(n).into());
        }
        self.largest_grid = self.largest_grid.max(n);
        let op = self.operator(n, params);
        let mut p = *params;
        let sol = match self.newton_at(&op, &p, theta0.clone()) {
            Ok(sol) => sol,
            Err(e) if ContactModel::of(&p).is_some() => {
                // contact: a stiff penalty from a far guess; continue from a soft one
                let top = p.stiffness;
                p.stiffness = top * SOFT_START;
                let mut sol = self.newton_at(&op, &p, theta0).map_err(|_| e.clone())?;
                while p.stiffness < top {
                    p.stiffness = (p.stiffness * 10.0).min(top);
                    sol = self
                        .newton_at(&op, &p, sol.theta.clone())
                        .map_err(|_| e.clone())?;
                }
                // the path from `theta0` went through the penalty (it is why it is soft)
                sol.touched_on_the_way = true;
                sol
            }
            Err(e) => return Err(e),
        };
        Ok(self.raise(&op, p, sol, ceiling))
    }

    /// Raises the stiffness of `sol` (found at `p` on `op`'s grid) by √10 a step until
    /// it penetrates less than 1 % of h, below `ceiling` only; a stiffer solution is kept
    /// only when it penetrates less (else the last one is returned, labelled
    /// penetrating), and a refused raise lowers `ceiling` to the stiffness it tried.
    fn raise(
        &mut self,
        op: &Arc<Operator>,
        mut p: Params,
        mut sol: Solution,
        ceiling: &mut f64,
    ) -> Solution {
        for _ in 0..STIFFNESS_RAISES {
            let Some(depth) = sol
                .contact
                .as_ref()
                .filter(|c| c.penetrating())
                .map(|c| c.penetration)
            else {
                break;
            };
            p.stiffness *= 10f64.sqrt();
            // (a relative margin: the same stiffness reached from another start by
            // factors of √10 may differ in its last bits)
            if p.stiffness >= *ceiling * (1.0 - 1e-9) {
                break;
            }
            match self.newton_at(op, &p, sol.theta.clone()) {
                Ok(next)
                    if next.contact.as_ref().is_none_or(|c| c.penetration < depth)
                        && no_new_crossing(&sol, &next) =>
                {
                    sol = next
                }
                // refused (Newton failed, or the stiffer state penetrates no less or newly
                // crosses itself): not tried again on a finer rung either. Lowering the
                // ceiling on failures alone let a wild state found from far off (the
                // tests/contact.rs climb at G = 20, A = −3.6) reach a stiffness on one rung
                // from which Newton failed on the next, leaving it unchecked in N.
                _ => {
                    *ceiling = p.stiffness;
                    break;
                }
            }
        }
        sol
    }

    /// One Newton run at `p` on `op`'s grid, as a `Solution`.
    fn newton_at(
        &mut self,
        op: &Arc<Operator>,
        p: &Params,
        theta0: Vec<f64>,
    ) -> Result<Solution, SolveError> {
        let n = op.grid.degree();
        let system = System::new(op, p);
        let mut lu = match self.workspace.take() {
            Some(lu) if lu.dim() == n + 1 => lu,
            _ => NewtonWorkspace::new(n + 1),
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
        let mut sol = Solution::build(*p, op, theta, iterations, history);
        sol.det_sign = det_sign;
        sol.touched_on_the_way = system.engaged();
        Ok(sol)
    }

    /// A touching state compared with the same state on the next `CONTACT_RUNGS` finer
    /// rungs of the ladder (its `n_check`, the largest change); in automatic resolution,
    /// the coarsest rung from the one below it upwards whose state passes. The change to a
    /// single finer rung underestimates the error of an algebraically converging state
    /// (N = 24 at G = 20, W_s = 0.3, A = −3.6 changed by 8.9e-5 to N = 32 but was 1.6e-4
    /// off). Anything else is returned as it is.
    pub fn check_contact(&mut self, sol: Solution) -> Solution {
        if !sol.touching() || sol.n_check.is_some() {
            return sol;
        }
        let auto = self.resolution == Resolution::Auto;
        let params = sol.params;
        let coarser = AUTO_LADDER.iter().rev().copied().find(|&m| m < sol.n);
        let coarser = coarser.filter(|&m| auto && self.kernel_error(m, &params) <= AUTO_KERNEL_TOL);
        let sizes: Vec<usize> = coarser
            .into_iter()
            .chain([sol.n])
            .chain(AUTO_LADDER.iter().copied().filter(|&m| m > sol.n))
            .collect();
        let at = usize::from(coarser.is_some());
        let mut states: Vec<Option<Solution>> = (0..sizes.len()).map(|_| None).collect();
        states[at] = Some(sol);
        // the lowest stiffness Newton failed at on a rung of this climb; at first one raise
        // beyond what the raises of one solve reach from the given state's stiffness (so
        // a climb that starts each rung where the last stopped cannot compound them)
        let mut ceiling = params.stiffness * 10f64.sqrt().powi(STIFFNESS_RAISES as i32 + 1);
        if at == 1 {
            // the rung below, if its state passes, serves (so N comes down again)
            states[0] = self
                .solve_rung(sizes[0], &params, states[1].as_ref(), &mut ceiling)
                .ok()
                .filter(Solution::touching);
        }
        let first = if states[0].is_some() { 0 } else { at };
        let (mut last_change, mut stalls, mut given_change) = (None, 0, f64::NAN);
        // the rung (from the given one up) with the smallest change so far
        let mut best: Option<(usize, f64)> = None;
        for i in first..sizes.len() {
            let last = i + 1 + CONTACT_RUNGS;
            // compared with the full number of finer rungs (the top of the ladder has
            // fewer: its states stay unchecked)
            let mut complete = last <= sizes.len();
            let last = last.min(sizes.len());
            let mut change = 0.0_f64;
            for j in i + 1..last {
                if states[j].is_none() {
                    match self.solve_rung(sizes[j], &params, states[j - 1].as_ref(), &mut ceiling) {
                        Ok(next) => states[j] = Some(next),
                        Err(_) => {
                            complete = false;
                            break;
                        }
                    }
                }
                let (Some(judged), Some(next)) = (&states[i], &states[j]) else {
                    unreachable!("rungs {i} and {j} are solved above")
                };
                if auto && !next.touching() {
                    // a finer grid found no contact: judge it as any other state
                    let next = states[j].take().expect("solved above");
                    return self.refine(next);
                }
                change = change.max(observable_change(judged, next));
            }
            if !complete {
                // not compared (a finer solve failed, or too few finer rungs): the state
                // given, unchecked
                let given = if i < at { at } else { i };
                return states[given].take().expect("judged rungs are solved");
            }
            let mut judged = states[i].take().expect("judged rungs are solved");
            // a change that stops shrinking up the ladder is no convergence in N (a
            // state found from far away that differs on every grid): it stays unresolved
            // instead of climbing to the largest grid
            if i >= at {
                stalls = if last_change.is_some_and(|c| change >= c) {
                    stalls + 1
                } else {
                    0
                };
                last_change = Some(change);
            }
            if !auto || change <= CONTACT_N_TOL {
                judged.n_check = Some(change);
                return judged;
            }
            if i == at {
                given_change = change;
            }
            let held = judged.contact.as_ref().is_some_and(|c| !c.penetrating());
            if i >= at && held && best.is_none_or(|(_, c)| change < c) {
                best = Some((i, change));
            }
            states[i] = Some(judged);
            if stalls >= CONTACT_STALLS {
                // Where the grids converged by a factor of ten or more before the change
                // stopped shrinking, the best-resolved rung held within 1 % of h, labelled
                // with its change: the coil after the snap at G = 30, W_s = 0.05,
                // A = −1.4286 was handed back at N = 64 (κ0 −28.740, 4.6 % of h deep at
                // 3.2·10⁷, change 0.30, 0.33 off) where N = 320 holds it at 10⁹
                // (κ0 −28.4077, change 4.6e-4). Otherwise the state given, with its own
                // change (a state found from far away that differs on every grid, or one
                // sunk 96 % of h into itself whose rungs drift on when checked again; so
                // the next call, e.g. at the next point of a sweep, does not start two
                // rungs higher).
                let (k, c) = match best {
                    Some((k, c)) if c < CONTACT_PROGRESS * given_change => (k, c),
                    _ => (at, given_change),
                };
                let mut chosen = states[k].take().expect("judged rungs are kept");
                chosen.n_check = Some(c);
                return chosen;
            }
        }
        unreachable!("the top rung has no finer one and returns unchecked")
    }

    /// One rung of `check_contact`'s climb: Newton on the grid of degree `n` from the
    /// rung below's state, starting at the stiffness that state reached (a touching state
    /// raises it until it penetrates less than 1 % of h: from the given state's stiffness,
    /// `params`', every rung above the next would repeat the raises) and raising below
    /// `ceiling` only. At G = 30,
    /// W_s = 0.05, A = −1.4 (a coil, N = 48 to 1024) each rung had run Newton at
    /// k̂ = 10⁷ and 3.2·10⁷ and failed at 10⁸: 26 iterations a rung instead of 7.
    fn solve_rung(
        &mut self,
        n: usize,
        params: &Params,
        guess: Option<&Solution>,
        ceiling: &mut f64,
    ) -> Result<Solution, SolveError> {
        let Some(guess) = guess.filter(|_| (MIN_N..=MAX_N).contains(&n)) else {
            return self.solve_on(n, params, guess);
        };
        let mut p = *params;
        p.stiffness = p.stiffness.max(guess.params.stiffness);
        let theta0 = self.interpolate_to(n, guess);
        self.solve_below(n, &p, theta0, ceiling)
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

    /// Drops the factorisation kept for chord steps, so the next solve starts as a cold
    /// one would (used where results must not depend on what was solved before).
    pub fn forget_factorization(&mut self) {
        self.workspace = None;
    }

    /// Stability of a converged solution: the eigenvalues of its constrained
    /// linearisation, followed from the last classification where that is proven safe.
    pub fn stability(&mut self, sol: &Solution) -> Option<super::Stability> {
        if sol.n < 3 {
            return None;
        }
        let op = self.operator(sol.n, &sol.params);
        let system = System::new(&op, &sol.params);
        match system.interior_factored(&sol.theta) {
            Some((form, point)) => self.tracker.classify_factored(form, point),
            None => self.tracker.classify_with(sol.n - 1, |s| {
                system.interior_operator_and_point(&sol.theta, s)
            }),
        }
    }

    /// Stability of a state unrelated to the last one classified (a full decomposition,
    /// without the tracker's reference work; O(N³), about 1 s at `ALONE_MAX_N`, which
    /// callers that classify one state at a time keep to).
    pub fn stability_alone(&mut self, sol: &Solution) -> Option<super::Stability> {
        super::stability_of(&self.jacobian_of(sol))
    }

    /// The full Jacobian (boundary rows included) of a solution, on its own grid.
    fn jacobian_of(&mut self, sol: &Solution) -> faer::Mat<f64> {
        let op = self.operator(sol.n, &sol.params);
        System::new(&op, &sol.params).jacobian(&sol.theta)
    }

    /// The largest grid degree Newton has run on since this solver was made.
    pub fn largest_grid(&self) -> usize {
        self.largest_grid
    }

    /// What Newton did so far on this solver's current grid size (runs, runs on a kept
    /// factorisation alone, factorisations, linear solves, solves of the sign bound's
    /// norm estimates).
    pub fn newton_counts(&self) -> super::newton::NewtonCounts {
        self.workspace
            .as_ref()
            .map(|w| w.counts)
            .unwrap_or_default()
    }

    /// Quadrature error of both kernels of `p` on the grid of degree `n` (cached).
    pub fn kernel_error(&mut self, n: usize, p: &Params) -> f64 {
        if p.global {
            return 0.0;
        }
        let mut worst = 0.0f64;
        for w in [p.ws, p.wa] {
            if w == 0.0 {
                continue;
            }
            let key = (n, w.to_bits());
            let e = match self.kernel_errors.get(&key) {
                Some(&e) => e,
                None => {
                    let grid = self.grid(n);
                    let e = crate::model::kernel_error(&grid, w);
                    self.kernel_errors.insert(key, e);
                    e
                }
            };
            worst = worst.max(e);
        }
        worst
    }

    /// The smallest ladder degree ≥ `from` whose grid integrates the kernels of `p`
    /// (the top of the ladder when none does).
    fn first_kernel_degree(&mut self, p: &Params, from: usize) -> usize {
        for &n in AUTO_LADDER.iter().filter(|&&n| n >= from) {
            if self.kernel_error(n, p) <= AUTO_KERNEL_TOL {
                return n;
            }
        }
        MAX_N
    }

    /// The first converged Newton run of `solve`, before `settle` moves it along the
    /// ladder or compares a touching state with finer grids: on the fixed grid, or on the
    /// guess's (or the smallest that holds the kernels), trying up to four times finer
    /// where Newton fails.
    pub fn solve_unrefined(
        &mut self,
        params: &Params,
        guess: Option<&Solution>,
    ) -> Result<Solution, SolveError> {
        self.first_run(params, guess, true)
    }

    /// `solve_unrefined`, with the finer grids tried only when `climb`: a short step from
    /// a state its grid holds fails because the branch does not reach the new point (a
    /// fold), not because the grid is too coarse.
    pub(super) fn first_run(
        &mut self,
        params: &Params,
        guess: Option<&Solution>,
        climb: bool,
    ) -> Result<Solution, SolveError> {
        params.validate()?;
        if let Resolution::Fixed(n) = self.resolution.validated()? {
            return self.solve_on(n, params, guess);
        }
        let from = guess.map_or(AUTO_LADDER[0], |g| g.n);
        let mut n = self.first_kernel_degree(params, from);
        // Newton may fail on a coarse grid that cannot hold the shape: try finer ones.
        loop {
            match self.solve_on(n, params, guess) {
                Ok(sol) => return Ok(sol),
                Err(e) => match AUTO_LADDER.iter().find(|&&m| m > n) {
                    Some(&m) if climb && m <= 4 * from.max(AUTO_LADDER[0]) => {
                        n = self.first_kernel_degree(params, m)
                    }
                    _ => return Err(e),
                },
            }
        }
    }

    /// Moves a converged solution to the degree automatic resolution asks for: up the
    /// ladder (re-solving from the interpolated shape) while the kernels or the
    /// coefficient tail fail the test, down when a much smaller grid would pass it.
    /// Returns the best solution found; `Solution::resolved` says whether it passed.
    pub fn refine(&mut self, sol: Solution) -> Solution {
        if sol.touching() {
            return self.check_contact(sol);
        }
        if sol.resolved() {
            return self.coarsen(sol);
        }
        let params = sol.params;
        let mut best = sol;
        let mut from = best.n + 1;
        while from <= MAX_N {
            let n = self.first_kernel_degree(&params, from);
            if n <= best.n {
                break;
            }
            match self.solve_on(n, &params, Some(&best)) {
                Ok(next) => {
                    let done = next.resolved();
                    best = next;
                    if done {
                        return best;
                    }
                }
                Err(_) if n < MAX_N => {}
                Err(_) => break,
            }
            // Far from the tolerance: skip ahead (the cost is in the last rungs).
            from = if best.n == n && best.tail > 1e-6 {
                2 * n
            } else {
                n + 1
            }
            .min(MAX_N);
        }
        best
    }

    /// The resolved `sol` moved to the smallest ladder degree at most ¾ of its own whose
    /// trailing tenth its coefficients already leave far below the tolerance.
    fn coarsen(&mut self, sol: Solution) -> Solution {
        let grid = self.grid(sol.n);
        let mut coefs = vec![grid.coefficients(&sol.theta)];
        if sol.params.a != 0.0 && !sol.params.global {
            coefs.push(grid.coefficients(sol.moment()));
        }
        let fits = |m: usize| {
            coefs.iter().all(|c| {
                let scale = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let start = m + 1 - ((m + 1) / 10).max(3);
                let beyond = c[start.min(c.len())..]
                    .iter()
                    .fold(0.0f64, |a, v| a.max(v.abs()));
                scale == 0.0 || beyond <= COARSEN_MARGIN * AUTO_TAIL_TOL * scale
            })
        };
        let params = sol.params;
        let candidate = AUTO_LADDER
            .iter()
            .copied()
            .filter(|&m| 4 * m <= 3 * sol.n)
            .find(|&m| fits(m) && self.kernel_error(m, &params) <= AUTO_KERNEL_TOL);
        match candidate.map(|m| self.solve_on(m, &params, Some(&sol))) {
            Some(Ok(small)) if small.resolved() => small,
            _ => sol,
        }
    }
}

/// A change of the penalty's stiffness from `from` to `to` does not make the centreline
/// cross itself where it did not.
fn no_new_crossing(from: &Solution, to: &Solution) -> bool {
    to.crossing().is_none() || from.crossing().is_some()
}

/// The largest change of κ0, ỹ(1), x̃(1) between two solutions.
pub(crate) fn observable_change(a: &Solution, b: &Solution) -> f64 {
    (a.kappa0 - b.kappa0)
        .abs()
        .max((a.tip_y - b.tip_y).abs())
        .max((a.tip_x - b.tip_x).abs())
}
