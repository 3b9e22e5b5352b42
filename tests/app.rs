//! The explorer: its UI driven through egui_kittest with the real solver thread behind it,
//! a wgpu snapshot of the main view on lavapipe, and the real binary under Xvfb.

mod common;

use common::pixels::on_colour_map;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use elastica::app::{Explorer, Settings};
use elastica::model::Regime;
use elastica::{Params, Resolution, Solver};
use std::time::Duration;

fn harness(settings: Settings) -> Harness<'static, Explorer> {
    Harness::builder()
        .with_size(egui::vec2(1400.0, 880.0))
        .build_ui_state(
            |ui, app: &mut Explorer| app.draw(ui),
            Explorer::new(settings, || {}),
        )
}

/// Lets the UI send its requests, waits for the worker, and draws the answer.
fn settle(h: &mut Harness<'static, Explorer>) {
    h.run_steps(2);
    assert!(
        h.state_mut().settle(Duration::from_secs(60)),
        "worker did not answer"
    );
    h.run_steps(2);
}

/// Switches to morphing mode, waits for the morphing worker, and draws its answer.
fn settle_morphing(h: &mut Harness<'static, Explorer>) {
    h.state_mut().mode = elastica::app::Mode::Morphing;
    h.run_steps(2);
    assert!(
        h.state_mut().morph.settle(Duration::from_secs(60)),
        "no answer"
    );
    h.run_steps(2);
}

fn reference(p: Params) -> elastica::Solution {
    Solver::new(Resolution::Fixed(64)).reach(&p).unwrap().0
}

#[test]
fn the_g_slider_drives_the_solver_and_the_display() {
    let mut h = harness(Settings::default());
    settle(&mut h);
    // move the G slider the way assistive technology does
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "G")
        .set_value_accesskit(12.5);
    settle(&mut h);
    let app = h.state();
    let shape = app.shape.as_ref().expect("a solution");
    let expected = reference(Params::kernel(12.5, 1.5, 0.22, 0.0));
    assert_eq!(shape.params.g, 12.5);
    assert!(
        (shape.kappa0 - expected.kappa0).abs() < 1e-9,
        "{} vs {}",
        shape.kappa0,
        expected.kappa0
    );
    assert!(
        app.branch_done && app.branch.len() == 121,
        "{}",
        app.branch.len()
    );
    // the status bar reports convergence
    assert!(h.query_by_label_contains("converged · residual").is_some());
}

#[test]
fn switching_regime_and_loading_a_preset_change_the_state() {
    let mut h = harness(Settings::default());
    settle(&mut h);
    h.state_mut().settings.regime = Regime::Local;
    h.state_mut().settings.enforce_regime();
    settle(&mut h);
    let shape = h.state().shape.clone().unwrap();
    assert_eq!(shape.params.regime(), Regime::Local);
    let g_eff = reference(Params::kernel(8.0 / 2.5, 0.0, 0.0, 0.0));
    assert!((shape.kappa0 - g_eff.kappa0).abs() < 1e-9);
    assert!(h.state_mut().load_preset("Snap and hysteresis"));
    settle(&mut h);
    let app = h.state();
    assert_eq!(
        (app.settings.g, app.settings.ws, app.settings.x_axis.name()),
        (20.0, 0.3, "A")
    );
    assert_eq!(app.branch_param, elastica::continuation::SweepParam::A);
    // its branch over A ∈ [−4, 0] contains the snap
    assert!(
        app.branch.iter().any(|p| p.jump),
        "no jump on the hysteresis branch"
    );
}

