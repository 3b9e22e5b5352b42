use elastica::morph::*;
use std::time::Instant;
fn main() {
    let m = Morpher::new(Target::default(), elastica::Resolution::Auto);
    for &(n, w) in &[(64usize, 0.1), (320, 0.0128)] {
        let p = MorphParams {
            w,
            k: 1.5,
            ..Default::default()
        };
        let c = m.column(n, &p).unwrap();
        let s = c.solve(1.5, None);
        let reps = if n == 64 { 20000 } else { 200 };
        let mut ws = Workspace::default();
        let t = Instant::now();
        let mut th = s.theta.clone();
        let mut maxdiff = 0.0f64;
        for i in 0..reps {
            let k = 1.5 + 0.01 * (i % 7) as f64;
            let s2 = c.solve_in(k, Some(&th), &mut ws);
            th = s2.theta.clone();
            if i < 7 {
                let full = c.solve(k, None);
                maxdiff = maxdiff.max((full.error - s2.error).abs());
            }
        }
        println!(
            "N={n}: warm chord {:?}, {} factorisations / {reps}, max |ΔE| vs Newton {maxdiff:.1e}",
            t.elapsed() / reps,
            ws.factorisations
        );
    }
    let spec = LandscapeSpec {
        g: 1.0,
        k: Axis::new(0.5, 2.5, 40),
        w: Axis::new(0.0, 0.5, 40),
        wa: None,
        tip: MorphTip::Free,
    };
    let t = Instant::now();
    let pts: Vec<_> = spec
        .w
        .values()
        .iter()
        .flat_map(|&w| width_line(&m, &spec, w, None).unwrap())
        .collect();
    let grid_t = t.elapsed();
    let t = Instant::now();
    let ws = optimal_widths(&m, &spec, &pts, None).unwrap();
    println!(
        "grid {:?} (serial), W* {:?} ({} rows)",
        grid_t,
        t.elapsed(),
        ws.len()
    );
}
