//! `mfprc structure` on the shipped bodies (issue 23): each robot file's [structure] is
//! checked, its form found and drawn, and `mfprc simulate` drives it; a bad one is refused
//! naming the field; and a training plan runs on each.

use std::process::Command;

const MFPRC: &str = env!("CARGO_BIN_EXE_mfprc");

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mfprc-structure-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_shipped_bodies_find_their_forms_and_draw_them() {
    let root = env!("CARGO_MANIFEST_DIR").to_string() + "/../..";
    for (file, faces) in [
        ("robots/prism3.toml", 8),
        ("robots/prism4.toml", 12),
        ("robots/twelve-bar.toml", 44),
    ] {
        let out = scratch(file.trim_start_matches("robots/"));
        let done = Command::new(MFPRC)
            .current_dir(&root)
            .args(["structure", file, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&done.stdout);
        assert!(
            done.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&done.stderr)
        );
        assert!(
            stdout.contains(&format!("faces              {faces} ")),
            "{stdout}"
        );
        let form: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("form.json")).unwrap()).unwrap();
        assert_eq!(form["faces"].as_array().unwrap().len(), faces);
        assert!(
            form["cable_tensions"]
                .as_array()
                .unwrap()
                .iter()
                .all(|t| t.as_f64().unwrap() > 0.0)
        );
        for figure in ["structure.png", "structure.svg"] {
            assert!(
                std::fs::metadata(out.join(figure)).unwrap().len() > 5_000,
                "{figure}"
            );
        }
        // A training plan runs on it too, at its own reservoir dimension.
        let done = Command::new(MFPRC)
            .current_dir(&root)
            .args([
                "reproduce",
                "--robot",
                file,
                "--plan",
                "plans/paper.toml",
                "--steps",
                "100",
                "--out",
            ])
            .arg(out.join("reproduce"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(0), "{stderr}");
        assert!(out.join("reproduce/checks.csv").is_file());
    }
}

/// `mfprc simulate --robot` drives a structure: its CSV has a reservoir column per cable
/// length and rate, its summary a touch rate per node and a face of its hull.
#[test]
fn simulate_drives_a_structure_from_its_file() {
    let root = env!("CARGO_MANIFEST_DIR").to_string() + "/../..";
    for (file, cables, nodes, faces) in [
        ("robots/prism3.toml", 9, 6, 8),
        ("robots/prism4.toml", 12, 8, 12),
        ("robots/twelve-bar.toml", 36, 24, 44),
    ] {
        let out = scratch(&format!("simulate-{}", file.trim_start_matches("robots/")));
        let done = Command::new(MFPRC)
            .current_dir(&root)
            .args([
                "simulate", "--steps", "600", "--window", "300", "--face", "2",
            ])
            .args(["--robot", file, "--out"])
            .arg(out.join("drive.csv"))
            .arg("--summary-json")
            .arg(out.join("summary.json"))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&done.stdout);
        assert!(
            done.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&done.stderr)
        );
        assert!(stdout.contains(&format!(" of {faces} (nodes ")), "{stdout}");
        let csv = std::fs::read_to_string(out.join("drive.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        assert_eq!(header.len(), 9 + 2 * cables, "{file}");
        assert_eq!(*header.last().unwrap(), format!("r{}", 2 * cables));
        assert_eq!(csv.lines().count(), 601);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["start_face"], 2);
        assert_eq!(summary["touch_rates"].as_array().unwrap().len(), nodes);
        assert!(summary["diverged"].is_null());
        assert!(summary["physics_steps_per_s"].as_f64().unwrap() > 0.0);
        // A face the hull does not have is refused with the faces it has.
        let done = Command::new(MFPRC)
            .current_dir(&root)
            .args(["simulate", "--steps", "5", "--face", "50", "--robot", file])
            .arg("--out")
            .arg(out.join("x.csv"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(&format!(
                "--face 50 is not one of {file}'s faces 1..={faces}"
            )),
            "{stderr}"
        );
    }
}

