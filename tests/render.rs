//! The headless renderer on Mesa's software Vulkan: frames of si-video-3 checked pixel by
//! pixel against the solver, determinism, atomic output and scenario errors.

mod common;

use common::pixels::on_colour_map;
use elastica::render::{Offscreen, RenderSettings, Scenario, render};
use elastica::view::{RodStyle, ShapeView, VideoFrame, video_frame};
use elastica::{Params, Resolution, Solver};
use image::RgbaImage;
use std::path::{Path, PathBuf};

fn scenario() -> Scenario {
    Scenario::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/si-video-3.toml"
    )))
    .unwrap()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elastica-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn settings(out: &Path) -> RenderSettings {
    RenderSettings {
        out: out.to_path_buf(),
        width: 640,
        height: 360,
        fps: 10,
        gif: None,
        force: false,
        progress: false,
    }
}

fn load(dir: &Path, i: usize) -> RgbaImage {
    image::open(dir.join(format!("frame_{i:05}.png")))
        .unwrap()
        .to_rgba8()
}

/// The rod panel's columns: right of the plots, left of the colour bar (the frame's
/// layout: plots take 48 % of the width, the colour bar the last 56 px).
fn rod_panel(img: &RgbaImage) -> std::ops::Range<u32> {
    (img.width() as f64 * 0.48) as u32 + 24..img.width() - 72
}

/// Pixels of the rod inside the rod panel: colours of the curvature map (the translucent
/// green/orange footprints, the grey ghost and clamp, and text are not).
fn rod_pixels(img: &RgbaImage) -> Vec<(u32, u32)> {
    let cols = rod_panel(img);
    img.enumerate_pixels()
        .filter(|(x, _, p)| cols.contains(x) && on_colour_map(p.0))
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// Lowest rod pixel row (image rows grow downwards).
fn lowest_rod_row(img: &RgbaImage) -> f64 {
    rod_pixels(img)
        .iter()
        .map(|p| p.1)
        .max()
        .expect("rod drawn") as f64
}

/// Centroid of the green current-state marker in the left half.
fn marker(img: &RgbaImage) -> Option<(f64, f64)> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (x, y, p) in img.enumerate_pixels() {
        let [r, g, b, _] = p.0;
        if x < img.width() / 2
            && (r as i32 - 44).abs() < 25
            && (g as i32 - 160).abs() < 25
            && (b as i32 - 44).abs() < 25
        {
            sx += x as f64;
            sy += y as f64;
            n += 1.0;
        }
    }
    (n > 5.0).then(|| (sx / n, sy / n))
}

