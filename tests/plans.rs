//! Training plans end to end: a short K = 3 plan evolved embedded and on a 2-worker cluster
//! with the same bytes, its candidate reproduced bit for bit, the paper's plan giving
//! `mfprc reproduce`'s objectives, malformed plans refused at submit with the field named,
//! and plans on the square prism and the 12-bar (reproduced, evolved embedded and on two
//! workers with the same bytes).

mod support;

use std::process::Command;

use mfprc_proto::pb;
use support::*;
use tonic::Code;

/// Three behaviours: A and B free, C fixed; B trained from rest on face 8, C under stiffer
/// passive tendons; one check from rest expecting nothing.
const THREE: &str = include_str!("support/three-targets.toml");

fn mfprc(args: &[&str]) -> (String, String) {
    let out = Command::new(MFPRC)
        .args(args)
        .env_remove("MFPRC_TOKEN")
        .output()
        .expect("mfprc runs");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    );
    assert!(out.status.success(), "mfprc {args:?}: {stdout}{stderr}");
    (stdout, stderr)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_three_target_plan_evolves_alike_embedded_and_on_two_workers() {
    let scratch = Scratch::new("plans");
    let plan = scratch.path("three.toml");
    std::fs::write(&plan, THREE).unwrap();
    let out = scratch.path("evolve");
    let plan_arg = plan.to_str().unwrap();
    let out_arg = out.to_str().unwrap();
    mfprc(&[
        "evolve",
        "--plan",
        plan_arg,
        "--population",
        "4",
        "--generations",
        "1",
        "--steps",
        "300",
        "--seed",
        "3",
        "--workers",
        "2",
        "--out",
        out_arg,
    ]);
    let embedded: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(embedded["state"], "finished");
    let evaluations = embedded["evaluations"].as_array().unwrap();
    assert_eq!(evaluations.len(), 8);
    for e in evaluations {
        assert_eq!(e["genes"].as_array().unwrap().len(), 16, "A and B free");
        let classes = e["classes"].as_array().unwrap();
        assert_eq!(classes.len(), 4, "one class per check: {e}");
    }
    // The CSVs name the class of each check, and a front member is its targets by name.
    let front = std::fs::read_to_string(out.join("front.csv")).unwrap();
    let header: Vec<&str> = front.lines().next().unwrap().split(',').collect();
    for column in ["class_A", "class_B", "class_C", "class_rest3"] {
        assert!(header.contains(&column), "{header:?}");
    }
    let rows = front.lines().nth(1).unwrap().split(',').count();
    assert_eq!(rows, header.len(), "every row has the header's columns");
    let member = embedded["pareto_front"][0]["id"].as_u64().unwrap();
    let named: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join(format!("phenotypes/candidate-{member}.json"))).unwrap(),
    )
    .unwrap();
    assert!(
        named["A"]["omega"].is_array() && named["B"]["b"].is_array(),
        "{named}"
    );
    assert!(named.get("C").is_none(), "C is fixed");
    assert!(out.join("phenotypes/plan.toml").exists());

    // The candidate reproduces bit for bit, and draws one figure per check.
    let reproduced = scratch.path("reproduce");
    let (stdout, _) = mfprc(&[
        "reproduce",
        "--from",
        &format!("{out_arg}:{member}"),
        "--out",
        reproduced.to_str().unwrap(),
    ]);
    assert!(stdout.contains("reproduced bit for bit"), "{stdout}");
    assert!(stdout.contains("closed loop rest3"), "{stdout}");
    for file in [
        "check_A.png",
        "check_rest3.svg",
        "phase_plane.png",
        "checks.csv",
        "train_C.csv",
    ] {
        assert!(reproduced.join(file).exists(), "{file}");
    }

    // The same spec on a coordinator with two workers: the same bytes.
    let spec = embedded["spec_toml"].as_str().unwrap().to_string();
    let c = start_default_coordinator(&scratch).await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    let end = follow(&mut cl, run_id, |_, _| {}).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(
        end.population_digest,
        embedded["population_digest"].as_str().unwrap()
    );
    let (_, evals) = results(&mut cl, run_id).await;
    for e in &evals {
        let same = evaluations
            .iter()
            .find(|x| x["candidate_id"].as_u64() == Some(e.candidate_id.0))
            .unwrap();
        let objectives: Vec<f64> = serde_json::from_value(same["objectives"].clone()).unwrap();
        assert_eq!(bits(e.outcome.objectives().unwrap()), bits(&objectives));
    }

    // Malformed plans are refused at submit, naming the field; nothing is stored.
    let bad = THREE.replace("face = 8", "face = 21");
    let bad_path = scratch.path("bad.toml");
    std::fs::write(&bad_path, &bad).unwrap();
    let refused = Command::new(MFPRC)
        .args([
            "submit",
            "--plan",
            bad_path.to_str().unwrap(),
            "--coordinator",
            &c.addr,
        ])
        .env_remove("MFPRC_TOKEN")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(stderr.contains("train[1].face"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // A spec carrying a malformed plan (written by hand, past the client) is refused by the
    // coordinator with the field named.
    let cycle = spec.replacen(
        "[evaluation.plan.train.start.rest]",
        "[evaluation.plan.train.start.after]\nsegment = \"C\"",
        1,
    );
    assert_ne!(cycle, spec, "the stored form starts segments at rest");
    let e = cl
        .submit_run(pb::SubmitRunRequest {
            spec_toml: cycle,
            ..Default::default()
        })
        .await
        .expect_err("a cycle is refused");
    assert_eq!(e.code(), Code::InvalidArgument, "{}", e.message());
    assert!(e.message().contains("evaluation.plan"), "{}", e.message());
    assert!(e.message().contains("train[0].after"), "{}", e.message());
    let runs = cl
        .list_runs(pb::ListRunsRequest {})
        .await
        .unwrap()
        .into_inner()
        .runs;
    assert_eq!(runs.len(), 1, "only the good run is stored");
}

#[test]
fn the_papers_plan_reproduces_the_papers_objectives() {
    let scratch = Scratch::new("paper-plan");
    let [plain, planned] = ["plain", "planned"].map(|n| scratch.path(n));
    mfprc(&[
        "reproduce",
        "--steps",
        "400",
        "--out",
        plain.to_str().unwrap(),
    ]);
    let plan = concat!(env!("CARGO_MANIFEST_DIR"), "/../../plans/paper.toml");
    mfprc(&[
        "reproduce",
        "--plan",
        plan,
        "--steps",
        "400",
        "--out",
        planned.to_str().unwrap(),
    ]);
    let fitness = |dir: &std::path::Path| {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        v["evaluation"]["fitness"].to_string()
    };
    assert_eq!(fitness(&plain), fitness(&planned));
    // Its genome is the phenotype's: an evolution with it is the paper's, digest and all.
    let digest = |plan: Option<&str>, name: &str| {
        let out = scratch.path(name);
        let mut args = vec![
            "evolve",
            "--population",
            "4",
            "--generations",
            "1",
            "--steps",
            "300",
            "--seed",
            "3",
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(p) = plan {
            args.extend(["--plan", p]);
        }
        let (stdout, _) = mfprc(&args);
        stdout
            .lines()
            .find_map(|l| l.strip_prefix("population digest ").map(String::from))
            .unwrap_or_else(|| panic!("no digest in {stdout}"))
    };
    assert_eq!(
        digest(None, "evolve-plain"),
        digest(Some(plan), "evolve-planned")
    );
}

fn study_csv(dir: &std::path::Path) -> String {
    std::fs::read_to_string(dir.join("study.csv")).unwrap()
}

/// The cells of column `name` of a study CSV's rows.
fn column(csv: &str, name: &str) -> Vec<String> {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let i = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').nth(i).unwrap_or_default().to_string())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_subject_is_studied_alike_embedded_and_on_two_workers() {
    let scratch = Scratch::new("plan-studies");
    let plan = scratch.path("three.toml");
    std::fs::write(&plan, THREE).unwrap();
    let plan_arg = plan.to_str().unwrap();
    let c = start_default_coordinator(&scratch).await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let short = ["--train-steps", "300", "--steps", "600"];
    let kinds: [(&[&str], usize, &str); 6] = [
        (&["persistence"], 3, "persistence_outputs"),
        (
            &[
                "faces",
                "--faces",
                "1,8",
                "--gravity",
                "1.62",
                "--command-offset",
                "0.1,-0.1",
            ],
            2,
            "attractors",
        ),
        (
            &["sweep", "--faces", "1,8", "--range", "1.62,9.81,8.19"],
            4,
            "sweep",
        ),
        (&["region", "--grid", "2"], 8, "stiffness"),
        (
            &["basin", "--grid", "2", "--drive-steps", "300"],
            4,
            "basin",
        ),
        (
            &["bifurcation", "--k-pas", "375", "--k-act", "370,380,10"],
            4,
            "bifurcation",
        ),
    ];
    for (kind, jobs, figure) in kinds {
        let embedded = scratch.path(&format!("{}-embedded", kind[0]));
        let mut args = vec!["study"];
        args.extend(kind);
        args.extend(["--plan", plan_arg]);
        args.extend(short);
        args.extend(["--workers", "2", "--out", embedded.to_str().unwrap()]);
        let (stdout, _) = mfprc(&args);
        let csv = study_csv(&embedded);
        assert_eq!(csv.lines().count(), jobs + 1, "{}: {csv}", kind[0]);
        // Every loop is classified among the three targets.
        assert!(
            column(&csv, "plan_errors")
                .iter()
                .all(|e| e.split(';').count() == 3),
            "{}: {csv}",
            kind[0]
        );
        for ext in ["png", "svg"] {
            assert!(
                embedded.join(format!("{figure}.{ext}")).is_file(),
                "{figure}"
            );
        }
        let subject: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(embedded.join("subject.json")).unwrap())
                .unwrap();
        assert_eq!(subject["plan"]["targets"].as_array().unwrap().len(), 3);
        assert!(!stdout.contains("Some("), "{stdout}");
        let cluster = scratch.path(&format!("{}-cluster", kind[0]));
        let mut args = vec!["study"];
        args.extend(kind);
        args.extend(["--plan", plan_arg]);
        args.extend(short);
        args.extend(["--coordinator", &c.addr, "--out", cluster.to_str().unwrap()]);
        mfprc(&args);
        assert_eq!(
            study_csv(&cluster),
            csv,
            "{}: cluster and embedded differ",
            kind[0]
        );
    }
    // Persistence runs from each target's own trained state, the end of its first segment.
    let csv = study_csv(&scratch.path("persistence-embedded"));
    assert_eq!(column(&csv, "initial"), ["segment"; 3]);
    assert_eq!(column(&csv, "target"), ["0", "1", "2"]);
    // The Moon's faces with their label, and the sweep's values, are in their rows.
    let csv = study_csv(&scratch.path("faces-embedded"));
    assert_eq!(column(&csv, "gravity"), ["1.62"; 2]);
    assert_eq!(column(&csv, "command_offset"), ["0.1;-0.1"; 2]);
    let csv = study_csv(&scratch.path("sweep-embedded"));
    assert_eq!(column(&csv, "gravity"), ["1.62", "1.62", "9.81", "9.81"]);
    assert_eq!(column(&csv, "face"), ["1", "8", "1", "8"]);
    // A subject file of a plan is reused as it is (format 2 carries the plan).
    let reused = scratch.path("reused");
    let subject = scratch.path("persistence-embedded/subject.subject");
    mfprc(&[
        "study",
        "persistence",
        "--subject",
        subject.to_str().unwrap(),
        "--steps",
        "600",
        "--out",
        reused.to_str().unwrap(),
    ]);
    assert_eq!(
        study_csv(&reused),
        study_csv(&scratch.path("persistence-embedded"))
    );
    // A faces study of a plan with checks from rest is counted against the plan's mapping.
    let designed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../plans/designed-basin.toml"
    );
    let mapped = scratch.path("mapped");
    let (stdout, _) = mfprc(&[
        "study",
        "faces",
        "--plan",
        designed,
        "--faces",
        "1,6",
        "--train-steps",
        "300",
        "--steps",
        "600",
        "--out",
        mapped.to_str().unwrap(),
    ]);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("against the plan's mapping: "))
        .unwrap_or_else(|| panic!("no mapping line in {stdout}"));
    assert!(
        line.contains(" of 2 faces reach their designated attractor"),
        "{line}"
    );
    // Overrides of a study from trained states, and --plan with a trained subject file, are
    // refused with what is wrong.
    for (args, says) in [
        (
            vec!["persistence", "--plan", plan_arg, "--gravity", "1.62"],
            "study.overrides",
        ),
        (
            vec![
                "persistence",
                "--plan",
                plan_arg,
                "--subject",
                subject.to_str().unwrap(),
            ],
            "--plan do not apply",
        ),
        (vec!["sweep", "--param", "mass"], "--param must be"),
        (
            vec!["faces", "--command-offset", "0.5,0"],
            "study.overrides.command_offset",
        ),
        (
            vec!["faces", "--command-offset", "up"],
            "--command-offset must be two numbers",
        ),
        (
            vec!["faces", "--range", "1,2,1"],
            "--param and --range are for `sweep`",
        ),
    ] {
        let out = Command::new(MFPRC)
            .arg("study")
            .args(&args)
            .args(short)
            .args(["--out", scratch.path("refused").to_str().unwrap()])
            .env_remove("MFPRC_TOKEN")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// A plan runs on any body: the three-target plan on the square prism evolves alike embedded
/// and on two workers, its candidate reproduces bit for bit, and the paper's plan reproduces
/// on the prism and the twelve-bar at their own reservoir dimensions (every cable's length
/// and rate) with the paper's procedure's objectives.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_runs_on_the_prism_and_the_twelve_bar() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let robot = |file: &str| format!("{root}/robots/{file}");
    let scratch = Scratch::new("plans-bodies");
    // `mfprc reproduce ARGS --out DIR/NAME` and its summary.json.
    let reproduce = |args: &[&str], name: &str| -> serde_json::Value {
        let out = scratch.path(name);
        let mut all = vec!["reproduce"];
        all.extend(args);
        all.extend(["--out", out.to_str().unwrap()]);
        mfprc(&all);
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    let paper_plan = format!("{root}/plans/paper.toml");
    for (file, channels, steps) in [("prism4.toml", 24, "300"), ("twelve-bar.toml", 72, "200")] {
        let body = robot(file);
        let body_args = ["--robot", body.as_str(), "--steps", steps];
        let mut plan_args = vec!["--plan", paper_plan.as_str()];
        plan_args.extend(body_args);
        let plan = reproduce(&plan_args, &format!("plan-{file}"));
        let weights = &plan["evaluation"]["readout"]["readout"]["weights"];
        assert_eq!(weights[0].as_array().unwrap().len(), channels, "{file}");
        assert_eq!(plan["evaluation"]["checks"].as_array().unwrap().len(), 2);
        // The paper's plan is the paper's procedure, on this body too.
        let paper = reproduce(&body_args, &format!("paper-{file}"));
        assert_eq!(
            plan["evaluation"]["fitness"], paper["evaluation"]["fitness"],
            "{file}"
        );
        assert_eq!(
            weights,
            &paper["evaluation"]["readout"]["readout"]["weights"]
        );
    }

    let plan = scratch.path("three.toml");
    std::fs::write(&plan, THREE).unwrap();
    let out = scratch.path("evolve");
    let out_arg = out.to_str().unwrap();
    mfprc(&[
        "evolve",
        "--plan",
        plan.to_str().unwrap(),
        "--robot",
        &robot("prism4.toml"),
        "--population",
        "4",
        "--generations",
        "1",
        "--steps",
        "200",
        "--workers",
        "2",
        "--out",
        out_arg,
    ]);
    let embedded: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(embedded["state"], "finished");
    let member = embedded["pareto_front"][0]["id"].as_u64().unwrap();
    let (stdout, _) = mfprc(&[
        "reproduce",
        "--from",
        &format!("{out_arg}:{member}"),
        "--out",
        scratch.path("candidate").to_str().unwrap(),
    ]);
    assert!(stdout.contains("reproduced bit for bit"), "{stdout}");

    let spec = embedded["spec_toml"].as_str().unwrap().to_string();
    assert!(spec.contains("structure"), "{spec}");
    let c = start_default_coordinator(&scratch).await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    let end = follow(&mut cl, run_id, |_, _| {}).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(
        end.population_digest,
        embedded["population_digest"].as_str().unwrap(),
        "the same bytes on two workers"
    );
}
