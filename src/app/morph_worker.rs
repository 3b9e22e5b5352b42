//! The morphing mode's solver threads: one answers live (K, W) solves (latest request
//! wins, warm-started from the last answer); a landscape runs on its own thread and
//! streams each width's line as it finishes, cancelled when a newer one is asked for.
//! It never sees egui: answers are plain views.

use crate::continuation::CancelToken;
use crate::model::Resolution;
use crate::morph::{
    Landscape, LandscapePoint, LandscapeSpec, MorphParams, MorphSolution, Morpher, Target,
    landscape,
};
use crate::view::MorphView;
use crossbeam_channel::{Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

/// What the window asks for.
#[derive(Debug, Clone)]
pub enum MorphRequest {
    Solve {
        id: u64,
        params: MorphParams,
        target: Target,
    },
    Landscape {
        id: u64,
        spec: LandscapeSpec,
        target: Target,
    },
    Shutdown,
}

/// What the threads answer.
#[derive(Debug, Clone)]
pub enum MorphReply {
    Solved {
        id: u64,
        view: Box<MorphView>,
        micros: f64,
    },
    Failed {
        id: u64,
        message: String,
    },
    Line {
        id: u64,
        iw: usize,
        points: Vec<LandscapePoint>,
    },
    LandscapeDone {
        id: u64,
        landscape: Box<Landscape>,
    },
    LandscapeFailed {
        id: u64,
        message: String,
    },
}

const SHAPE_SAMPLES: usize = 300;

/// Handle to the morphing threads.
pub struct MorphWorker {
    tx: Sender<MorphRequest>,
    rx: Receiver<MorphReply>,
    handle: Option<JoinHandle<()>>,
}

impl MorphWorker {
    /// Starts the solve thread; `waker` is called after every reply.
    pub fn spawn(waker: impl Fn() + Send + Sync + 'static) -> Self {
        let (tx, requests) = crossbeam_channel::unbounded();
        let (replies, rx) = crossbeam_channel::unbounded();
        let waker: Arc<dyn Fn() + Send + Sync> = Arc::new(waker);
        let handle = std::thread::Builder::new()
            .name("elastica-morph".into())
            .spawn(move || serve(requests, replies, waker))
            .expect("spawning the morphing thread");
        Self {
            tx,
            rx,
            handle: Some(handle),
        }
    }

    pub fn send(&self, r: MorphRequest) {
        let _ = self.tx.send(r);
    }

    pub fn try_recv(&self) -> Option<MorphReply> {
        self.rx.try_recv().ok()
    }

    pub fn recv_timeout(&self, timeout: std::time::Duration) -> Option<MorphReply> {
        self.rx.recv_timeout(timeout).ok()
    }
}

impl Drop for MorphWorker {
    fn drop(&mut self) {
        let _ = self.tx.send(MorphRequest::Shutdown);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn serve(
    requests: Receiver<MorphRequest>,
    replies: Sender<MorphReply>,
    waker: Arc<dyn Fn() + Send + Sync>,
) {
    let reply = |r: MorphReply| {
        let _ = replies.send(r);
        waker();
    };
    let mut morpher: Option<Morpher> = None;
    let mut last: Option<MorphSolution> = None;
    let mut running: Option<CancelToken> = None;
    'outer: while let Ok(first) = requests.recv() {
        // latest solve wins; every landscape request is honoured in order (each cancels
        // the one before)
        let mut solve = None;
        let mut queue = vec![first];
        while let Ok(r) = requests.try_recv() {
            queue.push(r);
        }
        for r in queue {
            match r {
                MorphRequest::Shutdown => break 'outer,
                MorphRequest::Solve { .. } => solve = Some(r),
                MorphRequest::Landscape { id, spec, target } => {
                    if let Some(t) = running.take() {
                        t.cancel();
                    }
                    let token = CancelToken::new();
                    running = Some(token.clone());
                    let (replies, waker) = (replies.clone(), waker.clone());
                    std::thread::spawn(move || {
                        run_landscape(id, spec, target, token, replies, waker)
                    });
                }
            }
        }
        if let Some(MorphRequest::Solve { id, params, target }) = solve {
            if morpher.as_ref().is_none_or(|m| *m.target() != target) {
                morpher = Some(Morpher::new(target, Resolution::Auto));
                last = None;
            }
            let m = morpher.as_ref().expect("set above");
            let started = Instant::now();
            let warm = last
                .as_ref()
                .filter(|l| l.params.tip == params.tip && l.params.g == params.g);
            match m.solve(&params, warm) {
                Ok(sol) => {
                    let micros = started.elapsed().as_secs_f64() * 1e6;
                    let view = Box::new(MorphView::from_solution(&sol, SHAPE_SAMPLES));
                    if sol.converged {
                        last = Some(sol);
                    }
                    reply(MorphReply::Solved { id, view, micros });
                }
                Err(e) => reply(MorphReply::Failed {
                    id,
                    message: e.to_string(),
                }),
            }
        }
    }
    if let Some(t) = running {
        t.cancel();
    }
}

fn run_landscape(
    id: u64,
    spec: LandscapeSpec,
    target: Target,
    token: CancelToken,
    replies: Sender<MorphReply>,
    waker: Arc<dyn Fn() + Send + Sync>,
) {
    let morpher = Morpher::new(target, Resolution::Auto);
    let send = |r: MorphReply| {
        let _ = replies.send(r);
        waker();
    };
    let result = landscape(
        &morpher,
        &spec,
        &|iw, points| {
            send(MorphReply::Line {
                id,
                iw,
                points: points.to_vec(),
            })
        },
        Some(&token),
    );
    match result {
        Ok(l) => send(MorphReply::LandscapeDone {
            id,
            landscape: Box::new(l),
        }),
        Err(crate::morph::MorphError::Cancelled) => {}
        Err(e) => send(MorphReply::LandscapeFailed {
            id,
            message: e.to_string(),
        }),
    }
}
