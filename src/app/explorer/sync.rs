//! Keeping the window and the solver thread in step: requests sent when the settings
//! change, replies applied as they arrive.

use super::*;

impl Explorer {
    /// Sends the requests the current settings need (only when they changed).
    pub fn sync(&mut self) {
        self.sync_motion();
        let p = self.settings.params();
        let res = self.settings.resolution();
        let asked = SolveKey {
            params: p,
            resolution: res,
        };
        if self.sent_solve != Some(asked) {
            self.sent_solve = Some(asked);
            let id = self.bump();
            self.worker.send(Request::Solve {
                id,
                params: p,
                resolution: res,
            });
        }
        let x = self.settings.x_param();
        let r = self.settings.range(x);
        let steps = self.settings.branch_steps.clamp(2, 2000);
        // the branch does not depend on the x-axis value itself
        let key_params = x.set(&p, r.min);
        let key = BranchKey {
            base: key_params,
            param: x,
            from: r.min,
            to: r.max,
            steps,
            resolution: res,
        };
        if self.sent_branch != Some(key) && r.max > r.min {
            self.sent_branch = Some(key);
            let id = self.bump();
            self.branch_id = id;
            self.branch.clear();
            self.branch_done = false;
            self.branch_finished = false;
            self.branch_param = x;
            self.worker.send(Request::Branch {
                id,
                base: key_params,
                param: x,
                from: r.min,
                to: r.max,
                steps,
                resolution: res,
            });
        }
        let replay_key = key;
        if self.settings.show_replay && r.max > r.min && self.sent_replay != Some(replay_key) {
            self.sent_replay = Some(replay_key);
            self.replay.clear();
            self.replay_id = self.bump();
            let values = crate::continuation::grid(r.min, r.max, steps);
            self.worker.send(Request::Replay {
                id: self.replay_id,
                base: key_params,
                param: x,
                values,
            });
        }
        if !self.settings.show_replay {
            self.sent_replay = None;
            self.replay.clear();
        }
    }

    pub(super) fn bump(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id
    }

    /// Applies every reply waiting from the worker (never blocks).
    pub fn poll(&mut self) {
        while let Some(r) = self.worker.try_recv() {
            self.apply(r);
        }
        while let Some(r) = self.motion_worker.try_recv() {
            self.apply_motion(r);
        }
    }

    /// Keeps the dynamics thread in step: a parameter change redirects the motion (from
    /// the parameters before it, the first time); switching dynamics off stops it.
    fn sync_motion(&mut self) {
        use super::super::motion_worker::MotionRequest;
        if !self.settings.dynamics {
            if self.sent_motion.take().is_some() {
                self.motion_worker.send(MotionRequest::Stop);
                self.trajectory.clear();
                self.trajectory_params.clear();
                self.moving_shape = None;
                self.motion_note = None;
            }
            return;
        }
        if self.sent_scale != self.settings.time_scale {
            self.sent_scale = self.settings.time_scale;
            self.motion_worker
                .send(MotionRequest::Scale(self.settings.time_scale));
        }
        let p = self.settings.params();
        if self.sent_motion != Some(p) {
            let from = self.sent_motion.unwrap_or(p);
            self.sent_motion = Some(p);
            self.motion_id = self.bump();
            let n = match self.settings.resolution() {
                Resolution::Fixed(n) => n,
                Resolution::Auto => self.shape.as_ref().map_or(64, |s| s.n),
            };
            self.motion_note = None;
            self.motion_worker.send(MotionRequest::Redirect {
                id: self.motion_id,
                params: p,
                from,
                n,
            });
        }
    }

    /// Perturbs the moving shape along its slowest mode (the "kick" button).
    pub fn kick(&mut self) {
        let size = 0.05 * (1.0 + self.moving_shape.as_ref().map_or(0.0, |s| s.kappa0.abs()));
        self.motion_note = None;
        self.motion_worker
            .send(super::super::motion_worker::MotionRequest::Kick { size });
    }

