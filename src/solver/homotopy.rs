//! Reaching a strongly nonlinear point from the straight rod, as the paper's Methods do:
//! ramp G with the feedback off, then ramp the gain (and α) up to the target, halving the
//! step whenever Newton fails or the shape moves farther than one step along a branch may.

use super::error::SolveError;
use super::solution::Solution;
use super::solve::Solver;
use crate::model::{Params, Regime};
use serde::Serialize;

/// How a target was reached.
#[derive(Debug, Clone, Default, Serialize)]
pub struct HomotopyReport {
    /// True when Newton from θ = 0 converged directly (every iteration lowering the
    /// residual, landing on a state free of contact and of self-crossing whose
    /// determinant sign shows no saddle).
    pub direct: bool,
    /// Converged intermediate solves in the G ramp and in the gain ramp.
    pub g_steps: usize,
    pub gain_steps: usize,
    /// Failed attempts (each followed by a halved step): Newton did not converge, or
    /// the shape moved farther than `super::MAX_STEP_CHANGE`.
    pub rejected: usize,
    /// Where a ramp had to step farther than `super::MAX_STEP_CHANGE` even at its shortest
    /// step, or after Newton failed at every step down to it (the parameter's name and its
    /// last value on the branch): its branch ended there (a fold, as far as the ramp can
    /// tell), and the state reached is a far one, not one the ramp followed from rest.
    pub left_branch: Option<(&'static str, f64)>,
}

/// The shortest ramp step (a fraction of the ramp).
const MIN_STEP: f64 = 1.0 / (1u64 << 30) as f64;
const MAX_SOLVES: usize = 2000;
/// Ramp steps shorter than this (a fraction of the ramp) do not try finer grids when
/// Newton fails on the current one; nor do steps along the branch from a resolved state.
const CLIMB_STEP: f64 = 1.0 / 64.0;
/// The first step off the end of a branch (a fraction of the ramp).
const LEAVE_STEP: f64 = 0.25;

impl Solver {
    /// Solves at `target`, from θ = 0 if Newton gets there, otherwise by continuation.
    pub fn reach(&mut self, target: &Params) -> Result<(Solution, HomotopyReport), SolveError> {
        target.validate()?;
        let mut report = HomotopyReport::default();
        // Newton from the straight rod is trusted only when every iteration reduced the
        // residual: a wandering iteration may land on a branch not connected to θ = 0.
        // The residual's floor grows like N⁴ × rounding, so "reduced" is judged above ten
        // times the final residual. A landing in contact is not trusted either: the
        // penalty switches on where the gap closes, the equations are not smooth there,
        // and which side of that switch an iterate falls on can decide the state reached
        // (at G = 30, A = −3.89, W_s = 0.3 a change of the LU's rounding alone moved the
        // direct landing from the sagging branch to a coil resting on itself). Nor is a
        // landing whose Jacobian's determinant sign shows an odd number of real growing
        // modes (a saddle: the same point once landed on the unstable middle branch,
        // κ0 = −2.35, after a change of the cosine's rounding), or a shape that passes
        // through itself. Nor is a landing free of contact whose Newton iterates met the
        // penalty on the way (the same switch): at G = 30, A = −2, W_s = 0.3, N = 64 Newton
        // from rest went through contact and landed, monotonically and free, on the
        // curled stable state κ0 = 3.2389, where the ramp (and automatic N) give the
        // sagging κ0 = −7.1695 connected to rest.
        // The residual's history and the cheap refusals are judged on the first
        // converged run, before automatic resolution refines it: that run is the one
        // from θ = 0 (a refined run starts next to its answer), and a landing that is
        // refused anyway is not carried up the ladder (at G = 20, A = −1.5, W = 0.01 a
        // wild landing climbed to N = 2048 for 17 s before its refusal). A landing in
        // contact is not compared with finer grids either, for the same reason.
        let monotone = |sol: &Solution| {
            sol.residual_history
                .windows(2)
                .all(|w| w[1] < w[0].max(1e-8).max(10.0 * sol.residual))
        };
        if let Ok(first) = self.solve_unrefined(target, None)
            && monotone(&first)
            && !first.touching()
            && !first.touched_on_the_way
            && first.crossing().is_none()
        {
            let sol = self.settle(first);
            if monotone(&sol) && self.admits_direct_landing(&sol) {
                report.direct = true;
                return Ok((sol, report));
            }
        }
        // Stage 1: the passive rod (feedback off; the local regime is the passive rod at G_eff).
        let mut passive = Params {
            a: 0.0,
            alpha: 0.0,
            ..*target
        };
        let g_end = if target.regime() == Regime::Local {
            target.g_eff()
        } else {
            target.g
        };
        if target.regime() == Regime::Local {
            passive.ws = 0.0;
            passive.wa = 0.0;
        }
        let start = Params { g: 0.0, ..passive };
        let mut current = self.solve(&start, None)?;
        current = self.ramp(
            &mut report,
            "G",
            current,
            |t| Params {
                g: t * g_end,
                ..passive
            },
            true,
        )?;
        // Stage 2: the gain and the tip moment.
        if target.regime() != Regime::Local {
            let from = current.params;
            current = self.ramp(
                &mut report,
                "gain",
                current,
                |t| Params {
                    a: from.a + t * (target.a - from.a),
                    alpha: from.alpha + t * (target.alpha - from.alpha),
                    ..*target
                },
                false,
            )?;
        }
        let sol = self.solve(target, Some(&current))?;
        Ok((sol, report))
    }