#[test]
fn a_point_without_equilibrium_keeps_the_last_shape_and_says_so() {
    let mut h = harness(Settings {
        regime: Regime::Local,
        a: 0.5,
        ..Settings::default()
    });
    settle(&mut h);
    let good = h.state().shape.clone().unwrap();
    h.state_mut().settings.a = -1.0; // singular local gain
    settle(&mut h);
    let app = h.state();
    assert!(
        app.failure.as_deref().is_some_and(|m| m.contains("A = -1")),
        "{:?}",
        app.failure
    );
    assert_eq!(
        app.shape.as_ref().unwrap().params,
        good.params,
        "last good shape kept"
    );
    assert!(h.query_by_label_contains("NOT CONVERGED").is_some());
    assert!(h.query_by_label_contains("last good shape shown").is_some());
}

#[test]
fn main_view_snapshot_through_wgpu() {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1000.0, 640.0))
        .wgpu()
        .build_ui_state(
            |ui, app: &mut Explorer| app.draw(ui),
            Explorer::new(Settings::default(), || {}),
        );
    settle(&mut h);
    let image = h.render().expect("wgpu render (needs mesa-vulkan-drivers)");
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/snapshots/main_view.png"
    ));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        image.save(path).unwrap();
    }
    let want = image::open(path)
        .expect("stored snapshot (regenerate with UPDATE_SNAPSHOTS=1)")
        .to_rgba8();
    assert_eq!(want.dimensions(), image.dimensions());
    // Tolerance: text and lines may shift by a pixel. The status bar (the bottom 30 rows)
    // is left out: its solve time and frame rate change from run to run and shift the
    // text after them (862 pixels between a loaded and an idle run); its content is
    // checked through its labels elsewhere.
    let status_bar = image.height() - 30;
    let differing = want
        .enumerate_pixels()
        .zip(image.pixels())
        .filter(|((_, y, _), _)| *y < status_bar)
        .map(|((_, _, a), b)| (a, b))
        .filter(|(a, b)| {
            a.0.iter()
                .zip(b.0.iter())
                .any(|(x, y)| (*x as i32 - *y as i32).abs() > 48)
        })
        .count();
    // The tolerance is set by the rod itself: the pixels that leave the curvature colour map
    // when the rod is drawn grey (the window greys it when a point fails) are the rod's; a
    // snapshot that lost the rod would differ in at least those, so fewer than half of them
    // may differ. (Measured on lavapipe: 42 pixels differ, the rod has 301; the old bound
    // was 1 % of the window, 6400 pixels. With the rod not drawn the test fails.)
    h.state_mut().failure = Some(String::new());
    h.run_steps(1);
    let greyed = h.render().expect("wgpu render");
    let rod = image
        .pixels()
        .zip(greyed.pixels())
        .filter(|(a, b)| on_colour_map(a.0) && !on_colour_map(b.0))
        .count();
    assert!(rod > 200, "rod pixels: {rod}");
    assert!(
        2 * differing < rod,
        "{differing} pixels differ from the snapshot; the rod has {rod}"
    );
}

/// Whether xvfb-run is here (CI must have it).
fn xvfb() -> bool {
    let here = std::process::Command::new("xvfb-run")
        .arg("--help")
        .output()
        .is_ok();
    if !here {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install xvfb (see .ci/run)"
        );
        eprintln!("xvfb-run not installed: skipping a real-window test");
    }
    here
}