#[test]
fn a_bad_structure_is_refused_naming_the_field() {
    let out = scratch("bad");
    let file = out.join("bad.toml");
    std::fs::write(
        &file,
        "[structure]\nbars = [{ nodes = [0, 1] }, { nodes = [2, 3] }, { nodes = [4, 5] }]\n\
         cables = [{ nodes = [0, 0] }]\nactuators = [{ nodes = [0, 3] }]\n",
    )
    .unwrap();
    let done = Command::new(MFPRC)
        .arg("structure")
        .arg(&file)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("`structure.cables[0].nodes` joins node 0 to itself"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `mfprc reproduce --robot` and `mfprc evolve --robot` run the paper's procedure on a
/// structure: a readout of its own dimension, objectives, a finished evolution with a front
/// whose candidates reproduce bit for bit.
#[test]
fn reproduce_and_evolve_run_on_a_structure() {
    let root = env!("CARGO_MANIFEST_DIR").to_string() + "/../..";
    let out = scratch("pipeline");
    let done = Command::new(MFPRC)
        .current_dir(&root)
        .args([
            "reproduce",
            "--robot",
            "robots/prism4.toml",
            "--steps",
            "600",
            "--out",
        ])
        .arg(out.join("reproduce"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        done.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(
        stdout.contains("robots/prism4.toml: 4 bars, 12 cables (24 reservoir channels)"),
        "{stdout}"
    );
    assert!(stdout.contains("F1 = "), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reproduce/summary.json")).unwrap())
            .unwrap();
    let weights = &summary["evaluation"]["readout"]["readout"]["weights"];
    assert_eq!(weights[0].as_array().unwrap().len(), 24);
    assert_eq!(
        summary["config"]["structure"]["cables"]
            .as_array()
            .unwrap()
            .len(),
        12
    );
    // The series: open loops from step 0, closed loops from step T, one row per step, in
    // the six-bar's schema with the body's channels (r13 is the first cable's rate).
    let header = "step,time_s,d1,d2,u1,u2,y1,y2,com_x,com_y,com_z,r1,r2,r3,r4,r13,r14,r15,r16";
    for (name, first) in [("open_loop_b.csv", "0,"), ("closed_loop_a.csv", "600,")] {
        let csv = std::fs::read_to_string(out.join("reproduce").join(name)).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some(header), "{name}");
        assert!(lines.next().unwrap().starts_with(first), "{name}");
        assert_eq!(csv.lines().count(), 601, "{name}");
    }
    // ...and the six-bar's figures, drawn from the body's own channels.
    for figure in ["phase_plane.png", "com_path.svg"] {
        assert!(out.join("reproduce").join(figure).is_file(), "{figure}");
    }
    // --all-channels: every cable's length and rate in the open loops, the same values as the
    // default columns (the first 100 steps of a shorter run are the same simulation).
    let done = Command::new(MFPRC)
        .current_dir(&root)
        .args([
            "reproduce",
            "--robot",
            "robots/prism4.toml",
            "--steps",
            "100",
        ])
        .args(["--all-channels", "--out"])
        .arg(out.join("all-channels"))
        .output()
        .unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let columns = |file: &std::path::Path| -> Vec<(String, String)> {
        let csv = std::fs::read_to_string(file).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap().split(',').map(String::from);
        let row = lines.nth(50).unwrap().split(',').map(String::from);
        header.zip(row).collect()
    };
    let all = columns(&out.join("all-channels/open_loop_a.csv"));
    let names: Vec<&str> = all.iter().skip(11).map(|(name, _)| name.as_str()).collect();
    let expected: Vec<String> = (1..=24).map(|c| format!("r{c}")).collect();
    assert_eq!(names, expected);
    for (name, value) in columns(&out.join("reproduce/open_loop_a.csv")) {
        let same = all.iter().find(|(n, _)| *n == name).unwrap();
        assert_eq!(&same.1, &value, "{name} at step 50");
    }

    let done = Command::new(MFPRC)
        .current_dir(&root)
        .args([
            "evolve",
            "--robot",
            "robots/prism3.toml",
            "--population",
            "4",
        ])
        .args([
            "--generations",
            "1",
            "--steps",
            "300",
            "--workers",
            "2",
            "--out",
        ])
        .arg(out.join("evolve"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        done.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(stdout.contains("finished at generation 1/1"), "{stdout}");
    let front = std::fs::read_to_string(out.join("evolve/front.csv")).unwrap();
    let id = front
        .lines()
        .nth(1)
        .expect("a front member")
        .split(',')
        .next()
        .unwrap();
    // Its candidates come back bit for bit from the run's own config and structure.
    let done = Command::new(MFPRC)
        .current_dir(&root)
        .arg("reproduce")
        .arg("--from")
        .arg(format!("{}:{id}", out.join("evolve").display()))
        .arg("--out")
        .arg(out.join("candidate"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(done.status.success(), "{stdout}");
    assert!(stdout.contains("reproduced bit for bit"), "{stdout}");
    // Longer closed loops from the same training: the check that both attractors hold.
    let done = Command::new(MFPRC)
        .current_dir(&root)
        .arg("reproduce")
        .arg("--from")
        .arg(format!("{}:{id}", out.join("evolve").display()))
        .args(["--closed-loop-steps", "900", "--out"])
        .arg(out.join("longer"))
        .output()
        .unwrap();
    assert!(done.status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("longer/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["config"]["open_loop_steps"], 300);
    for k in 0..2 {
        let steps = summary["evaluation"]["closed_loop"][k]["steps"]
            .as_u64()
            .unwrap();
        // All 900, unless the loop diverged on the way.
        assert!(
            steps <= 900 && summary["config"]["closed_loop_steps"] == 900,
            "{steps}"
        );
    }
}
