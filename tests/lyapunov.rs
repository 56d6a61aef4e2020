//! The `lyapunov` study end to end (`mfprc study lyapunov`): the same `study.csv`,
//! `lyapunov.csv` and `lyapunov-running.csv` bytes embedded and on a coordinator with two
//! workers, one SIGKILLed mid-study; its rows are the trained states then the training
//! drives; `--of DIR` measures an earlier study's distinct attractors; bad flags are clear
//! errors.

mod support;

use support::studies::*;

fn table(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

const MEASURE: &[&str] = &[
    "--lyapunov-steps",
    "200",
    "--renormalise-every",
    "50",
    "--perturbations",
    "2",
    "--drive-steps",
    "300",
];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lyapunov_on_a_cluster_with_a_sigkilled_worker_matches_embedded() {
    let mut args = vec!["lyapunov"];
    args.extend(MEASURE);
    let (scratch, _c, _run_id, _) = killed_worker_matches_embedded(
        "lyapunov",
        &args,
        4,
        &["lyapunov.png", "lyapunov.svg"],
        &["lyapunov.csv", "lyapunov-running.csv"],
    )
    .await;
    let rows = table(&std::fs::read_to_string(scratch.path("embedded/lyapunov.csv")).unwrap());
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    let starts: Vec<&str> = rows[1..].iter().map(|r| r[col("start")].as_str()).collect();
    assert_eq!(starts, ["s_A^I", "s_B^I", "drive d_A", "drive d_B"]);
    let of: Vec<&str> = rows[1..].iter().map(|r| r[col("of")].as_str()).collect();
    assert_eq!(of, ["closed_loop", "closed_loop", "drive", "drive"]);
    for r in &rows[1..3] {
        assert!(r[col("catalog")].starts_with('#'), "{r:?}");
    }
    // Each direction's running values, up to the 200 steps (2 s).
    let running =
        table(&std::fs::read_to_string(scratch.path("embedded/lyapunov-running.csv")).unwrap());
    assert_eq!(
        running.len(),
        1 + 4 * 2 * 4,
        "4 jobs, 2 directions, 4 renormalisations"
    );

    // `--of` the faces of a short study: one closed loop per distinct attractor, then the
    // two drives.
    // Both filed in one catalogue: each attractor is named by the subject's catalogue (these
    // short irregular loops need not match their sources: the measurement runs on after the
    // loop, and the tail it is matched by moves with it).
    let faces = scratch.path("faces");
    let catalog = scratch.path("catalog");
    let c = catalog.to_str().unwrap();
    let mut args = vec!["faces", "--faces", "1,8", "--out", faces.to_str().unwrap()];
    args.extend(SHORT);
    args.extend(["--catalog", c]);
    study(&args);
    let out = scratch.path("faces-lyapunov");
    let mut args = vec![
        "lyapunov",
        "--of",
        faces.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--catalog",
        c,
    ];
    args.extend(MEASURE);
    study(&args);
    let rows = table(&std::fs::read_to_string(out.join("lyapunov.csv")).unwrap());
    assert!(rows.len() >= 1 + 1 + 2, "{rows:?}");
    assert!(rows[1][1].contains("source job"), "{rows:?}");
    let filed = table(&std::fs::read_to_string(out.join("catalog-ids.csv")).unwrap());
    let names = table(&std::fs::read_to_string(catalog.join("catalog.csv")).unwrap());
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    for r in &rows[1..] {
        let mine = filed.iter().find(|f| f[0] == r[col("job")]).unwrap();
        assert_eq!(r[col("catalog")], mine[3], "{r:?}");
        if r[col("of")] == "closed_loop" {
            assert!(names.iter().any(|n| n[1] == mine[3]), "{r:?}");
        }
    }
}

#[test]
fn bad_lyapunov_flags_are_clear_errors() {
    for (args, needle) in [
        (vec!["--lyapunov-steps", "0"], "--lyapunov-steps"),
        (vec!["--renormalise-every", "0"], "--renormalise-every"),
        (
            vec!["--lyapunov-steps", "100", "--renormalise-every", "200"],
            "--renormalise-every",
        ),
        (vec!["--perturbations", "0"], "--perturbations"),
        (vec!["--perturbations", "100"], "--perturbations"),
        (vec!["--perturbation-size", "0"], "--perturbation-size"),
        (vec!["--perturbation-size", "nan"], "--perturbation-size"),
        (vec!["--perturbation-size", "5"], "--perturbation-size"),
        (vec!["--drive-steps", "0"], "study.drive_steps"),
        (vec!["--drive-face", "21"], "study.drive_face"),
        (vec!["--stiffness", "375,375"], "study.stiffness"),
    ] {
        let args: Vec<&str> = std::iter::once("lyapunov")
            .chain(args)
            .chain(SHORT.iter().copied())
            .collect();
        assert_study_refused(&args, needle);
    }
    assert_study_refused(&["faces", "--perturbations", "3"], "are for `lyapunov`");
    assert_study_refused(&["lyapunov", "--of", "no/such/dir"], "study.toml");
    assert_study_refused(
        &["lyapunov", "--of", "a", "--train-steps", "300"],
        "studies the subject of --of",
    );
}
