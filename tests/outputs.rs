//! Outputs are never lost or stale, and the command line says what it wants: stale frames
//! removed by --force, a locked output folder, a streamed GIF with bounded memory, an
//! interrupted render or phase leaving only complete files, exit codes and messages.

mod common;

use elastica::continuation::CancelToken;
use elastica::render::{LOCK_FILE, QUEUE_FRAMES, RenderSettings, Scenario, claim_dir, render};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_elastica");

fn scenario(frames: usize) -> Scenario {
    let mut sc = Scenario::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/si-video-3.toml"
    )))
    .unwrap();
    sc.values.truncate(frames);
    sc
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("elastica-out-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn settings(out: &Path) -> RenderSettings {
    RenderSettings {
        out: out.to_path_buf(),
        width: 320,
        height: 200,
        fps: 10,
        gif: None,
        force: false,
        progress: false,
    }
}

/// The names in `dir` (none when it does not exist).
fn names(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<String> = entries
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn frame_names(dir: &Path) -> Vec<String> {
    names(dir)
        .into_iter()
        .filter(|n| n.starts_with("frame_"))
        .collect()
}

/// data rows of data.csv (after the comment and the header).
fn data_rows(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("data.csv"))
        .unwrap()
        .lines()
        .skip(2)
        .map(String::from)
        .collect()
}

fn gif_frames(path: &Path) -> usize {
    use image::AnimationDecoder;
    let f = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    image::codecs::gif::GifDecoder::new(f)
        .unwrap()
        .into_frames()
        .count()
}