/// Runs the binary in a virtual display with HOME at `home`; its exit status and stderr.
fn windowed(
    home: &std::path::Path,
    args: &[&std::ffi::OsStr],
) -> (std::process::ExitStatus, String) {
    let out = std::process::Command::new("timeout")
        .args(["120", "xvfb-run", "-a", "-s", "-screen 0 1500x950x24"])
        .arg(env!("CARGO_BIN_EXE_elastica"))
        .args(args)
        .env("HOME", home)
        .env_remove("XDG_DATA_HOME")
        .output()
        .unwrap();
    (
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_preset_opens_with_its_parameters_and_saved_settings_stay_untouched() {
    if !xvfb() {
        return;
    }
    let home = std::env::temp_dir().join(format!("elastica-preset-{}", std::process::id()));
    let store = home.join(".local/share/elastica");
    std::fs::create_dir_all(&store).unwrap();
    // what a user saved earlier: a scripted run must leave it byte for byte
    let saved = "{\"app\":\"(G:3.5,A:0.25)\"}";
    std::fs::write(store.join("app.ron"), saved).unwrap();
    let presets = elastica::app::builtin_presets();
    let p = presets
        .iter()
        .find(|p| p.id == "snap-and-hysteresis")
        .unwrap();
    let shot = home.join("preset.png");
    let (status, stderr) = windowed(
        &home,
        &[
            "--preset".as_ref(),
            p.id.as_ref(),
            "--quit-after".as_ref(),
            "5".as_ref(),
            "--screenshot".as_ref(),
            shot.as_os_str(),
        ],
    );
    assert!(status.success(), "{status}: {stderr}");
    let n = elastica::output::num;
    let mut opened = p.settings.clone();
    opened.enforce_regime();
    let q = opened.params();
    let expected = format!(
        "status bar: G = {} · A = {} · Ws = {} · Wa = {}",
        n(q.g),
        n(q.a),
        n(q.ws),
        n(q.wa)
    );
    assert!(stderr.contains(&expected), "{expected:?} not in {stderr}");
    let img = image::open(&shot).unwrap().to_rgba8();
    let distinct: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 50, "not blank");
    assert_eq!(
        std::fs::read_to_string(store.join("app.ron")).unwrap(),
        saved
    );
    // a screenshot that cannot be written is an error, not a quiet success
    let (status, stderr) = windowed(
        &home,
        &[
            "--fresh".as_ref(),
            "--quit-after".as_ref(),
            "3".as_ref(),
            "--screenshot".as_ref(),
            home.join("missing/dir/shot.png").as_os_str(),
        ],
    );
    assert!(!status.success(), "{stderr}");
    assert!(stderr.contains("screenshot"), "{stderr}");
    std::fs::remove_dir_all(&home).unwrap();
}

#[test]
fn saved_settings_are_repaired_field_by_field() {
    let mut s = Settings {
        g: f64::NAN,
        ws: 1.5,
        n: 4,
        a: 2.0,
        ..Settings::default()
    };
    s.ranges[1] = elastica::app::SliderRange {
        min: 5.0,
        max: -5.0,
    };
    s.morph.w = f64::INFINITY;
    let (fixed, notes) = s.sanitized();
    let d = Settings::default();
    assert_eq!(fixed.g, d.g);
    assert_eq!(fixed.ws, d.ws);
    assert_eq!(fixed.n, d.n);
    assert_eq!(fixed.ranges[1], d.ranges[1]);
    assert_eq!(fixed.morph.w, d.morph.w);
    // a good field is kept
    assert_eq!(fixed.a, 2.0);
    assert_eq!(notes.len(), 5, "{notes:?}");
    for field in [
        "G = NaN",
        "Ws = 1.5",
        "N = 4",
        "slider range A",
        "morphing W = inf",
    ] {
        assert!(
            notes.iter().any(|n| n.contains(field)),
            "{field}: {notes:?}"
        );
    }
    let (same, none) = Settings::default().sanitized();
    assert!(none.is_empty());
    assert_eq!(same, Settings::default());
}

#[test]
fn the_binary_opens_a_window_draws_and_exits() {
    if !xvfb() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("elastica-window-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("window.png");
    let status = std::process::Command::new("timeout")
        .args([
            "120",
            "xvfb-run",
            "-a",
            "-s",
            "-screen 0 1500x950x24",
            env!("CARGO_BIN_EXE_elastica"),
            "--fresh",
            "--quit-after",
            "5",
            "--screenshot",
        ])
        .arg(&shot)
        .env("HOME", &dir)
        .status()
        .unwrap();
    assert!(status.success(), "{status}");
    let img = image::open(&shot).unwrap().to_rgba8();
    assert!(img.width() >= 800 && img.height() >= 500);
    let blue = img
        .pixels()
        .filter(|p| p.0[2] > 130 && p.0[0] < 110 && p.0[1] < 150)
        .count();
    assert!(blue > 200, "the rod is drawn: {blue} blue pixels");
    let distinct: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 50, "not blank");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn worker_serves_the_latest_request_and_streams_branches() {
    use elastica::app::{Reply, Request, Worker};
    use elastica::continuation::SweepParam;
    let w = Worker::spawn(|| {});
    // a burst: only the last solve need be answered
    for i in 0..50 {
        w.send(Request::Solve {
            id: i,
            params: Params::kernel(1.0 + i as f64 * 0.1, 1.0, 0.2, 0.0),
            resolution: Resolution::Fixed(48),
        });
    }
    let mut answered = Vec::new();
    while let Some(r) = w.recv_timeout(Duration::from_secs(5)) {
        if let Reply::Solved { id, shape, .. } = r {
            answered.push((id, shape.params.g));
            if id == 49 {
                break;
            }
        }
    }
    assert_eq!(answered.last().map(|a| a.0), Some(49));
    assert!(answered.len() < 50, "coalesced: {} answers", answered.len());
    w.send(Request::Branch {
        id: 100,
        base: Params::kernel(0.1, 1.0, 0.2, 0.0),
        param: SweepParam::G,
        from: 0.1,
        to: 8.0,
        steps: 40,
        resolution: Resolution::Fixed(48),
    });
    let mut points = 0;
    loop {
        match w
            .recv_timeout(Duration::from_secs(30))
            .expect("branch answers")
        {
            Reply::BranchPoint { id: 100, .. } => points += 1,
            Reply::BranchDone { id: 100, partial } => {
                assert!(!partial);
                break;
            }
            _ => {}
        }
    }
    assert_eq!(points, 40);
}

#[test]
fn the_window_follows_the_rods_history_through_a_hysteresis_loop() {
    let mut h = harness(Settings::default());
    settle(&mut h);
    assert!(h.state_mut().load_preset("Snap and hysteresis"));
    settle(&mut h);
    let mut seen = Vec::new();
    let down: Vec<f64> = (0..=80).map(|i| -0.05 * i as f64).collect();
    let up: Vec<f64> = down.iter().rev().skip(1).copied().collect();
    for (leg, path) in [(0, &down), (1, &up)] {
        for &a in path.iter() {
            h.state_mut().settings.a = a;
            settle(&mut h);
            let app = h.state();
            let s = app.shape.as_ref().expect("a shape");
            assert_eq!(s.params.a, a);
            assert_eq!(s.stable, Some(true), "unstable state shown at A = {a}");
            seen.push((leg, a, s.kappa0, s.crossing.is_some(), app.snap.clone()));
        }
    }
    // down: on the sagging branch (κ0 < −2, clean) to the fold at A = −3.4527, then
    // snapped onto the coil, which passes through itself
    for &(leg, a, k0, crossing, _) in &seen {
        if leg == 0 && a > -3.45 {
            assert!(k0 < -2.0 && !crossing, "A = {a}: κ0 = {k0}");
        }
    }
    let at = |leg: usize, a: f64| {
        seen.iter()
            .find(|s| s.0 == leg && (s.1 - a).abs() < 1e-9)
            .unwrap()
            .clone()
    };
    assert!(at(0, -3.5).3, "the snapped shape is flagged");
    // back: on the other branch between the folds, the same states beyond them
    for &(leg, a, k0, _, _) in &seen {
        if leg == 1 && (-3.45..=-2.4).contains(&a) {
            assert!(
                (at(0, a).2 - k0).abs() > 0.1,
                "A = {a}: same state both ways"
            );
        }
        if leg == 1 && (-2.35..=-1.35).contains(&a) {
            assert!(
                (at(0, a).2 - k0).abs() < 1e-6,
                "A = {a}: {} vs {k0}",
                at(0, a).2
            );
        }
    }
    // the independent numbers of the report: κ0 = −3.91 at −2.40 back, −5.50 at −2.35
    assert!((at(1, -2.4).2 + 3.9088).abs() < 1e-3, "{}", at(1, -2.4).2);
    assert!((at(1, -2.35).2 + 5.5018).abs() < 1e-3);
    let snap_down = seen.iter().find(|s| s.0 == 0 && s.4.is_some()).unwrap();
    assert!(
        (snap_down.1 + 3.5).abs() < 1e-9,
        "snapped at {}",
        snap_down.1
    );
    let snap_up = seen.iter().find(|s| s.0 == 1 && s.4.is_some()).unwrap();
    assert!(
        (snap_up.1 + 2.35).abs() < 1e-9,
        "snapped back at {}",
        snap_up.1
    );
    // the window says so: the rod view and the status bar flag the coil
    h.state_mut().settings.a = -3.6;
    settle(&mut h);
    assert!(h.query_by_label_contains("passes through itself").is_some());
}

#[test]
fn morphing_mode_answers_with_the_library_numbers() {
    use elastica::morph::{MorphParams, MorphTip, Morpher, Target};
    let mut h = harness(Settings::default());
    settle_morphing(&mut h);
    let direct = |k: f64, w: f64| {
        Morpher::new(Target::default(), Resolution::Auto)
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
            .unwrap()
            .error
    };
    let v = h.state().morph.view.clone().expect("a morphing answer");
    assert!((v.error - direct(1.5, 0.05)).abs() < 1e-12, "{}", v.error);
    // the landscape is complete and its values are the library's
    let l = &h.state().morph.landscape;
    assert_eq!(l.progress(), 1.0);
    let nk = l.k.len();
    let (ik, iw) = (7, 5);
    assert!((l.error[iw * nk + ik] - direct(l.k[ik], l.w[iw])).abs() < 1e-12);
    assert!(l.wstar.len() >= 30 && l.fit.is_some());
    // the K slider moves the point
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "K (gain)")
        .set_value_accesskit(2.0);
    h.run_steps(2);
    assert!(h.state_mut().morph.settle(Duration::from_secs(60)));
    h.run_steps(2);
    let v = h.state().morph.view.clone().unwrap();
    assert_eq!(v.k, 2.0);
    assert!((v.error - direct(2.0, 0.05)).abs() < 1e-12);
    // a bad target is reported with its position and nothing is solved for it
    h.state_mut().settings.morph.target = "3*(s+".into();
    h.run_steps(2);
    let e = h.state().morph.target_error.clone().expect("an error");
    assert!(e.contains("position 5"), "{e}");
    assert_eq!(h.state().morph.view.as_ref().unwrap().k, 2.0);
}

#[test]
fn the_published_iteration_is_overlaid_and_labelled_not_an_equilibrium() {
    use elastica::Convention;
    let mut s = Settings {
        x_axis: elastica::continuation::SweepParam::A,
        a: 1.0,
        convention: Convention::Paper,
        show_replay: true,
        branch_steps: 33,
        ..Default::default()
    };
    s.ranges[1] = elastica::app::SliderRange { min: 0.0, max: 1.6 };
    let mut h = harness(s);
    settle(&mut h);
    let end = std::time::Instant::now() + Duration::from_secs(60);
    while h.state().replay.is_empty() && std::time::Instant::now() < end {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
    h.run_steps(2);
    let replay = &h.state().replay;
    assert_eq!(replay.len(), 33);
    let at = |a: f64| replay.iter().find(|p| (p.value - a).abs() < 1e-9).unwrap();
    assert!(at(0.2).converged && (at(0.2).kappa0 - at(0.2).newton_kappa0).abs() < 1e-8);
    assert!(!at(1.0).converged && at(1.0).residual > 1.0);
    if let Some(dir) = std::env::var_os("ELASTICA_SAVE") {
        let img = h.render().expect("render");
        img.save(std::path::Path::new(&dir).join("replay_window.png"))
            .unwrap();
    }
}

#[test]
fn switching_the_kernel_convention_changes_the_live_state() {
    use elastica::Convention;
    let mut h = harness(Settings::default());
    settle(&mut h);
    let stated = h.state().shape.as_ref().unwrap().kappa0;
    h.state_mut().settings.convention = Convention::Paper;
    settle(&mut h);
    let shape = h.state().shape.clone().unwrap();
    assert_eq!(shape.params.convention, Convention::Paper);
    let expected = Solver::new(Resolution::Fixed(64))
        .reach(&Params::kernel(8.0, 1.5, 0.22, 0.0).with_convention(Convention::Paper))
        .unwrap()
        .0;
    assert!(
        (shape.kappa0 - expected.kappa0).abs() < 1e-9,
        "{} vs {}",
        shape.kappa0,
        expected.kappa0
    );
    assert!((shape.kappa0 - stated).abs() > 1e-3);
    // the branch is the paper model's too
    let b = &h.state().branch;
    assert!(!b.is_empty());
}

#[test]
fn presets_and_scenarios_open_the_window_where_they_say() {
    let bin = env!("CARGO_BIN_EXE_elastica");
    let out = std::process::Command::new(bin)
        .arg("--list-presets")
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), elastica::app::builtin_presets().len());
    assert!(lines.iter().all(|l| l.split('\t').count() == 2), "{text}");
    assert!(lines.iter().any(|l| l.starts_with("snap-and-hysteresis\t")));
    let bad = std::process::Command::new(bin)
        .args(["--preset", "nope"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("si-video-3"), "{err}");
    // a branch scenario sets the sliders, the x-axis and its range
    let sc = elastica::render::Scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/si-video-3.toml"
    )))
    .unwrap();
    let s = Settings::from_scenario(&sc);
    assert_eq!(s.x_axis, elastica::continuation::SweepParam::A);
    assert_eq!((s.ranges[1].min, s.ranges[1].max), (0.0, 1.6));
    assert_eq!((s.g, s.ws, s.a), (8.0, 0.22, 0.0));
    assert!(!s.auto_n && s.n == 64);
    assert_eq!(s.params().regime(), Regime::Mixed);
}

