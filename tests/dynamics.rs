//! The overdamped dynamics against independent numbers: decay rates and periods from the
//! spectrum of the linearisation, the energy of the gradient case, convergence in the
//! step tolerance, and self-contact against a polyline-crossing check written here.

use elastica::continuation::stability_at;
use elastica::dynamics::{DynamicsOptions, End, Sample, has_energy, integrate};
use elastica::model::TipBc;
use elastica::solver::{System, spectrum_of};
use elastica::{Params, Resolution, Solver};

fn run(
    p: &Params,
    theta0: Vec<f64>,
    opts: &DynamicsOptions,
) -> (elastica::dynamics::Trajectory, Vec<Vec<f64>>) {
    let mut solver = Solver::new(Resolution::Fixed(theta0.len() - 1));
    let mut shapes = Vec::new();
    let tr = integrate(&mut solver, p, theta0, opts, None, &mut |_, th| {
        shapes.push(th.to_vec())
    });
    (tr, shapes)
}

fn equilibrium(p: &Params, n: usize) -> elastica::Solution {
    Solver::new(Resolution::Fixed(n)).reach(p).unwrap().0
}

/// θ* + ε s² (a smooth kick that keeps the clamp).
fn kicked(eq: &elastica::Solution, eps: f64) -> Vec<f64> {
    eq.theta
        .iter()
        .zip(eq.s())
        .map(|(t, s)| t + eps * s * s)
        .collect()
}

#[test]
fn a_small_perturbation_decays_at_the_leading_eigenvalue() {
    // the gradient case (moment-free tip, one kernel): a real spectrum
    let mut p = Params::kernel(4.0, 1.0, 0.2, 0.0);
    p.bc = TipBc::Moment;
    let eq = equilibrium(&p, 48);
    let mut solver = Solver::new(Resolution::Fixed(48));
    let st = stability_at(&mut solver, &eq).unwrap();
    assert_eq!(st.unstable, 0);
    let lambda = st.leading;
    assert!(lambda < -0.5, "{lambda}");
    let opts = DynamicsOptions {
        t_end: 4.0,
        samples: 81,
        tol: 1e-12,
        stop_when_settled: false,
        ..DynamicsOptions::default()
    };
    let (tr, _) = run(&p, kicked(&eq, 1e-3), &opts);
    // the distance in κ0 decays as e^{λt} once the faster modes are gone (by t = 1 they
    // are down by e^{−20}), while it is still far above the integration error
    let d = |s: &Sample| (s.kappa0 - eq.kappa0).abs();
    let at = |t: f64| tr.samples.iter().find(|s| (s.t - t).abs() < 1e-9).unwrap();
    let observed = (d(at(1.5)) / d(at(1.0))).ln() / 0.5;
    eprintln!("decay rate {observed} against λ = {lambda}");
    assert!(
        (observed - lambda).abs() < 1e-4 * lambda.abs(),
        "rate {observed} against λ = {lambda}"
    );
}

