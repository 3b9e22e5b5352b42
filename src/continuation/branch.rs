//! The record a continuation produces, whichever method made it: one entry per point,
//! with the events (jumps, folds, branch points) found along the way.

use super::param::SweepParam;
use crate::output::num;
use crate::solver::{Solution, Stability};
use serde::Serialize;

/// What a branch point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PointKind {
    /// A stable equilibrium (every eigenvalue has negative real part).
    Stable,
    /// An unstable equilibrium, followed by continuation on purpose (the rod would leave it).
    Unstable,
    /// An equilibrium whose stability was not computed.
    Unclassified,
    /// The stable state the rod relaxed to after its branch ended.
    JumpDestination,
    /// The branch ended and the rod's dynamics ran away (no equilibrium reached).
    Diverged,
    /// The branch ended and the rod kept oscillating.
    Oscillating,
    /// No equilibrium found (Newton failed, or the dynamics did not settle in time).
    NotConverged,
}

impl PointKind {
    pub fn name(self) -> &'static str {
        match self {
            PointKind::Stable => "stable",
            PointKind::Unstable => "unstable",
            PointKind::Unclassified => "unclassified",
            PointKind::JumpDestination => "jump-destination",
            PointKind::Diverged => "diverged",
            PointKind::Oscillating => "oscillating",
            PointKind::NotConverged => "not-converged",
        }
    }

    /// An equilibrium of the equations (whatever its stability).
    pub fn is_equilibrium(self) -> bool {
        matches!(
            self,
            PointKind::Stable
                | PointKind::Unstable
                | PointKind::Unclassified
                | PointKind::JumpDestination
        )
    }
}

/// One point of a branch.
#[derive(Debug, Clone, Serialize)]
pub struct BranchPoint {
    pub kind: PointKind,
    pub value: f64,
    pub kappa0: f64,
    pub tip_y: f64,
    pub tip_x: f64,
    pub converged: bool,
    /// The solution left its branch on the way to this point (draw the segment dotted).
    pub jump: bool,
    /// This point is a located fold (limit point).
    pub fold: bool,
    pub stability: Option<Stability>,
    pub iterations: usize,
    pub residual: f64,
    #[serde(rename = "N")]
    pub n: usize,
    /// Passed the resolution test (tail and kernel quadrature) at its N.
    pub resolved: bool,
    /// The centreline crosses itself: an equilibrium of the equations, not of a real rod.
    pub self_intersecting: bool,
    /// Where it first crosses itself (s₁, s₂).
    pub crossing: Option<(f64, f64)>,
    /// The rod touches itself or the clamp's wall (a contact equilibrium).
    #[serde(default)]
    pub touching: bool,
    /// Penetration deeper than the tolerance (1 % of h): held by the penalty, not a rod.
    #[serde(default)]
    pub penetrating: bool,
    /// Total contact force (0 when not touching).
    #[serde(default)]
    pub contact_force: f64,
    /// A touching state's largest change in κ0 and the tip to the next finer grids, what
    /// `resolved` judges against 1e-4 (none when not touching, or not compared: a free
    /// state is judged by its coefficient tail instead).
    #[serde(default)]
    pub grid_change: Option<f64>,
    /// The penalty stiffness k̂ holding a touching state (none when not touching).
    #[serde(default)]
    pub stiffness: Option<f64>,
}

impl BranchPoint {
    pub fn from_solution(
        value: f64,
        sol: &Solution,
        jump: bool,
        stability: Option<Stability>,
    ) -> Self {
        let crossing = sol.crossing();
        let kind = match stability {
            _ if jump => PointKind::JumpDestination,
            Some(s) if s.unstable > 0 => PointKind::Unstable,
            Some(_) => PointKind::Stable,
            None => PointKind::Unclassified,
        };
        Self {
            kind,
            value,
            kappa0: sol.kappa0,
            tip_y: sol.tip_y,
            tip_x: sol.tip_x,
            converged: true,
            jump,
            fold: false,
            stability,
            iterations: sol.iterations,
            residual: sol.residual,
            n: sol.n,
            resolved: sol.resolved(),
            self_intersecting: crossing.is_some(),
            crossing: crossing.map(|c| (c.s1, c.s2)),
            touching: sol.touching(),
            penetrating: sol.contact.as_ref().is_some_and(|c| c.penetrating()),
            contact_force: sol.contact.as_ref().map_or(0.0, |c| c.force()),
            grid_change: sol.n_check,
            stiffness: sol.contact.as_ref().map(|c| c.stiffness),
        }
    }

    /// A point where no equilibrium was found: recorded, never faked.
    pub fn failed(value: f64, iterations: usize, residual: f64, n: usize) -> Self {
        Self::lost(PointKind::NotConverged, value, iterations, residual, n)
    }

    /// A point without an equilibrium, of the given kind (diverged, oscillating, …).
    pub fn lost(kind: PointKind, value: f64, iterations: usize, residual: f64, n: usize) -> Self {
        Self {
            kind,
            value,
            kappa0: f64::NAN,
            tip_y: f64::NAN,
            tip_x: f64::NAN,
            converged: false,
            jump: false,
            fold: false,
            stability: None,
            iterations,
            residual,
            n,
            resolved: false,
            self_intersecting: false,
            crossing: None,
            touching: false,
            penetrating: false,
            contact_force: 0.0,
            grid_change: None,
            stiffness: None,
        }
    }

