//! Random finite parameters in wide ranges: the solver returns Ok or a typed error,
//! never panics, never hangs; every Ok is a genuine equilibrium.

use elastica::{Params, Resolution, Solver, TipBc};
use proptest::prelude::*;

fn width() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.02f64..=1.0]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn solver_never_panics(
        g in -60.0f64..60.0,
        a in -6.0f64..60.0,
        ws in width(),
        wa in width(),
        alpha in -10.0f64..10.0,
        global in any::<bool>(),
        moment in any::<bool>(),
        n in prop_oneof![Just(16usize), Just(32usize)],
    ) {
        let bc = if moment { TipBc::Moment } else { TipBc::Paper };
        let p = Params { g, a, ws, wa, alpha, global, bc };
        let mut solver = Solver::new(Resolution::Fixed(n));
        match solver.reach(&p) {
            Ok((sol, _)) => {
                prop_assert!(sol.kappa0.is_finite() && sol.tip_y.is_finite());
                prop_assert!(sol.residual.is_finite() && sol.residual < 1e-6, "{}", sol.residual);
                prop_assert!(sol.tip_x.hypot(sol.tip_y) <= 1.0 + 1e-9);
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
