//! The 3D replay in a real browser: `mfprc simulate` and `mfprc reproduce --replay` write a
//! self-contained page, and headless Chromium opens it from file://, plays it (time
//! advances), logs no errors, and draws a robot (a screenshot that is not blank).
//!
//! Needs Chromium: `bash tests/run.sh` (the README's test command) installs it; set
//! `MFPRC_CHROMIUM` to use another binary.

mod support;

use std::process::Command;

use support::browser::*;
use support::*;

fn mfprc(args: &[&str]) -> String {
    let out = Command::new(MFPRC).args(args).output().expect("mfprc runs");
    assert!(
        out.status.success(),
        "mfprc {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn a_replay_plays_in_a_real_browser() {
    let scratch = Scratch::new("replay");
    let page = scratch.path("sim.html");
    let csv = scratch.path("sim.csv");
    let stdout = mfprc(&[
        "simulate",
        "--steps",
        "3000",
        "--out",
        csv.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
    ]);
    assert!(stdout.contains("wrote replay"), "{stdout}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("id=\"segment-0\"") && html.contains("The MIT License"));

    // Playing at 4x for 3 s of virtual time: the page shows many frames and no error.
    let (dom, stderr) = browse(&scratch, &file_url(&page, "speed=4"), 3000, &["--dump-dom"]);
    assert!(
        dom.contains("data-ready=\"1\""),
        "the player did not start:\n{stderr}"
    );
    assert!(!dom.contains("data-error"), "the player failed: {dom}");
    let attribute = |name: &str| -> u64 {
        dom.split(&format!("{name}=\""))
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in the DOM:\n{dom}"))
    };
    // Headless Chromium runs few animation frames in virtual time; each moves the clock on.
    let (shown, frame) = (attribute("data-frames-shown"), attribute("data-frame"));
    assert!(
        shown >= 2 && frame > 0,
        "time did not advance: {shown} frames shown, at frame {frame}"
    );
    assert_eq!(console_errors(&stderr), Vec::<&str>::new());

    // Paused at t = 20 s: a screenshot with the robot, the floor and the plot in it.
    let shot = scratch.path("sim.png");
    let (_, stderr) = browse(
        &scratch,
        &file_url(&page, "t=20&play=0"),
        2000,
        &[&format!("--screenshot={}", shot.display())],
    );
    assert!(shot.is_file(), "no screenshot:\n{stderr}");
    let colours = distinct_colours(&shot);
    assert!(
        colours > 200,
        "a blank-looking screenshot: {colours} colours"
    );
}

/// Any topology plays: a structure's replays (the square prism: 4 bars, 12 cables, 8 nodes),
/// of `simulate` and of `reproduce`'s four loops; the latter starts, advances, logs no error
/// and draws the robot.
#[test]
fn a_structures_replay_plays_in_a_real_browser() {
    let scratch = Scratch::new("replay-structure");
    let page = scratch.path("prism4.html");
    let csv = scratch.path("prism4.csv");
    let robot = format!("{}/../../robots/prism4.toml", env!("CARGO_MANIFEST_DIR"));
    let stdout = mfprc(&[
        "simulate",
        "--robot",
        &robot,
        "--steps",
        "2000",
        "--out",
        csv.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
    ]);
    assert!(stdout.contains("wrote replay"), "{stdout}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("\"nodes\":8"),
        "the page carries the topology"
    );
    let out = scratch.path("reproduce");
    let stdout = mfprc(&[
        "reproduce",
        "--robot",
        &robot,
        "--steps",
        "500",
        "--out",
        out.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
    ]);
    assert!(stdout.contains("in 4 segments"), "{stdout}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("\"nodes\":8") && html.contains("closed loop B"));
    let (dom, stderr) = browse(&scratch, &file_url(&page, "speed=4"), 3000, &["--dump-dom"]);
    assert!(
        dom.contains("data-ready=\"1\""),
        "the player did not start:\n{stderr}"
    );
    assert!(!dom.contains("data-error"), "the player failed: {dom}");
    assert_eq!(console_errors(&stderr), Vec::<&str>::new());
    let shot = scratch.path("prism4.png");
    let (_, stderr) = browse(
        &scratch,
        &file_url(&page, "t=10&play=0"),
        2000,
        &[&format!("--screenshot={}", shot.display())],
    );
    assert!(shot.is_file(), "no screenshot:\n{stderr}");
    let colours = distinct_colours(&shot);
    assert!(
        colours > 200,
        "a blank-looking screenshot: {colours} colours"
    );
}

#[test]
fn reproduce_writes_a_replay_of_all_four_loops() {
    let scratch = Scratch::new("replay-reproduce");
    let out = scratch.path("repro");
    let page = scratch.path("r.html");
    let stdout = mfprc(&[
        "reproduce",
        "--steps",
        "1000",
        "--out",
        out.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
        "--replay-every",
        "1",
    ]);
    assert!(
        stdout.contains("4000 frames in 4 segments"),
        "a frame per control step of 2 x (1000 + 1000): {stdout}"
    );
    let html = std::fs::read_to_string(&page).unwrap();
    for name in [
        "open loop A",
        "open loop B",
        "closed loop A",
        "closed loop B",
    ] {
        assert!(html.contains(name), "{name} missing");
    }
    // The closed loop B segment opens and shows its outputs.
    let (dom, stderr) = browse(
        &scratch,
        &file_url(&page, "segment=3&t=5&play=0"),
        2000,
        &["--dump-dom"],
    );
    assert!(dom.contains("data-segment=\"3\""), "{dom}\n{stderr}");
    assert!(dom.contains("<b>closed loop B</b>"), "{dom}");
    assert_eq!(console_errors(&stderr), Vec::<&str>::new());
}

#[test]
fn a_study_job_replays_with_its_drive() {
    let scratch = Scratch::new("replay-study");
    let out = scratch.path("basin");
    let page = scratch.path("job.html");
    let stdout = mfprc(&[
        "study",
        "basin",
        "--grid",
        "2",
        "--drive-steps",
        "400",
        "--train-steps",
        "300",
        "--steps",
        "600",
        "--out",
        out.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
        "--replay-job",
        "3",
    ]);
    assert!(
        stdout.contains("500 frames in 2 segments"),
        "the drive and the closed loop, every 2nd step: {stdout}"
    );
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("drive u(p = 1, q = 1)") && html.contains("closed loop"));
    let (dom, stderr) = browse(
        &scratch,
        &file_url(&page, "segment=1&play=0"),
        2000,
        &["--dump-dom"],
    );
    assert!(dom.contains("<b>closed loop</b>"), "{dom}\n{stderr}");
    assert_eq!(console_errors(&stderr), Vec::<&str>::new());
    // A job the study does not have is refused before anything runs.
    let bad = Command::new(MFPRC)
        .args([
            "study",
            "basin",
            "--grid",
            "2",
            "--replay",
            "x.html",
            "--replay-job",
            "4",
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--replay-job 4"));
}
