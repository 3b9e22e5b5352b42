//! A branch with folds: W_s = 0.3, G = 20, the gain A from 0 down to −4 by
//! pseudo-arclength continuation, which follows the branch around its folds; the folds
//! and the stability of every point are reported.
//!
//! `cargo run --release --example sweep_folds`

use elastica::continuation::{ArclengthBounds, EventKind, SweepOptions, SweepParam, arclength};
use elastica::{Params, Resolution, Solver};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = Params::kernel(20.0, 0.0, 0.3, 0.0);
    let mut solver = Solver::new(Resolution::Auto);
    let opts = SweepOptions {
        stability: true,
        ..SweepOptions::default()
    };
    let bounds = ArclengthBounds {
        from: 0.0,
        to: -4.0,
        steps: 200,
        max_points: 4000,
    };
    let branch = arclength(
        &mut solver,
        &base,
        SweepParam::A,
        bounds,
        None,
        &opts,
        &mut |_, _| {},
    )?;
    let unstable = branch.points.iter().filter(|p| p.is_unstable()).count();
    println!("{} points, {unstable} unstable", branch.points.len());
    for e in branch.events_of(EventKind::Fold) {
        println!("fold at A = {:.6} (κ0 = {:.4})", e.value, e.kappa0);
    }
    Ok(())
}
