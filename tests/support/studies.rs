//! Helpers of the study tests (`tests/study.rs`): running `mfprc study`, and the same study
//! embedded and on a cluster with a SIGKILLed worker.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mfprc_proto::pb;

use super::*;

/// Short procedure lengths: the study is about the plumbing, not the physics.
pub const SHORT: &[&str] = &["--train-steps", "300", "--steps", "1500"];

pub fn study(args: &[&str]) -> std::process::Output {
    let output = Command::new(MFPRC)
        .arg("study")
        .args(args)
        .env_remove("MFPRC_TOKEN")
        .output()
        .expect("mfprc study runs");
    assert!(
        output.status.success(),
        "mfprc study {args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Asserts `mfprc study ARGS...` fails with `needle` in its error, and without a panic.
pub fn assert_study_refused(args: &[&str], needle: &str) {
    let output = Command::new(MFPRC)
        .arg("study")
        .args(args)
        .output()
        .expect("mfprc study runs");
    assert!(!output.status.success(), "{args:?} was accepted");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
}

/// Runs the study `kind` embedded, then on a coordinator with two workers, one SIGKILLed once
/// two jobs are in; asserts the two `study.csv` (and each of `also`) have the same bytes.
/// Returns the scratch, the coordinator, the cluster run's id and the embedded `study.csv`.
pub async fn killed_worker_matches_embedded(
    name: &str,
    kind: &[&str],
    rows: usize,
    figures: &[&str],
    also: &[&str],
) -> (Scratch, CoordinatorProc, u64, Vec<u8>) {
    killed_worker_matches_embedded_at(name, kind, "study.csv", rows, figures, also).await
}

/// [`killed_worker_matches_embedded`] for a study whose first level's `study.csv` is at
/// `main` (`level-0/study.csv` of a multi-level study); the worker is killed in that level.
pub async fn killed_worker_matches_embedded_at(
    name: &str,
    kind: &[&str],
    main: &str,
    rows: usize,
    figures: &[&str],
    also: &[&str],
) -> (Scratch, CoordinatorProc, u64, Vec<u8>) {
    let scratch = Scratch::new(name);
    let embedded = scratch.path("embedded");
    let mut args: Vec<&str> = kind.to_vec();
    args.extend(SHORT);
    args.extend(["--workers", "2", "--out", embedded.to_str().unwrap()]);
    study(&args);
    let expected = std::fs::read(embedded.join(main)).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&expected).lines().count(),
        rows + 1,
        "a header and a row per job"
    );
    for figure in figures {
        assert!(embedded.join(figure).is_file(), "{figure} written");
    }

    let c = start_coordinator(
        &scratch,
        &scratch.path("db.sqlite"),
        &CoordinatorOptions {
            lease_timeout_s: 2.0,
            heartbeat_interval_s: 0.5,
            ..CoordinatorOptions::default()
        },
        "a",
    )
    .await;
    let mut victim = start_worker(&scratch, &c.addr, None, 1, "victim");
    let _survivor = start_worker(&scratch, &c.addr, None, 1, "survivor");
    let cluster = scratch.path("cluster");
    let mut args: Vec<&str> = kind.to_vec();
    args.extend(SHORT);
    args.extend(["--coordinator", &c.addr, "--out", cluster.to_str().unwrap()]);
    let mut child = Command::new(MFPRC)
        .arg("study")
        .args(&args)
        .env_remove("MFPRC_TOKEN")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(scratch.path("study-cluster.log")).unwrap())
        .spawn()
        .expect("mfprc study starts");
    // Find the run the command submitted, then kill a worker once two jobs are in.
    let mut cl = client(&c.addr, None).await;
    let start = Instant::now();
    let run_id = loop {
        let runs = cl
            .list_runs(pb::ListRunsRequest {})
            .await
            .unwrap()
            .into_inner()
            .runs;
        if let Some(r) = runs.first() {
            break r.run_id;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "no study run");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let mut killed = false;
    let end = follow(&mut cl, run_id, |_, done| {
        if !killed && done >= 2 {
            victim.kill();
            killed = true;
        }
    })
    .await;
    assert!(killed, "the worker was killed mid-study");
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    let status = child.wait().unwrap();
    assert!(status.success(), "mfprc study --coordinator failed");
    for file in std::iter::once(&main).chain(also) {
        assert_eq!(
            String::from_utf8_lossy(&std::fs::read(cluster.join(file)).unwrap()),
            String::from_utf8_lossy(&std::fs::read(embedded.join(file)).unwrap()),
            "cluster and embedded {file} differ"
        );
    }
    (scratch, c, run_id, expected)
}
