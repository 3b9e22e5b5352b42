//! Self-contact (rod thickness h): the penalty against independent numbers — the stated
//! model where nothing touches, finite differences of the residual, the stiffness
//! sequence, the hysteresis loop of a rod resting on itself, and the snap in time.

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

/// The touching state at A on the coil: the snap from the sagging fold, then continued.
fn coil_at(a: f64, n: usize) -> Solution {
    let mut solver = Solver::new(Resolution::Fixed(n));
    let values: Vec<f64> = (0..=40)
        .map(|i| -3.8 - (a.abs() - 3.8) * i as f64 / 40.0)
        .collect();
    let opts = SweepOptions {
        keep_solutions: true,
        stability: false,
        ..SweepOptions::default()
    };
    let base = Params {
        a: -3.8,
        ..loop_params()
    };
    let start = solver.reach(&base).unwrap().0;
    let b = natural(
        &mut solver,
        &loop_params(),
        SweepParam::A,
        &values,
        Some(start),
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    let sol = b.solutions.last().unwrap().clone().unwrap();
    assert!(sol.touching(), "the coil at A = {a} touches");
    sol
}

#[test]
fn where_nothing_touches_the_stated_model_is_unchanged() {
    // sagging states (θ spans less than the contact bound): bit for bit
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
        assert!(d <= 1e-12, "{p:?}: θ differs by {d}");
    }
    // a curled state that the cheap bound cannot rule out, but far from touching: the
    // over-the-top state of the moment tip (θ spans more than 2.5) has no penetrating pair
    let p = Params::kernel(30.0, -0.8, 0.3, 0.0)
        .with_bc(elastica::TipBc::Moment)
        .with_thickness(0.11);
    let with = Solver::new(Resolution::Fixed(64)).reach(&p).unwrap().0;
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
    // independent: central differences of R, at a touching state and off it
    let sol = coil_at(-4.0, 48);
    let mut solver = Solver::new(Resolution::Fixed(48));
    let op = solver.operator(48, &sol.params);
    let system = System::new(&op, &sol.params);
    // a nearby shape that penetrates more (so the pairs are well inside the penalty)
    let theta: Vec<f64> = sol
        .theta
        .iter()
        .zip(&sol.s)
        .map(|(t, s)| t - 0.002 * s * s)
        .collect();
    assert!(system.touch(&theta).is_some_and(|t| t.active()));
    let j = system.jacobian(&theta);
    let n = theta.len();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    let h = 1e-6;
    for c in 0..n {
        let mut up = theta.clone();
        let mut down = theta.clone();
        up[c] += h;
        down[c] -= h;
        let (ru, rd) = (system.residual(&up), system.residual(&down));
        for r in 0..n {
            let fd = (ru[r] - rd[r]) / (2.0 * h);
            worst = worst.max((fd - j[(r, c)]).abs());
            scale = scale.max(j[(r, c)].abs());
        }
    }
    eprintln!("‖J − FD‖max = {worst:.3e}, ‖J‖max = {scale:.3e}");
    assert!(worst < 1e-6 * scale, "{worst} against {scale}");
    // and without the contact part the two differ: the contact part is there
    let free = System::new(&op, &sol.params.without_contact()).jacobian(&theta);
    let diff = (0..n)
        .flat_map(|r| (0..n).map(move |c| (r, c)))
        .map(|(r, c)| (free[(r, c)] - j[(r, c)]).abs())
        .fold(0.0, f64::max);
    assert!(diff > 1e3 * worst, "contact Jacobian {diff}");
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
        // penetration ∝ k^(−1/2) for a quadratic penalty between curved surfaces: a
        // factor 10^(1/4) = 1.78 per step
        let ratio = w[0].0 / w[1].0;
        assert!((1.6..2.1).contains(&ratio), "penetration ratio {ratio}");
    }
    let df: Vec<f64> = rows.windows(2).map(|w| (w[1].1 - w[0].1).abs()).collect();
    assert!(df[3] < df[0], "force changes {df:?}");
    assert!(df[3] < 0.02 * rows[4].1, "force converges: {df:?}");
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
    let opts = SweepOptions {
        keep_solutions: true,
        ..SweepOptions::default()
    };
    let b = natural(
        &mut solver,
        &loop_params(),
        SweepParam::A,
        &values,
        None,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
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
