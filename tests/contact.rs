//! Self-contact (rod thickness h): the penalty against independent numbers — the stated
//! model where nothing touches, finite differences of the residual, the stiffness
//! sequence, the hysteresis loop of a rod resting on itself, the snap in time, and an
//! independent constrained minimisation.

// the dense algebra of the independent minimisation reads best with index loops
#![allow(clippy::needless_range_loop)]

use elastica::continuation::{
    ArclengthBounds, EventKind, SweepOptions, SweepParam, arclength, natural,
};
use elastica::dynamics::{DynamicsOptions, End, integrate};
use elastica::solver::{System, contact::PENETRATION_TOL};
use elastica::{Params, Resolution, Solution, Solver};

/// The loop of the notes: paper tip, W_s = 0.3, G = 30, thickness 0.02.
fn loop_params() -> Params {
    Params::kernel(30.0, 0.0, 0.3, 0.0)
}

/// `loop_params()` followed in A through `values` (from `start`, else solved at the
/// first value), every solution kept.
fn a_sweep(
    solver: &mut Solver,
    values: &[f64],
    start: Option<Solution>,
    stability: bool,
) -> elastica::continuation::Branch {
    a_sweep_of(solver, &loop_params(), values, start, stability)
}

/// `base` followed in A through `values` (from `start`, else solved at the first
/// value), every solution kept.
fn a_sweep_of(
    solver: &mut Solver,
    base: &Params,
    values: &[f64],
    start: Option<Solution>,
    stability: bool,
) -> elastica::continuation::Branch {
    let opts = SweepOptions {
        keep_solutions: true,
        stability,
        ..SweepOptions::default()
    };
    natural(
        solver,
        base,
        SweepParam::A,
        values,
        start,
        &opts,
        &mut |_, _| {},
    )
    .unwrap()
}

/// The touching state at A on the coil: the snap from the sagging fold, then continued.
fn coil_at(a: f64, n: usize) -> Solution {
    let mut solver = Solver::new(Resolution::Fixed(n));
    let values: Vec<f64> = (0..=40)
        .map(|i| -3.8 - (a.abs() - 3.8) * i as f64 / 40.0)
        .collect();
    let base = Params {
        a: -3.8,
        ..loop_params()
    };
    let start = solver.reach(&base).unwrap().0;
    let b = a_sweep(&mut solver, &values, Some(start), false);
    let sol = b.solutions.last().unwrap().clone().unwrap();
    assert!(sol.touching(), "the coil at A = {a} touches");
    sol
}

