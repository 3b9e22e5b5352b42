//! The morphing renderer (SI video 4) on Mesa's software Vulkan: data.csv against direct
//! solves, the heat map, marker and shapes found in the pixels, and the shipped scenario.

use elastica::Resolution;
use elastica::morph::{MorphParams, MorphTip, Morpher, Target};
use elastica::render::{MorphScenario, RenderSettings, is_morph_scenario, render_morph};
use elastica::view::viridis;
use image::RgbaImage;
use std::path::{Path, PathBuf};

const SCENARIO: &str = "kind = \"morph\"\ntitle = \"test\"\n[params]\nG = 1.0\n[landscape]\nK = [0.5, 2.5, 12]\nW = [0.0, 0.5, 12]\n[path]\nwaypoints = [[0.7, 0.3], [1.5, 0.05], [2.2, 0.4]]\nframes = 4\n";

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elastica-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Distance to the nearest viridis colour (sampled finely).
fn viridis_distance([r, g, b, _]: [u8; 4]) -> f64 {
    (0..=200)
        .map(|i| {
            let c = viridis(i as f64 / 200.0);
            let d = |a: u8, b: u8| (a as f64 - b as f64).abs();
            d(r, c.r()).max(d(g, c.g())).max(d(b, c.b()))
        })
        .fold(f64::INFINITY, f64::min)
}

fn count(img: &RgbaImage, cols: std::ops::Range<u32>, f: impl Fn([u8; 4]) -> bool) -> usize {
    img.enumerate_pixels()
        .filter(|(x, _, p)| cols.contains(x) && f(p.0))
        .count()
}

#[test]
fn morph_frames_match_direct_solves_and_show_the_landscape() {
    assert!(is_morph_scenario(SCENARIO));
    let scenario = MorphScenario::parse("t.toml", SCENARIO).unwrap();
    let out = temp("morph");
    let settings = RenderSettings {
        out: out.clone(),
        width: 900,
        height: 450,
        fps: 10,
        gif: None,
        force: false,
        progress: false,
    };
    let report = render_morph(&scenario, &settings, None).unwrap();
    assert_eq!(report.frames, 4);
    // data.csv: every frame's E equals a cold solve at its (K, W)
    let csv = std::fs::read_to_string(out.join("data.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    let morpher = Morpher::new(Target::default(), Resolution::Auto);
    for (row, &[k, w]) in rows.iter().zip(&scenario.path) {
        let e: f64 = row[3].parse().unwrap();
        let direct = morpher
            .solve(
                &MorphParams {
                    g: 1.0,
                    k,
                    w,
                    wa: None,
                    tip: MorphTip::Free,
                },
                None,
            )
            .unwrap();
        assert!(
            (e - direct.error).abs() < 1e-10,
            "K = {k}, W = {w}: {e} vs {}",
            direct.error
        );
        assert_eq!(row[4], "true");
    }
    assert!(out.join("landscape.csv").exists());
    // pixels: the left half is mostly the heat map's colours, the marker is there, and
    // the right half holds the orange target and the grey achieved shape
    let img = image::open(out.join("frame_00001.png")).unwrap().to_rgba8();
    let (w, h) = (img.width(), img.height());
    let left = 0..w / 2;
    let right = w / 2 + 20..w;
    let heat = count(&img, left.clone(), |p| viridis_distance(p) <= 3.0);
    assert!(
        heat as f64 > 0.2 * (w / 2 * h) as f64,
        "heat-map pixels {heat}"
    );
    let red = count(&img, left, |[r, g, b, _]| r > 200 && g < 60 && b < 60);
    assert!(red > 20, "marker pixels {red}");
    let orange = count(&img, right.clone(), |[r, g, b, _]| {
        r > 230 && (110..150).contains(&g) && b < 40
    });
    assert!(orange > 100, "target pixels {orange}");
    let grey = count(&img, right, |[r, g, b, _]| {
        r == g && g == b && (60..=80).contains(&r)
    });
    assert!(grey > 100, "achieved-shape pixels {grey}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn shipped_si_video_4_parses() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/si-video-4.toml"
    ));
    let text = std::fs::read_to_string(path).unwrap();
    assert!(is_morph_scenario(&text));
    let s = MorphScenario::parse("si-video-4.toml", &text).unwrap();
    assert_eq!(s.path.len(), 200);
    // the path stays where the kernels resolve on modest grids
    assert!(s.path.iter().all(|p| p[1] >= 0.02 - 1e-12));
}