#[test]
fn zooming_to_the_rod_draws_it_larger() {
    let count = |fit: bool| {
        let mut h = harness(Settings {
            rod_fit: fit,
            rod_axes: fit,
            ..Settings::default()
        });
        settle(&mut h);
        let img = h.render().expect("wgpu render");
        // rod pixels: the curvature colours in the rod panel (upper half, right of the
        // side panel, left of the colour bar)
        img.enumerate_pixels()
            .filter(|(x, y, p)| {
                *y < img.height() / 2 && *x > 310 && *x < img.width() - 80 && on_colour_map(p.0)
            })
            .count()
    };
    let (fitted, whole) = (count(true), count(false));
    assert!(fitted as f64 > 1.4 * whole as f64, "{fitted} vs {whole}");
}

#[test]
fn classroom_mode_shows_lessons_and_only_the_sliders_in_use() {
    let mut h = harness(Settings {
        classroom: true,
        ..Settings::default()
    });
    settle(&mut h);
    // the default lesson runs over G in the mixed regime: G and A, not the widths
    assert!(h.query_by_label("Ws").is_none());
    // a lesson button loads its preset and keeps classroom mode
    h.get_by_label("Straightened").click();
    settle(&mut h);
    let app = h.state();
    assert!(app.settings.classroom);
    assert_eq!(app.settings.params().regime(), Regime::Local);
    let shape = app.shape.as_ref().expect("a solution");
    let expected = reference(app.settings.params());
    assert!((shape.kappa0 - expected.kappa0).abs() < 1e-9);
    if let Some(dir) = std::env::var_os("ELASTICA_SAVE") {
        h.render()
            .unwrap()
            .save(std::path::Path::new(&dir).join("classroom.png"))
            .unwrap();
    }
}

