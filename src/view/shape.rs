//! The part of an equilibrium the views need: the centreline sampled at equal arclength
//! and the scalars, copied out of a solver `Solution`.

use crate::continuation::{BranchPoint, PointKind};
use crate::model::Params;
use crate::solver::{ContactReport, Crossing, Solution};
use serde::Serialize;

/// A sampled equilibrium shape (plain vectors; cheap to send between threads).
#[derive(Debug, Clone, Serialize)]
pub struct ShapeView {
    pub params: Params,
    pub s: Vec<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub theta: Vec<f64>,
    pub kappa: Vec<f64>,
    pub sensing: Vec<f64>,
    pub moment: Vec<f64>,
    pub kappa0: f64,
    pub tip_y: f64,
    pub tip_x: f64,
    pub n: usize,
    pub iterations: usize,
    pub residual: f64,
    /// None when not classified.
    pub stable: Option<bool>,
    /// Passed the resolution test at its N.
    pub resolved: bool,
    /// Where the centreline first crosses itself.
    pub crossing: Option<Crossing>,
    /// Where the rod touches itself or the wall, with the contact forces.
    pub contact: Option<ContactReport>,
    /// A touching state's largest change to the next finer grids (see `BranchPoint`).
    pub grid_change: Option<f64>,
}

impl ShapeView {
    /// Samples `count` points from clamp to tip.
    pub fn from_solution(sol: &Solution, count: usize, stable: Option<bool>) -> Self {
        let m = count.max(2);
        let mut v = Self {
            params: sol.params,
            s: Vec::with_capacity(m),
            x: Vec::with_capacity(m),
            y: Vec::with_capacity(m),
            theta: Vec::with_capacity(m),
            kappa: Vec::with_capacity(m),
            sensing: Vec::with_capacity(m),
            moment: Vec::with_capacity(m),
            kappa0: sol.kappa0,
            tip_y: sol.tip_y,
            tip_x: sol.tip_x,
            n: sol.n,
            iterations: sol.iterations,
            residual: sol.residual,
            stable,
            resolved: sol.resolved(),
            crossing: None,
            contact: sol.contact.clone(),
            grid_change: sol.n_check,
        };
        for i in 0..m {
            let t = i as f64 / (m - 1) as f64;
            let p = sol.eval(t);
            v.s.push(t);
            v.x.push(p.x);
            v.y.push(p.y);
            v.theta.push(p.theta);
            v.kappa.push(p.kappa);
            v.moment.push(p.moment);
            v.sensing.push(crate::spectral::lobatto_interpolate(
                sol.s(),
                sol.sensing(),
                t,
            ));
        }
        v.crossing = crate::solver::crossing(&v.s, &v.x, &v.y, &v.theta);
        v
    }

    /// This state as a branch point at parameter value `value` (for the current marker).
    pub fn as_point(&self, value: f64) -> BranchPoint {
        BranchPoint {
            kind: match self.stable {
                Some(true) => PointKind::Stable,
                Some(false) => PointKind::Unstable,
                None => PointKind::Unclassified,
            },
            value,
            kappa0: self.kappa0,
            tip_y: self.tip_y,
            tip_x: self.tip_x,
            converged: true,
            jump: false,
            fold: false,
            stability: None,
            iterations: self.iterations,
            residual: self.residual,
            n: self.n,
            resolved: self.resolved,
            self_intersecting: self.crossing.is_some(),
            crossing: self.crossing.map(|c| (c.s1, c.s2)),
            touching: self.contact.is_some(),
            penetrating: self.contact.as_ref().is_some_and(|c| c.penetrating()),
            contact_force: self.contact.as_ref().map_or(0.0, |c| c.force()),
            grid_change: self.grid_change,
            stiffness: self.contact.as_ref().map(|c| c.stiffness),
        }
    }
}

impl ShapeView {
    /// CSV of the sampled profiles: s, x, y, θ, κ, S, m_a.
    pub fn to_csv(&self) -> String {
        crate::output::profiles_csv([
            &self.s,
            &self.x,
            &self.y,
            &self.theta,
            &self.kappa,
            &self.sensing,
            &self.moment,
        ])
    }
}
