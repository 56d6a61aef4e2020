//! `mfprc study --robot FILE` on other bodies (issue 23): a structure's studies run embedded
//! and on a cluster with the same bytes, over the structure's own faces and nodes, with their
//! figures; what a structure lacks is refused naming the field.

mod support;

use support::studies::*;

fn robot(file: &str) -> String {
    format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"))
}

fn table(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// The triangular prism's faces study: one loop from rest on each of its 8 faces (not the
/// six-bar's 20), the same `study.csv` bytes embedded and on a cluster whose worker is
/// SIGKILLed mid-study.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_structures_faces_study_on_a_cluster_with_a_sigkilled_worker_matches_embedded() {
    let prism = robot("prism3.toml");
    let (_scratch, _c, _run, expected) = killed_worker_matches_embedded(
        "structure-faces",
        &["faces", "--robot", &prism],
        8,
        &["attractors.png", "attractors.svg"],
        &[],
    )
    .await;
    let rows = table(&String::from_utf8_lossy(&expected));
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    let faces: Vec<&str> = rows[1..].iter().map(|r| r[col("face")].as_str()).collect();
    assert_eq!(faces, ["1", "2", "3", "4", "5", "6", "7", "8"]);
    for r in &rows[1..] {
        let bottom = &r[col("final_bottom_face")];
        assert!(
            bottom.is_empty() || (1..=8).contains(&bottom.parse::<u8>().unwrap()),
            "{r:?}"
        );
    }
}

/// Drives, stiffness maps, parameter sweeps, pushes and Lyapunov exponents on the square
/// prism, embedded: each writes its rows and figures; the touch windows have one rate per
/// node of the prism, and every exponent comes out.
#[test]
fn a_structures_studies_run_embedded_with_their_figures() {
    let scratch = support::Scratch::new("structure-studies");
    let prism = robot("prism4.toml");
    let short = ["--train-steps", "300", "--steps", "400", "--robot", &prism];
    let cases: [(&[&str], usize, &str); 6] = [
        (
            &[
                "basin",
                "--grid",
                "2",
                "--drive-steps",
                "200",
                "--drive-face",
                "12",
            ],
            4,
            "basin.png",
        ),
        (
            &[
                "touch",
                "--grid",
                "2",
                "--drive-steps",
                "300",
                "--touch-windows",
                "0..100,200..300",
            ],
            4,
            "touch.png",
        ),
        (&["stiffness", "--grid", "2"], 8, "stiffness.png"),
        (
            &[
                "sweep",
                "--param",
                "gravity",
                "--range",
                "7,9.81,2.81",
                "--faces",
                "1,6",
            ],
            4,
            "sweep.png",
        ),
        (&["switch", "--push", "100:7:0.5,0,0.3"], 2, "switch.png"),
        (
            &[
                "lyapunov",
                "--lyapunov-steps",
                "200",
                "--perturbations",
                "2",
                "--drive-steps",
                "300",
            ],
            4,
            "lyapunov.png",
        ),
    ];
    for (kind, jobs, figure) in cases {
        let out = scratch.path(kind[0]);
        let mut args: Vec<&str> = kind.to_vec();
        args.extend(short);
        args.extend(["--out", out.to_str().unwrap()]);
        study(&args);
        let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
        assert_eq!(csv.lines().count(), jobs + 1, "{kind:?}: {csv}");
        assert!(out.join(figure).is_file(), "{kind:?}: {figure}");
        let subject = std::fs::read(out.join("subject.subject")).unwrap();
        let subject = mfprc_attractor::Subject::decode(&subject).unwrap();
        assert_eq!(subject.faces_and_nodes(), (12, 8));
    }
    // A job of the finished basin study replays, drawn from the prism's topology.
    let page = scratch.path("basin.html");
    let out = scratch.path("basin");
    let mut args = vec![
        "basin",
        "--grid",
        "2",
        "--drive-steps",
        "200",
        "--drive-face",
        "12",
    ];
    args.extend(short);
    args.extend([
        "--out",
        out.to_str().unwrap(),
        "--replay-job",
        "3",
        "--replay",
    ]);
    args.push(page.to_str().unwrap());
    study(&args);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("\"nodes\":8") && html.contains("drive u(p = 1, q = 1)"));
    let touch: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(scratch.path("touch").join("study.json")).unwrap(),
    )
    .unwrap();
    let windows = &touch["rows"][0]["result"]["drive_touch"];
    assert_eq!(windows.as_array().unwrap().len(), 2, "{touch}");
    assert_eq!(windows[0]["rates"].as_array().unwrap().len(), 8);
    let lyapunov = std::fs::read_to_string(scratch.path("lyapunov").join("lyapunov.csv")).unwrap();
    let rows = table(&lyapunov);
    assert_eq!(rows.len(), 5, "{lyapunov}");
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    let (of, exponent) = (col("of"), col("exponent_per_s"));
    // The drives always come out; a closed loop of this short training may diverge first.
    let drives: Vec<f64> = rows[1..]
        .iter()
        .filter(|r| r[of] == "drive")
        .map(|r| r[exponent].parse().unwrap_or_else(|_| panic!("{lyapunov}")))
        .collect();
    assert_eq!(drives.len(), 2, "{lyapunov}");
    assert!(drives.iter().all(|e| e.is_finite()), "{lyapunov}");
}

