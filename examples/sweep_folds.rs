//! The stated model's hysteresis loop: the paper's tip condition, W_s = 0.3, G = 20,
//! no contact, the gain A from 0 down to −4 by pseudo-arclength continuation, which
//! follows the branch around both folds and along the unstable middle branch between
//! them; the folds and the count of unstable points are reported.
//!
//! `cargo run --release --example sweep_folds`

use elastica::continuation::{ArclengthBounds, EventKind, SweepOptions, SweepParam, arclength};
use elastica::model::TipBc;
use elastica::{Params, Resolution, Solver};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut base = Params::kernel(20.0, 0.0, 0.3, 0.0).without_contact();
    base.bc = TipBc::Paper;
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