    /// Whether `reach` may take `sol` as Newton's direct landing from the straight rod,
    /// as far as the state itself goes (the residual's history is checked apart): free
    /// of contact, not passing through itself, and with the determinant sign of a state
    /// without an odd number of real growing modes
    /// (`System::det_sign_without_real_growth`), which rules out saddles.
    pub fn admits_direct_landing(&mut self, sol: &Solution) -> bool {
        let op = self.operator(sol.n, &sol.params);
        let sign = super::newton::System::new(&op, &sol.params).det_sign_without_real_growth();
        !sol.touching() && sol.det_sign == sign && sol.crossing().is_none()
    }

    fn ramp(
        &mut self,
        report: &mut HomotopyReport,
        stage: &'static str,
        mut current: Solution,
        at: impl Fn(f64) -> Params,
        is_g: bool,
    ) -> Result<Solution, SolveError> {
        let (mut t, mut dt) = (0.0f64, 0.25f64);
        let mut solves = 0;
        // the branch ended (no step of the shortest length stays on it): the next
        // converged step is taken wherever it lands, and recorded as leaving the branch
        let mut leaving = false;
        let ended = |t: f64| {
            let p = at(t);
            match (is_g, p.global) {
                (true, _) => ("G", p.g),
                (false, true) => ("alpha", p.alpha),
                (false, false) => ("A", p.a),
            }
        };
        while t < 1.0 {
            let next = (t + dt).min(1.0);
            solves += 1;
            // Finer grids only for a long step from a state its grid does not hold, or
            // the first, long step off the end of the branch (which may land on a state
            // that needs one). Otherwise Newton failing means the branch does not reach
            // the next value (a fold), and finer grids would only fail more slowly: near
            // G = 20, A = −1.05, W = 0.01 each try climbed to N = 2048 and cost 9 s, for
            // a two-minute failing solve.
            let climb = dt >= CLIMB_STEP && (!current.resolved() || (leaving && dt >= LEAVE_STEP));
            // A step in contact stays on its first grid: comparing a landing in contact
            // with finer grids can climb the whole ladder, a minute or more at the top
            // (at G = 30, W_s = 0.3, A = −4 two trial steps past the fold landed on the
            // coil and climbed to N = 1024 and 2048, 100 s, only to be rejected as far).
            // The ramp's last state is judged once, by the solve at the target.
            let attempt = (solves <= MAX_SOLVES).then(|| -> Result<Solution, SolveError> {
                let first = self.first_run(&at(next), Some(&current), climb)?;
                Ok(if first.touching() {
                    first
                } else {
                    self.settle(first)
                })
            });
            match attempt {
                // farther than a step along the branch goes: shorter steps, down to the
                // shortest, where the branch is taken to have ended
                Some(Ok(sol)) if !leaving && current.moved_far(&sol) && dt > MIN_STEP => {
                    report.rejected += 1;
                    dt *= 0.5;
                }
                Some(Ok(sol)) => {
                    // (a converged step near the last state, after Newton failed at every
                    // shorter one, stays on the branch: only a far one leaves it)
                    if current.moved_far(&sol) && report.left_branch.is_none() {
                        report.left_branch = Some(ended(t));
                    }
                    leaving = false;
                    current = sol;
                    t = next;
                    dt = (dt * 1.5).min(0.5);
                    if is_g {
                        report.g_steps += 1
                    } else {
                        report.gain_steps += 1
                    }
                }
                Some(Err(_)) if dt > MIN_STEP => {
                    report.rejected += 1;
                    dt *= 0.5;
                }
                // Newton fails at every step off the end of the branch (a fold): step off
                // it, as far as Newton converges, to whatever state it finds
                Some(Err(_)) if !leaving && t > 0.0 => {
                    report.rejected += 1;
                    leaving = true;
                    dt = LEAVE_STEP;
                }
                Some(Err(e)) => {
                    return Err(SolveError::ContinuationFailed {
                        stage,
                        reached: t,
                        cause: Box::new(e),
                    });
                }
                None => {
                    let e = SolveError::NotConverged {
                        n: current.n,
                        iterations: MAX_SOLVES,
                        residual: f64::NAN,
                    };
                    return Err(SolveError::ContinuationFailed {
                        stage,
                        reached: t,
                        cause: Box::new(e),
                    });
                }
            }
        }
        Ok(current)
    }
}