#[test]
fn the_unstable_focus_spirals_out_with_the_period_of_its_complex_pair() {
    // W = 0.2, A = −2.6, paper tip, G = 25: an unstable focus
    let p = Params::kernel(25.0, -2.6, 0.2, 0.0).without_contact();
    let eq = equilibrium(&p, 64);
    let mut solver = Solver::new(Resolution::Fixed(64));
    let op = solver.operator(64, &p);
    let spec = spectrum_of(&System::new(&op, &p).jacobian(&eq.theta)).unwrap();
    let (re, im) = spec[0];
    assert!(re > 0.0 && im.abs() > 0.5, "leading pair {re} ± {im}i");
    let period = 2.0 * std::f64::consts::PI / im.abs();
    let opts = DynamicsOptions {
        t_end: 10.0,
        samples: 2001,
        tol: 1e-11,
        stop_at_contact: false,
        settle_residual: 0.0,
        ..DynamicsOptions::default()
    };
    let (tr, _) = run(&p, kicked(&eq, 1e-9), &opts);
    // zero crossings of κ0 − κ0* (linearly interpolated): spaced by half the period
    let v: Vec<(f64, f64)> = tr
        .samples
        .iter()
        .map(|s| (s.t, s.kappa0 - eq.kappa0))
        .collect();
    let crossings: Vec<f64> = v
        .windows(2)
        .filter(|w| w[0].1.signum() != w[1].1.signum() && w[0].1 != 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .filter(|&t| t > 1.0)
        .collect();
    assert!(crossings.len() >= 4, "{crossings:?}");
    let observed =
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    eprintln!("leading pair {re} ± {im}i: period {observed} against 2π/Im λ = {period}");
    assert!(
        (observed - period).abs() < 1e-3 * period,
        "period {observed} against 2π/Im λ = {period}"
    );
    // and it grows at Re λ
    let amp = |t0: f64| {
        v.iter()
            .filter(|(t, _)| (t - t0).abs() <= 0.5 * period)
            .fold(0.0f64, |m, (_, x)| m.max(x.abs()))
    };
    let growth = (amp(7.0) / amp(7.0 - 2.0 * period)).ln() / (2.0 * period);
    assert!(
        (growth - re).abs() < 0.02 * re,
        "growth {growth} against Re λ = {re}"
    );
}

#[test]
fn the_gradient_flow_loses_energy_and_settles_where_newton_does() {
    let mut p = Params::kernel(10.0, 1.0, 0.2, 0.0);
    p.bc = TipBc::Moment;
    assert!(has_energy(&p));
    let opts = DynamicsOptions {
        t_end: 10.0,
        samples: 2001,
        tol: 1e-11,
        ..DynamicsOptions::default()
    };
    let (tr, _) = run(&p, vec![0.0; 65], &opts);
    let e: Vec<f64> = tr.samples.iter().map(|s| s.energy.unwrap()).collect();
    for w in e.windows(2) {
        assert!(
            w[1] <= w[0] + 1e-12 * (1.0 + w[0].abs()),
            "E rose: {} → {}",
            w[0],
            w[1]
        );
    }
    assert!(e[0] - e[e.len() - 1] > 1.0, "{e:?}");
    assert!(matches!(tr.end, End::Settled { .. }), "{:?}", tr.end);
    // resolved at N = 64; the same motion on a 12-point grid is labelled under-resolved
    assert!(tr.samples.iter().all(|s| s.resolved()));
    let coarse = run(&p, vec![0.0; 13], &DynamicsOptions { samples: 3, ..opts }).0;
    assert!(
        !coarse.samples.last().unwrap().resolved(),
        "tail {}",
        coarse.samples.last().unwrap().tail
    );
    let mut solver = Solver::new(Resolution::Fixed(64));
    let newton = solver.solve_from_theta(64, &p, tr.theta.clone()).unwrap();
    let far = newton
        .theta
        .iter()
        .zip(&tr.theta)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(far < 1e-9, "settled {far:e} from Newton's equilibrium");
    // dE/dt = −∫R²: the energy drop over a stretch equals the integral of ‖R‖²
    let (a, b) = (&tr.samples[100], &tr.samples[300]);
    let integral: f64 = tr.samples[100..=300]
        .windows(2)
        .map(|w| 0.5 * (w[0].residual.powi(2) + w[1].residual.powi(2)) * (w[1].t - w[0].t))
        .sum();
    let drop = a.energy.unwrap() - b.energy.unwrap();
    eprintln!("settled {far:e} from Newton; E drop {drop} against ∫‖R‖² {integral}");
    assert!(
        (drop - integral).abs() < 1e-3 * drop,
        "drop {drop} against ∫‖R‖² {integral}"
    );
    // without a gradient structure no energy is reported
    let paper = Params::kernel(10.0, 1.0, 0.2, 0.0);
    assert!(!has_energy(&paper));
    assert!(!has_energy(&Params::kernel(10.0, 1.0, 0.1, 0.3)));
}

#[test]
fn halving_the_tolerance_moves_the_answer_by_the_tolerances_order() {
    let p = Params::kernel(8.0, 1.5, 0.22, 0.0);
    let at5 = |tol: f64| {
        let opts = DynamicsOptions {
            t_end: 5.0,
            samples: 2,
            tol,
            stop_when_settled: false,
            ..DynamicsOptions::default()
        };
        run(&p, vec![0.0; 49], &opts)
            .0
            .samples
            .last()
            .unwrap()
            .kappa0
    };
    let (k6, k8, k10) = (at5(1e-6), at5(1e-8), at5(1e-10));
    assert!((k6 - k10).abs() < 1e-4, "{k6} vs {k10}");
    eprintln!("κ0(5) at tol 1e-6, 1e-8, 1e-10: {k6} {k8} {k10}");
    assert!((k8 - k10).abs() < 1e-6, "{k8} vs {k10}");
    // the tolerance matters (a run that ignored it would give three equal numbers)
    assert!((k6 - k10).abs() > 1e-9, "{k6} {k8} {k10}");
    assert!(
        (k8 - k10).abs() < 0.1 * (k6 - k10).abs(),
        "no convergence: {k6} {k8} {k10}"
    );
}

/// Segments (a, b) and (c, d) cross (proper intersection).
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let o = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    o(a, b, c) * o(a, b, d) < 0.0 && o(c, d, a) * o(c, d, b) < 0.0
}

/// The centreline of nodal θ integrated independently (trapezoid on 4000 points of the
/// Chebyshev interpolant) and checked segment against segment.
fn polyline_crosses(theta: &[f64]) -> bool {
    let n = theta.len() - 1;
    let nodes: Vec<f64> = (0..=n)
        .map(|j| {
            (std::f64::consts::PI * j as f64 / (2.0 * n as f64))
                .sin()
                .powi(2)
        })
        .collect();
    let m = 4000;
    let th: Vec<f64> = (0..=m)
        .map(|i| elastica::spectral::lobatto_interpolate(&nodes, theta, i as f64 / m as f64))
        .collect();
    let mut pts = vec![[0.0, 0.0]];
    for i in 0..m {
        let h = 1.0 / m as f64;
        let [x, y] = pts[i];
        pts.push([
            x + 0.5 * h * (th[i].cos() + th[i + 1].cos()),
            y + 0.5 * h * (th[i].sin() + th[i + 1].sin()),
        ]);
    }
    let step = 8;
    let coarse: Vec<[f64; 2]> = pts.iter().step_by(step).copied().collect();
    for i in 0..coarse.len() - 1 {
        for j in i + 2..coarse.len() - 1 {
            if cross(coarse[i], coarse[i + 1], coarse[j], coarse[j + 1]) {
                return true;
            }
        }
    }
    false
}

