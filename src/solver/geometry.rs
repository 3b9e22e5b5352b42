//! Whether a centreline passes through itself. The model has no contact, so such a shape
//! is an equilibrium of the equations but not of a real rod; every output says so.

use serde::Serialize;

/// Points this far apart along the rod count as "far apart" for the smallest gap.
pub const GAP_SEPARATION: f64 = 0.1;
/// Samples of the centreline used by the checks (equal steps in s).
pub const SAMPLES: usize = 257;

/// Where the sampled centreline first crosses itself (smallest s₁, then s₂).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossing {
    pub s1: f64,
    pub s2: f64,
    pub x: f64,
    pub y: f64,
}

/// Self-intersection and the smallest distance between points ≥ `GAP_SEPARATION` apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SelfCheck {
    pub crossing: Option<Crossing>,
    /// Smallest |r(s) − r(s′)| over |s − s′| ≥ GAP_SEPARATION (0 when it crosses).
    pub min_gap: f64,
}

impl SelfCheck {
    pub fn intersects(&self) -> bool {
        self.crossing.is_some()
    }
}

/// Checks a polyline given at increasing s. A curve whose tangent angle stays inside an
/// interval shorter than π is a graph over the bisecting direction and cannot cross
/// itself; the crossing search is skipped then (the gap is still measured).
pub fn self_check(s: &[f64], x: &[f64], y: &[f64], theta: &[f64]) -> SelfCheck {
    let crossing = crossing(s, x, y, theta);
    let min_gap = if crossing.is_some() {
        0.0
    } else {
        smallest_gap(s, x, y)
    };
    SelfCheck { crossing, min_gap }
}

/// The first crossing only (no gap): skipped when θ spans less than π.
pub fn crossing(s: &[f64], x: &[f64], y: &[f64], theta: &[f64]) -> Option<Crossing> {
    if can_cross(theta) {
        first_crossing(s, x, y)
    } else {
        None
    }
}

/// A curve can cross itself only when its tangent angle spans at least π.
pub fn can_cross(theta: &[f64]) -> bool {
    let (lo, hi) = theta_span(theta);
    hi - lo >= std::f64::consts::PI
}

/// The smallest and largest nodal angle.
pub(crate) fn theta_span(theta: &[f64]) -> (f64, f64) {
    theta
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        })
}

fn smallest_gap(s: &[f64], x: &[f64], y: &[f64]) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            if s[j] - s[i] < GAP_SEPARATION {
                continue;
            }
            best = best.min((x[i] - x[j]).hypot(y[i] - y[j]));
        }
    }
    best
}

/// The first pair of non-adjacent segments that intersect.
fn first_crossing(s: &[f64], x: &[f64], y: &[f64]) -> Option<Crossing> {
    let m = s.len();
    for i in 0..m.saturating_sub(1) {
        let (p, r) = ((x[i], y[i]), (x[i + 1] - x[i], y[i + 1] - y[i]));
        for j in i + 2..m - 1 {
            let (q, d) = ((x[j], y[j]), (x[j + 1] - x[j], y[j + 1] - y[j]));
            let denom = cross(r, d);
            if denom == 0.0 {
                continue;
            }
            let qp = (q.0 - p.0, q.1 - p.1);
            let t = cross(qp, d) / denom;
            let u = cross(qp, r) / denom;
            if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
                return Some(Crossing {
                    s1: s[i] + t * (s[i + 1] - s[i]),
                    s2: s[j] + u * (s[j + 1] - s[j]),
                    x: p.0 + t * r.0,
                    y: p.1 + t * r.1,
                });
            }
        }
    }
    None
}

fn cross(a: (f64, f64), b: (f64, f64)) -> f64 {
    a.0 * b.1 - a.1 * b.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(theta: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        // midpoint-rule centreline, fine enough for the checks
        let m = 2001;
        let s: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let th: Vec<f64> = s.iter().map(|&v| theta(v)).collect();
        let (mut x, mut y) = (vec![0.0; m], vec![0.0; m]);
        for i in 1..m {
            let t = theta(0.5 * (s[i] + s[i - 1]));
            let h = s[i] - s[i - 1];
            x[i] = x[i - 1] + h * t.cos();
            y[i] = y[i - 1] + h * t.sin();
        }
        (s, x, y, th)
    }

    #[test]
    fn a_closed_loop_with_a_straight_tail_crosses_it() {
        // A circle of length 0.6 that turns 2π + 0.5, then a straight tail: the loop closes
        // over its own start and goes on inside it.
        // (Curves of monotone curvature never cross themselves: the loop must close.)
        let turn = 2.0 * std::f64::consts::PI + 0.5;
        let (s, x, y, th) = curve(|s| turn * s.min(0.6) / 0.6);
        let c = self_check(&s, &x, &y, &th);
        let cr = c.crossing.expect("crosses");
        // it first closes where the circle has turned 2π: s = 0.6 · 2π / turn ≈ 0.556
        let closing = 0.6 * 2.0 * std::f64::consts::PI / turn;
        assert!(cr.s1 < 0.01 && (cr.s2 - closing).abs() < 0.01, "{cr:?}");
        assert_eq!(c.min_gap, 0.0);
        // the crossing point lies on both pieces of the curve
        let near = |sv: f64| {
            let i = (sv * 2000.0).round() as usize;
            (x[i] - cr.x).hypot(y[i] - cr.y)
        };
        assert!(near(cr.s1) < 1e-3 && near(cr.s2) < 1e-3);
    }

    #[test]
    fn a_half_circle_does_not_cross_and_its_gap_is_measured() {
        let (s, x, y, th) = curve(|s| 0.9 * std::f64::consts::PI * s);
        let c = self_check(&s, &x, &y, &th);
        assert!(c.crossing.is_none());
        // the closest far-apart pair is s and s + 0.1 at the ends: chord of 0.1 of arc
        let r = 1.0 / (0.9 * std::f64::consts::PI);
        let chord = 2.0 * r * (0.05 / r).sin();
        assert!((c.min_gap - chord).abs() < 1e-3, "{}", c.min_gap);
        // a spiral that turns 1.9π without closing does not cross either
        let (s, x, y, th) = curve(|s| 1.9 * std::f64::consts::PI * s * s);
        assert!(self_check(&s, &x, &y, &th).crossing.is_none());
    }
}
