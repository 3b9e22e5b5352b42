//! The explorer's solver thread. The window sends requests over one crossbeam channel
//! and reads answers from another; the worker always serves the newest request of each
//! kind (latest wins, so a drag never builds a queue), warm-starts from the nearest
//! converged solution, streams branch points as they are found, and calls a waker (the
//! window's request_repaint) after each answer. It never sees egui.

use crate::continuation::{
    AfterLoss, BranchPoint, CancelToken, EventKind, SweepOptions, SweepParam, natural, stability_at,
};
use crate::model::{Params, Resolution};
use crate::solver::{Solution, Solver};
use crate::view::ShapeView;
use crossbeam_channel::{Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::Instant;

/// What the window asks for.
#[derive(Debug, Clone)]
pub enum Request {
    /// The equilibrium at one point.
    Solve {
        id: u64,
        params: Params,
        resolution: Resolution,
    },
    /// The branch over one parameter's range at the other parameters' values.
    Branch {
        id: u64,
        base: Params,
        param: SweepParam,
        from: f64,
        to: f64,
        steps: usize,
        resolution: Resolution,
    },
    /// The published fixed-point iteration replayed along the branch's path.
    Replay {
        id: u64,
        base: Params,
        param: SweepParam,
        values: Vec<f64>,
    },
    Shutdown,
}

/// What the worker answers.
#[derive(Debug, Clone)]
pub enum Reply {
    Solved {
        id: u64,
        shape: Box<ShapeView>,
        micros: f64,
        /// The rod's branch ended on the way here and it snapped to this state.
        snap: Option<Snap>,
    },
    Failed {
        id: u64,
        params: Params,
        message: String,
    },
    /// A branch computation (re)starts: forget earlier points of this id.
    BranchStarted {
        id: u64,
        param: SweepParam,
    },
    BranchPoint {
        id: u64,
        point: BranchPoint,
    },
    BranchDone {
        id: u64,
        partial: bool,
    },
    /// The replay of the published iteration (its states are equilibria only where they
    /// converged).
    Replayed {
        id: u64,
        points: Vec<crate::replay::ReplayPoint>,
    },
}

/// A snap on the way to a live solve: the branch the rod was on ended.
#[derive(Debug, Clone)]
pub struct Snap {
    pub param: SweepParam,
    /// Parameter value of the last state on the old branch.
    pub at: f64,
    /// How the rod got to the new state (time to settle, contact on the way).
    pub note: String,
}

/// A live state reached by following the rod's history (and the snap on the way), or why
/// there is none.
type Followed = Result<(Solution, Option<Snap>), String>;

/// Largest grid on which a live solve is also classified (eigenvalues cost O(N³)).
const LIVE_STABILITY_MAX_N: usize = 200;
const SHAPE_SAMPLES: usize = 300;

/// Handle to the worker thread.
pub struct Worker {
    tx: Sender<Request>,
    rx: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    /// Starts the thread; `waker` is called after every reply.
    pub fn spawn(waker: impl Fn() + Send + 'static) -> Self {
        let (tx, requests) = crossbeam_channel::unbounded();
        let (replies, rx) = crossbeam_channel::unbounded();
        let handle = std::thread::Builder::new()
            .name("elastica-solver".into())
            .spawn(move || State::new(requests, replies, Box::new(waker)).run())
            .expect("spawning the solver thread");
        Self {
            tx,
            rx,
            handle: Some(handle),
        }
    }

    pub fn send(&self, r: Request) {
        let _ = self.tx.send(r);
    }

    /// The next reply, if one is waiting (never blocks).
    pub fn try_recv(&self) -> Option<Reply> {
        self.rx.try_recv().ok()
    }

    /// Waits up to `timeout` for a reply (for tests and headless use).
    pub fn recv_timeout(&self, timeout: std::time::Duration) -> Option<Reply> {
        self.rx.recv_timeout(timeout).ok()
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.tx.send(Request::Shutdown);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

struct State {
    requests: Receiver<Request>,
    replies: Sender<Reply>,
    waker: Box<dyn Fn() + Send>,
    solver: Solver,
    last: Option<Solution>,
    /// Converged solutions of the current branch, by parameter value.
    branch: Vec<(f64, Solution)>,
    branch_param: Option<(SweepParam, Params)>,
    pending_solve: Option<Request>,
    pending_branch: Option<Request>,
    pending_replay: Option<Request>,
    shutdown: bool,
}

impl State {
    fn new(
        requests: Receiver<Request>,
        replies: Sender<Reply>,
        waker: Box<dyn Fn() + Send>,
    ) -> Self {
        Self {
            requests,
            replies,
            waker,
            solver: Solver::new(Resolution::Fixed(64)),
            last: None,
            branch: Vec::new(),
            branch_param: None,
            pending_solve: None,
            pending_branch: None,
            pending_replay: None,
            shutdown: false,
        }
    }

    fn absorb(&mut self, r: Request) {
        match r {
            Request::Solve { .. } => self.pending_solve = Some(r),
            Request::Branch { .. } => self.pending_branch = Some(r),
            Request::Replay { .. } => self.pending_replay = Some(r),
            Request::Shutdown => self.shutdown = true,
        }
    }

    /// Takes everything waiting; returns false when the window is gone.
    fn drain(&mut self) -> bool {
        loop {
            match self.requests.try_recv() {
                Ok(r) => self.absorb(r),
                Err(TryRecvError::Empty) => return true,
                Err(TryRecvError::Disconnected) => return false,
            }
        }
    }

    fn reply(&self, r: Reply) {
        let _ = self.replies.send(r);
        (self.waker)();
    }

    fn run(mut self) {
        loop {
            if self.pending_solve.is_none()
                && self.pending_branch.is_none()
                && self.pending_replay.is_none()
            {
                match self.requests.recv() {
                    Ok(r) => self.absorb(r),
                    Err(_) => return,
                }
            }
            if !self.drain() || self.shutdown {
                return;
            }
            if self.serve_pending_solve() {
                continue;
            }
            if let Some(Request::Branch {
                id,
                base,
                param,
                from,
                to,
                steps,
                resolution,
            }) = self.pending_branch.take()
            {
                self.serve_branch(id, base, param, (from, to, steps), resolution);
                continue;
            }
            if let Some(Request::Replay {
                id,
                base,
                param,
                values,
            }) = self.pending_replay.take()
            {
                // the published iteration ran with the paper's kernel normalisation
                let opts = crate::replay::ReplayOptions::default();
                let base = base.with_convention(crate::model::Convention::Paper);
                let points = crate::replay::replay(&base, param, &values, &opts);
                self.reply(Reply::Replayed { id, points });
            }
        }
    }

    /// Warm start from the nearest branch solution (same other parameters) or the last one.
    fn guess_for(&self, p: &Params) -> Option<&Solution> {
        let on_branch = self.branch_param.and_then(|(param, base)| {
            (param.set(&base, param.get(p)) == *p).then(|| {
                let v = param.get(p);
                self.branch
                    .iter()
                    .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
                    .map(|(_, s)| s)
            })?
        });
        on_branch.or(self.last.as_ref())
    }

    /// Answers the newest waiting solve, if any; true when there was one.
    fn serve_pending_solve(&mut self) -> bool {
        match self.pending_solve.take() {
            Some(Request::Solve {
                id,
                params,
                resolution,
            }) => {
                self.serve_solve(id, params, resolution);
                true
            }
            _ => false,
        }
    }

    fn serve_solve(&mut self, id: u64, params: Params, resolution: Resolution) {
        let started = Instant::now();
        self.solver.resolution = resolution;
        let result = match self.follow(&params) {
            Some(r) => r,
            None => {
                // No history to follow (first solve, or several parameters changed at
                // once): warm start from the nearest branch point, else from rest.
                let guess = self.guess_for(&params).cloned();
                match guess.map(|g| self.solver.solve(&params, Some(&g))) {
                    Some(Ok(sol)) => Ok((sol, None)),
                    _ => self
                        .solver
                        .reach(&params)
                        .map(|(s, _)| (s, None))
                        .map_err(|e| e.to_string()),
                }
            }
        };
        match result {
            Ok((sol, snap)) => {
                let stability = (sol.n <= LIVE_STABILITY_MAX_N)
                    .then(|| stability_at(&mut self.solver, &sol))
                    .flatten();
                let shape = ShapeView::from_solution(
                    &sol,
                    SHAPE_SAMPLES,
                    stability.map(|s| s.unstable == 0),
                );
                self.last = Some(sol);
                let micros = started.elapsed().as_secs_f64() * 1e6;
                self.reply(Reply::Solved {
                    id,
                    shape: Box::new(shape),
                    micros,
                    snap,
                });
            }
            Err(message) => self.reply(Reply::Failed {
                id,
                params,
                message,
            }),
        }
    }

    /// Follows the rod's own history: when exactly one parameter changed since the last
    /// live state, continue from that state to the new value (natural continuation, which
    /// relaxes the rod when its branch ends). `None` when there is no history to follow.
    fn follow(&mut self, params: &Params) -> Option<Followed> {
        let last = self.last.as_ref()?;
        let from = last.params;
        let changed: Vec<SweepParam> = SweepParam::ALL
            .into_iter()
            .filter(|p| p.get(&from).to_bits() != p.get(params).to_bits())
            .collect();
        let same_model = from.global == params.global
            && from.bc == params.bc
            && from.convention == params.convention;
        if !same_model || from.regime() != params.regime() {
            return None;
        }
        let param = match changed.as_slice() {
            [] => return Some(Ok((last.clone(), None))),
            [p] => *p,
            _ => return None,
        };
        let opts = SweepOptions {
            stability: false,
            keep_solutions: true,
            after_loss: AfterLoss::Stop,
            ..SweepOptions::default()
        };
        let values = [param.get(&from), param.get(params)];
        let start = last.clone();
        // the user's stiffness, not the one the last state was held at (the floor of
        // each point's stiffness)
        let base = Params {
            stiffness: params.stiffness,
            ..from
        };
        let branch = natural(
            &mut self.solver,
            &base,
            param,
            &values,
            Some(start),
            &opts,
            &mut |_, _| {},
        );
        let mut branch = match branch {
            Ok(b) => b,
            Err(e) => return Some(Err(e.to_string())),
        };
        let point = branch.points.get(1)?.clone();
        let event = branch
            .events
            .iter()
            .find(|e| e.kind != EventKind::Resolution)
            .cloned();
        match branch.solutions.get_mut(1).and_then(Option::take) {
            Some(sol) => {
                let snap = point.jump.then(|| Snap {
                    param,
                    at: values[0],
                    note: event.map(|e| e.note).unwrap_or_default(),
                });
                Some(Ok((sol, snap)))
            }
            None => Some(Err(match event {
                Some(e) => format!("no stable state at {param} = {}: {}", values[1], e.note),
                None => format!("no equilibrium found at {param} = {}", values[1]),
            })),
        }
    }

    fn serve_branch(
        &mut self,
        id: u64,
        base: Params,
        param: SweepParam,
        (from, to, steps): (f64, f64, usize),
        resolution: Resolution,
    ) {
        let cancel = CancelToken::new();
        let opts = SweepOptions {
            cancel: Some(cancel.clone()),
            keep_solutions: false,
            ..SweepOptions::default()
        };
        let values = crate::continuation::grid(from, to, steps.max(2));
        let mut solver = Solver::new(resolution);
        self.branch.clear();
        self.branch_param = Some((param, base));
        self.reply(Reply::BranchStarted { id, param });
        let start = param.set(&base, from);
        // There and back when the way there jumped: both directions of a hysteresis loop.
        let back: Vec<f64> = values.iter().rev().copied().collect();
        let mut end: Option<Solution> = None;
        let mut result = Ok(());
        for (leg, path) in [&values, &back].into_iter().enumerate() {
            let first = if leg == 0 { None } else { end.take() };
            if leg == 1 && first.is_none() {
                break;
            }
            let r = natural(
                &mut solver,
                &start,
                param,
                path,
                first,
                &opts,
                &mut |pt, sol| {
                    self.reply(Reply::BranchPoint {
                        id,
                        point: pt.clone(),
                    });
                    match sol {
                        Some(s) => {
                            self.branch.push((pt.value, s.clone()));
                            end = Some(s.clone());
                        }
                        None => end = None,
                    }
                    // Live solves are answered between branch steps; a newer branch (or the window
                    // closing) cancels this one.
                    if !self.drain() {
                        self.shutdown = true;
                    }
                    if self.pending_branch.is_some() || self.shutdown {
                        cancel.cancel();
                    }
                    self.serve_pending_solve();
                },
            );
            match r {
                Ok(b) if b.partial => {
                    result = Err(None);
                    break;
                }
                // The way back differs only where the way there left its branch.
                Ok(b)
                    if !b.events.iter().any(|e| {
                        !matches!(
                            e.kind,
                            EventKind::Resolution | EventKind::Branch | EventKind::StabilityChange
                        )
                    }) =>
                {
                    break;
                }
                Ok(_) => {}
                Err(e) => {
                    result = Err(Some(e));
                    break;
                }
            }
        }
        let partial = result.is_err();
        if let Err(Some(e)) = result {
            self.reply(Reply::Failed {
                id,
                params: base,
                message: e.to_string(),
            });
        }
        self.reply(Reply::BranchDone { id, partial });
    }
}
