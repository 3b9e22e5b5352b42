//! The window's dynamics thread: integrates θ_t = R(θ) in paced real time (a frame of
//! state every 1/60 s of screen time, `scale` τ of simulated time per second), is
//! redirected when a slider moves (the motion goes on from the current shape under the
//! new parameters), kicks the shape on request, and streams frames to the window,
//! which never integrates and never waits.

use crate::dynamics::{Sample, Stepper, crossing_cause, sample, touches};
use crate::model::Params;
use crate::solver::{Lu, Solver, System, inf_norm};
use crate::view::ShapeView;
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Screen frames per second of the motion.
pub const MOTION_FPS: f64 = 60.0;

/// What the window asks of the dynamics thread.
#[derive(Debug, Clone)]
pub enum MotionRequest {
    /// Move under `params`: from the current shape if there is one on a grid of degree
    /// `n`, else from the equilibrium at `from` (the parameters before the change).
    Redirect {
        id: u64,
        params: Params,
        from: Params,
        n: usize,
    },
    /// Perturb the shape by `size` along the slowest mode of the linearisation.
    Kick {
        size: f64,
    },
    /// Simulated time per second of screen time (τ/s).
    Scale(f64),
    /// Forget the motion (dynamics switched off).
    Stop,
    Shutdown,
}

/// What it streams back.
#[derive(Debug, Clone)]
pub enum MotionReply {
    /// The motion (re)started; `fresh`: from a new state at t = 0 (forget the samples).
    Started { id: u64, fresh: bool },
    Frame {
        id: u64,
        sample: Sample,
        shape: Box<ShapeView>,
        /// The parameters the rod moves under (they change while a slider plays).
        params: Params,
    },
    /// The motion stopped: at rest, touching itself, run away, or no start found.
    Ended { id: u64, why: String },
}

/// Handle to the dynamics thread.
pub struct MotionWorker {
    tx: Sender<MotionRequest>,
    rx: Receiver<MotionReply>,
    handle: Option<JoinHandle<()>>,
}

impl MotionWorker {
    pub fn spawn(waker: impl Fn() + Send + 'static) -> Self {
        let (tx, requests) = crossbeam_channel::unbounded();
        let (replies, rx) = crossbeam_channel::unbounded();
        let handle = std::thread::Builder::new()
            .name("elastica-dynamics".into())
            .spawn(move || Motion::new(requests, replies, Box::new(waker)).run())
            .expect("spawning the dynamics thread");
        Self {
            tx,
            rx,
            handle: Some(handle),
        }
    }

    pub fn send(&self, r: MotionRequest) {
        let _ = self.tx.send(r);
    }

    pub fn try_recv(&self) -> Option<MotionReply> {
        self.rx.try_recv().ok()
    }

    pub fn recv_timeout(&self, timeout: Duration) -> Option<MotionReply> {
        self.rx.recv_timeout(timeout).ok()
    }
}