/// The 12-bar's faces beyond the six-bar's 20 are faces of its own: accepted, run, and
/// checked against its 44.
#[test]
fn the_twelve_bars_faces_beyond_twenty_are_its_own() {
    let scratch = support::Scratch::new("structure-twelve");
    let twelve = robot("twelve-bar.toml");
    let out = scratch.path("faces");
    let short = ["--train-steps", "300", "--steps", "300", "--robot", &twelve];
    let mut args = vec!["faces", "--faces", "30,44"];
    args.extend(short);
    args.extend(["--out", out.to_str().unwrap()]);
    let output = study(&args);
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let rows = table(&csv);
    let col = rows[0].iter().position(|h| h == "face").unwrap();
    assert_eq!([&rows[1][col], &rows[2][col]], ["30", "44"]);
    // Its cost estimate is scaled by its own step cost, timed against the six-bar's (a
    // timing, so only its presence is asserted; docs/bodies.md has the measured rates).
    let stderr = String::from_utf8_lossy(&output.stderr);
    let ratio: f64 = stderr
        .split("physics steps cost ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(ratio.is_finite() && ratio > 0.0, "{stderr}");
    let mut args = vec!["faces", "--faces", "45"];
    args.extend(short);
    let bad = scratch.path("bad");
    args.extend(["--out", bad.to_str().unwrap()]);
    assert_study_refused(&args, "must be a face label in 1..=44, got 45");
}

/// What a structure lacks is refused before anything runs, naming the field.
#[test]
fn a_structures_study_refuses_what_its_body_lacks() {
    let scratch = support::Scratch::new("structure-refusals");
    let prism = robot("prism3.toml");
    let short = ["--train-steps", "300", "--steps", "400", "--robot", &prism];
    let refused = |kind: &[&str], needle: &str| {
        let out = scratch.path(kind[0]);
        let mut args: Vec<&str> = kind.to_vec();
        args.extend(short);
        args.extend(["--out", out.to_str().unwrap()]);
        assert_study_refused(&args, needle);
        assert!(!out.join("study.csv").exists(), "{kind:?} ran");
    };
    refused(&["faces", "--faces", "1,9"], "study.faces[1]");
    refused(
        &["basin", "--drive-face", "9", "--grid", "2"],
        "study.drive_face",
    );
    refused(&["switch", "--push", "100:6:1,0,0"], "pushes[0].node");
    refused(&["lyapunov", "--drive-face", "9"], "study.drive_face");
}