#[test]
fn exports_go_to_the_chosen_folder_and_never_overwrite() {
    let dir = std::env::temp_dir().join(format!("elastica-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut h = harness(Settings {
        export_dir: dir.display().to_string(),
        ..Settings::default()
    });
    settle(&mut h);
    for _ in 0..2 {
        h.get_by_label("Export CSV/JSON").click();
        h.run_steps(2);
        h.get_by_label("Save scenario").click();
        h.run_steps(2);
    }
    for name in [
        "elastica-shape.csv",
        "elastica-shape-1.csv",
        "elastica-branch.csv",
        "elastica-branch-1.csv",
        "elastica-state.json",
        "elastica-state-1.json",
        "elastica-scenario.toml",
        "elastica-scenario-1.toml",
    ] {
        assert!(dir.join(name).exists(), "{name}");
    }
    let csv = std::fs::read_to_string(dir.join("elastica-shape.csv")).unwrap();
    assert!(csv.starts_with("# kernel convention: stated\n"));
    // the saved scenario replays the window's state
    let sc = elastica::render::Scenario::load(&dir.join("elastica-scenario.toml")).unwrap();
    assert_eq!(sc.base.convention, elastica::Convention::Stated);
    assert_eq!(sc.base.g, 8.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn physics_flags_have_lower_case_aliases() {
    let out = common::elastica_ok(["solve", "--g", "2", "--a", "0.5", "--ws", "0.2", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v["solution"];
    assert_eq!(
        (s["G"].as_f64(), s["A"].as_f64(), s["Ws"].as_f64()),
        (Some(2.0), Some(0.5), Some(0.2))
    );
}

#[test]
fn with_dynamics_on_a_slider_change_moves_the_rod_to_the_new_equilibrium_in_time() {
    let mut h = harness(Settings::default());
    settle(&mut h);
    h.state_mut().settings.dynamics = true;
    h.state_mut().settings.time_scale = 20.0;
    h.run_steps(2);
    // a change of G: the rod moves from the old equilibrium towards the new one
    let old = h.state().shape.as_ref().unwrap().kappa0;
    h.state_mut().settings.g = 10.0;
    settle(&mut h);
    let target = h.state().shape.as_ref().unwrap().kappa0;
    assert!((target - old).abs() > 0.1, "{old} → {target}");
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while h.state().motion_note.is_none() && std::time::Instant::now() < deadline {
        h.state_mut().wait_for_motion(Duration::from_millis(200));
        h.run_steps(1);
    }
    let app = h.state();
    let tr = &app.trajectory;
    assert!(tr.len() > 3, "{} frames", tr.len());
    // it starts at the old shape, moves monotonically in time, and comes to rest on the
    // equilibrium the solver finds
    assert!(
        (tr[0].kappa0 - old).abs() < 0.05 * (target - old).abs(),
        "{} vs {old}",
        tr[0].kappa0
    );
    assert!(tr.windows(2).all(|w| w[1].t > w[0].t));
    let note = app.motion_note.clone().unwrap_or_default();
    assert!(note.contains("at rest"), "{note}");
    let last = tr.last().unwrap().kappa0;
    assert!(
        (last - target).abs() < 1e-5,
        "came to rest at κ0 = {last}, equilibrium {target}"
    );
    // the rod drawn is the moving one,
    assert_eq!(app.moving_shape.as_ref().unwrap().kappa0, last);
    h.state_mut().tab = elastica::app::Tab::Time;
    h.run_steps(2);
    if let Some(dir) = std::env::var_os("ELASTICA_SAVE") {
        let img = h.render().expect("render");
        img.save(std::path::Path::new(&dir).join("dynamics_window.png"))
            .unwrap();
    }
    // switching dynamics off forgets the motion
    h.state_mut().settings.dynamics = false;
    h.run_steps(2);
    assert!(h.state().trajectory.is_empty() && h.state().moving_shape.is_none());
}

#[test]
fn playing_a_slider_with_dynamics_on_draws_the_rod_lagging_behind_the_branch() {
    let mut h = harness(Settings::default());
    settle(&mut h);
    {
        let app = h.state_mut();
        app.settings.dynamics = true;
        app.settings.time_scale = 0.5;
        app.settings.play_speed = 0.2;
    }
    h.run_steps(2);
    h.state_mut().playing = true;
    // a few seconds of play: G ramps at 0.2 × 60 per s = 12 per s, i.e. 24 per τ
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_secs(3) {
        h.state_mut().wait_for_motion(Duration::from_millis(50));
        h.run_steps(1);
    }
    h.state_mut().playing = false;
    if let Some(dir) = std::env::var_os("ELASTICA_SAVE") {
        h.run_steps(2);
        let img = h.render().expect("render");
        img.save(std::path::Path::new(&dir).join("ramp_window.png"))
            .unwrap();
    }
    let app = h.state();
    let moved: Vec<_> = app
        .trajectory
        .iter()
        .filter(|s| s.value.is_finite())
        .collect();
    assert!(moved.len() > 10, "{} frames", moved.len());
    let seconds = started.elapsed().as_secs_f64();
    eprintln!(
        "motion: {} frames in {seconds:.1} s = {:.0} frames/s of screen time",
        moved.len(),
        moved.len() as f64 / seconds
    );
    let values: Vec<f64> = moved.iter().map(|s| s.value).collect();
    let span = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - values.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(span > 1.0, "the parameter moved by {span}");
    // at this rate the rod lags: its κ0 differs from the quasi-static branch's at the
    // same G by more than the branch's own resolution
    // the quasi-static κ0 at G, interpolated linearly between the branch's points
    let pts: Vec<(f64, f64)> = app
        .branch
        .iter()
        .filter(|p| p.converged)
        .map(|p| (p.value, p.kappa0))
        .collect();
    let on_branch = |g: f64| {
        pts.windows(2)
            .find(|w| (w[0].0 - g) * (w[1].0 - g) <= 0.0 && w[0].0 != w[1].0)
            .map(|w| w[0].1 + (w[1].1 - w[0].1) * (g - w[0].0) / (w[1].0 - w[0].0))
    };
    // the interpolation error of the branch itself, for scale: halfway between points
    let interp_err = pts
        .windows(3)
        .map(|w| (w[1].1 - 0.5 * (w[0].1 + w[2].1)).abs())
        .fold(0.0f64, f64::max);
    let lag = moved
        .iter()
        .filter_map(|s| on_branch(s.value).map(|k| (s.kappa0 - k).abs()))
        .fold(0.0f64, f64::max);
    eprintln!("lag {lag}, branch interpolation error below {interp_err}");
    assert!(
        lag > 10.0 * interp_err,
        "lag {lag} not above the branch's own error {interp_err}"
    );
    assert!(lag > 0.05, "no lag behind the branch: {lag}");
}

/// Every input widget a user can act on has an accessible name, in both modes and in
/// classroom mode, once the answers are drawn (egui_kittest also checks this whenever a
/// run settles, which made the tests fail now and then where a frame showed the unnamed
/// range fields, the presets box or the export folder; seen: 8 widgets unnamed before
/// they were labelled).
#[test]
fn every_input_widget_has_an_accessible_name_in_both_modes() {
    let mut h = harness(Settings::default());
    settle(&mut h);
    assert_eq!(h.unnamed_widgets(), Vec::<String>::new(), "self-weight");
    settle_morphing(&mut h);
    assert_eq!(h.unnamed_widgets(), Vec::<String>::new(), "morphing");
    // classroom mode's own sliders (labelled by an empty label until session 25, which
    // failed one CI run of the classroom test when the check ran on such a frame)
    let mut h = harness(Settings {
        classroom: true,
        ..Settings::default()
    });
    settle(&mut h);
    assert_eq!(h.unnamed_widgets(), Vec::<String>::new(), "classroom");
}