    /// Unstable when some eigenvalue has positive real part (unknown counts as stable).
    pub fn is_unstable(&self) -> bool {
        self.stability.is_some_and(|s| s.unstable > 0)
    }
}

/// What kind of event happened between points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// Natural continuation left the branch (a fold was passed).
    Jump,
    /// A limit point, where the branch turns back in the parameter.
    Fold,
    /// The determinant changed sign without a fold: two branches cross.
    Branch,
    /// A sign change of the tangent's parameter component whose location failed.
    FoldNotLocated,
    /// Automatic resolution changed N (the note says from what to what).
    Resolution,
    /// The branch ended and the rod ran away instead of settling.
    Diverged,
    /// The branch ended and the rod kept oscillating.
    Oscillating,
    /// The branch ended and the rod did not settle within the time limit.
    Unsettled,
    /// The rod came to touch itself or the wall.
    ContactOnset,
    /// The rod stopped touching.
    ContactRelease,
    /// The number of growing modes changed along the branch where no fold or branch
    /// point is: a complex pair crossed the imaginary axis (an oscillatory instability
    /// sets in or dies out), or, within one step, an even number of real modes.
    StabilityChange,
    /// Folds follow each other ever more closely around one value (judged from the last
    /// 11, `snaking::accumulating_folds`), and an arclength sweep stops there. The value
    /// is the middle of the last two folds; the state is the last fold's.
    FoldsAccumulate,
}

impl EventKind {
    pub const ALL: [EventKind; 12] = [
        EventKind::Jump,
        EventKind::Fold,
        EventKind::Branch,
        EventKind::FoldNotLocated,
        EventKind::Resolution,
        EventKind::Diverged,
        EventKind::Oscillating,
        EventKind::Unsettled,
        EventKind::ContactOnset,
        EventKind::ContactRelease,
        EventKind::StabilityChange,
        EventKind::FoldsAccumulate,
    ];

    pub fn name(self) -> &'static str {
        match self {
            EventKind::Jump => "jump",
            EventKind::Fold => "fold",
            EventKind::Branch => "branch point",
            EventKind::FoldNotLocated => "fold (not located)",
            EventKind::Resolution => "resolution",
            EventKind::Diverged => "diverged",
            EventKind::Oscillating => "oscillating",
            EventKind::Unsettled => "unsettled",
            EventKind::ContactOnset => "contact onset",
            EventKind::ContactRelease => "contact release",
            EventKind::StabilityChange => "stability change",
            EventKind::FoldsAccumulate => "folds accumulate",
        }
    }

    /// The kind whose `name` this is.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// A located event along a branch.
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    pub kind: EventKind,
    /// Where: for a jump or a runaway, the last value natural continuation reached on the
    /// branch (at a fold, within twice its shortest step of it); for a change of N, the
    /// point's value; else where the method placed it (a located fold, or between the two
    /// points around it).
    pub value: f64,
    /// For a jump, the state the rod landed on (the point at `index`); for a runaway, the
    /// last state on the branch (the point at `index` has none); else the point's.
    pub kappa0: f64,
    pub tip_y: f64,
    /// Index of the branch point at or just after the event.
    pub index: usize,
    /// Details (the new N, the time to run away or settle, contact, period …).
    #[serde(skip_serializing_if = "String::is_empty")]
    pub note: String,
    /// For a jump or a runaway: κ0 and ỹ(1) of the last state on the branch left, at
    /// `value`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left: Option<[f64; 2]>,
}

impl Event {
    /// An event at `value` with the state `sol`, at point `index`, with no note.
    pub(super) fn of(kind: EventKind, value: f64, sol: &Solution, index: usize) -> Self {
        Self {
            kind,
            value,
            kappa0: sol.kappa0,
            tip_y: sol.tip_y,
            index,
            note: String::new(),
            left: None,
        }
    }
}

/// Where the ramp from rest (`Solver::reach`) lost its branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RampEnd {
    /// The parameter ramped when the branch ended ("G", "A" or "alpha").
    pub param: &'static str,
    /// Its last value on the branch.
    pub value: f64,
}

impl RampEnd {
    /// From a ramp's report: where its branch ended, if it did.
    pub fn of(report: &crate::solver::HomotopyReport) -> Option<Self> {
        report
            .left_branch
            .map(|(param, value)| RampEnd { param, value })
    }
}

/// A computed branch.
#[derive(Debug, Clone, Serialize)]
pub struct Branch {
    pub param: SweepParam,
    pub method: &'static str,
    pub points: Vec<BranchPoint>,
    pub events: Vec<Event>,
    /// Stopped early (cancelled or out of steps): what is here is valid but incomplete.
    pub partial: bool,
    /// The first point was reached from rest by a ramp whose branch ended (a fold) at
    /// this parameter value: the state followed is not the one connected to rest.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_off_rest: Option<RampEnd>,
    #[serde(skip)]
    pub solutions: Vec<Option<Solution>>,
}

