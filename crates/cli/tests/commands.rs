//! The `mfprc` commands as a user runs them: real processes, files on disk.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mfprc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mfprc"))
        .args(args)
        .output()
        .expect("mfprc runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mfprc-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn simulate_is_bit_identical_across_processes() {
    let dir = temp_dir("simulate");
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    for out in [&a, &b] {
        let run = mfprc(&[
            "simulate",
            "--steps",
            "300",
            "--window",
            "100",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let stdout = String::from_utf8_lossy(&run.stdout);
        assert!(stdout.contains("physics steps/s"), "{stdout}");
    }
    let (a, b) = (text(&a), text(&b));
    assert_eq!(a, b);
    let lines: Vec<&str> = a.lines().collect();
    assert_eq!(lines.len(), 301);
    assert_eq!(lines[0].split(',').count(), 9 + 48);
}

#[test]
fn simulate_rejects_bad_input_with_a_clear_message() {
    let dir = temp_dir("bad");
    let robot = dir.join("robot.toml");
    std::fs::write(&robot, "[passive]\nstiffness = 375.0\ndampnig = 1.0\n").unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["simulate", "--face", "21"], "21"),
        (&["simulate", "--target", "c"], "a or b"),
        (&["simulate", "--lissajous", "1,2,3"], "8 numbers"),
        (&["simulate", "--robot", robot.to_str().unwrap()], "dampnig"),
    ];
    for (args, expected) in cases {
        let run = mfprc(args);
        assert!(!run.status.success(), "{args:?} should fail");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn reproduce_writes_summary_series_and_figures() {
    let dir = temp_dir("reproduce");
    let run = mfprc(&[
        "reproduce",
        "--steps",
        "400",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&text(&dir.join("summary.json"))).unwrap();
    let fitness = &summary["evaluation"]["fitness"];
    for key in ["locomotion", "behavior_difference", "reconstruction"] {
        assert!(
            fitness[key].as_f64().unwrap().is_finite(),
            "{key}: {fitness}"
        );
    }
    assert_eq!(summary["config"]["open_loop_steps"], 400);
    for file in [
        "open_loop_a.csv",
        "open_loop_b.csv",
        "closed_loop_a.csv",
        "closed_loop_b.csv",
        "output_a.png",
        "output_b.svg",
        "phase_plane.png",
        "com_path.svg",
        "reservoir_a.png",
    ] {
        let len = std::fs::metadata(dir.join(file))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 1000, "{file}: {len} bytes");
    }
    assert_eq!(text(&dir.join("closed_loop_a.csv")).lines().count(), 401);
}