/// One frame of the video layout at G = 8, A = 0.8, W_s = 0.22, with the given rod style.
/// Runs `f` on a frame of the si-video-3 path at A = 0.8.
fn with_frame<R>(rod: RodStyle, f: impl FnOnce(&VideoFrame<'_>) -> R) -> R {
    let sol = Solver::new(Resolution::Auto)
        .reach(&Params::kernel(8.0, 0.8, 0.22, 0.0))
        .unwrap()
        .0;
    let shape = ShapeView::from_solution(&sol, 400, Some(true));
    let current = shape.as_point(0.8);
    f(&VideoFrame {
        title: "test",
        param: "A",
        points: std::slice::from_ref(&current),
        current: Some(&current),
        shape: Some(&shape),
        ghost: None,
        tip_reference: None,
        x_range: (0.0, 1.6),
        y_ranges: None,
        rod,
    })
}

fn one_frame(rod: RodStyle) -> RgbaImage {
    with_frame(rod, |frame| {
        Offscreen::new(640, 360)
            .expect("offscreen target (needs mesa-vulkan-drivers)")
            .render(|ui| video_frame(ui, frame))
            .unwrap()
    })
}

#[test]
fn copied_plot_backgrounds_leave_every_pixel_as_drawn() {
    // the plots' backgrounds are written by a buffer copy instead of rasterised; the
    // frame must be the same to the byte as the one drawn with everything rasterised
    with_frame(RodStyle::default(), |frame| {
        let mut target = Offscreen::new(1280, 720).expect("offscreen target");
        // whole frames both times: the second is drawn again, not kept from the first
        target.set_incremental(false);
        let copied = target.render(|ui| video_frame(ui, frame)).unwrap();
        let blocks = target.solid_fills();
        target.set_solid_fills(false);
        let drawn = target.render(|ui| video_frame(ui, frame)).unwrap();
        assert_eq!(target.solid_fills(), 0);
        assert!(blocks >= 2, "both plot backgrounds copied, {blocks} blocks");
        let differ = copied
            .enumerate_pixels()
            .find(|(x, y, p)| drawn.get_pixel(*x, *y) != *p);
        assert!(differ.is_none(), "first differing pixel {differ:?}");
    });
}

#[test]
fn frames_drawn_only_where_they_changed_equal_frames_drawn_whole() {
    // a marker moving along a fixed branch, the rod and the value box changing: the
    // incremental target draws only the changed tiles, and every frame must equal to the
    // byte the one a target drawing whole frames gives
    let values: Vec<f64> = (0..7).map(|i| 0.2 + 0.2 * i as f64).collect();
    let shapes: Vec<ShapeView> = values
        .iter()
        .map(|&a| {
            let sol = Solver::new(Resolution::Fixed(64))
                .reach(&Params::kernel(8.0, a, 0.22, 0.0))
                .unwrap()
                .0;
            ShapeView::from_solution(&sol, 400, Some(true))
        })
        .collect();
    let points: Vec<_> = shapes
        .iter()
        .zip(&values)
        .map(|(s, &a)| s.as_point(a))
        .collect();
    let mut incremental = Offscreen::new(1280, 720).expect("offscreen target");
    let mut whole = Offscreen::new(1280, 720).expect("offscreen target");
    // the reference uses neither shortcut: every frame rasterised whole
    whole.set_incremental(false);
    whole.set_solid_fills(false);
    let mut shares = Vec::new();
    let mut fills = Vec::new();
    // titles whose digits change as in si-video-4's first frames, where new glyphs
    // entered the font atlas in consecutive frames under one tile
    let titles = [0.350, 0.342, 0.334, 0.325, 0.317, 0.308, 0.300]
        .map(|w: f64| format!("K = 1.20, W = {w:.3}: E = {:.4e}", 0.5 - w));
    for (i, shape) in shapes.iter().enumerate() {
        let frame = VideoFrame {
            title: &titles[i],
            param: "A",
            points: &points,
            current: Some(&points[i]),
            shape: Some(shape),
            ghost: None,
            tip_reference: None,
            x_range: (0.0, 1.6),
            y_ranges: None,
            rod: RodStyle::default(),
        };
        if i == 4 {
            // another panel colour: the clear changes, so the frame is drawn whole
            for t in [&mut incremental, &mut whole] {
                let mut v = egui::Visuals::light();
                v.panel_fill = egui::Color32::from_gray(236);
                t.ctx.set_visuals(v);
            }
        }
        let a = incremental.render(|ui| video_frame(ui, &frame)).unwrap();
        let b = whole.render(|ui| video_frame(ui, &frame)).unwrap();
        assert_eq!((whole.drawn_share(), whole.solid_fills()), (1.0, 0));
        let differ = a
            .enumerate_pixels()
            .find(|(x, y, p)| b.get_pixel(*x, *y) != *p);
        assert!(
            differ.is_none(),
            "frame {i}: first differing pixel {differ:?}"
        );
        shares.push(incremental.drawn_share());
        fills.push(incremental.solid_fills());
    }
    assert_eq!(
        (shares[0], shares[4]),
        (1.0, 1.0),
        "first and recoloured frames whole"
    );
    // elsewhere the plots' grids, axes and branch are not drawn again (measured:
    // 0.064–0.074)
    let later = [1, 2, 3, 5, 6].map(|i| shares[i]);
    assert!(later.iter().all(|&s| s > 0.0 && s < 0.2), "{shares:?}");
    // and the partly drawn frames still copy pieces of solid blocks into their changed
    // areas (measured: 6–7 pieces a frame; 3 blocks in the whole frames 0 and 4)
    assert!([1, 2, 3, 5, 6].iter().all(|&i| fills[i] > 0), "{fills:?}");
}

#[test]
fn the_rod_pixel_checks_see_the_rod_and_nothing_else() {
    // The same frame with the rod drawn grey instead of in the colour map: every other
    // element (plots, marker, colour bar, footprints, clamp, text) is still there, so what
    // the counter finds in the first frame and not in the second is the rod. (Measured at
    // 640 × 360: 288 pixels with the rod, 0 without.)
    let drawn = one_frame(RodStyle::default());
    let hidden = one_frame(RodStyle {
        greyed: true,
        ..RodStyle::default()
    });
    let (a, b) = (rod_pixels(&drawn).len(), rod_pixels(&hidden).len());
    assert!(a > 200, "rod pixels with the rod drawn: {a}");
    assert!(b < 5, "rod pixels with the rod not in colour: {b}");
    // and the colour bar, with both ends saturated, is outside the counted columns
    let bar = drawn
        .enumerate_pixels()
        .filter(|(x, _, p)| *x >= drawn.width() - 56 && on_colour_map(p.0))
        .count();
    assert!(bar > 50, "the colour bar is drawn ({bar}) but not counted");
}

#[test]
fn si_video_3_frames_show_what_the_solver_says() {
    let sc = scenario();
    let dir = temp("v3");
    let report = render(&sc, &settings(&dir), None).expect("render (needs mesa-vulkan-drivers)");
    assert_eq!(report.frames, 33);
    assert!(!report.interrupted);
    // data.csv equals independent solves
    let csv = std::fs::read_to_string(dir.join("data.csv")).unwrap();
    assert!(csv.starts_with("# kernel convention: stated\n"));
    let rows: Vec<Vec<String>> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 33);
    for row in rows.iter().step_by(8) {
        let a: f64 = row[1].parse().unwrap();
        let k0: f64 = row[2].parse().unwrap();
        let y1: f64 = row[3].parse().unwrap();
        let sol = Solver::new(Resolution::Fixed(64))
            .reach(&Params::kernel(8.0, a, 0.22, 0.0))
            .unwrap()
            .0;
        assert!(
            (k0 - sol.kappa0).abs() < 1e-8 && (y1 - sol.tip_y).abs() < 1e-8,
            "A = {a}"
        );
        assert_eq!(
            (row[5].as_str(), row[6].as_str()),
            ("true", "false"),
            "converged, no jumps on this path"
        );
    }
    let (first, last) = (load(&dir, 0), load(&dir, 32));
    assert_eq!(first.dimensions(), (640, 360));
    // the rod is drawn, and its lowest pixel rises as ỹ(1) does
    let (cf, cl) = (rod_pixels(&first).len(), rod_pixels(&last).len());
    assert!(cf > 100 && cl > 100, "{cf} {cl}");
    let y0: f64 = rows[0][3].parse().unwrap();
    let y32: f64 = rows[32][3].parse().unwrap();
    assert!(y32 > y0 + 0.05, "the feedback lifts the tip: {y0} → {y32}");
    // rod panel: width ≈ 640·0.52 minus margins and the colour bar; scale px per unit L
    let rise = lowest_rod_row(&first) - lowest_rod_row(&last);
    assert!(rise > 0.0, "lowest rod pixel should move up: {rise}");
    let panel_w = 640.0 - (640.0 * 0.48f64).floor() - 16.0 - 56.0;
    let panel_h = 360.0 - 16.0;
    let scale = (panel_w / 2.25).min(panel_h / 2.2);
    let expected = (y32 - y0) * scale;
    assert!(
        (rise - expected).abs() < 0.25 * expected + 4.0,
        "rise {rise:.1} px, expected {expected:.1} px"
    );
    // the current-state marker moves right along the A axis
    let (mf, ml) = (
        marker(&first).expect("marker in frame 0"),
        marker(&last).expect("marker in frame 32"),
    );
    assert!(ml.0 > mf.0 + 50.0, "{mf:?} → {ml:?}");
    // the plot panels are not blank
    let bg = first.get_pixel(2, 2).0;
    let busy = first
        .enumerate_pixels()
        .filter(|(x, _, p)| *x < 300 && p.0 != bg)
        .count();
    assert!(busy > 3000, "{busy}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rendering_is_deterministic_and_refuses_a_busy_folder() {
    let mut sc = scenario();
    sc.values.truncate(3);
    let (a, b) = (temp("det-a"), temp("det-b"));
    render(&sc, &settings(&a), None).unwrap();
    render(&sc, &settings(&b), None).unwrap();
    for i in 0..3 {
        let name = format!("frame_{i:05}.png");
        assert_eq!(
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap(),
            "{name}"
        );
    }
    // only complete files: no temporaries left behind
    assert!(
        std::fs::read_dir(&a).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with('.'))
    );
    let e = render(&sc, &settings(&a), None).unwrap_err().to_string();
    assert!(e.contains("not empty") && e.contains("--force"), "{e}");
    let forced = RenderSettings {
        force: true,
        ..settings(&a)
    };
    assert_eq!(render(&sc, &forced, None).unwrap().frames, 3);
    let file = a.join("frame_00000.png");
    let e = render(&sc, &settings(&file.join("sub")), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot create output folder"), "{e}");
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn shipped_scenarios_parse_and_malformed_ones_name_key_and_line() {
    for name in ["si-video-1", "si-video-2", "si-video-3", "hysteresis"] {
        let path = format!(
            "{}/assets/scenarios/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let s = Scenario::load(Path::new(&path)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.values.len() >= 33, "{name}");
    }
    let text = std::fs::read_to_string(format!(
        "{}/assets/scenarios/si-video-3.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let line = text.lines().position(|l| l.starts_with("Ws")).unwrap() + 1;
    let e = Scenario::parse("bad.toml", &text.replace("Ws = 0.22", "Ws = -3"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("line {line}")) && e.contains("Ws") && e.contains("-3"),
        "{e}"
    );
    let e = Scenario::parse(
        "bad.toml",
        &text.replace("frames = 33", "frames = 33\nspeed = 2"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("speed") && e.contains("bad.toml: line"), "{e}");
    let e = Scenario::parse("bad.toml", &text.replace("G = 8.0", "G = \"eight\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml: line"), "{e}");
    // the global regime: the gain it ignores, and a sweep of it, are errors naming them
    let global = text.replace("regime = \"mixed\"", "regime = \"global\"");
    assert_ne!(global, text, "the scenario names its regime");
    let e = Scenario::parse("g.toml", &global).unwrap_err().to_string();
    assert!(
        e.contains("Ws") && e.contains("does not enter the global regime"),
        "{e}"
    );
    let e = Scenario::parse("g.toml", &global.replace("Ws = 0.22", "Ws = 0.0"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("param") && e.contains("A does not enter"), "{e}");
}

/// Pixels of the branch colour (tab10 blue) in the plots' half of a frame.
fn branch_pixels(img: &RgbaImage) -> usize {
    img.enumerate_pixels()
        .filter(|(x, _, p)| {
            let [r, g, b, _] = p.0;
            *x < img.width() / 2
                && (r as i32 - 31).abs() < 20
                && (g as i32 - 119).abs() < 20
                && (b as i32 - 180).abs() < 20
        })
        .count()
}

#[test]
fn frames_show_the_whole_branch_on_fixed_axes_unless_progressive() {
    let whole = scenario();
    assert!(whole.whole_branch);
    let dir = temp("whole");
    render(&whole, &settings(&dir), None).unwrap();
    let (f0, f32_) = (load(&dir, 0), load(&dir, 32));
    let (a, b) = (branch_pixels(&f0) as f64, branch_pixels(&f32_) as f64);
    assert!(
        a > 200.0 && (a - b).abs() < 0.15 * b,
        "whole branch in frame 0: {a} vs {b}"
    );
    // the marker still travels
    assert!(marker(&f32_).unwrap().0 > marker(&f0).unwrap().0 + 50.0);
    std::fs::remove_dir_all(&dir).unwrap();
    // progressive: the curve grows
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/si-video-3.toml"
    ))
    .unwrap()
    .replace(
        "frames = 33",
        "frames = 33\n\n[frame]\nplot = \"progressive\"",
    );
    let prog = Scenario::parse("p.toml", &text).unwrap();
    assert!(!prog.whole_branch);
    let dir = temp("progressive");
    render(&prog, &settings(&dir), None).unwrap();
    let (p0, p32) = (
        branch_pixels(&load(&dir, 0)),
        branch_pixels(&load(&dir, 32)),
    );
    assert!(
        (p0 as f64) < 0.3 * p32 as f64,
        "progressive frame 0: {p0} vs {p32}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let e =
        Scenario::parse("p.toml", &text.replace("\"progressive\"", "\"sideways\"")).unwrap_err();
    assert!(e.to_string().contains("plot"), "{e}");
}

#[test]
fn a_missing_scenario_says_not_found_with_its_path() {
    let e = Scenario::load(Path::new("/nonexistent/where.toml"))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "/nonexistent/where.toml: not found");
}

#[test]
fn dynamics_scenarios_render_the_motion_and_say_how_it_ended() {
    use elastica::render::{MotionScenario, render_motion};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/snap.toml");
    let sc = MotionScenario::parse(path, &std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(sc.frames(), 801);
    let dir = temp("motion");
    let report = render_motion(&sc, &settings(&dir), None).unwrap();
    // the snap curls up until the tip lands on the rod's middle (thickness 0.02), where
    // it comes to rest: the run settles
    let elastica::dynamics::End::Settled { time } = report.end else {
        panic!("{:?}", report.end);
    };
    assert!(time > 1.0 && time < 40.0, "{time}");
    let data = std::fs::read_to_string(dir.join("data.csv")).unwrap();
    let rows: Vec<&str> = data.lines().skip(2).collect();
    assert_eq!(rows.len(), report.frames);
    assert!(
        rows.last().unwrap().ends_with("settled"),
        "{}",
        rows.last().unwrap()
    );
    // κ0 rises from the sagging branch's −3.1 towards the coil
    let k0 = |r: &str| r.split(',').nth(1).unwrap().parse::<f64>().unwrap();
    assert!(k0(rows[0]) < -3.0 && k0(rows[rows.len() - 1]) > k0(rows[0]) + 1.0);
    for i in [0, report.frames - 1] {
        let img = load(&dir, i);
        assert_eq!((img.width(), img.height()), (640, 360));
        assert!(rod_pixels(&img).len() > 50, "frame {i}: the rod is drawn");
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // `dynamics = true` says the same as `kind = "dynamics"`
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("kind = \"dynamics\"", "dynamics = true");
    assert!(elastica::render::is_motion_scenario(&text));
    assert_eq!(
        MotionScenario::parse("snap.toml", &text).unwrap().frames(),
        801
    );
    // errors name the key
    let bad = std::fs::read_to_string(path)
        .unwrap()
        .replace("frame_dt = 0.05", "frame_dt = -1");
    let e = MotionScenario::parse("snap.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("frame_dt") && e.contains("positive"), "{e}");
    let bad = std::fs::read_to_string(path)
        .unwrap()
        .replace("from = \"equilibrium\"", "from = \"nowhere\"");
    let e = MotionScenario::parse("snap.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("from") && e.contains("rest"), "{e}");
}