impl Branch {
    pub fn new(param: SweepParam, method: &'static str) -> Self {
        Self {
            param,
            method,
            points: Vec::new(),
            events: Vec::new(),
            partial: false,
            start_off_rest: None,
            solutions: Vec::new(),
        }
    }

    /// Records a change in the number of growing modes between the last two points of a
    /// stretch with no fold and no branch point. Where the determinant kept its sign on one
    /// grid (`same_sign`) a complex pair crossed the imaginary axis (a real eigenvalue through
    /// zero flips it), or an even number of real ones did within the step; across a change
    /// of grid the signs do not compare, and the note says only what changed.
    pub(super) fn stability_change(&mut self, before: f64, at: f64, same_sign: bool) {
        let [.., a, b] = self.points.as_slice() else {
            return;
        };
        let (Some(sa), Some(sb)) = (a.stability, b.stability) else {
            return;
        };
        if sa.unstable == sb.unstable || !a.converged || !b.converged {
            return;
        }
        let (kappa0, tip_y) = (b.kappa0, b.tip_y);
        let index = self.points.len() - 1;
        self.events.push(Event {
            kind: EventKind::StabilityChange,
            value: 0.5 * (before + at),
            kappa0,
            tip_y,
            index,
            note: if same_sign {
                format!(
                    "growing modes {} → {} with no fold or branch point and the determinant's sign kept: a complex pair crossed the axis (or, within one step, an even number of real modes)",
                    sa.unstable, sb.unstable
                )
            } else {
                format!(
                    "growing modes {} → {} (across a change of grid: a real mode is not ruled out)",
                    sa.unstable, sb.unstable
                )
            },
            left: None,
        });
    }

    pub fn failed_count(&self) -> usize {
        self.points.iter().filter(|p| !p.converged).count()
    }

    /// Appends a point (and its solution when kept), with a contact onset or release
    /// event when it touches and the last converged point did not, or the reverse.
    pub fn push_point(&mut self, pt: BranchPoint, sol: Option<Solution>) {
        if pt.converged
            && let Some(last) = self.points.iter().rev().find(|p| p.converged)
            && last.touching != pt.touching
        {
            self.events.push(Event {
                kind: if pt.touching {
                    EventKind::ContactOnset
                } else {
                    EventKind::ContactRelease
                },
                value: pt.value,
                kappa0: pt.kappa0,
                tip_y: pt.tip_y,
                index: self.points.len(),
                note: if pt.touching {
                    format!("contact force {:.4}", pt.contact_force)
                } else {
                    String::new()
                },
                left: None,
            });
        }
        self.points.push(pt);
        self.solutions.push(sol);
    }

    pub fn events_of(&self, kind: EventKind) -> impl Iterator<Item = &Event> {
        self.events.iter().filter(move |e| e.kind == kind)
    }

    /// The values of the two points an event lies between, for the events placed at the
    /// midpoint of a step because nothing located them within it (a stability change, a
    /// branch point, a fold that was not located); `None` for an event at a point or at a
    /// located value. The event's state is that of the second point.
    pub fn bracket(&self, e: &Event) -> Option<(f64, f64)> {
        let midpoint = matches!(
            e.kind,
            EventKind::StabilityChange | EventKind::Branch | EventKind::FoldNotLocated
        );
        if !midpoint {
            return None;
        }
        let b = self.points.get(e.index)?.value;
        let a = self.points.get(e.index.checked_sub(1)?)?.value;
        (a != b && 0.5 * (a + b) == e.value).then_some((a, b))
    }

    /// CSV: one row per point.
    pub fn to_csv(&self) -> String {
        points_csv(self.param, &self.points)
    }
}

/// CSV of branch points (one row each), with `param` naming the first column.
pub fn points_csv(param: SweepParam, points: &[BranchPoint]) -> String {
    let mut out = format!(
        "{},kind,kappa0,tip_y,tip_x,converged,jump,fold,unstable,iterations,residual,N,resolved,self_intersecting,touching,penetrating,contact_force,grid_change,stiffness\n",
        param
    );
    for p in points {
        let unstable = p
            .stability
            .map(|s| s.unstable.to_string())
            .unwrap_or_default();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{:.3e},{},{},{},{},{},{}\n",
            num(p.value),
            p.kind.name(),
            num(p.kappa0),
            num(p.tip_y),
            num(p.tip_x),
            p.converged,
            p.jump,
            p.fold,
            unstable,
            p.iterations,
            p.residual,
            p.n,
            p.resolved,
            p.self_intersecting,
            p.touching,
            p.penetrating,
            contact_cells(p)
        ));
    }
    out
}

/// The CSV cells `contact_force,grid_change,stiffness` of a point (the last two empty
/// when it touches nothing), shared by every CSV of branch points.
pub fn contact_cells(p: &BranchPoint) -> String {
    format!(
        "{},{},{}",
        num(p.contact_force),
        p.grid_change
            .map(|d| format!("{d:.3e}"))
            .unwrap_or_default(),
        p.stiffness.map(|k| format!("{k:e}")).unwrap_or_default()
    )
}