impl Drop for MotionWorker {
    fn drop(&mut self) {
        let _ = self.tx.send(MotionRequest::Shutdown);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The moving state.
struct State {
    id: u64,
    params: Params,
    theta: Vec<f64>,
    /// The shape at the start of the frame being computed.
    theta_before: Vec<f64>,
    t: f64,
    dt: f64,
}

struct Motion {
    requests: Receiver<MotionRequest>,
    replies: Sender<MotionReply>,
    waker: Box<dyn Fn() + Send>,
    solver: Solver,
    state: Option<State>,
    running: bool,
    scale: f64,
    /// Why the motion stopped itself in a state it must not go on from (touching
    /// itself, run away): redirects then report it again instead of moving on.
    halted: Option<String>,
}

impl Motion {
    fn new(
        requests: Receiver<MotionRequest>,
        replies: Sender<MotionReply>,
        waker: Box<dyn Fn() + Send>,
    ) -> Self {
        Self {
            requests,
            replies,
            waker,
            solver: Solver::new(crate::model::Resolution::Fixed(64)),
            state: None,
            running: false,
            scale: 1.0,
            halted: None,
        }
    }

    fn reply(&self, r: MotionReply) {
        let _ = self.replies.send(r);
        (self.waker)();
    }

    /// Handles one request; false on shutdown.
    fn handle(&mut self, r: MotionRequest) -> bool {
        match r {
            MotionRequest::Redirect {
                id,
                params,
                from,
                n,
            } => {
                let keep = self.state.as_ref().is_some_and(|s| s.theta.len() == n + 1);
                if keep && let Some(why) = self.halted.clone() {
                    if let Some(s) = &mut self.state {
                        s.id = id;
                        s.params = params;
                    }
                    self.reply(MotionReply::Ended { id, why });
                    return true;
                }
                if keep {
                    let s = self.state.as_mut().expect("checked");
                    s.params = params;
                    s.id = id;
                } else {
                    self.solver.resolution = crate::model::Resolution::Fixed(n);
                    match self.solver.reach(&from) {
                        Ok((eq, _)) => {
                            self.halted = None;
                            self.state = Some(State {
                                id,
                                params,
                                theta_before: eq.theta.clone(),
                                theta: eq.theta,
                                t: 0.0,
                                dt: 1e-3,
                            });
                        }
                        Err(e) => {
                            self.state = None;
                            self.running = false;
                            self.reply(MotionReply::Ended {
                                id,
                                why: format!("no shape to start from: {e}"),
                            });
                            return true;
                        }
                    }
                }
                self.reply(MotionReply::Started { id, fresh: !keep });
                if !keep {
                    // a fresh motion shows where it starts
                    self.send_state();
                }
                self.running = true;
            }
            MotionRequest::Kick { size } => {
                if self.halted.is_some() {
                    return true;
                }
                if let Some(s) = &mut self.state {
                    let n = s.theta.len() - 1;
                    let op = self.solver.operator(n, &s.params);
                    let system = System::new(&op, &s.params);
                    let d = slowest_mode(&system, &s.theta);
                    s.theta.iter_mut().zip(&d).for_each(|(t, d)| *t += size * d);
                    self.running = true;
                }
            }
            MotionRequest::Scale(v) => self.scale = v.clamp(1e-3, 1e3),
            MotionRequest::Stop => {
                self.state = None;
                self.running = false;
                self.halted = None;
            }
            MotionRequest::Shutdown => return false,
        }
        true
    }

    fn run(mut self) {
        let mut next_frame = Instant::now();
        loop {
            // idle: wait for a request; moving: take what is waiting until the next frame
            let got = if self.running {
                let wait = next_frame.saturating_duration_since(Instant::now());
                self.requests.recv_timeout(wait)
            } else {
                self.requests
                    .recv()
                    .map_err(|_| RecvTimeoutError::Disconnected)
            };
            match got {
                Ok(r) => {
                    if !self.handle(r) {
                        return;
                    }
                    continue;
                }
                Err(RecvTimeoutError::Disconnected) => return,
                Err(RecvTimeoutError::Timeout) => {}
            }
            if self.running {
                next_frame = Instant::now() + Duration::from_secs_f64(1.0 / MOTION_FPS);
                self.frame();
            }
        }
    }

    /// Sends the current state as a frame (the start of a motion).
    fn send_state(&mut self) {
        let Some(s) = &self.state else {
            return;
        };
        let n = s.theta.len() - 1;
        let op = self.solver.operator(n, &s.params);
        let system = System::new(&op, &s.params);
        let mut theta = s.theta.clone();
        system.impose_boundary(&mut theta);
        let rate = crate::dynamics::interior_rate(&system, &theta);
        let smp = sample(&op, &s.params, s.t, &theta, &rate);
        let (id, params) = (s.id, s.params);
        self.send_frame(id, params, smp, theta);
    }

    /// Sends one frame: the sample and the shape of θ under `params`.
    fn send_frame(&mut self, id: u64, params: Params, smp: Sample, theta: Vec<f64>) {
        let sol = self.solver.assemble(&params, theta, 0, smp.residual);
        let shape = ShapeView::from_solution(&sol, 300, None);
        self.reply(MotionReply::Frame {
            id,
            sample: smp,
            shape: Box::new(shape),
            params,
        });
    }

    /// Advances one screen frame of simulated time and sends it.
    fn frame(&mut self) {
        let Some(s) = &mut self.state else {
            self.running = false;
            return;
        };
        let n = s.theta.len() - 1;
        let op = self.solver.operator(n, &s.params);
        let system = System::new(&op, &s.params);
        s.theta_before = s.theta.clone();
        let mut stepper = Stepper::new(&system, std::mem::take(&mut s.theta), s.t, 1e-9);
        stepper.dt = s.dt;
        let target = s.t + self.scale / MOTION_FPS;
        let started = Instant::now();
        let mut why = None;
        while stepper.t < target - 1e-12 {
            if stepper.advance(target - stepper.t).is_err() {
                why = Some(
                    "the time step collapsed: the shape changes faster than it can be followed"
                        .to_string(),
                );
                break;
            }
            // never fall behind the screen by more than a frame's worth of work
            if started.elapsed().as_secs_f64() > 0.8 / MOTION_FPS {
                break;
            }
        }
        let theta_max = inf_norm(&stepper.theta);
        let grid = &op.grid;
        if why.is_none() && theta_max > 40.0 * std::f64::consts::PI {
            why = Some(format!("runs away: |θ| reached {theta_max:.0}"));
        }
        if why.is_none() && touches(grid, &stepper.theta) {
            why = Some(format!(
                "passes through itself at t = {:.2} τ: stopped ({})",
                stepper.t,
                crossing_cause(&s.params)
            ));
        }
        // at rest: the shape barely moves over the frame and Newton from it finds a
        // stable equilibrium within 1e-7 (the trapezoidal rule leaves the stiffest modes
        // ringing at the tolerance's level, so R itself need not vanish)
        let moved = stepper
            .theta
            .iter()
            .zip(&s.theta_before)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let size = 1.0 + theta_max;
        if why.is_none()
            && moved < 1e-5 * size * (stepper.t - s.t).max(1e-9)
            && let Ok(eq) = self
                .solver
                .solve_from_theta(n, &s.params, stepper.theta.clone())
        {
            let dist = eq
                .theta
                .iter()
                .zip(&stepper.theta)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let stable = crate::solver::stability_of(&system.jacobian(&eq.theta))
                .is_some_and(|st| st.unstable == 0);
            if stable && dist < 1e-7 * size {
                why = Some(format!("at rest at t = {:.2} τ", stepper.t));
            }
        }
        let smp = sample(&op, &s.params, stepper.t, &stepper.theta, &stepper.rate);
        s.t = stepper.t;
        s.dt = stepper.dt;
        s.theta = stepper.theta.clone();
        let (id, params, theta) = (s.id, s.params, s.theta.clone());
        self.send_frame(id, params, smp, theta);
        if let Some(why) = why {
            self.running = false;
            if !why.starts_with("at rest") {
                self.halted = Some(why.clone());
            }
            self.reply(MotionReply::Ended { id, why });
        }
    }
}

/// The slowest mode of the linearisation at θ (boundary rows kept): five steps of
/// inverse iteration with J from a smooth start, scaled to max |·| = 1.
fn slowest_mode(system: &System, theta: &[f64]) -> Vec<f64> {
    let n = theta.len() - 1;
    let mut lu = Lu::new(system.jacobian(theta).as_ref());
    let nodes: Vec<f64> = (0..=n)
        .map(|j| {
            (std::f64::consts::PI * j as f64 / (2.0 * n as f64))
                .sin()
                .powi(2)
        })
        .collect();
    let mut x: Vec<f64> = nodes.iter().map(|s| s * s).collect();
    for _ in 0..5 {
        x[0] = 0.0;
        x[n] = 0.0;
        lu.solve_in_place(&mut x);
        let m = inf_norm(&x).max(1e-300);
        x.iter_mut().for_each(|v| *v /= m);
    }
    if x.iter().all(|v| v.is_finite()) {
        x
    } else {
        nodes.iter().map(|s| s * s).collect()
    }
}
