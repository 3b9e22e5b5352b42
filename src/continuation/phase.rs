//! Phase diagrams: on a grid of two parameters, continue along the third and record
//! where the morphology changes (jumps, branch points), with the shape on each side.
//! Lines are independent and run in parallel (rayon); results keep the grid order.

use super::branch::{Branch, EventKind};
use super::natural::{SweepOptions, natural};
use super::param::{Range, RangeError, SweepParam};
use crate::model::{Convention, Params, Resolution, TipBc};
use crate::solver::Solver;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Largest number of solves a diagram may ask for (lines × steps).
pub const MAX_PHASE_POINTS: usize = 20_000_000;

/// Which diagram: the paper's Fig. 2C (mixed) or Fig. 3 (nonlocal at fixed W_s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PhaseKind {
    /// Axes (G, W, A/W) with W_s = W, W_a = 0.
    Mixed,
    /// Axes (G, W_a, A/(W_s W_a)) at fixed W_s.
    Nonlocal { ws: f64 },
}

/// The axis the continuation runs along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Along {
    G,
    /// The scaled gain (A/W or A/(W_s W_a)).
    Gain,
}

/// One grid line: the two fixed axis values and the parameter points along it.
type GridLine = ([f64; 2], Vec<Params>);

/// A full diagram request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSpec {
    pub kind: PhaseKind,
    pub g: Range,
    /// W (mixed) or W_a (nonlocal).
    pub w: Range,
    /// A/W (mixed) or A/(W_s W_a) (nonlocal).
    pub gain: Range,
    pub along: Along,
    pub bc: TipBc,
    pub resolution: Resolution,
    /// Kernel strength convention of every point.
    pub convention: Convention,
}

/// A change of morphology along one line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transition {
    pub kind: EventKind,
    /// Where on the continued axis: the event's value (for a jump or a runaway the last
    /// value on the branch), along the gain in units of the axis (A/W or A/(W_s·W_a)).
    pub at: f64,
    /// The state at `at` on the branch being left, for a jump or a runaway (before, the
    /// grid point before, at another value); for other events the event's state.
    pub kappa0_before: f64,
    pub tip_y_before: f64,
    /// The state at the next grid point (where a jump lands).
    pub kappa0_after: f64,
    pub tip_y_after: f64,
}

/// The outcome of one line of the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineResult {
    /// Values of the two fixed axes (in the order G, W, gain minus the continued one).
    pub fixed: [f64; 2],
    pub points: usize,
    pub failed: usize,
    pub transitions: Vec<Transition>,
    /// Set when the line could not start (no equilibrium at its first point).
    pub error: Option<String>,
}

impl PhaseSpec {
    /// Checks widths and size; errors name the axis.
    pub fn validate(&self) -> Result<(), RangeError> {
        let (field, range) = match self.kind {
            PhaseKind::Mixed => ("W", self.w),
            PhaseKind::Nonlocal { .. } => ("Wa", self.w),
        };
        for v in [range.from, range.to] {
            if !(0.0..=1.0).contains(&v) {
                return Err(RangeError::OutOfBounds {
                    field: field.into(),
                    value: v,
                    lo: 0.0,
                    hi: 1.0,
                });
            }
        }
        if let PhaseKind::Nonlocal { ws } = self.kind
            && !(ws > 0.0 && ws <= 1.0)
        {
            return Err(RangeError::OutOfBounds {
                field: "Ws".into(),
                value: ws,
                lo: 0.0,
                hi: 1.0,
            });
        }
        let along = self.along_range();
        if along.count < 2 {
            return Err(RangeError::Steps(along.count));
        }
        let total = self.g.count * self.w.count * self.gain.count;
        if total > MAX_PHASE_POINTS {
            return Err(RangeError::Count {
                field: "grid (lines × steps)".into(),
                count: total,
                max: MAX_PHASE_POINTS,
            });
        }
        Ok(())
    }

    fn along_range(&self) -> Range {
        match self.along {
            Along::G => self.g,
            Along::Gain => self.gain,
        }
    }

    /// Parameters at (G, W-axis, gain-axis).
    pub fn params(&self, g: f64, w: f64, gain: f64) -> Params {
        let p = match self.kind {
            PhaseKind::Mixed => Params::kernel(g, gain * w, w, 0.0).without_contact(),
            PhaseKind::Nonlocal { ws } => Params::kernel(g, gain * ws * w, ws, w).without_contact(),
        };
        p.with_bc(self.bc).with_convention(self.convention)
    }

    /// The lines: (fixed values, parameters at each step, continued SweepParam).
    fn lines(&self) -> Vec<GridLine> {
        let mut out = Vec::new();
        match self.along {
            Along::G => {
                for &w in &self.w.values() {
                    for &k in &self.gain.values() {
                        out.push((
                            [w, k],
                            self.g
                                .values()
                                .iter()
                                .map(|&g| self.params(g, w, k))
                                .collect(),
                        ));
                    }
                }
            }
            Along::Gain => {
                for &g in &self.g.values() {
                    for &w in &self.w.values() {
                        out.push((
                            [g, w],
                            self.gain
                                .values()
                                .iter()
                                .map(|&k| self.params(g, w, k))
                                .collect(),
                        ));
                    }
                }
            }
        }
        out
    }

    /// The fixed values of every line, in grid order (what `lines` pairs with each path).
    pub fn fixed_values(&self) -> Vec<[f64; 2]> {
        let (outer, inner) = match self.along {
            Along::G => (self.w.values(), self.gain.values()),
            Along::Gain => (self.g.values(), self.w.values()),
        };
        outer
            .iter()
            .flat_map(|&a| inner.iter().map(move |&b| [a, b]))
            .collect()
    }