#[test]
fn the_run_stops_where_the_centreline_first_touches_itself() {
    // from the unstable focus the rod spirals out and curls until it passes through itself
    let p = Params::kernel(25.0, -2.6, 0.2, 0.0).without_contact();
    let eq = equilibrium(&p, 64);
    let opts = DynamicsOptions {
        t_end: 30.0,
        samples: 3001,
        settle_residual: 0.0,
        ..DynamicsOptions::default()
    };
    let (tr, shapes) = run(&p, kicked(&eq, 1e-4), &opts);
    let End::SelfContact { time } = tr.end else {
        panic!("expected self-contact, got {:?}", tr.end);
    };
    assert!(time > 0.0 && time < 30.0);
    eprintln!("self-contact at t = {time}");
    assert!(
        polyline_crosses(&tr.theta),
        "the independent check sees no crossing at t = {time}"
    );
    // one output before the stop, it did not yet cross
    let before = &shapes[shapes.len() - 2];
    assert!(
        !polyline_crosses(before),
        "it already crossed before t = {time}"
    );
    // the words name why a centreline can cross: contact off here; with a thickness the
    // penalty must have given way (they used to say the model has no contact either way)
    #[cfg(feature = "render")]
    {
        let said = elastica::render::describe_end(&tr.end, &p);
        assert!(said.contains("contact is off: h = 0"), "{said}");
        let thick = Params { h: 0.02, ..p };
        let said = elastica::render::describe_end(&tr.end, &thick);
        assert!(said.contains("the contact penalty gave way"), "{said}");
    }
}

#[test]
fn a_slow_ramp_through_the_fold_jumps_late_by_eps_to_the_two_thirds() {
    use elastica::continuation::{ArclengthBounds, EventKind, SweepOptions, SweepParam, arclength};
    // the sagging branch of the hysteresis loop (G = 30, W_s = 0.3, paper tip) folds;
    // where, at this N, from arclength continuation
    let base = Params::kernel(30.0, -3.85, 0.3, 0.0).without_contact();
    let mut solver = Solver::new(Resolution::Fixed(64));
    let bounds = ArclengthBounds {
        from: -3.85,
        to: -4.0,
        steps: 30,
        max_points: 600,
    };
    let opts = SweepOptions {
        stability: false,
        ..SweepOptions::default()
    };
    let b = arclength(
        &mut solver,
        &base,
        SweepParam::A,
        bounds,
        None,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let fold = b
        .events
        .iter()
        .find(|e| e.kind == EventKind::Fold)
        .expect("the fold")
        .value;
    assert!((fold + 3.898).abs() < 2e-3, "{fold}");
    let eq = equilibrium(&base, 64);
    let mut delays = Vec::new();
    for eps in [1e-4, 3e-4, 1e-3, 3e-3, 1e-2] {
        let t_end = 0.06 / eps + 20.0;
        let opts = DynamicsOptions {
            t_end,
            samples: 8001,
            ramp: Some((SweepParam::A, -eps)),
            stop_at_contact: false,
            ..DynamicsOptions::default()
        };
        let (tr, _) = run(&base, eq.theta.clone(), &opts);
        // the jump: κ0 crosses 0 on its way from the sagging branch (κ0 ≈ −2.7 at the
        // fold) to the coil (κ0 ≈ +2); A at the crossing, interpolated
        let w = tr
            .samples
            .windows(2)
            .find(|w| w[0].kappa0 < 0.0 && w[1].kappa0 >= 0.0)
            .unwrap_or_else(|| panic!("no jump at ε = {eps}: ended {:?}", tr.end));
        let f = w[0].kappa0 / (w[0].kappa0 - w[1].kappa0);
        let a_jump = w[0].value + f * (w[1].value - w[0].value);
        assert!(
            a_jump < fold,
            "jumped before the fold at ε = {eps}: {a_jump}"
        );
        delays.push((eps, fold - a_jump));
    }
    // least squares of ln(delay) against ln(ε)
    let pts: Vec<(f64, f64)> = delays.iter().map(|(e, d)| (e.ln(), d.ln())).collect();
    let k = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / k,
        pts.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    eprintln!("fold at A = {fold}; delays {delays:?}; exponent {slope}");
    assert!(
        (slope - 2.0 / 3.0).abs() < 0.05,
        "delay ∝ ε^{slope}, expected 2/3: {delays:?}"
    );
}
