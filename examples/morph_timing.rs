use elastica::morph::*;
use std::time::Instant;
fn main() {
    let text = std::fs::read_to_string("assets/scenarios/si-video-4.toml").unwrap();
    let sc = elastica::render::MorphScenario::parse("x", &text).unwrap();
    let m = Morpher::new(sc.target.clone(), sc.resolution);
    let mut last: Option<MorphSolution> = None;
    let t0 = Instant::now();
    let mut worst = (0.0, [0.0, 0.0], 0);
    for &[k, w] in &sc.path {
        let p = MorphParams {
            g: 1.0,
            k,
            w,
            wa: None,
            tip: MorphTip::Free,
        };
        let t = Instant::now();
        let sol = m.solve(&p, last.as_ref()).unwrap();
        let dt = t.elapsed().as_secs_f64();
        if dt > worst.0 {
            worst = (dt, [k, w], sol.n());
        }
        last = Some(sol);
    }
    println!("path {:?}, worst {:?}", t0.elapsed(), worst);
}
