//! The `continuation` study end to end (`mfprc study continuation`): the same `study.csv`,
//! branches, chains and hysteresis bytes embedded and on a coordinator with two workers, one
//! SIGKILLed mid-study; each chain's loops are rows of its job in the order it visits the
//! values; bad flags are clear errors.

mod support;

use support::studies::*;

fn table(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn continuation_on_a_cluster_with_a_sigkilled_worker_matches_embedded() {
    // 3 values of k_act, 2 draws each: 4 chains of 3 loops, then 3 x (2 + 2) starts.
    let (scratch, _c, _run_id, expected) = killed_worker_matches_embedded(
        "continuation",
        &[
            "continuation",
            "--param",
            "k_act",
            "--range",
            "370,380,5",
            "--samples",
            "2",
            "--drive-steps",
            "300",
            "--faces",
            "1,8,19",
            "--early-stop",
        ],
        4 * 3 + 3 * 4,
        &["continuation.png", "continuation.svg"],
        &[
            "continuation.csv",
            "chains.csv",
            "branches.csv",
            "hysteresis.csv",
        ],
    )
    .await;
    let rows = table(&String::from_utf8_lossy(&expected));
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    let of_job = |job: &str| -> Vec<(String, String)> {
        rows[1..]
            .iter()
            .filter(|r| r[col("job")] == job)
            .map(|r| (r[col("value")].clone(), r[col("link")].clone()))
            .collect()
    };
    let pairs = |v: [(&str, &str); 3]| v.map(|(a, b)| (a.to_string(), b.to_string())).to_vec();
    assert_eq!(
        of_job("0"),
        pairs([("370", "0"), ("375", "1"), ("380", "2")]),
        "up from s_A^I"
    );
    assert_eq!(
        of_job("3"),
        pairs([("380", "0"), ("375", "1"), ("370", "2")]),
        "down from s_B^I"
    );
    assert!(rows[1..].iter().all(|r| r[col("parameter")] == "k_act"));
    // Every value's draws are counted once in the branches' fractions.
    let points = std::fs::read_to_string(scratch.path("embedded/continuation.csv")).unwrap();
    let points = table(&points);
    for value in ["370", "375", "380"] {
        let draws: usize = points[1..]
            .iter()
            .filter(|p| p[0] == value)
            .map(|p| p[3].parse::<usize>().unwrap())
            .sum();
        assert_eq!(draws, 2, "at {value}");
    }
    let chains = std::fs::read_to_string(scratch.path("embedded/chains.csv")).unwrap();
    assert_eq!(table(&chains).len(), 1 + 4 * 3, "a row per chain loop");
}

#[test]
fn bad_continuation_flags_are_clear_errors() {
    for (args, needle) in [
        (vec!["--param", "k_act"], "--range LO,HI,STEP is needed"),
        (vec!["--param", "k_act", "--range", "370,380"], "--range"),
        (
            vec!["--param", "stiff", "--range", "1,2,1"],
            "--param must be",
        ),
        (
            vec!["--param", "k_act", "--range", "380,370,1"],
            "study.sweep_range",
        ),
        (
            vec!["--param", "k_act", "--range", "370,380,0"],
            "study.sweep_step",
        ),
        (
            vec!["--param", "k_act", "--range", "350,400,0.01"],
            "study.sweep_step",
        ),
        (
            vec![
                "--param",
                "k_act",
                "--range",
                "370,380,5",
                "--stiffness",
                "375,375",
            ],
            "study.stiffness",
        ),
        (
            vec!["--param", "gravity", "--drive-face", "3"],
            "study.drive_face",
        ),
    ] {
        let args: Vec<&str> = std::iter::once("continuation")
            .chain(args)
            .chain(SHORT.iter().copied())
            .collect();
        assert_study_refused(&args, needle);
    }
    assert_study_refused(&["faces", "--param", "k_act"], "`sweep` and `continuation`");
}