    fn apply_motion(&mut self, r: super::super::motion_worker::MotionReply) {
        use super::super::motion_worker::MotionReply;
        match r {
            // a motion is continuous across redirects: frames count from the last fresh
            // start on (ids only grow)
            MotionReply::Started { id, fresh: true } if id <= self.motion_id => {
                self.motion_epoch = id;
                self.trajectory.clear();
                self.trajectory_params.clear();
            }
            MotionReply::Frame {
                id,
                mut sample,
                shape,
                params,
            } if id >= self.motion_epoch && id <= self.motion_id => {
                if self.trajectory.len() >= 20_000 {
                    self.trajectory.drain(..10_000);
                    self.trajectory_params.drain(..10_000);
                }
                // the x-axis parameter the rod moved under (its lagging path over the
                // quasi-static branch while a slider plays; the plot reads the params)
                sample.value = self.settings.x_param().get(&params);
                self.trajectory.push(sample);
                self.trajectory_params.push(params);
                self.moving_shape = Some(*shape);
            }
            MotionReply::Ended { id, why } if id == self.motion_id => self.motion_note = Some(why),
            _ => {}
        }
    }

    /// Waits until the dynamics thread has sent a frame (tests).
    pub fn wait_for_motion(&mut self, timeout: std::time::Duration) -> bool {
        let end = Instant::now() + timeout;
        let before = self.trajectory.len();
        while Instant::now() < end {
            if let Some(r) = self
                .motion_worker
                .recv_timeout(std::time::Duration::from_millis(20))
            {
                self.apply_motion(r);
            }
            if self.trajectory.len() > before {
                return true;
            }
        }
        false
    }

    /// Waits until the worker has answered everything sent so far (tests, screenshots).
    pub fn settle(&mut self, timeout: std::time::Duration) -> bool {
        let end = Instant::now() + timeout;
        loop {
            self.poll();
            let solve_done = self.sent_solve.is_some_and(|k| {
                self.shape.as_ref().is_some_and(|s| s.params == k.params) || self.failure.is_some()
            });
            if solve_done && self.branch_finished {
                return true;
            }
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            if let Some(r) = self
                .worker
                .recv_timeout(left.min(std::time::Duration::from_millis(50)))
            {
                self.apply(r);
            }
        }
    }

    pub(super) fn apply(&mut self, r: Reply) {
        match r {
            Reply::Solved {
                shape,
                micros,
                snap,
                ..
            } => {
                // The worker says when the rod snapped (its branch ended on the way): the old
                // shape stays as a ghost, with the note, until the parameters move on.
                let moved = self
                    .shape
                    .as_ref()
                    .is_none_or(|old| old.params != shape.params);
                if let Some(snap) = snap {
                    self.ghost = self.shape.take();
                    self.snap = Some(format!(
                        "snapped at {} = {:.4}: {}",
                        snap.param, snap.at, snap.note
                    ));
                } else if moved {
                    self.ghost = None;
                    self.snap = None;
                }
                self.failure = None;
                self.solve_micros = micros;
                self.shape = Some(*shape);
            }
            Reply::Failed {
                message, params, ..
            } => {
                if self.sent_solve.is_some_and(|k| k.params == params) {
                    self.failure = Some(message);
                } else {
                    self.note = Some(format!("branch: {message}"));
                }
            }
            Reply::BranchStarted { id, param } if id == self.branch_id => {
                self.branch.clear();
                self.branch_param = param;
                self.branch_done = false;
                self.branch_finished = false;
            }
            Reply::BranchPoint { id, point } if id == self.branch_id => self.branch.push(point),
            Reply::BranchDone { id, partial } if id == self.branch_id => {
                self.branch_done = !partial;
                self.branch_finished = true;
            }
            Reply::Replayed { id, points } if id == self.replay_id => self.replay = points,
            _ => {}
        }
    }
}
