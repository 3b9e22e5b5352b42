//! One equilibrium: the sagging rod with mixed sensing (W_s = 0.22) and gain A = 1.5 at
//! G = 8, reached from the straight rod, at automatic resolution.
//!
//! `cargo run --release --example solve`

use elastica::{Params, Resolution, Solver};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = Params::kernel(8.0, 1.5, 0.22, 0.0);
    let mut solver = Solver::new(Resolution::Auto);
    let (sol, _report) = solver.reach(&params)?;
    println!(
        "G = {}, A = {}, W_s = {}: κ0 = {:.10}, ỹ(1) = {:.10} (N = {}, resolved: {})",
        params.g,
        params.a,
        params.ws,
        sol.kappa0,
        sol.tip_y,
        sol.n,
        sol.resolved()
    );
    Ok(())
}
