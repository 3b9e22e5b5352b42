//! The rod in time: the overdamped dynamics θ_t = R(θ), with R the equilibrium residual
//! (its collocation rows; the clamp and tip rows are constraints). Time is in units of
//! the relaxation time τ = η L² / B_p, η a rotational drag per unit length.
//!
//! With the moment-free tip and a symmetric feedback kernel (one kernel, or equal
//! widths), R = −δE/δθ for E[θ] = ∫₀¹ [½θ′² + ½θ′·(A K_a K_s θ′) + G(1−s) sin θ] ds, so
//! the flow is a gradient flow and dE/dt = −∫R² ≤ 0; `energy` returns E only then.

mod stepper;
mod trajectory;

pub use stepper::{StepFailure, Stepper, interior_rate};
pub use trajectory::{
    DynamicsOptions, End, Sample, Trajectory, crossing_cause, integrate, l2_norm, sample, touches,
    trajectory_csv,
};

use crate::model::{Params, Regime, TipBc};
use crate::solver::Operator;

/// Where a motion starts: the straight rod on a grid of degree N, or the equilibrium
/// the solver reaches from rest at some parameters.
#[derive(Debug, Clone, Copy)]
pub enum Start {
    Rest(usize),
    Equilibrium(Params),
}

/// The initial shape of a motion, plus a smooth kick ε·s² (it keeps θ(0) = 0; the tip
/// row is imposed by the stepper).
pub fn start_shape(
    solver: &mut crate::solver::Solver,
    start: Start,
    kick: f64,
) -> Result<Vec<f64>, crate::solver::SolveError> {
    let theta = match start {
        Start::Rest(n) => vec![0.0; n + 1],
        Start::Equilibrium(q) => solver.reach(&q)?.0.theta,
    };
    let nodes = solver.grid(theta.len() - 1);
    Ok(theta
        .iter()
        .zip(nodes.nodes())
        .map(|(t, s)| t + kick * s * s)
        .collect())
}

/// Whether the flow of `p` is a gradient flow (moment-free tip, symmetric kernel).
pub fn has_energy(p: &Params) -> bool {
    let symmetric = p.ws == 0.0 || p.wa == 0.0 || p.ws == p.wa;
    // the paper tip θ′(1) = 0 is the natural condition only without feedback moment at
    // the tip: no gain, or the local regime (where it equals the moment-free tip)
    let natural_tip = p.bc == TipBc::Moment || p.a == 0.0 || (p.ws == 0.0 && p.wa == 0.0);
    p.regime() != Regime::Global && natural_tip && symmetric
}

/// E[θ] by Clenshaw–Curtis quadrature on the operator's grid, when the flow has one.
pub fn energy(op: &Operator, p: &Params, theta: &[f64]) -> Option<f64> {
    if !has_energy(p) {
        return None;
    }
    let grid = &op.grid;
    let kappa = grid.derivative(theta);
    // K_a K_s θ′ (the moment per unit gain); the identity for a zero width
    let m = crate::spectral::mat_vec(&op.moment, theta);
    let e = grid
        .weights()
        .iter()
        .zip(grid.nodes())
        .enumerate()
        .map(|(i, (w, s))| {
            w * (0.5 * kappa[i] * kappa[i]
                + 0.5 * p.a * kappa[i] * m[i]
                + p.g * (1.0 - s) * libm::sin(theta[i]))
        })
        .sum::<f64>();
    // the contact penalty's energy, where it acts
    let contact = crate::solver::System::new(op, p)
        .touch(theta)
        .map_or(0.0, |t| t.energy);
    Some(e + contact)
}