#[test]
fn force_removes_only_the_stale_frames_of_a_longer_run() {
    let dir = temp("force");
    render(&scenario(6), &settings(&dir), None).unwrap();
    assert_eq!(frame_names(&dir).len(), 6);
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let forced = RenderSettings {
        force: true,
        ..settings(&dir)
    };
    let report = render(&scenario(3), &forced, None).unwrap();
    assert_eq!(report.frames, 3);
    assert_eq!(
        frame_names(&dir),
        ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    );
    assert_eq!(data_rows(&dir).len(), 3);
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    // nothing hidden left behind: no temporaries, no lock
    assert!(
        names(&dir).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_locked_folder_refuses_a_second_render_and_a_stale_lock_is_taken_over() {
    let dir = temp("lock");
    let held = claim_dir(&dir, false).unwrap();
    let lock = std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap();
    assert_eq!(lock.trim(), std::process::id().to_string());
    let e = format!(
        "{:#}",
        render(&scenario(2), &settings(&dir), None).unwrap_err()
    );
    assert!(e.contains("in use by another render"), "{e}");
    assert!(e.contains(&std::process::id().to_string()), "{e}");
    assert!(frame_names(&dir).is_empty());
    drop(held);
    assert!(!dir.join(LOCK_FILE).exists());
    // a lock left by a process that is gone (no such pid) does not block
    std::fs::write(dir.join(LOCK_FILE), "4000000000\n").unwrap();
    assert_eq!(
        render(&scenario(2), &settings(&dir), None).unwrap().frames,
        2
    );
    assert!(!dir.join(LOCK_FILE).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_gif_is_streamed_with_a_bounded_number_of_frames_in_memory() {
    let dir = temp("gif");
    std::fs::create_dir_all(&dir).unwrap();
    let frames = dir.join("frames");
    let gif = dir.join("movie.gif");
    let s = RenderSettings {
        gif: Some(gif.clone()),
        ..settings(&frames)
    };
    let report = render(&scenario(24), &s, None).unwrap();
    assert_eq!(report.frames, 24);
    assert_eq!(gif_frames(&gif), 24);
    // the queue to the writer plus the frame being encoded and the one being pushed;
    // before streaming, all 24 were held until the end
    assert!(
        report.peak_frames_held >= 1 && report.peak_frames_held <= QUEUE_FRAMES + 2,
        "{} frames held at once",
        report.peak_frames_held
    );
    assert!(
        names(&dir).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gif_paths_are_checked_before_anything_is_rendered() {
    let dir = temp("gifcheck");
    std::fs::create_dir_all(&dir).unwrap();
    let frames = dir.join("frames");
    let cases: [(PathBuf, &str); 4] = [
        (dir.clone(), "is a folder"),
        (frames.join("inside.gif"), "inside the frame folder"),
        (dir.join("missing/x.gif"), "does not exist"),
        (dir.join("old.gif"), "exists (use --force"),
    ];
    std::fs::write(dir.join("old.gif"), "keep").unwrap();
    for (gif, expect) in cases {
        let _ = std::fs::remove_dir_all(&frames);
        let s = RenderSettings {
            gif: Some(gif.clone()),
            ..settings(&frames)
        };
        let e = render(&scenario(3), &s, None).unwrap_err().to_string();
        assert!(e.contains(expect), "{}: {e}", gif.display());
        assert!(frame_names(&frames).is_empty(), "{}", gif.display());
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("old.gif")).unwrap(),
        "keep"
    );
    // the scenario file itself is refused by the command line, even with --force
    let sc = dir.join("s.toml");
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/scenarios/si-video-3.toml"
        ),
        &sc,
    )
    .unwrap();
    let out = Command::new(BIN)
        .arg("render")
        .arg(&sc)
        .arg("--out")
        .arg(&frames)
        .arg("--gif")
        .arg(&sc)
        .arg("--force")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("scenario file itself"));
    assert!(std::fs::read_to_string(&sc).unwrap().contains("SI video 3"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_stopped_render_leaves_complete_frames_rows_and_gif() {
    let dir = temp("stop");
    std::fs::create_dir_all(&dir).unwrap();
    let frames = dir.join("frames");
    let gif = dir.join("movie.gif");
    let stop = CancelToken::new();
    let watcher = {
        let stop = stop.clone();
        let third = frames.join("frame_00002.png");
        std::thread::spawn(move || {
            let t = Instant::now();
            while !third.exists() && t.elapsed() < Duration::from_secs(60) {
                std::thread::sleep(Duration::from_millis(2));
            }
            stop.cancel();
        })
    };
    let s = RenderSettings {
        gif: Some(gif.clone()),
        ..settings(&frames)
    };
    let report = render(&scenario(33), &s, Some(stop)).unwrap();
    watcher.join().unwrap();
    assert!(report.interrupted);
    assert!(
        report.frames >= 3 && report.frames < 33,
        "{}",
        report.frames
    );
    let written = frame_names(&frames);
    assert_eq!(written.len(), report.frames);
    assert_eq!(data_rows(&frames).len(), report.frames);
    assert_eq!(gif_frames(&gif), report.frames);
    for f in &written {
        image::open(frames.join(f)).expect("every frame left is a whole PNG");
    }
    assert!(names(&frames).iter().all(|n| !n.starts_with('.')));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ctrl_c_stops_a_render_with_exit_130_and_complete_files() {
    let dir = temp("sigint");
    let child = Command::new(BIN)
        .args([
            "render",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/scenarios/hysteresis.toml"
            ),
            "--width",
            "320",
            "--height",
            "200",
            "--out",
        ])
        .arg(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !dir.join("frame_00002.png").exists() && t.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let sent = Instant::now();
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted after"), "{stderr}");
    assert!(
        sent.elapsed() < Duration::from_secs(20),
        "not prompt: {:?}",
        sent.elapsed()
    );
    let frames = frame_names(&dir);
    assert!(!frames.is_empty());
    assert_eq!(data_rows(&dir).len(), frames.len());
    assert!(
        names(&dir).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_interrupted_phase_keeps_the_previous_result() {
    let dir = temp("phase");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("phase.csv");
    std::fs::write(&out, "previous result\n").unwrap();
    // the default grid takes seconds: killed long before it finishes
    let mut child = Command::new(BIN)
        .arg("phase")
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "previous result\n",
        "the earlier file is untouched while the new one is computed"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous result\n");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// stderr and exit code of a command line that must fail.
fn fails(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn command_line_errors_name_the_problem_and_exit_non_zero() {
    let (code, e) = fails(&["solve", "--G", "-inf"]);
    assert_ne!(code, 0);
    assert!(e.contains("--G=-inf"), "{e}");
    let (code, e) = fails(&["solve", "--G", "2", "--alpha", "1"]);
    assert_eq!(code, 2);
    assert!(e.contains("alpha = 1") && e.contains("global"), "{e}");
    // the gain and the widths do not enter the global regime: an error, not ignored
    for (flag, value, named) in [
        ("--A", "-2", "A = -2"),
        ("--Ws", "0.3", "Ws = 0.3"),
        ("--Wa", "0.2", "Wa = 0.2"),
    ] {
        let (code, e) = fails(&["solve", "--regime", "global", "--G", "2", flag, value]);
        assert_eq!(code, 2, "{e}");
        assert!(e.contains(named) && e.contains("global"), "{e}");
    }
    let (code, e) = fails(&[
        "sweep", "--regime", "global", "--param", "A", "--from", "0", "--to", "1", "--steps", "3",
    ]);
    assert_eq!(code, 2, "{e}");
    assert!(e.contains("A does not enter the global regime"), "{e}");
    // a ramp of the gain in the global regime, and a NaN gain there (named as NaN first)
    let (code, e) = fails(&[
        "dynamics", "--regime", "global", "--G", "2", "--ramp", "A:1",
    ]);
    assert_ne!(code, 0, "{e}");
    assert!(e.contains("--ramp A") && e.contains("global"), "{e}");
    let (code, e) = fails(&["solve", "--regime", "global", "--A", "nan"]);
    assert_eq!(code, 2, "{e}");
    assert!(!e.contains("does not enter"), "{e}");
    // a global solve with the gain and widths left at 0 still runs
    common::elastica_ok(["solve", "--regime", "global", "--G", "2", "--alpha", "0.5"]);
    let (code, e) = fails(&["solve", "--bc", "free"]);
    assert_ne!(code, 0);
    assert!(e.contains("paper") && e.contains("moment"), "{e}");
    let (code, e) = fails(&["phase", "--along", "W"]);
    assert_ne!(code, 0);
    assert!(e.contains("G") && e.contains("gain"), "{e}");
    let (code, e) = fails(&["solve", "--N", "7"]);
    assert_ne!(code, 0);
    assert!(e.contains("[8, 2048]"), "{e}");
    let (code, e) = fails(&["bench", "--only", "no_such_case"]);
    assert_eq!(code, 2);
    assert!(
        e.contains("matches no case") && e.contains("mixed_A_sweep"),
        "{e}"
    );
    // every flag has a help line and enumerations list their values
    let help = common::elastica_ok(["phase", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("- mixed:") && help.contains("- nonlocal:"),
        "{help}"
    );
    let help = common::elastica_ok(["render", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    for flag in ["--width", "--height", "--fps", "--gif", "--force"] {
        let line = help
            .lines()
            .find(|l| l.trim_start().starts_with(flag))
            .unwrap();
        let documented = line.split_whitespace().count() > 2
            || help
                .lines()
                .skip_while(|l| !l.trim_start().starts_with(flag))
                .nth(1)
                .is_some_and(|l| !l.trim_start().starts_with("--"));
        assert!(documented, "{flag} has no help: {line}");
    }
}

#[test]
fn sweep_png_draws_the_branch_in_the_window_colours() {
    let dir = temp("sweeppng");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("branch.png");
    let csv = dir.join("branch.csv");
    common::elastica_ok(
        [
            "sweep", "--g", "8", "--ws", "0.22", "--param", "A", "--from", "0", "--to", "1.6",
            "--steps", "33", "--N", "64", "--png",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([
            png.display().to_string(),
            "--csv".into(),
            csv.display().to_string(),
        ]),
    );
    let img = image::open(&png).unwrap().to_rgba8();
    assert!(img.width() >= 1000 && img.height() >= 500);
    let near = |p: [u8; 4], c: [u8; 3]| (0..3).all(|i| (p[i] as i32 - c[i] as i32).abs() <= 12);
    let blue = img
        .pixels()
        .filter(|p| near(p.0, elastica::figures::BRANCH_RGB))
        .count();
    assert!(blue > 300, "branch-coloured pixels: {blue}");
    let distinct: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 30, "not blank");
    // the CSV beside it: 33 points, grid values exactly as typed
    let text = std::fs::read_to_string(&csv).unwrap();
    for typed in ["0.15,", "0.35,", "1.55,"] {
        assert!(
            text.lines().any(|l| l.starts_with(typed)),
            "{typed} in {text}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `elastica merge OUT` that must fail (exit 2); its message.
fn merge_error(out: &Path) -> String {
    let run = Command::new(BIN).arg("merge").arg(out).output().unwrap();
    assert_eq!(run.status.code(), Some(2));
    String::from_utf8_lossy(&run.stderr).into_owned()
}

#[test]
fn sharded_phase_parts_merge_into_the_unsharded_bytes() {
    let dir = temp("shard");
    std::fs::create_dir_all(&dir).unwrap();
    let grid = [
        "--G",
        "10:40:16",
        "--W",
        "0.2:0.4:3",
        "--AoverW",
        "-8:-16:5",
    ];
    let run = |extra: &[&str], out: &Path| {
        let mut args: Vec<String> = ["phase"]
            .iter()
            .chain(&grid)
            .map(|s| s.to_string())
            .collect();
        args.extend(extra.iter().map(|s| s.to_string()));
        args.push("--out".into());
        args.push(out.display().to_string());
        common::elastica_ok(args)
    };
    let full = dir.join("full.csv");
    run(&[], &full);
    let merged = dir.join("merged.csv");
    for k in 1..=3 {
        run(&["--shard", &format!("{k}/3")], &merged);
    }
    let part = |k: usize| dir.join(format!("merged.csv.part-{k}-of-3"));
    assert!(part(1).exists() && part(2).exists() && part(3).exists());
    assert!(!merged.exists(), "a shard writes only its part");
    common::elastica_ok(["merge".to_string(), merged.display().to_string()]);
    let bytes = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(bytes(&full), bytes(&merged));
    assert_eq!(
        bytes(&dir.join("full.lines.csv")),
        bytes(&dir.join("merged.lines.csv"))
    );
    // the diagram is not trivial: transitions of more than one kind, 15 lines
    let text = std::fs::read_to_string(&full).unwrap();
    assert!(text.lines().count() >= 4, "{text}");
    assert_eq!(
        std::fs::read_to_string(dir.join("full.lines.csv"))
            .unwrap()
            .lines()
            .count(),
        2 + 15
    );
    let merge_err = || merge_error(&merged);
    // a missing part is named
    let two = std::fs::read(part(2)).unwrap();
    std::fs::remove_file(part(2)).unwrap();
    let e = merge_err();
    assert!(
        e.contains("missing") && e.contains("merged.csv.part-2-of-3"),
        "{e}"
    );
    // a duplicated part (part 1 copied under part 2's name) is named
    std::fs::copy(part(1), part(2)).unwrap();
    let e = merge_err();
    assert!(
        e.contains("merged.csv.part-2-of-3") && e.contains("holds part 1 of 3"),
        "{e}"
    );
    // a line moved to another grid index is named
    let text = String::from_utf8(two.clone()).unwrap();
    let row = text.lines().find(|l| l.starts_with("L\t")).unwrap();
    let index: usize = row.split('\t').nth(1).unwrap().parse().unwrap();
    let moved = row.replacen(&format!("L\t{index}\t"), &format!("L\t{}\t", index + 3), 1);
    std::fs::write(part(2), text.replacen(row, &moved, 1)).unwrap();
    let e = merge_err();
    assert!(
        e.contains("merged.csv.part-2-of-3") && e.contains("is not at"),
        "{e}"
    );
    // a part cut short is named
    std::fs::write(part(2), &two[..two.len() - 20]).unwrap();
    let e = merge_err();
    assert!(e.contains("merged.csv.part-2-of-3"), "{e}");
    std::fs::write(part(2), &two).unwrap();
    // a stale part of another shard count
    std::fs::write(dir.join("merged.csv.part-1-of-2"), "x").unwrap();
    let e = merge_err();
    assert!(e.contains("different shard counts"), "{e}");
    std::fs::remove_file(dir.join("merged.csv.part-1-of-2")).unwrap();
    // a part of another diagram
    let other = dir.join("other.csv");
    let mut args: Vec<String> = [
        "phase",
        "--G",
        "10:40:16",
        "--W",
        "0.2:0.4:3",
        "--AoverW",
        "-8:-15:5",
        "--shard",
        "2/3",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(other.display().to_string());
    common::elastica_ok(args);
    std::fs::copy(dir.join("other.csv.part-2-of-3"), part(2)).unwrap();
    let e = merge_err();
    assert!(e.contains("different grid"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sharded_landscape_parts_merge_into_the_unsharded_bytes() {
    // two landscapes (G = 1 and 2) of 9 gains × 11 widths: 22 width lines in 3 shards
    let dir = temp("landscape-shard");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |extra: &[&str], out: &Path| {
        let mut args: Vec<String> = [
            "morph-landscape",
            "--G",
            "1,2",
            "--K",
            "0.5:2.5:9",
            "--W",
            "0:0.5:11",
            "--no-png",
        ]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect();
        args.push("--out".into());
        args.push(out.display().to_string());
        common::elastica_ok(args)
    };
    let full = dir.join("full");
    run(&[], &full);
    let merged = dir.join("merged");
    for k in 1..=3 {
        run(&["--shard", &format!("{k}/3")], &merged);
    }
    let part = |k: usize| dir.join(format!("merged.part-{k}-of-3"));
    assert!(!merged.exists(), "a shard writes only its part");
    let rows = |k: usize| {
        std::fs::read_to_string(part(k))
            .unwrap()
            .lines()
            .filter(|l| l.starts_with('P'))
            .count()
    };
    // lines dealt out in turn: 8, 7 and 7 width lines of 9 points
    assert_eq!([rows(1), rows(2), rows(3)], [72, 63, 63]);
    common::elastica_ok(["merge".to_string(), merged.display().to_string()]);
    for f in ["landscape.csv", "wstar.csv", "fit.json"] {
        let a = std::fs::read(full.join(f)).unwrap();
        assert_eq!(a, std::fs::read(merged.join(f)).unwrap(), "{f}");
        assert!(a.len() > 200, "{f} is nearly empty");
    }
    // the merge refined W* itself: the fit has interior minima for both G
    let fit = std::fs::read_to_string(merged.join("fit.json")).unwrap();
    assert_eq!(fit.matches("\"zeta\"").count(), 2, "{fit}");
    let merge_err = || merge_error(&merged);
    let two = std::fs::read(part(2)).unwrap();
    std::fs::remove_file(part(2)).unwrap();
    let e = merge_err();
    assert!(
        e.contains("missing") && e.contains("merged.part-2-of-3"),
        "{e}"
    );
    std::fs::copy(part(1), part(2)).unwrap();
    let e = merge_err();
    assert!(e.contains("holds part 1 of 3"), "{e}");
    // a line with a point missing (a row deleted, the end line kept): the next point
    // is then not where the grid puts it
    let text = String::from_utf8(two.clone()).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    let damaged = cut[..4]
        .iter()
        .chain(&cut[5..])
        .fold(String::new(), |s, l| s + l + "\n");
    std::fs::write(part(2), damaged).unwrap();
    let e = merge_err();
    assert!(
        e.contains("merged.part-2-of-3") && e.contains("point 1 of line 1 is not at"),
        "{e}"
    );
    std::fs::write(part(2), &two).unwrap();
    // a part of another landscape (different K axis)
    let other = dir.join("other");
    let mut args: Vec<String> = [
        "morph-landscape",
        "--G",
        "1,2",
        "--K",
        "0.5:2.4:9",
        "--W",
        "0:0.5:11",
        "--no-png",
        "--shard",
        "2/3",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(other.display().to_string());
    common::elastica_ok(args);
    std::fs::copy(dir.join("other.part-2-of-3"), part(2)).unwrap();
    let e = merge_err();
    assert!(e.contains("different grid"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `solve` says whether what it prints is stable: the sagging state just before the
/// fold at G = 30, A = −3.89, W_s = 0.3 is, with its leading growth rate (−0.467); the
/// JSON carries the same.
#[test]
fn solve_prints_the_stability_of_its_state() {
    let args = [
        "solve", "--G", "30", "--A", "-3.89", "--Ws", "0.3", "--N", "64",
    ];
    let out = common::elastica_ok(args);
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("stability"))
        .unwrap_or_else(|| panic!("no stability line in\n{text}"));
    assert!(line.contains("stable (leading growth rate -4.67"), "{line}");
    let mut json = args.to_vec();
    json.push("--json");
    let out = common::elastica_ok(json);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stability"]["unstable"].as_u64(), Some(0), "{v}");
    let leading = v["stability"]["leading"].as_f64().unwrap();
    assert!((leading + 0.4672).abs() < 1e-3, "{leading}");
    assert!((v["solution"]["kappa0"].as_f64().unwrap() + 3.1252).abs() < 1e-3);
}

/// Negative values after a space reach validation, which names the field; a closed
/// stderr (`2>&1 | head -1`) is not a panic: the exit code still says what happened.
#[test]
fn negative_values_are_named_and_a_closed_stderr_keeps_the_exit_code() {
    // the validators' own words (the argument parser's were "unexpected argument '-0'"
    // and "a value is required")
    for (args, field) in [
        (["--h", "-0.1"], "thickness h must lie in"),
        (["--stiffness", "-1"], "stiffness must be positive, got"),
        (
            ["--N", "-3"],
            "resolution must be an integer N or \"auto\", got",
        ),
    ] {
        let out = Command::new(BIN).arg("solve").args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(field) && err.contains(args[1]),
            "{args:?}: {err}"
        );
    }
    // an under-resolved grid (exit 2), its error written to a pipe closed at once (the
    // binary before this test panicked there, exit 101)
    let mut child = Command::new(BIN)
        .args(["solve", "--G", "50", "--N", "8"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(2), "{status:?}");
}

/// A sweep whose start lies beyond the fold of the branch connected to rest says so in
/// its summary and JSON (`start_off_rest`); one that starts on the branch has neither.
#[test]
fn a_sweep_started_beyond_a_fold_says_so_in_its_summary_and_json() {
    let run = |from: &str, json: bool| {
        let mut args = vec![
            "sweep", "--G", "20", "--Ws", "0.3", "--h", "0", "--param", "A", "--from", from,
            "--to", "-3.0", "--steps", "3",
        ];
        if json {
            args.push("--json");
        }
        String::from_utf8(common::elastica_ok(&args).stdout).unwrap()
    };
    let text = run("-3.5", false);
    assert!(
        text.contains("not on the branch connected to rest") && text.contains("A = -3.45267357"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&run("-3.5", true)).unwrap();
    assert_eq!(v["start_off_rest"]["param"], "A");
    let at = v["start_off_rest"]["value"].as_f64().unwrap();
    assert!((at + 3.45267358).abs() < 1e-6, "{at}");
    // the CSV (printed after the summary) carries it as a comment line
    assert!(
        text.contains("# start not connected to rest: the ramp's branch ended at A = -3.45267"),
        "{text}"
    );
    assert!(!run("-3.4", false).contains("connected to rest"));
    let v: serde_json::Value = serde_json::from_str(&run("-3.4", true)).unwrap();
    assert!(v.get("start_off_rest").is_none(), "{v}");
}

/// Without XDG_RUNTIME_DIR (a server, CI) a headless render succeeds without the Vulkan
/// loader's "error: XDG_RUNTIME_DIR is invalid or not set" line on stderr.
#[test]
fn a_headless_render_without_a_runtime_dir_prints_no_error_line() {
    let dir = temp("no-runtime-dir");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("branch.png");
    let out = Command::new(BIN)
        .env_remove("XDG_RUNTIME_DIR")
        .args([
            "sweep", "--param", "A", "--from", "0", "--to", "1", "--steps", "3", "--png",
        ])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(png.exists());
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--max-points` bounds an arclength sweep on a branch that snakes through ever more
/// folds (at automatic N its coils need ever larger grids: 400 points took 36 s); the
/// branch stops there, marked partial, its first fold found. Without --arclength the
/// flag is an error naming it.
#[test]
fn max_points_bounds_an_arclength_sweep_on_a_snaking_branch() {
    let out = common::elastica_ok(
        "sweep --param A --from 0 --to -3.5 --G 20 --Ws 0.3 --Wa 0.2 --h 0 --arclength \
         --steps 21 --max-points 60"
            .split_whitespace(),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(": 60 points, 0 not converged (partial)"),
        "{text}"
    );
    // the first fold, against an outside collocation solver's −3.3343758136
    assert!(
        text.contains("fold               at A = -3.33437581"),
        "{text}"
    );
    let rows = text
        .lines()
        .filter(|l| l.starts_with("-") || l.starts_with("0,"))
        .count();
    assert_eq!(rows, 60, "{text}");
    let args: Vec<&str> = "sweep --param A --from 0 --to -1 --max-points 5"
        .split_whitespace()
        .collect();
    let (code, e) = fails(&args);
    assert_eq!(code, 2);
    assert!(e.contains("--max-points 5"), "{e}");
}

/// The same snaking branch without a point bound: its folds close in on A ≈ −2.6954
/// from both sides (an outside collocation solver's first folds: −3.3343758136,
/// −2.5701613683, −2.7958493753), so the sweep stops with a "folds accumulate" event
/// whose bracket, the last two folds, holds every later fold (seen with
/// `--through-accumulating-folds`: 74 folds in 300 points, the last ones within
/// −2.69520 … −2.69559).
#[test]
fn an_arclength_sweep_stops_where_its_folds_accumulate() {
    let args = "sweep --param A --from 0 --to -3.5 --G 20 --Ws 0.3 --Wa 0.2 --h 0 --arclength \
                --steps 21 --json";
    let out = common::elastica_ok(args.split_whitespace());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let events = json["events"].as_array().unwrap();
    let folds: Vec<f64> = events
        .iter()
        .filter(|e| e["kind"] == "fold")
        .map(|e| e["value"].as_f64().unwrap())
        .collect();
    for (got, want) in folds
        .iter()
        .zip([-3.3343758136, -2.5701613683, -2.7958493753])
    {
        assert!((got - want).abs() < 1e-8, "fold {got} against {want}");
    }
    let last = events.last().unwrap();
    assert_eq!(last["kind"], "folds-accumulate", "{last}");
    assert_eq!(json["partial"], true);
    let (a, b) = (folds[folds.len() - 2], folds[folds.len() - 1]);
    let (lo, hi) = (a.min(b), a.max(b));
    assert!(lo < -2.69559 && -2.69520 < hi, "bracket {lo} … {hi}");
    assert!((last["value"].as_f64().unwrap() - 0.5 * (a + b)).abs() < 1e-12);
    // the state given is the last fold's, at its point
    let last_fold = events.iter().rfind(|e| e["kind"] == "fold").unwrap();
    assert_eq!(last["index"], last_fold["index"]);
    assert_eq!(last["kappa0"], last_fold["kappa0"]);
    assert!(
        last["note"].as_str().unwrap().contains("the last 11 folds"),
        "{last}"
    );
    assert!(
        folds.len() >= 11 && folds.len() < 30,
        "{} folds",
        folds.len()
    );
    // without the rule the sweep goes on through the later folds, to its point bound
    let on = common::elastica_ok(
        format!("{args} --through-accumulating-folds --max-points 120").split_whitespace(),
    );
    let json: serde_json::Value = serde_json::from_slice(&on.stdout).unwrap();
    let events = json["events"].as_array().unwrap();
    assert!(events.iter().all(|e| e["kind"] != "folds-accumulate"));
    let more = events.iter().filter(|e| e["kind"] == "fold").count();
    assert!(more > folds.len(), "{more} folds against {}", folds.len());
    let (code, e) = fails(&[
        "sweep",
        "--param",
        "A",
        "--from",
        "0",
        "--to",
        "-1",
        "--through-accumulating-folds",
    ]);
    assert_eq!(code, 2);
    assert!(e.contains("--through-accumulating-folds"), "{e}");
}

/// An event placed between two points (here a complex pair crossing the axis, found
/// between W_s = 0.10 and 0.08 on the README's example) is printed with both values, and
/// its κ0 and ỹ(1) are labelled as the second point's. Before, the summary said
/// "at Ws = 0.09", a value no point was solved at, beside the state at 0.08.
#[test]
fn an_event_between_two_points_names_both_and_whose_state_it_prints() {
    let args: Vec<&str> = "sweep --param Ws --from 0.5 --to 0.02 --steps 25 --G 20 --A -1.5 --h 0"
        .split(' ')
        .collect();
    let text = String::from_utf8(common::elastica_ok(&args).stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("stability change"))
        .unwrap_or_else(|| panic!("no stability change in\n{text}"));
    assert!(
        line.contains("between Ws = 0.1000000000 and 0.0800000000")
            && line.contains("growing modes 0 → 2"),
        "{line}"
    );
    // the state printed is the CSV's row at W_s = 0.08
    let header: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("Ws,"))
        .expect("CSV header")
        .split(',')
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let row: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("0.0"))
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|r| (r[0].parse::<f64>().unwrap() - 0.08).abs() < 1e-12)
        .expect("a row at W_s = 0.08");
    let kappa0: f64 = row[col("kappa0")].parse().unwrap();
    let tip_y: f64 = row[col("tip_y")].parse().unwrap();
    let shown = format!("(kappa0 {kappa0:.6}, tip_y {tip_y:.6} at Ws = 0.0800000000)");
    assert!(line.contains(&shown), "{line} lacks {shown}");
    // events at a point keep "at": the first change of N, at a solved value
    assert!(
        text.lines().any(|l| l.trim_start().starts_with("resolution")
            && l.contains("at Ws = 0.1400000000")),
        "{text}"
    );
    assert!(
        !text
            .lines()
            .any(|l| l.trim_start().starts_with("stability change")
                && l.contains(" at Ws = 0.0")
                && !l.contains("between")),
        "{text}"
    );
}

/// `equilibria` labels every state that is less than a resolved state of a real rod:
/// passing through itself, under-resolved on a fixed grid, penetrating where contact is
/// on. Before, it printed all of them as plain equilibria, "stable" or "unstable".
#[test]
fn equilibria_labels_what_each_state_is() {
    let run = |extra: &[&str]| {
        let mut args = vec!["equilibria", "--G", "20", "--Ws", "0.3", "--A", "-3.2"];
        args.extend_from_slice(extra);
        String::from_utf8(common::elastica_ok(&args).stdout).unwrap()
    };
    let line = |text: &str, kappa0: &str| {
        text.lines()
            .find(|l| l.trim_start().starts_with(kappa0))
            .unwrap_or_else(|| panic!("no state at κ0 = {kappa0} in\n{text}"))
            .to_string()
    };
    // contact off, fixed N = 32: the curled state is under-resolved and crosses itself
    let fixed = run(&["--h", "0", "--N", "32"]);
    let curled = line(&fixed, "2.52559357");
    assert!(
        curled.contains("UNDER-RESOLVED (tail 2.1e-8") && curled.contains("passes through itself"),
        "{curled}"
    );
    assert!(
        line(&fixed, "-3.70854983").ends_with("resolved, free"),
        "{fixed}"
    );
    assert!(fixed.contains("2 under-resolved at their N"), "{fixed}");
    // automatic resolution refines it (N = 64) and drops the label
    let auto = run(&["--h", "0"]);
    let curled = line(&auto, "2.52559534");
    assert!(
        !curled.contains("UNDER-RESOLVED") && curled.contains("(contact off): not a real rod"),
        "{curled}"
    );
    assert!(!auto.contains("under-resolved"), "{auto}");
    // contact on (h = 0.02): the curled roots the penalty holds are marked as such
    let contact = run(&[]);
    let held = contact
        .lines()
        .filter(|l| l.contains("penetrating (the penalty holds it"))
        .count();
    assert!(held >= 3, "{contact}");
    // the search's own touching roots say they were not compared with a finer grid
    let unchecked = contact
        .lines()
        .filter(|l| l.contains("touching") || l.contains("penetrating ("))
        .filter(|l| !l.contains("not compared with a finer grid"))
        .count();
    assert_eq!(unchecked, 0, "{contact}");
    assert!(contact.contains("not compared with a finer grid\" are the search's own roots"));
    // …and are not counted as under-resolved: their resolution is not known
    assert!(!contact.contains("under-resolved at their N"), "{contact}");
    let free = line(&contact, "-3.70854983");
    assert!(free.ends_with("resolved, free"), "{contact}");
    assert_eq!(
        contact
            .lines()
            .filter(|l| l.ends_with("resolved, free"))
            .count(),
        1,
        "{contact}"
    );
    // the JSON carries the same facts
    let json = run(&["--h", "0", "--N", "32", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let states = v.as_array().unwrap();
    let curled = states
        .iter()
        .find(|s| s["kappa0"].as_f64().unwrap() > 2.0)
        .unwrap();
    assert_eq!(curled["resolved"], false);
    assert_eq!(curled["self_intersecting"], true);
    assert_eq!(curled["touching"], false);
    assert!(curled["tail"].as_f64().unwrap() > 1e-9);
}

/// A touching point says how far it is from resolved and which stiffness holds it: the
/// coil after the snap at G = 30, W_s = 0.05 (tests/contact.rs follows it on finer grids)
/// in the sweep's CSV and JSON, and the coil at rest at G = 20, A = −3.6, W_s = 0.3 in
/// `solve --json` (resolved at N = 32 with a change of 7.8e-5, the contact tests' number).
#[test]
fn touching_points_carry_their_grid_change_and_stiffness() {
    let sweep = |json: bool| {
        let mut args = vec![
            "sweep",
            "--G",
            "30",
            "--Ws",
            "0.05",
            "--param",
            "A",
            "--from",
            "-1.3265306122448979",
            "--to",
            "-1.4285714285714286",
            "--steps",
            "2",
        ];
        if json {
            args.push("--json");
        }
        String::from_utf8(common::elastica_ok(&args).stdout).unwrap()
    };
    let csv = sweep(false);
    // (the events and warnings come first, then the table)
    let mut rows = csv.lines().skip_while(|l| !l.starts_with("A,kind,"));
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (change, stiffness, touching) = (col("grid_change"), col("stiffness"), col("touching"));
    let rows: Vec<Vec<&str>> = rows.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    // the free point: nothing to say
    assert_eq!(rows[0][touching], "false");
    assert_eq!((rows[0][change], rows[0][stiffness]), ("", ""));
    // the coil: under-resolved by a change of about 5e-4, held at 10⁹
    assert_eq!(rows[1][touching], "true");
    let d: f64 = rows[1][change].parse().unwrap();
    let k: f64 = rows[1][stiffness].parse().unwrap();
    assert!((1e-4..1e-3).contains(&d), "change {d:e}");
    assert!((k / 1e9 - 1.0).abs() < 1e-9, "stiffness {k:e}");
    let v: serde_json::Value = serde_json::from_str(&sweep(true)).unwrap();
    let coil = &v["points"][1];
    assert_eq!(coil["resolved"], false);
    assert!((coil["grid_change"].as_f64().unwrap() / d - 1.0).abs() < 1e-3);
    assert!((coil["stiffness"].as_f64().unwrap() / k - 1.0).abs() < 1e-12);
    // present, and null, for the free point (a missing key would read as null too)
    let free = v["points"][0].as_object().unwrap();
    for key in ["grid_change", "stiffness"] {
        assert!(
            free.get(key).is_some_and(|x| x.is_null()),
            "{key}: {free:?}"
        );
    }
    // the data.csv beside rendered frames carries the same cells (render: lavapipe)
    let dir = temp("grid-change");
    std::fs::create_dir_all(&dir).unwrap();
    let toml = dir.join("coil.toml");
    std::fs::write(
        &toml,
        "title = \"coil\"\nregime = \"mixed\"\nbc = \"paper\"\nresolution = \"auto\"\n\
         [params]\nG = 30.0\nWs = 0.05\nh = 0.02\n\
         [sweep]\nparam = \"A\"\nfrom = -1.3265306122448979\nto = -1.4285714285714286\nframes = 2\n",
    )
    .unwrap();
    let frames = dir.join("frames");
    common::elastica_ok([
        "render",
        toml.to_str().unwrap(),
        "--out",
        frames.to_str().unwrap(),
    ]);
    let data = std::fs::read_to_string(frames.join("data.csv")).unwrap();
    let mut lines = data.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &head[head.len() - 3..],
        ["contact_force", "grid_change", "stiffness"]
    );
    let last: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!(
        last[last.len() - 3..],
        rows[1][rows[1].len() - 3..],
        "data.csv against the sweep's CSV"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // solve: the resting coil, resolved at N = 32
    let out = common::elastica_ok(["solve", "--G", "20", "--A", "-3.6", "--Ws", "0.3", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v["solution"];
    assert_eq!(
        (s["N"].as_u64(), &s["resolved"]),
        (Some(32), &serde_json::Value::Bool(true))
    );
    let d = s["grid_change"].as_f64().unwrap();
    assert!((7.0e-5..8.5e-5).contains(&d), "change {d:e}");
}
