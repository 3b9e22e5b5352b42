//! The shape-morphing error landscape of the paper's Fig. 4 on a coarse grid: E(K, W) at
//! G = 1 for the paper's target, the optimal width W*(K) and the fitted power law.
//!
//! `cargo run --release --example morph_landscape`

use elastica::Resolution;
use elastica::morph::{Axis, LandscapeSpec, MorphTip, Morpher, Target, landscape};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let morpher = Morpher::new(Target::default(), Resolution::Auto);
    let spec = LandscapeSpec {
        g: 1.0,
        k: Axis::new(0.5, 2.5, 21),
        w: Axis::new(0.0, 0.5, 21),
        wa: None,
        tip: MorphTip::Free,
    };
    let l = landscape(&morpher, &spec, &|_, _| {}, None)?;
    for w in l.wstar.iter().step_by(4) {
        println!("K = {:.2}: W* = {:.4}, E = {:.3e}", w.k, w.w_star, w.e_min);
    }
    if let Some(f) = l.fit {
        println!("W* ≈ {:.3} (K − {:.3})^{:.3}", f.c, f.k_star, f.zeta);
    }
    Ok(())
}
