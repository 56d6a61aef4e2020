//! The `shock` search end to end (`mfprc study shock`): every level's `study.csv` and the
//! search's `shock.csv` have the same bytes embedded and on a coordinator with two workers,
//! one SIGKILLed mid-level; each level's jobs are the unperturbed loop and one push per open
//! ray, halving the brackets; bad flags are clear errors.

mod support;

use support::studies::*;

fn table(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shock_on_a_cluster_with_a_sigkilled_worker_matches_embedded() {
    // 2 nodes x 4 directions = 8 rays at 30 N s, then 2 bisections of the rays that left.
    let levels = ["level-1/study.csv", "level-2/study.csv"];
    let mut also = vec!["shock.csv", "shock-attractors.csv", "shock-labels.csv"];
    let (scratch, _c, _run_id, level0) = killed_worker_matches_embedded_at(
        "shock",
        &[
            "shock",
            "--from",
            "b",
            "--nodes",
            "5,7",
            "--directions",
            "4",
            "--max-impulse",
            "30",
            "--bisections",
            "2",
            "--shock-step",
            "500",
            "--early-stop",
        ],
        "level-0/study.csv",
        1 + 8,
        &["shock.png", "shock.svg", "shock.json"],
        &{
            also.extend(levels);
            also
        },
    )
    .await;
    let level0 = table(&String::from_utf8_lossy(&level0));
    assert!(level0[1..].iter().all(|r| r[1] == "trained" && r[2] == "B"));
    let rays = table(&std::fs::read_to_string(scratch.path("embedded/shock.csv")).unwrap());
    assert_eq!(rays.len(), 1 + 8, "a row per ray");
    let col = |name: &str| rays[0].iter().position(|h| h == name).unwrap();
    let left: Vec<&Vec<String>> = rays[1..]
        .iter()
        .filter(|r| !r[col("leaves_n_s")].is_empty())
        .collect();
    for r in &rays[1..] {
        let stays: f64 = r[col("stays_n_s")].parse().unwrap();
        match r[col("leaves_n_s")].parse::<f64>() {
            // Two bisections of 30 N s: brackets of 7.5 N s, the destination named.
            Ok(leaves) => {
                assert_eq!(leaves - stays, 7.5, "{r:?}");
                assert!(
                    r[col("destination")].starts_with('#') || r[col("destination")] == "diverged"
                );
            }
            Err(_) => assert_eq!(stays, 30.0, "a ray that never left stayed at the maximum"),
        }
    }
    // Each later level pushes exactly the rays that left, at their brackets' middles.
    let level1 =
        table(&std::fs::read_to_string(scratch.path("embedded/level-1/study.csv")).unwrap());
    assert_eq!(
        level1.len(),
        1 + 1 + left.len(),
        "the unperturbed loop and one per open ray"
    );
    let toml = std::fs::read_to_string(scratch.path("embedded/level-1/study.toml")).unwrap();
    assert!(toml.contains("kind = \"shock\""), "{toml}");
}

#[test]
fn bad_shock_flags_are_clear_errors() {
    for (args, needle) in [
        (vec!["--nodes", "12"], "--nodes must be nodes 0..12"),
        (vec!["--nodes", "1,1"], "--nodes names a node twice"),
        (vec!["--nodes", "a"], "--nodes must be node numbers"),
        (vec!["--directions", "0"], "--directions"),
        (vec!["--max-impulse", "0"], "--max-impulse"),
        (vec!["--max-impulse", "nan"], "--max-impulse"),
        (vec!["--max-impulse", "5000"], "--max-impulse"),
        (vec!["--bisections", "99"], "--bisections"),
        (vec!["--shock-step", "1500"], "--shock-step must be below"),
        (vec!["--from", "c"], "--from must be"),
        (vec!["--push", "10:1:1,0,0"], "--push is for `switch`"),
        (vec!["--stiffness", "375,375"], "study.stiffness"),
        (vec!["--gravity", "1.62"], "study.overrides"),
    ] {
        let args: Vec<&str> = std::iter::once("shock")
            .chain(args)
            .chain(SHORT.iter().copied())
            .collect();
        assert_study_refused(&args, needle);
    }
    assert_study_refused(&["faces", "--max-impulse", "3"], "are for `shock`");
}