#[test]
fn where_nothing_touches_the_stated_model_is_unchanged() {
    // sagging states (θ spans less than the contact bound): the same state to Newton's
    // tolerance (steps below 1e-12 of max(1, ‖θ‖∞); the two ramps of `reach` need not take
    // the same chord steps, since the contact run plain-Newtons wherever the shape might
    // touch, so they agree to rounding of that size, not bit for bit)
    for p in [
        Params::kernel(8.0, 1.5, 0.22, 0.0),
        Params::kernel(30.0, -3.8, 0.3, 0.0),
        Params::kernel(0.1, 2.0, 0.1, 0.3),
    ] {
        let with = Solver::new(Resolution::Fixed(64)).reach(&p).unwrap().0;
        let without = Solver::new(Resolution::Fixed(64))
            .reach(&p.without_contact())
            .unwrap()
            .0;
        assert!(!with.touching());
        let d = with
            .theta
            .iter()
            .zip(&without.theta)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let size = without.theta.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        assert!(d <= 4e-12 * size, "{p:?}: θ differs by {d}");
    }
    // a curled state that the cheap bound cannot rule out, but far from touching: the
    // over-the-top state of the moment tip (θ spans more than 2.5) has no penetrating pair
    // (Newton from rest lands on it through contact, so `reach`, which refuses such a
    // landing since session 27, ramps to the sagging state instead: Newton itself here)
    let p = Params::kernel(30.0, -0.8, 0.3, 0.0)
        .with_bc(elastica::TipBc::Moment)
        .with_thickness(0.11);
    let with = Solver::new(Resolution::Fixed(64)).solve(&p, None).unwrap();
    let range = with.theta.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - with.theta.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(range > 2.5, "θ spans {range}");
    assert!(!with.touching());
    let again = Solver::new(Resolution::Fixed(64))
        .solve(&p.without_contact(), Some(&with))
        .unwrap();
    let d = with
        .theta
        .iter()
        .zip(&again.theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // one more Newton step from a converged state moves θ by rounding only (the step
    // floor ε·N² ≈ 1e-12 at N = 64)
    assert!(d <= 1e-11, "θ differs by {d}");
}

#[test]
fn the_contact_jacobian_is_the_derivative_of_the_residual() {
    // independent: central differences of R, at a touching state and off it; at N = 48
    // the contact part's D·G is a matrix product, at N = 256 it goes by transforms
    let coil = coil_at(-4.0, 48);
    for n in [48, 256] {
        jacobian_against_differences(&coil, n);
    }
}

/// The contact Jacobian on the grid of degree `n` near `coil` against central differences.
fn jacobian_against_differences(coil: &Solution, n: usize) {
    let mut solver = Solver::new(Resolution::Fixed(n));
    let sol = solver
        .solve_on(n, &coil.params, Some(coil))
        .expect("the coil on this grid");
    let op = solver.operator(n, &sol.params);
    let system = System::new(&op, &sol.params);
    // a nearby shape that penetrates more (so the pairs are well inside the penalty)
    let theta: Vec<f64> = sol
        .theta
        .iter()
        .zip(sol.s())
        .map(|(t, s)| t - 0.002 * s * s)
        .collect();
    assert!(system.touch(&theta).is_some_and(|t| t.active()));
    let free_system = System::new(&op, &sol.params.without_contact());
    let j = system.jacobian(&theta);
    let free = free_system.jacobian(&theta);
    let cols = theta.len();
    // the whole J, and its contact part alone against differences of the contact part
    // of R (R with contact less R without, at the same θ: the rest of R, large on a fine
    // grid, cancels, and its differences' rounding with it)
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let (mut worst_c, mut scale_c) = (0.0f64, 0.0f64);
    let h = 1e-6;
    for c in 0..cols {
        let mut up = theta.clone();
        let mut down = theta.clone();
        up[c] += h;
        down[c] -= h;
        let (ru, rd) = (system.residual(&up), system.residual(&down));
        let (fu, fdn) = (free_system.residual(&up), free_system.residual(&down));
        for r in 0..cols {
            let fd = (ru[r] - rd[r]) / (2.0 * h);
            worst = worst.max((fd - j[(r, c)]).abs());
            scale = scale.max(j[(r, c)].abs());
            let fd_c = ((ru[r] - fu[r]) - (rd[r] - fdn[r])) / (2.0 * h);
            let jc = j[(r, c)] - free[(r, c)];
            worst_c = worst_c.max((fd_c - jc).abs());
            scale_c = scale_c.max(jc.abs());
        }
    }
    eprintln!(
        "N = {n}: ‖J − FD‖max = {worst:.3e} of {scale:.3e}; contact part {worst_c:.3e} of {scale_c:.3e}"
    );
    assert!(worst < 1e-6 * scale, "N = {n}: {worst} against {scale}");
    // the contact part is there, and it is the derivative of the contact residual
    assert!(scale_c > 1.0, "N = {n}: contact Jacobian {scale_c}");
    assert!(
        worst_c < 1e-5 * scale_c,
        "N = {n}: contact part {worst_c} against {scale_c}"
    );
}

#[test]
fn the_penetration_falls_as_the_stiffness_grows_and_the_force_converges() {
    let sol = coil_at(-4.0, 64);
    let mut solver = Solver::new(Resolution::Fixed(64));
    let mut rows = Vec::new();
    let mut guess = sol.theta.clone();
    // stiffer by √10 each time, each from the last (within the tolerance throughout, so
    // the solver does not raise it further)
    for k in [1e6, 3.16e6, 1e7, 3.16e7, 1e8] {
        let mut p = sol.params;
        p.stiffness = k;
        let s = solver.solve_from_theta(64, &p, guess.clone()).unwrap();
        let c = s.contact.clone().expect("touching");
        eprintln!(
            "k̂ = {k:e}: penetration {:.4e} ({:.3} % of h), force {:.6}, κ0 {:.6}",
            c.penetration,
            100.0 * c.penetration / c.h,
            c.force(),
            s.kappa0
        );
        rows.push((c.penetration, c.force(), s.kappa0));
        guess = s.theta.clone();
    }
    for w in rows.windows(2) {
        // penetration ∝ k^(−1/2) for a quadratic penalty between two curved stretches
        // (10^(1/4) = 1.78 per step), k^(−2/3) for the rod's end on a stretch
        // (10^(1/3) = 2.15): measured 1.94, 2.14, 1.84, 1.72
        let ratio = w[0].0 / w[1].0;
        assert!((1.6..2.3).contains(&ratio), "penetration ratio {ratio}");
    }
    // the force settles (0.7691, 0.7699, 0.7687, 0.7653, 0.7634) while the penetration
    // falls 13-fold: each change below 0.5 % of it (the active samples change in steps,
    // so the changes do not shrink monotonically)
    let df: Vec<f64> = rows.windows(2).map(|w| (w[1].1 - w[0].1).abs()).collect();
    assert!(
        df.iter().all(|d| *d < 0.005 * rows[4].1),
        "force changes {df:?}"
    );
    // at the default stiffness the tolerance holds
    assert!(rows[0].0 <= PENETRATION_TOL * 0.02);
}

#[test]
fn the_hysteresis_loop_rests_on_itself_and_has_a_new_fold() {
    // automatic resolution: at N = 64 some touching states change by 1.3e-4 on the next
    // grid and are labelled under-resolved
    let mut solver = Solver::new(Resolution::Auto);
    let down: Vec<f64> = (0..=45).map(|i| -0.1 * i as f64).collect();
    let values: Vec<f64> = down
        .iter()
        .copied()
        .chain(down.iter().rev().skip(1).copied())
        .collect();
    let b = a_sweep(
        &mut solver,
        &values,
        None,
        SweepOptions::default().stability,
    );
    let jumps: Vec<_> = b.events_of(EventKind::Jump).collect();
    assert_eq!(jumps.len(), 2, "{:?}", b.events);
    // every state shown is stable, converged, resolved, free of crossings and within
    // the penetration tolerance
    for (pt, sol) in b.points.iter().zip(&b.solutions) {
        let sol = sol.as_ref().unwrap();
        assert!(
            pt.converged && pt.resolved,
            "A = {}: N {} check {:?}",
            pt.value,
            pt.n,
            sol.n_check
        );
        assert_eq!(pt.stability.unwrap().unstable, 0, "A = {}", pt.value);
        assert!(!pt.self_intersecting && !pt.penetrating, "A = {}", pt.value);
        if let Some(c) = &sol.contact {
            assert!(c.penetration <= PENETRATION_TOL * c.h);
        }
    }
    // down: sagging (no contact) to the fold at −3.898, then on itself
    let at = |i: usize| &b.points[i];
    let first_touch = b.points.iter().position(|p| p.touching).unwrap();
    assert!((at(first_touch).value + 3.9).abs() < 1e-9 && at(first_touch).jump);
    assert!(b.events_of(EventKind::ContactOnset).count() >= 1);
    // the contact: the tip on the rod's middle, equal and opposite
    let coil = b.solutions[first_touch].as_ref().unwrap();
    let zones = &coil.contact.as_ref().unwrap().zones;
    assert_eq!(zones.len(), 2, "{zones:?}");
    assert!(zones[0].s_to < 0.3 && zones[1].s_from > 0.99, "{zones:?}");
    assert!((zones[0].fx + zones[1].fx).abs() < 1e-9 && (zones[0].fy + zones[1].fy).abs() < 1e-9);
    eprintln!(
        "contact at A = -3.9: s ∈ [{:.4}, {:.4}] with the tip, force {:.4}",
        zones[0].s_from,
        zones[0].s_to,
        coil.contact.as_ref().unwrap().force()
    );
    // back: the contact branch ends between −3.9 and −3.8 (without contact the coil
    // lasts until −2.37)
    let back = b.points[46..]
        .iter()
        .position(|p| !p.touching)
        .map(|i| &b.points[46 + i])
        .unwrap();
    assert!(
        (back.value + 3.8).abs() < 1e-9 && back.jump,
        "{:?}",
        back.value
    );
    // the fold itself, by arclength from the coil
    let coil4 = coil_at(-4.0, 64);
    let bounds = ArclengthBounds {
        from: -4.0,
        to: -3.0,
        steps: 60,
        max_points: 400,
    };
    let mut s = Solver::new(Resolution::Fixed(64));
    let arc = arclength(
        &mut s,
        &coil4.params.clone(),
        SweepParam::A,
        bounds,
        Some(coil4),
        &SweepOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    let fold = arc
        .events_of(EventKind::Fold)
        .next()
        .expect("the contact branch folds")
        .value;
    eprintln!("contact branch fold at A = {fold:.6}");
    assert!((-3.86..-3.8).contains(&fold), "{fold}");
}

#[test]
fn the_snap_in_time_lands_on_itself_and_rests() {
    let p = Params {
        a: -3.95,
        ..loop_params()
    };
    let start = Solver::new(Resolution::Fixed(64))
        .reach(&Params { a: -3.89, ..p })
        .unwrap()
        .0;
    let opts = DynamicsOptions {
        t_end: 60.0,
        samples: 601,
        ..DynamicsOptions::default()
    };
    let mut solver = Solver::new(Resolution::Fixed(64));
    let tr = integrate(&mut solver, &p, start.theta, &opts, None, &mut |_, _| {});
    assert!(matches!(tr.end, End::Settled { .. }), "{:?}", tr.end);
    let rest = solver.solve_from_theta(64, &p, tr.theta.clone()).unwrap();
    assert!(rest.touching() && rest.crossing().is_none());
    // the equilibrium it rests at is the coil the continuation finds
    let coil = coil_at(-3.95, 64);
    assert!(
        (rest.kappa0 - coil.kappa0).abs() < 1e-6,
        "{} against {}",
        rest.kappa0,
        coil.kappa0
    );
}

/// Between A = 0 and the sagging branch's fold (near A = −3.898 at G = 30, W_s = 0.3)
/// Newton from the straight rod can land on a coil resting on itself: through the
/// penalty's switch the iteration is not smooth, and which A it does so at moves with
/// the rounding (at A = −3.89 it did, until the LU and the operator's refill changed;
/// later at A = −3.5; since session 27 at A = −3.375 and −3.525). `reach` must not take such a landing: at every A it gives the sagging
/// state that the gain's continuation from A = 0 reaches.
#[test]
fn a_direct_landing_in_contact_is_not_taken_for_the_state_connected_to_rest() {
    let base = loop_params();
    // the sagging branch followed in A from the rod at rest under its own weight
    let mut solver = Solver::new(Resolution::Fixed(64));
    let values: Vec<f64> = (0..=154).map(|i| -0.025 * i as f64).collect();
    let sweep = a_sweep(&mut solver, &values, None, false);
    let mut exercised = 0;
    for (k, sagging) in sweep.solutions.iter().enumerate().skip(120) {
        let sagging = sagging.clone().unwrap();
        let p = Params {
            a: values[k],
            ..base
        };
        assert!((sagging.params.a - p.a).abs() < 1e-12 && !sagging.touching());
        let mut solver = Solver::new(Resolution::Fixed(64));
        // the case the rule is for: Newton from rest converges, every iteration lowering
        // the residual, onto a state in contact
        if let Ok(direct) = solver.solve(&p, None)
            && direct.touching()
            && direct.residual_history.windows(2).all(|w| w[1] < w[0])
        {
            exercised += 1;
        }
        let (reached, report) = solver.reach(&p).unwrap();
        assert!(
            !reached.touching() && (reached.kappa0 - sagging.kappa0).abs() < 1e-8,
            "A = {}: reached κ0 = {} ({report:?}) against the continued {}",
            p.a,
            reached.kappa0,
            sagging.kappa0
        );
    }
    // if rounding ever moves every such landing out of this range, the test no longer
    // tests the rule, and the range must be widened (at steps of 0.05 none was left once
    // the contact Jacobian's D·G went by the Chebyshev transform; at 0.025 two are, at
    // A = −3.375 and −3.525; below A = −3 the rule is not this test's: at A = −2 Newton
    // from rest lands, monotonically and free of contact, on the curled stable state
    // κ0 = 3.24 beside the sagging one)
    assert!(
        exercised >= 1,
        "no direct landing in contact between A = −3 and −3.85"
    );
}

/// The smallest distance between points of `sol` at least `sep` apart along the rod
/// (801 equal steps).
fn gap_beyond(sol: &Solution, sep: f64) -> f64 {
    let pts = sol.sample(801);
    let mut best = f64::INFINITY;
    for (i, a) in pts.iter().enumerate() {
        for b in &pts[i + 1..] {
            if b.s - a.s >= sep {
                best = best.min((a.x - b.x).hypot(a.y - b.y));
            }
        }
    }
    best
}

/// Solves A x = b (A symmetric positive definite) by Cholesky; None when A is not.
fn cholesky_solve(a: &[Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

/// An independent discretisation of the variational case (moment-free tip, one kernel
/// W, gain A): K rigid links of angle θ_k, curvature at the joints, the Gaussian kernel
/// by the rectangle rule on the joints, the weight on the link midpoints, and the hard
/// constraint |r_a − r_b| ≥ h between link ends at least 4h apart along the rod enforced
/// by a penalty μ/2·(h − d)₊² whose stiffness is continued to 1e9.
struct Links {
    k: usize,
    h: f64,
    g: f64,
    /// ½ θᵀ Q θ: bending plus feedback.
    q: Vec<Vec<f64>>,
}

impl Links {
    fn new(k: usize, g: f64, a: f64, w: f64, h: f64) -> Self {
        let d = 1.0 / k as f64;
        // joints j = 0..k−1 at s = jΔ (joint 0 is the clamp, θ = 0 before it, half weight)
        let weight = |j: usize| if j == 0 { 0.5 * d } else { d };
        let span = |j: usize| if j == 0 { 0.5 * d } else { d };
        // κ_j = (θ_j − θ_{j−1}) / span_j: the rows of B
        let b = |j: usize, i: usize| -> f64 {
            if i == j {
                1.0 / span(j)
            } else if j > 0 && i == j - 1 {
                -1.0 / span(j)
            } else {
                0.0
            }
        };
        let kernel =
            |x: f64| (-x * x / (2.0 * w * w)).exp() / ((2.0 * std::f64::consts::PI).sqrt() * w);
        // M = W + A W K W on the joints
        let m: Vec<Vec<f64>> = (0..k)
            .map(|i| {
                (0..k)
                    .map(|j| {
                        let s = (i as f64 - j as f64) * d;
                        let diag = if i == j { weight(i) } else { 0.0 };
                        diag + a * weight(i) * kernel(s) * weight(j)
                    })
                    .collect()
            })
            .collect();
        // B is bidiagonal: θ_i enters κ_i and κ_{i+1}
        let rows = |i: usize| [i, i + 1].into_iter().filter(move |&p| p < k);
        let mut q = vec![vec![0.0; k]; k];
        for (i, qi) in q.iter_mut().enumerate() {
            for (j, qij) in qi.iter_mut().enumerate() {
                *qij = rows(i)
                    .flat_map(|p| rows(j).map(move |r| (p, r)))
                    .map(|(p, r)| b(p, i) * m[p][r] * b(r, j))
                    .sum();
            }
        }
        Self { k, h, g, q }
    }

    fn ends(&self, theta: &[f64]) -> Vec<[f64; 2]> {
        let d = 1.0 / self.k as f64;
        let mut r = vec![[0.0; 2]; self.k + 1];
        for (i, t) in theta.iter().enumerate() {
            r[i + 1] = [r[i][0] + d * t.cos(), r[i][1] + d * t.sin()];
        }
        r
    }

    /// Pairs of link ends at least 4h apart along the rod, closer than h.
    fn pairs(&self, r: &[[f64; 2]]) -> Vec<(usize, usize, f64, [f64; 2])> {
        let gap = (4.0 * self.h * self.k as f64).ceil() as usize;
        let mut out = Vec::new();
        for a in 0..r.len() {
            for b in a + gap..r.len() {
                let dx = [r[a][0] - r[b][0], r[a][1] - r[b][1]];
                let dist = dx[0].hypot(dx[1]);
                if dist < self.h {
                    out.push((a, b, dist, [dx[0] / dist, dx[1] / dist]));
                }
            }
        }
        out
    }

    fn energy(&self, theta: &[f64], mu: f64) -> f64 {
        let d = 1.0 / self.k as f64;
        let mut e = 0.0;
        for i in 0..self.k {
            for j in 0..self.k {
                e += 0.5 * theta[i] * self.q[i][j] * theta[j];
            }
            e += d * self.g * (1.0 - (i as f64 + 0.5) * d) * theta[i].sin();
        }
        let r = self.ends(theta);
        for (_, _, dist, _) in self.pairs(&r) {
            e += 0.5 * mu * (self.h - dist).powi(2);
        }
        e
    }

    fn gradient(&self, theta: &[f64], mu: f64) -> Vec<f64> {
        let d = 1.0 / self.k as f64;
        let mut g: Vec<f64> = (0..self.k)
            .map(|i| {
                (0..self.k).map(|j| self.q[i][j] * theta[j]).sum::<f64>()
                    + d * self.g * (1.0 - (i as f64 + 0.5) * d) * theta[i].cos()
            })
            .collect();
        let r = self.ends(theta);
        for (a, b, dist, u) in self.pairs(&r) {
            // ∂r_a/∂θ_k = Δ t⊥_k for k < a
            let f = -mu * (self.h - dist);
            for (k, gk) in g.iter_mut().enumerate().take(b).skip(a) {
                let tp = [-theta[k].sin(), theta[k].cos()];
                // Δ = r_a − r_b: ∂Δ/∂θ_k = −Δ t⊥_k for a ≤ k < b
                *gk += f * (u[0] * tp[0] + u[1] * tp[1]) * (-d);
            }
        }
        g
    }

    /// Newton with a finite-difference Hessian of the exact gradient and backtracking on
    /// the energy; returns the minimiser and whether its Hessian is positive definite.
    fn minimise(&self, mut theta: Vec<f64>, mu: f64) -> (Vec<f64>, bool) {
        let mut spd = false;
        for _ in 0..60 {
            let g = self.gradient(&theta, mu);
            let eps = 1e-7;
            let mut hess = vec![vec![0.0; self.k]; self.k];
            for j in 0..self.k {
                let mut up = theta.clone();
                up[j] += eps;
                let gu = self.gradient(&up, mu);
                for i in 0..self.k {
                    hess[i][j] = (gu[i] - g[i]) / eps;
                }
            }
            for i in 0..self.k {
                for j in 0..i {
                    let v = 0.5 * (hess[i][j] + hess[j][i]);
                    hess[i][j] = v;
                    hess[j][i] = v;
                }
            }
            let step = match cholesky_solve(&hess, &g) {
                Some(s) => {
                    spd = true;
                    s
                }
                None => {
                    spd = false;
                    g.clone()
                }
            };
            let e0 = self.energy(&theta, mu);
            let mut t = 1.0;
            loop {
                let trial: Vec<f64> = theta.iter().zip(&step).map(|(a, b)| a - t * b).collect();
                if self.energy(&trial, mu) <= e0 || t < 1e-8 {
                    theta = trial;
                    break;
                }
                t *= 0.5;
            }
            if step.iter().fold(0.0f64, |m, v| m.max(v.abs())) * t < 1e-11 {
                break;
            }
        }
        (theta, spd)
    }
}

#[test]
fn the_variational_contact_state_is_the_constrained_energy_minimum() {
    // moment-free tip, one kernel: the over-the-top state at G = 30, A = −1, W_s = 0.05
    // comes back to the clamp; with a thickness 10 % above its closest approach it rests
    // on itself there
    use elastica::TipBc;
    let free = Params::kernel(30.0, -1.0, 0.05, 0.0)
        .with_bc(TipBc::Moment)
        .without_contact();
    let mut solver = Solver::new(Resolution::Fixed(64));
    let over = elastica::continuation::equilibria(&mut solver, &free)
        .unwrap()
        .into_iter()
        .find(|e| e.solution.kappa0 > 5.0)
        .expect("the over-the-top state")
        .solution;
    let mut h = 0.02;
    for _ in 0..30 {
        h = 0.5 * (h + gap_beyond(&over, 4.0 * h));
    }
    let h = 1.1 * h;
    // a stiff penalty (penetration 0.05 % of h), since the force is set by how far the
    // free shape would overlap (h − 0.048 = 0.005) less the penetration
    let mut p = free.with_thickness(h);
    p.stiffness = 1e8;
    let touching = solver.solve_from_theta(64, &p, over.theta.clone()).unwrap();
    let sol = Solver::new(Resolution::Auto)
        .solve(&p, Some(&touching))
        .unwrap();
    let c = sol.contact.clone().expect("it touches");
    assert!(
        sol.resolved() && !c.penetrating(),
        "{:?} {c:?}",
        sol.n_check
    );
    let stability = {
        let op = solver.operator(sol.n, &p);
        elastica::solver::stability_of(&System::new(&op, &p).jacobian(&sol.theta)).unwrap()
    };
    assert_eq!(stability.unstable, 0);
    // the independent minimisation, from the contact-free shape (which penetrates)
    let k = 200;
    let links = Links::new(k, 30.0, -1.0, 0.05, h);
    let mut theta: Vec<f64> = (0..k)
        .map(|i| over.eval((i as f64 + 0.5) / k as f64).theta)
        .collect();
    {
        // without contact the two discretisations agree (9e-5 at K = 200, 3e-4 at 100)
        let (free_links, _) = links.minimise(theta.clone(), 0.0);
        let r = links.ends(&free_links);
        assert!(
            (r[k][0] - over.tip_x).abs() < 5e-4 && (r[k][1] - over.tip_y).abs() < 5e-4,
            "free: links tip {:?}, Newton ({}, {})",
            r[k],
            over.tip_x,
            over.tip_y
        );
    }
    let mut spd = false;
    for mu in [1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9] {
        (theta, spd) = links.minimise(theta, mu);
    }
    assert!(
        spd,
        "the minimiser's Hessian is positive definite: a minimum"
    );
    let r = links.ends(&theta);
    let pairs = links.pairs(&r);
    // the resultant on the far stretch (the clamp side takes the reaction)
    let resultant = pairs.iter().fold([0.0, 0.0], |f, p| {
        let m = 1e9 * (h - p.2);
        [f[0] - m * p.3[0], f[1] - m * p.3[1]]
    });
    let force = resultant[0].hypot(resultant[1]);
    let depth = pairs.iter().map(|p| h - p.2).fold(0.0, f64::max);
    let far = pairs.iter().map(|p| p.1 as f64 / k as f64).sum::<f64>() / pairs.len() as f64;
    let tip = r[k];
    let zone = c.zones.iter().find(|z| z.s_from > 0.1).unwrap();
    eprintln!(
        "h = {h:.5}, penetration {:.2e}: Newton tip ({:.5}, {:.5}), contact at s = {:.4}, force {:.4}; links tip ({:.5}, {:.5}), contact at s = {far:.4}, force {force:.4}, depth {depth:.1e}",
        c.penetration,
        sol.tip_x,
        sol.tip_y,
        0.5 * (zone.s_from + zone.s_to),
        c.force(),
        tip[0],
        tip[1]
    );
    assert!(depth < 1e-3 * h, "the constraint holds: {depth}");
    // measured: tip within 5e-4, contact 0.002 apart, force 2.076 against 2.114 (the links
    // converge from above: 2.196 at K = 100). Sampling the rod without its ends (the
    // clamp and the tip) put the contact 0.0016 off and the force at 1.29: caught here.
    assert!((tip[0] - sol.tip_x).abs() < 1.5e-3 && (tip[1] - sol.tip_y).abs() < 1.5e-3);
    assert!((far - 0.5 * (zone.s_from + zone.s_to)).abs() < 0.01);
    assert!(
        (force - c.force()).abs() < 0.05 * c.force(),
        "{force} against {}",
        c.force()
    );
}

/// The resting coil at G = 20, W_s = 0.3, A = −3.6 (the outside check's case of
/// session 15), reached from the straight rod on a fixed grid.
fn resting_coil_on(n: usize) -> Solution {
    let p = Params::kernel(20.0, -3.6, 0.3, 0.0);
    let mut solver = Solver::new(Resolution::Fixed(n));
    let sol = solver.reach(&p).unwrap().0;
    assert!(sol.touching(), "the state at N = {n} rests on itself");
    sol
}

#[test]
fn a_touching_state_labelled_resolved_is_within_the_tolerance_of_the_converged_one() {
    // Reference: the same state on a fine grid, against which N = 48 … 256 agree to
    // 3e-5 (the penalty's own floor); κ0 converges algebraically, from above.
    let reference = resting_coil_on(256);
    let tol = elastica::solver::CONTACT_N_TOL;
    let error = |s: &Solution| {
        (s.kappa0 - reference.kappa0)
            .abs()
            .max((s.tip_y - reference.tip_y).abs())
            .max((s.tip_x - reference.tip_x).abs())
    };
    // N = 24 agrees with N = 32 to 8.9e-5 but is 1.6e-4 off: comparing with one finer
    // rung passed it; it must not be labelled resolved
    let coarse = resting_coil_on(24);
    assert!(
        (1.3e-4..2.0e-4).contains(&error(&coarse)),
        "N = 24 is off by {:.2e}",
        error(&coarse)
    );
    // its change against N = 48 (1.5e-4) is what fails it, not a missing comparison
    let d = coarse.n_check.expect("compared with finer grids");
    assert!(
        (1.3e-4..1.7e-4).contains(&d) && !coarse.resolved(),
        "N = 24, off by {:.2e}, change {d:.2e}, resolved {}",
        error(&coarse),
        coarse.resolved()
    );
    for n in [32, 48, 64, 96] {
        let s = resting_coil_on(n);
        let d = s.n_check.expect("a fixed grid is compared with finer ones");
        assert!(
            s.resolved(),
            "N = {n}: change {d:.2e}, error {:.2e}",
            error(&s)
        );
        assert!(
            error(&s) <= tol,
            "N = {n} resolved but off by {:.2e}",
            error(&s)
        );
    }
    // automatic resolution settles on a grid whose state is within the tolerance
    let auto = Solver::new(Resolution::Auto)
        .reach(&Params::kernel(20.0, -3.6, 0.3, 0.0))
        .unwrap()
        .0;
    assert!(auto.touching() && auto.resolved());
    // the coarsest rung that passes (N = 32, 7.8e-5), not a finer one
    assert_eq!(auto.n, 32, "n_check {:?}", auto.n_check);
    assert!(
        error(&auto) <= tol,
        "auto N = {} off by {:.2e}",
        auto.n,
        error(&auto)
    );
}

#[test]
fn a_touching_state_that_does_not_converge_in_n_stops_climbing_and_stays_unresolved() {
    // Newton from far-off shapes θ = c s² at this point lands in contact on states of
    // which some are different on every grid (κ0 −1.39 at N = 32 from c = −2 changed by
    // 0.16 to the finer grids): their change never shrinks, so the climb stops low and the
    // state is labelled unresolved (it used to solve up to N = 2048, 86 s). Which start
    // lands where depends on rounding (from the straight rod Newton converged to such a
    // state with separate multiply-adds and fails with fused ones), so several starts are
    // tried and at least one must land on such a state. (From c = −8: κ0 −1.45 at N = 32,
    // change 0.27, sunk 96 % of h into itself. Its finer rungs come within 1.1e-4 of each
    // other from N = 320 before the change stops shrinking, but they are as deep, and
    // checked again from N = 448 they drift to κ0 −1.13 by N = 1536 at a stiffness 10⁴
    // times higher: a stalled climb hands back a finer rung only when it is held within
    // 1 % of h, so here it hands back the state given.)
    let p = Params::kernel(20.0, -3.6, 0.3, 0.0);
    let n = 32;
    let nodes = elastica::spectral::Grid::new(n).nodes().to_vec();
    let mut solver = Solver::new(Resolution::Auto);
    let mut unresolved = 0;
    for c in [
        -1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -8.0, -10.0, 1.0, 2.0, 4.0,
    ] {
        let theta0 = nodes.iter().map(|&s| c * s * s).collect();
        let Ok(first) = solver.solve_from_theta(n, &p, theta0) else {
            continue;
        };
        if !first.touching() {
            continue;
        }
        let sol = solver.settle(first);
        let d = sol.n_check.expect("compared with finer grids");
        if sol.resolved() {
            // an identity (`resolved` is this test of the change), kept as a guard
            assert!(
                d <= elastica::solver::CONTACT_N_TOL,
                "c = {c}: labelled resolved with change {d:.2e}"
            );
            continue;
        }
        unresolved += 1;
        assert!(d > 1e-2, "c = {c}: change {d:.2e}");
        // the state given back is the one the climb started from, so checking it again
        // (as the next point of a sweep would) does not move N up either
        assert!(sol.n <= 48, "c = {c}: climbed to N = {}", sol.n);
        let mut again = sol.clone();
        again.n_check = None;
        let again = solver.check_contact(again);
        assert_eq!(again.n, sol.n, "c = {c}: a second check moved N");
        assert!(!again.resolved());
    }
    assert!(
        unresolved >= 1,
        "no start landed on a state that differs on every grid"
    );
}

/// `solve --G 30 --A -4 --Ws 0.3` (contact on): the gain ramp ends at the sagging
/// branch's fold (A ≈ −3.89825) and lands beyond it on the coil resting on itself. Trial
/// steps past the fold that land in contact used to be compared with finer grids before
/// being rejected as far: two climbs to N = 1024 and 2048, 108 s for the solve. Now a
/// ramp step in contact stays on its grid and only the final state is judged. Checked
/// against the same state solved on a fixed N = 128 grid (a resolution check, to the
/// ladder's contact tolerance 1e-4) and against the coil as it was reached before.
#[test]
fn reaching_the_coil_past_the_fold_stays_on_small_grids_and_lands_on_a_rod() {
    let p = Params::kernel(30.0, -4.0, 0.3, 0.0);
    let mut solver = Solver::new(Resolution::Auto);
    let (sol, report) = solver.reach(&p).unwrap();
    let (name, at) = report
        .left_branch
        .expect("the ramp leaves the branch at the fold");
    assert_eq!(name, "A");
    assert!((at + 3.898_254_6).abs() < 1e-6, "left at {at}");
    assert!(
        sol.touching() && sol.resolved(),
        "n {} check {:?}",
        sol.n,
        sol.n_check
    );
    assert!(sol.crossing().is_none(), "the coil passes through itself");
    assert!(
        solver.largest_grid() <= 256,
        "Newton ran on N = {}",
        solver.largest_grid()
    );
    let mut fine = Solver::new(Resolution::Fixed(128));
    let check = fine.solve_on(128, &p, Some(&sol)).unwrap();
    assert!(check.touching());
    assert!(
        (check.kappa0 - sol.kappa0).abs() < 1e-4,
        "κ0 {} at N = {} against {} at N = 128",
        sol.kappa0,
        sol.n,
        check.kappa0
    );
    // the coil as `solve` printed it before this change (N = 64: κ0 −1.389203, tip at
    // (0.210543, −0.057154))
    assert!((sol.kappa0 + 1.3892).abs() < 1e-3, "κ0 {}", sol.kappa0);
    assert!((sol.tip_y + 0.0572).abs() < 1e-3 && (sol.tip_x - 0.2105).abs() < 1e-3);
}

#[test]
fn the_climb_starts_each_rung_at_the_stiffness_reached_and_lands_where_a_cold_solve_does() {
    // G = 30, W_s = 0.05: the sagging branch ends at A ≈ −1.3597 and the rod snaps into a
    // tight coil (κ0 ≈ −27) pressing on itself so hard that the penalty must be raised
    // from k̂ = 10⁶ to 3.2·10⁷ (at 10⁸ Newton fails) and the state still penetrates
    // 4 % of h. Its check up the ladder (N = 48 to 1024) starts each rung at the
    // stiffness the rung below reached and does not retry a raise that failed; a cold
    // solve on the judged grid from the state's own shape, started ten times softer and
    // raising as every solve does (no ceiling), must find the same stiffness and the same
    // state. (From the user's 10⁶ Newton fails on this shape: the softer penalty lets
    // the coil sink far into itself.)
    let base = Params::kernel(30.0, -1.3, 0.05, 0.0);
    let mut solver = Solver::new(Resolution::Auto);
    let opts = SweepOptions {
        keep_solutions: true,
        stability: false,
        ..SweepOptions::default()
    };
    let b = natural(
        &mut solver,
        &base,
        SweepParam::A,
        &[-1.3, -1.4],
        None,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let sol = b.solutions[1].clone().expect("a state at A = -1.4");
    let c = sol.contact.as_ref().expect("the coil touches");
    assert!(sol.kappa0 < -20.0, "the coil, κ0 = {}", sol.kappa0);
    assert!(c.penetrating(), "penetration {:.2e}", c.penetration);
    let change = sol.n_check.expect("compared with finer grids");
    assert!(sol.resolved() && change <= elastica::solver::CONTACT_N_TOL);
    // the raises happened: the judged state is stiffer than the user's 10⁶
    assert!(sol.params.stiffness > 10.0 * base.stiffness);
    // The climb itself, on a fresh solver from the judged state: the top rung (N = 1024,
    // where the newton counts are kept) runs Newton once, at the stiffness the rung below
    // reached; it used to run at the given state's stiffness, then fail at 10⁸ (two runs),
    // and without the ceiling it would still try 10⁸ (two)
    let mut fresh = Solver::new(Resolution::Auto);
    let mut again = sol.clone();
    again.n_check = None;
    let judged = fresh.check_contact(again);
    assert_eq!(fresh.largest_grid(), 1024);
    assert_eq!(
        fresh.newton_counts().runs,
        1,
        "Newton runs on the top rung: {:?}",
        fresh.newton_counts()
    );
    assert!(
        judged.n == sol.n && (judged.kappa0 - sol.kappa0).abs() < 1e-8,
        "judged again: N = {}, κ0 = {}",
        judged.n,
        judged.kappa0
    );
    let p = Params {
        a: -1.4,
        stiffness: sol.params.stiffness / 10.0,
        ..base
    };
    let cold = solver
        .solve_from_theta(sol.n, &p, sol.theta.clone())
        .expect("Newton from the state itself");
    let rel = (cold.params.stiffness / sol.params.stiffness - 1.0).abs();
    assert!(
        rel < 1e-9,
        "N = {}: stiffness {:e} from the climb, {:e} cold",
        sol.n,
        sol.params.stiffness,
        cold.params.stiffness
    );
    assert!(
        (cold.kappa0 - sol.kappa0).abs() < 1e-8 && (cold.tip_y - sol.tip_y).abs() < 1e-8,
        "κ0 {} vs {}, tip {} vs {}",
        sol.kappa0,
        cold.kappa0,
        sol.tip_y,
        cold.tip_y
    );
}

#[test]
fn a_direct_landing_that_went_through_contact_is_not_taken_either() {
    // G = 30, A = −2, W_s = 0.3: two stable states, the sagging one (κ0 = −7.1695, the
    // gain's continuation from A = 0) and a curled one (κ0 = 3.2389). At N = 64 Newton
    // from the rod at rest passed through contact and landed, every iteration lowering
    // the residual, on the curled state, free of contact: `reach` took it as the answer,
    // while at automatic N it gave the sagging one. Both are listed by `equilibria`.
    let p = Params::kernel(30.0, -2.0, 0.3, 0.0);
    let mut solver = Solver::new(Resolution::Fixed(64));
    let direct = solver.solve(&p, None).expect("Newton from rest converges");
    assert!(
        (direct.kappa0 - 3.2389).abs() < 1e-3 && !direct.touching(),
        "Newton from rest: κ0 = {}",
        direct.kappa0
    );
    assert!(
        direct.touched_on_the_way,
        "the penalty acted on the way there"
    );
    // the independent number: the sagging branch continued in A from the rod at rest
    let values: Vec<f64> = (0..=20).map(|i| -0.1 * i as f64).collect();
    let sweep = a_sweep(
        &mut Solver::new(Resolution::Fixed(64)),
        &values,
        None,
        false,
    );
    let sagging = sweep.solutions.last().unwrap().clone().unwrap();
    assert!((sagging.kappa0 + 7.1695).abs() < 1e-3, "{}", sagging.kappa0);
    for resolution in [Resolution::Fixed(64), Resolution::Auto] {
        let (reached, report) = Solver::new(resolution).reach(&p).unwrap();
        assert!(!report.direct, "{resolution:?}: {report:?}");
        assert!(
            (reached.kappa0 - sagging.kappa0).abs() < 1e-8,
            "{resolution:?}: reached κ0 = {} against the continued {}",
            reached.kappa0,
            sagging.kappa0
        );
    }
}

#[test]
fn a_tight_coil_is_followed_at_one_stiffness_and_each_point_gets_the_least_that_holds_it() {
    // G = 30, W_s = 0.05: past the sagging fold (A ≈ −1.3597) the rod snaps into a coil
    // pressing on itself (κ0 ≈ −27 at A = −1.4) that tightens as the gain grows. Each
    // trial step used to raise the penalty from the user's k̂ = 10⁶ again; from a stiff
    // coil's shape Newton at 10⁶ fails or lets the coil sink through itself, and the
    // raises stopped at 10⁶ to 10⁹ from one step to the next, so neighbouring states
    // differed by more than the step and the branch "ended" at every step (a
    // 50-point sweep to A = −5 ran past 25 minutes). Steps now run at the stiffness of
    // the state they start from, and each point is then moved to the least stiffness of
    // the ladder k̂·√10^j that holds it within 1 % of h.
    let base = Params::kernel(30.0, -1.3, 0.05, 0.0);
    let sweep = |solver: &mut Solver, values: &[f64], start: Option<Solution>| {
        a_sweep_of(solver, &base, values, start, false)
    };
    let mut solver = Solver::new(Resolution::Fixed(256));
    let snap = sweep(&mut solver, &[-1.3, -1.4], None);
    let coil = snap.solutions[1].clone().expect("the coil at A = -1.4");
    assert!(
        coil.touching() && coil.kappa0 < -20.0,
        "κ0 = {}",
        coil.kappa0
    );
    let down = [-1.4, -1.425, -1.45, -1.475, -1.5];
    let b = sweep(&mut solver, &down, Some(coil));
    assert_eq!(b.events_of(EventKind::Jump).count(), 0, "{:?}", b.events);
    let states: Vec<Solution> = b.solutions.iter().map(|s| s.clone().unwrap()).collect();
    for w in states.windows(2) {
        // the coil tightens steadily (old code: a jump to κ0 = −34.7 at A = −1.5)
        let step = w[1].kappa0 - w[0].kappa0;
        assert!(
            (-2.0..-0.5).contains(&step),
            "κ0 {} → {}",
            w[0].kappa0,
            w[1].kappa0
        );
    }
    let root10 = 10f64.sqrt();
    let (mut held, mut softer_checked) = (0, 0);
    for (pt, sol) in b.points.iter().zip(&states) {
        assert!(pt.converged && sol.touching(), "A = {}", pt.value);
        let c = sol.contact.as_ref().unwrap();
        let k = sol.params.stiffness;
        if c.penetrating() {
            continue;
        }
        // the least that holds it: √10 softer it penetrates beyond 1 % of h
        assert!(k > base.stiffness * 1.5, "A = {}: k̂ = {k:e}", pt.value);
        let softer = Params {
            stiffness: k / root10,
            ..sol.params
        };
        // (where Newton fails there, the lowering stopped for that reason)
        if let Ok(s) = solver.solve_at_stiffness(sol.n, &softer, sol.theta.clone()) {
            let d = s.contact.as_ref().map_or(0.0, |c| c.penetration);
            assert!(
                d > PENETRATION_TOL * c.h,
                "A = {}: at k̂ = {:e} the penetration {d:e} is within 1 % of h",
                pt.value,
                softer.stiffness
            );
            softer_checked += 1;
        }
        held += 1;
    }
    assert!(held >= 3, "{held} states held within 1 % of h");
    assert!(
        softer_checked >= 2,
        "{softer_checked} states solved √10 softer"
    );
    // and the way back reaches the same states: the stiffness is not carried along the path
    let up: Vec<f64> = down.iter().rev().copied().collect();
    let back = sweep(&mut solver, &up, states.last().cloned());
    assert_eq!(
        back.events_of(EventKind::Jump).count(),
        0,
        "{:?}",
        back.events
    );
    let mut compared = 0;
    for (i, s) in back.solutions.iter().enumerate() {
        let s = s.as_ref().unwrap();
        let there = &states[states.len() - 1 - i];
        if s.contact.as_ref().unwrap().penetrating()
            || there.contact.as_ref().unwrap().penetrating()
        {
            // a state no stiffness holds keeps what the raises from its own start reach
            continue;
        }
        compared += 1;
        let rel = (s.params.stiffness / there.params.stiffness - 1.0).abs();
        assert!(
            rel < 1e-9,
            "A = {}: k̂ {:e} back, {:e} down",
            up[i],
            s.params.stiffness,
            there.params.stiffness
        );
        // on the grid the sweep down used, from the state of the way back
        let theta: Vec<f64> = there
            .s()
            .iter()
            .map(|&t| elastica::spectral::lobatto_interpolate(s.s(), &s.theta, t))
            .collect();
        let again = solver
            .solve_at_stiffness(there.n, &s.params, theta)
            .expect("Newton from the state of the way back");
        assert!(
            (again.kappa0 - there.kappa0).abs() < 1e-8,
            "A = {}: κ0 {} back, {} down",
            up[i],
            again.kappa0,
            there.kappa0
        );
    }
    assert!(compared >= 3, "{compared} states compared");
}

/// The lowering half of `Solver::settle_stiffness`, which the sweeps above never need
/// (their points are only ever raised): the coil at rest (G = 20, A = −3.6, W_s = 0.3,
/// N = 64, found at the user's k̂ = 10⁶, 0.55 % of h deep) is solved 100 times stiffer,
/// and settling must bring it back down the ladder to the least stiffness at which it
/// still penetrates less than 1 % of h, and to the state there. The reference is walked
/// here by plain Newton solves from the coil's shape, one per stiffness, with none of
/// the settle logic: √10 softer than k̂ the coil sinks to 1.16 % of h.
#[test]
fn settling_a_stiffened_state_lowers_it_to_the_least_stiffness_that_holds_it() {
    let n = 64;
    let coil = resting_coil_on(n);
    let k0 = coil.params.stiffness;
    let depth = |s: &Solution| s.contact.as_ref().expect("touching").penetration;
    let h = coil.params.h;
    assert!((k0 / 1e6 - 1.0).abs() < 1e-12, "found at k̂ = {k0:e}");
    assert!((0.004..0.007).contains(&(depth(&coil) / h)));
    let mut solver = Solver::new(Resolution::Fixed(n));
    let at = |solver: &mut Solver, k: f64| {
        let p = Params {
            stiffness: k,
            ..coil.params
        };
        solver
            .solve_at_stiffness(n, &p, coil.theta.clone())
            .expect("Newton from the coil's shape")
    };
    // the reference ladder: √10 softer the coil is no longer held
    let soft = at(&mut solver, k0 / 10f64.sqrt());
    assert!(
        (0.011..0.013).contains(&(depth(&soft) / h)),
        "√10 softer: {:.3e} of h",
        depth(&soft) / h
    );
    let stiff = at(&mut solver, k0 * 100.0);
    assert!(depth(&stiff) < 0.5 * depth(&coil));
    assert!(
        (stiff.kappa0 - coil.kappa0).abs() > 1e-4,
        "the stiffness matters"
    );
    // far below k0: four rungs down, and not a fifth
    let back = solver.settle_stiffness(stiff.clone(), 100.0);
    let rel = back.params.stiffness / k0 - 1.0;
    assert!(rel.abs() < 1e-9, "settled at {:e}", back.params.stiffness);
    assert!(
        (back.kappa0 - coil.kappa0).abs() < 1e-10 && (back.tip_y - coil.tip_y).abs() < 1e-10,
        "κ0 {} against {}",
        back.kappa0,
        coil.kappa0
    );
    // a floor above k0 and off the ladder (2·10⁶): clamped to it, the state there
    let floor = 2e6;
    let clamped = solver.settle_stiffness(stiff, floor);
    assert_eq!(clamped.params.stiffness, floor);
    let reference = at(&mut solver, floor);
    assert!(
        (clamped.kappa0 - reference.kappa0).abs() < 1e-10,
        "κ0 {} against {}",
        clamped.kappa0,
        reference.kappa0
    );
    assert!((reference.kappa0 - coil.kappa0).abs() > 1e-6);
}

/// The snap at G = 30, W_s = 0.05 (the sagging branch ends at A ≈ −1.3597) lands on a
/// tight coil at A = −1.4286 (−5·14/49, a point of `sweep --from 0 --to -5 --steps 50`).
/// Found at N = 64 it is held by no stiffness (4.6 % of h deep at 3.2·10⁷, κ0 −28.740);
/// finer grids hold it at 10⁹ and converge to about 5e-4 in κ0 before the change stops
/// shrinking. The climb used to hand back the N = 64 state, 0.33 off, labelled with that
/// change; it now hands back its best-resolved held rung, labelled with its own change.
/// Checked against the same state solved here on three fixed finer grids.
#[test]
fn a_stalled_climb_hands_back_its_best_resolved_rung_that_is_held() {
    let (from, to) = (-5.0 * 13.0 / 49.0, -5.0 * 14.0 / 49.0);
    let base = Params::kernel(30.0, from, 0.05, 0.0);
    let mut solver = Solver::new(Resolution::Auto);
    let b = a_sweep_of(&mut solver, &base, &[from, to], None, false);
    let sol = b.solutions[1].clone().expect("a state at the second point");
    assert!(b.points[1].jump, "the snap is reported as a jump");
    let h = sol.params.h;
    let depth = |s: &Solution| s.contact.as_ref().expect("touching").penetration / h;
    assert!(sol.kappa0 < -25.0, "the coil, κ0 = {}", sol.kappa0);
    assert!(
        depth(&sol) < PENETRATION_TOL,
        "{:.2e} of h deep",
        depth(&sol)
    );
    assert!(sol.params.stiffness > 100.0 * base.stiffness);
    let d = sol.n_check.expect("compared with finer grids");
    assert!(
        sol.n == 320 && !sol.resolved() && (elastica::solver::CONTACT_N_TOL..1e-3).contains(&d),
        "N = {}, change {d:.2e}, resolved {}",
        sol.n,
        sol.resolved()
    );
    // the label is that rung's own change: against the next two rungs (N = 384, 448),
    // solved here from it
    let change_to = |m: usize| {
        let mut fine = Solver::new(Resolution::Fixed(m));
        let s = fine.solve_on(m, &sol.params, Some(&sol)).unwrap();
        (s.kappa0 - sol.kappa0)
            .abs()
            .max((s.tip_y - sol.tip_y).abs())
            .max((s.tip_x - sol.tip_x).abs())
    };
    let own = change_to(384).max(change_to(448));
    assert!(
        (own - d).abs() < 1e-6,
        "label {d:.3e}, own change {own:.3e}"
    );
    // the climb stopped where the change stopped shrinking, not at the ladder's top
    assert!(
        solver.largest_grid() <= 768,
        "N = {}",
        solver.largest_grid()
    );
    // independent: the state on three finer grids, each solved on its own, is within
    // twice the label of the state handed back (the label is a change between grids,
    // not an error bound: N = 640 is 5.3e-4 off against a label of 4.6e-4; the state
    // the climb used to hand back was 0.33 off)
    for m in [512, 640, 768] {
        let mut fine = Solver::new(Resolution::Fixed(m));
        let s = fine.solve_on(m, &sol.params, Some(&sol)).unwrap();
        assert!(depth(&s) < PENETRATION_TOL);
        assert!(
            (s.kappa0 - sol.kappa0).abs() <= 2.0 * d,
            "N = {m}: κ0 {} against {} (change {d:.2e})",
            s.kappa0,
            sol.kappa0
        );
    }
    // checked again (as the next point of a sweep would check its state), it stays, with
    // the same label (a guard on what the sweep does next, not a test of the rule: there
    // the best rung is the given one)
    let mut again = sol.clone();
    again.n_check = None;
    let mut fresh = Solver::new(Resolution::Auto);
    let again = fresh.check_contact(again);
    assert!(
        again.n == sol.n
            && (again.kappa0 - sol.kappa0).abs() < 1e-8
            && !again.resolved()
            && again.n_check.is_some_and(|c| (c - d).abs() < 0.1 * d),
        "checked again: N = {}, κ0 {}, change {:?}",
        again.n,
        again.kappa0,
        again.n_check
    );
    assert!(fresh.largest_grid() <= 768, "N = {}", fresh.largest_grid());
}

/// Automatic resolution along a pseudo-arclength sweep of the resting coil (G = 30,
/// W_s = 0.3, A from −3.95 to −4.3): every touching point is judged against finer grids,
/// also where N stays. The judged state used to be dropped when N did not move, so those
/// points (three of the ten) were labelled under-resolved with no change recorded.
/// Checked against the same states solved here on the next two rungs of the ladder.
#[test]
fn an_arclength_sweep_judges_every_touching_point_also_where_n_stays() {
    let start = coil_at(-3.95, 64);
    let bounds = ArclengthBounds {
        from: -3.95,
        to: -4.3,
        steps: 8,
        max_points: 100,
    };
    let opts = SweepOptions {
        keep_solutions: true,
        stability: false,
        ..SweepOptions::default()
    };
    let mut solver = Solver::new(Resolution::Auto);
    let arc = arclength(
        &mut solver,
        &start.params.clone(),
        SweepParam::A,
        bounds,
        Some(start),
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let ladder = elastica::solver::AUTO_LADDER;
    let mut kept = 0;
    let mut last_n = 0;
    for (pt, sol) in arc.points.iter().zip(&arc.solutions) {
        let sol = sol.as_ref().expect("every point kept");
        assert!(pt.touching, "A = {}: the coil rests on itself", pt.value);
        let d = sol.n_check.expect("judged against finer grids");
        assert!(
            pt.resolved && d <= elastica::solver::CONTACT_N_TOL,
            "A = {}: N = {}, change {d:.2e}",
            pt.value,
            pt.n
        );
        kept += usize::from(sol.n == last_n);
        last_n = sol.n;
        // independent: the next two rungs, solved here from the state
        let i = ladder.iter().position(|&m| m == sol.n).unwrap();
        for &m in &ladder[i + 1..i + 3] {
            let mut fine = Solver::new(Resolution::Fixed(m));
            let s = fine.solve_on(m, &sol.params, Some(sol)).unwrap();
            let change = (s.kappa0 - sol.kappa0)
                .abs()
                .max((s.tip_y - sol.tip_y).abs())
                .max((s.tip_x - sol.tip_x).abs());
            assert!(
                change <= elastica::solver::CONTACT_N_TOL,
                "A = {}: N = {} against {m}: {change:.2e}",
                pt.value,
                sol.n
            );
        }
    }
    assert!(arc.points.len() >= 8);
    assert!(kept >= 3, "points that kept the N before them: {kept}");
}