    pub fn line_count(&self) -> usize {
        match self.along {
            Along::G => self.w.count * self.gain.count,
            Along::Gain => self.g.count * self.w.count,
        }
    }

    /// Runs every line (in parallel), calling `tick` after each; results in grid order.
    pub fn run(&self, tick: &(dyn Fn() + Sync)) -> Result<Vec<LineResult>, RangeError> {
        Ok(self
            .run_selected(&|_| true, tick)?
            .into_iter()
            .map(|(_, l)| l)
            .collect())
    }

    /// Runs the lines whose grid index `keep` accepts (in parallel), with their index, in
    /// grid order. Each line's result depends on that line alone (no solver state
    /// crosses lines), so any selection reproduces the full run's lines exactly.
    pub fn run_selected(
        &self,
        keep: &(dyn Fn(usize) -> bool + Sync),
        tick: &(dyn Fn() + Sync),
    ) -> Result<Vec<(usize, LineResult)>, RangeError> {
        self.validate()?;
        let lines: Vec<(usize, GridLine)> = self
            .lines()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| keep(*i))
            .collect();
        let along = self.along;
        let resolution = self.resolution;
        // along the gain axis the continuation runs in A: A per unit of the axis (W or
        // W_s·W_a) takes its events back to the axis
        let per_unit = |fixed: [f64; 2]| match along {
            Along::G => 1.0,
            Along::Gain => self.params(fixed[0], fixed[1], 1.0).a,
        };
        Ok(lines
            .par_iter()
            .map_init(
                || Solver::new(resolution),
                |solver, (i, (fixed, path))| {
                    solver.forget_factorization();
                    let r = run_line(solver, *fixed, path, along, per_unit(*fixed));
                    tick();
                    (*i, r)
                },
            )
            .collect())
    }
}

/// Continues one line; `per_unit` is the continued parameter's change per unit of the
/// axis (events are reported on the axis).
fn run_line(
    solver: &mut Solver,
    fixed: [f64; 2],
    path: &[Params],
    along: Along,
    per_unit: f64,
) -> LineResult {
    let (param, values): (SweepParam, Vec<f64>) = match along {
        Along::G => (SweepParam::G, path.iter().map(|p| p.g).collect()),
        Along::Gain => (SweepParam::A, path.iter().map(|p| p.a).collect()),
    };
    let opts = SweepOptions {
        stability: false,
        ..SweepOptions::default()
    };
    let result = natural(
        solver,
        &path[0],
        param,
        &values,
        None,
        &opts,
        &mut |_, _| {},
    );
    match result {
        Ok(branch) => LineResult {
            fixed,
            points: branch.points.len(),
            failed: branch.failed_count(),
            transitions: transitions(&branch, per_unit),
            error: None,
        },
        Err(e) => LineResult {
            fixed,
            points: 0,
            failed: values.len(),
            transitions: Vec::new(),
            error: Some(e.to_string()),
        },
    }
}

/// Each event with the state where it happens and the grid point at it, its value
/// divided by `per_unit`.
fn transitions(branch: &Branch, per_unit: f64) -> Vec<Transition> {
    branch
        .events
        .iter()
        .filter(|e| e.index > 0 && e.kind != EventKind::Resolution)
        .map(|e| {
            let after = &branch.points[e.index];
            Transition {
                kind: e.kind,
                // (a gain line at W = 0 has A = 0 throughout: nothing to convert)
                at: if per_unit == 0.0 {
                    e.value
                } else {
                    e.value / per_unit
                },
                // the state left (a jump or a runaway), else the event's own (a fold,
                // a contact onset)
                kappa0_before: e.left.map_or(e.kappa0, |l| l[0]),
                tip_y_before: e.left.map_or(e.tip_y, |l| l[1]),
                kappa0_after: after.kappa0,
                tip_y_after: after.tip_y,
            }
        })
        .collect()
}

/// CSV of the transitions (one row each) and of the lines (one row each).
pub fn phase_csv(spec: &PhaseSpec, lines: &[LineResult]) -> (String, String) {
    let (a, b, c) = match (spec.kind, spec.along) {
        (PhaseKind::Mixed, Along::G) => ("W", "AoverW", "G"),
        (PhaseKind::Mixed, Along::Gain) => ("G", "W", "AoverW"),
        (PhaseKind::Nonlocal { .. }, Along::G) => ("Wa", "AoverWsWa", "G"),
        (PhaseKind::Nonlocal { .. }, Along::Gain) => ("G", "Wa", "AoverWsWa"),
    };
    let mut tr = format!("{a},{b},kind,{c},kappa0_before,tip_y_before,kappa0_after,tip_y_after\n");
    let mut summary = format!("{a},{b},points,failed,transitions,error\n");
    for l in lines {
        for t in &l.transitions {
            let kind = t.kind.name().replace(' ', "-");
            tr.push_str(&format!(
                "{},{},{kind},{:.10},{:.10},{:.10},{:.10},{:.10}\n",
                crate::output::num(l.fixed[0]),
                crate::output::num(l.fixed[1]),
                t.at,
                t.kappa0_before,
                t.tip_y_before,
                t.kappa0_after,
                t.tip_y_after
            ));
        }
        let err = l.error.as_deref().unwrap_or("").replace([',', '\n'], ";");
        summary.push_str(&format!(
            "{},{},{},{},{},{}\n",
            crate::output::num(l.fixed[0]),
            crate::output::num(l.fixed[1]),
            l.points,
            l.failed,
            l.transitions.len(),
            err
        ));
    }
    (tr, summary)
}
