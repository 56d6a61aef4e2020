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

#[test]
fn evolve_writes_figures_and_any_candidate_reproduces_bit_for_bit() {
    let dir = temp_dir("evolve-figures");
    let spec = dir.join("spec.toml");
    std::fs::write(
        &spec,
        "[evolution]\npopulation_size = 4\ngenerations = 2\n\
         [evaluation]\nkind = \"mfprc\"\nopen_loop_steps = 300\nclosed_loop_steps = 300\n",
    )
    .unwrap();
    let out = dir.join("evolve");
    let run = mfprc(&[
        "evolve",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for stem in ["objectives", "hypervolume", "front", "genes"] {
        for ext in ["png", "svg"] {
            let path = out.join(format!("{stem}.{ext}"));
            assert!(
                std::fs::metadata(&path).is_ok_and(|m| m.len() > 1000),
                "{} is missing or empty",
                path.display()
            );
        }
    }
    let results: serde_json::Value =
        serde_json::from_str(&text(&out.join("results.json"))).unwrap();
    let front: Vec<u64> = results["pareto_front"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["id"].as_u64().unwrap())
        .collect();
    assert!(!front.is_empty());
    for id in &front {
        assert!(out.join(format!("phenotypes/candidate-{id}.json")).exists());
    }
    assert!(text(&out.join("phenotypes/config.toml")).contains("open_loop_steps = 300"));
    // Every evaluated candidate (cache hits included) reproduces its stored objectives.
    let ids: Vec<u64> = results["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| !e["objectives"].is_null())
        .map(|e| e["candidate_id"].as_u64().unwrap())
        .collect();
    assert_eq!(ids.len(), 12);
    // Cache hits show the diagnostics (hence the classes) of the evaluation they came from.
    let evaluations = results["evaluations"].as_array().unwrap();
    assert!(
        evaluations.iter().any(|e| e["cached"] == true),
        "this run has a cache hit"
    );
    for e in results["evaluations"].as_array().unwrap() {
        assert!(
            e["classes"]
                .as_array()
                .is_some_and(|c| c.iter().all(|x| x.is_string())),
            "candidate {} (cached: {}) has no classes",
            e["candidate_id"],
            e["cached"]
        );
    }
    for id in ids.iter().step_by(3).chain(front.iter().take(1)) {
        let rep = dir.join(format!("rep-{id}"));
        let run = mfprc(&[
            "reproduce",
            "--from",
            &format!("{}:{id}", out.display()),
            "--out",
            rep.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&run.stdout);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(stdout.contains("reproduced bit for bit"), "{id}: {stdout}");
        let summary: serde_json::Value =
            serde_json::from_str(&text(&rep.join("summary.json"))).unwrap();
        assert_eq!(summary["from"]["reproduced_bit_for_bit"], true);
        assert_eq!(
            summary["config"]["open_loop_steps"], 300,
            "the run's own config"
        );
    }
    // Overriding the procedure says why the numbers differ.
    let run = mfprc(&[
        "reproduce",
        "--from",
        &format!("{}:{}", out.display(), front[0]),
        "--steps",
        "200",
        "--out",
        dir.join("rep-short").to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("differ") && stdout.contains("expected"),
        "{stdout}"
    );
    let run = mfprc(&["reproduce", "--from", &format!("{}:999", out.display())]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("has no candidate 999"));
}
