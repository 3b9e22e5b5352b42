//! Random finite parameters in wide ranges: the solver returns Ok or a typed error,
//! never panics, never hangs; every Ok is a genuine equilibrium; and most points do
//! reach an equilibrium (a solver that always gave up would otherwise pass).

use elastica::{Params, Resolution, Solver, TipBc};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRng, TestRunner};
use std::cell::Cell;

fn width() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.02f64..=1.0]
}

const CASES: u32 = 256;

#[test]
fn solver_never_panics_and_mostly_succeeds() {
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    };
    // a fixed seed, so that the success count below is a measured number, not a sample
    let rng = TestRng::deterministic_rng(config.rng_algorithm);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let strategy = (
        -60.0f64..60.0,
        -6.0f64..60.0,
        width(),
        width(),
        -10.0f64..10.0,
        any::<bool>(),
        any::<bool>(),
        prop_oneof![Just(16usize), Just(32usize)],
    );
    let (ok, total) = (Cell::new(0u32), Cell::new(0u32));
    let result = runner.run(&strategy, |(g, a, ws, wa, alpha, global, moment, n)| {
        total.set(total.get() + 1);
        let bc = if moment { TipBc::Moment } else { TipBc::Paper };
        let p = Params {
            g,
            a,
            ws,
            wa,
            alpha,
            global,
            bc,
            convention: elastica::Convention::Stated,
            ..Params::default()
        };
        let mut solver = Solver::new(Resolution::Fixed(n));
        match solver.reach(&p) {
            Ok((sol, _)) => {
                prop_assert!(sol.kappa0.is_finite() && sol.tip_y.is_finite());
                prop_assert!(
                    sol.residual.is_finite() && sol.residual < 1e-6,
                    "{}",
                    sol.residual
                );
                prop_assert!(sol.tip_x.hypot(sol.tip_y) <= 1.0 + 1e-9);
                ok.set(ok.get() + 1);
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (ok, total) = (ok.get(), total.get());
    assert_eq!(total, CASES);
    // Measured with this seed: 255 of 256 points (0.996) reach an equilibrium; the one
    // typed error is G = −37.0, α = −7.06 in the global regime at N = 32 (the homotopy
    // stops at 99.4 % of its ramp). Most draws have A > 0 (A is uniform in [−6, 60]).
    // Require 0.95, a margin of about a dozen points for changes in the homotopy.
    let fraction = f64::from(ok) / f64::from(total);
    eprintln!("{ok} of {total} random points reached an equilibrium ({fraction:.3})");
    assert!(fraction >= 0.95, "only {ok} of {total} points succeeded");
}
