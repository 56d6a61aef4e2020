//! End-to-end tests of the attractor studies (`mfprc study`): real processes on 127.0.0.1.
//!
//! The property that matters: a study's `study.csv` has the same bytes whether it ran
//! embedded or on a coordinator with worker processes, one of them SIGKILLed mid-study; and
//! every malformed study is refused with INVALID_ARGUMENT naming the field, storing nothing.

mod support;

use std::process::Command;

use mfprc_attractor::{Subject, SubjectId};
use mfprc_proto::pb;
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};
use support::studies::*;
use support::*;
use tonic::Code;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn basin_on_a_cluster_with_a_sigkilled_worker_matches_embedded() {
    let (scratch, c, run_id, expected) = killed_worker_matches_embedded(
        "basin",
        &["basin", "--grid", "4", "--drive-steps", "500"],
        16,
        &["basin.png", "basin.svg"],
        &[],
    )
    .await;
    // `mfprc export` of the study run writes the same CSV.
    let exported = scratch.path("exported");
    let output = Command::new(MFPRC)
        .args([
            "export",
            &run_id.to_string(),
            "--coordinator",
            &c.addr,
            "--out",
        ])
        .arg(&exported)
        .env_remove("MFPRC_TOKEN")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(std::fs::read(exported.join("study.csv")).unwrap(), expected);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stability_on_a_cluster_with_a_sigkilled_worker_matches_embedded() {
    let (scratch, _c, _run_id, expected) = killed_worker_matches_embedded(
        "stability",
        &[
            "stability",
            "--samples",
            "12",
            "--drive-steps",
            "300",
            "--faces",
            "1,8,19",
            "--early-stop",
        ],
        12,
        &["stability.png", "stability.svg"],
        &["stability.csv", "convergence.csv"],
    )
    .await;
    // Every sample is a drive from one of the study's faces, and the fractions add up.
    let table = |text: &str| -> Vec<Vec<String>> {
        text.lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let rows = table(&String::from_utf8_lossy(&expected));
    let header = &rows[0];
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for row in &rows[1..] {
        assert_eq!(row[col("initial")], "drive");
        assert!(
            ["1", "8", "19"].contains(&row[col("face")].as_str()),
            "{row:?}"
        );
    }
    let fractions = std::fs::read_to_string(scratch.path("embedded/stability.csv")).unwrap();
    let fractions = table(&fractions);
    assert_eq!(
        fractions[0],
        [
            "samples",
            "attractor",
            "count",
            "fraction",
            "ci_low",
            "ci_high"
        ]
    );
    let counted: usize = fractions[1..]
        .iter()
        .map(|r| r[2].parse::<usize>().unwrap())
        .sum();
    assert_eq!(counted, 12);
    for r in &fractions[1..] {
        let [f, lo, hi] = [3, 4, 5].map(|i| r[i].parse::<f64>().unwrap());
        assert!(
            lo <= f && f <= hi && (0.0..=1.0).contains(&lo) && hi <= 1.0,
            "{r:?}"
        );
    }
    // With the subject's catalogue, each fraction names the numbers of its loops.
    let numbered = scratch.path("numbered");
    let catalog = scratch.path("catalog");
    let mut args = vec![
        "stability",
        "--samples",
        "12",
        "--drive-steps",
        "300",
        "--faces",
        "1,8,19",
        "--early-stop",
        "--out",
        numbered.to_str().unwrap(),
        "--catalog",
        catalog.to_str().unwrap(),
    ];
    args.extend(SHORT);
    study(&args);
    assert_eq!(std::fs::read(numbered.join("study.csv")).unwrap(), expected);
    let filed = table(&std::fs::read_to_string(numbered.join("catalog-ids.csv")).unwrap());
    let numbered = table(&std::fs::read_to_string(numbered.join("stability.csv")).unwrap());
    assert_eq!(numbered[0].last().unwrap(), "catalog");
    for r in &numbered[1..] {
        let mut ids: Vec<&str> = filed[1..]
            .iter()
            .filter(|f| f[1] == r[1] && !f[2].is_empty())
            .map(|f| f[2].as_str())
            .collect();
        ids.sort_by_key(|id| id.parse::<usize>().unwrap());
        ids.dedup();
        assert_eq!(r[6], ids.join(";"), "{r:?}");
    }
    assert!(catalog.join("catalog.json").is_file());
}

#[test]
fn faces_study_embedded_resumes_and_reuses_its_subject() {
    let scratch = Scratch::new("faces");
    let out = scratch.path("faces");
    let mut args = vec!["faces", "--faces", "1,7,19"];
    args.extend(SHORT);
    args.extend(["--out", out.to_str().unwrap()]);
    let first = study(&args);
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(stdout.contains("3 faces:"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    for file in [
        "attractors.png",
        "attractors.svg",
        "subject.subject",
        "subject.json",
    ] {
        assert!(out.join(file).is_file(), "{file} written");
    }
    // The same command again finds the finished run in its database.
    let again = study(&args);
    assert!(
        String::from_utf8_lossy(&again.stderr).contains("resuming study run"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(std::fs::read_to_string(out.join("study.csv")).unwrap(), csv);
    // The saved subject gives the same study without training.
    let other = scratch.path("from-file");
    let subject = out.join("subject.subject");
    study(&[
        "faces",
        "--faces",
        "1,7,19",
        "--steps",
        "1500",
        "--subject",
        subject.to_str().unwrap(),
        "--out",
        other.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read_to_string(other.join("study.csv")).unwrap(),
        csv
    );
    // study.json records the estimate against the measured wall time.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let timing = &json["timing"];
    assert!(timing["estimate_s"].as_f64().unwrap() > 0.0, "{timing}");
    assert!(timing["wall_s"].as_f64().unwrap() > 0.0, "{timing}");
    assert_eq!(json["rows"].as_array().unwrap().len(), 3);
    // With --early-stop, loops too short for their final windows to lie ahead run their full
    // length: the same bytes, and the study says it asked.
    let early = scratch.path("early");
    let mut args = vec!["faces", "--faces", "1,7,19", "--early-stop"];
    args.extend(SHORT);
    args.extend(["--out", early.to_str().unwrap()]);
    let output = study(&args);
    assert!(
        String::from_utf8_lossy(&output.stderr).contains("early identification simulating"),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(early.join("study.csv")).unwrap(),
        csv
    );
    let toml = std::fs::read_to_string(early.join("study.toml")).unwrap();
    assert!(toml.contains("[study.early_stop]"), "{toml}");

    // With --strict-classes the class column is the strict class, every other cell the same,
    // and the spec records it.
    let strict = scratch.path("strict");
    let mut args = vec!["faces", "--faces", "1,7,19", "--strict-classes"];
    args.extend(SHORT);
    args.extend(["--out", strict.to_str().unwrap()]);
    let output = study(&args);
    assert!(
        String::from_utf8_lossy(&output.stdout).contains("by the strict rule"),
        "{}",
        String::from_utf8_lossy(&output.stdout)
    );
    let toml = std::fs::read_to_string(strict.join("study.toml")).unwrap();
    assert!(toml.contains("strict_classes = true"), "{toml}");
    let header: Vec<String> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (class, strict_class, attractor) =
        (column("class"), column("strict_class"), column("attractor"));
    let paper = csv_rows(&csv);
    let judged = csv_rows(&std::fs::read_to_string(strict.join("study.csv")).unwrap());
    assert_eq!(paper.len(), judged.len());
    for (p, j) in paper.iter().zip(&judged) {
        assert_eq!(j[class], j[strict_class], "{j:?}");
        assert_eq!(
            j[strict_class], p[strict_class],
            "the strict class is the same either way"
        );
        for (k, (a, b)) in p.iter().zip(j).enumerate() {
            if ![class, attractor].contains(&k) {
                assert_eq!(a, b, "column {}", header[k]);
            }
        }
    }
}

#[test]
fn bad_study_flags_are_clear_errors() {
    for (args, needle) in [
        (vec!["basin", "--grid", "0"], "study.grid"),
        (vec!["basin", "--p", "1,0"], "study.p"),
        (vec!["faces", "--faces", "1,21"], "study.faces[1]"),
        (vec!["switch"], "--push"),
        (vec!["switch", "--push", "5:3"], "--push"),
        (vec!["persistence", "--clip", "2,1"], "study.clipping"),
        (
            vec!["touch", "--touch-windows", "0..100,50..30"],
            "study.touch_windows[1]",
        ),
        (
            vec!["touch", "--drive-steps", "500", "--touch-windows", "0..600"],
            "study.touch_windows[0]",
        ),
        (
            vec!["faces", "--touch-windows", "0..10"],
            "study.touch_windows",
        ),
        (vec!["touch", "--touch-windows", "0-10"], "--touch-windows"),
        (vec!["spectra"], "--of"),
        (
            vec!["spectra", "--of", "no-such-study"],
            "no-such-study/study.toml",
        ),
        (vec!["faces", "--examples", "380"], "--examples"),
        (vec!["touch", "--early-stop"], "--early-stop"),
        (vec!["stability", "--samples", "0"], "study.samples"),
        (vec!["stability", "--drive-face", "3"], "study.drive_face"),
        (vec!["faces", "--samples", "50"], "--samples and --seed"),
        (
            vec!["persistence", "--subject", "no-such-file.json"],
            "no-such-file.json",
        ),
    ] {
        assert_study_refused(&args, needle);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_studies_are_refused_and_nothing_is_stored() {
    let scratch = Scratch::new("study-specs");
    let c = start_default_coordinator(&scratch).await;
    let mut cl = client(&c.addr, None).await;
    let bytes = Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::quick(50),
        &mut Evaluator::new(),
        &mut (),
    )
    .unwrap()
    .encode();
    let id = SubjectId::of(&bytes).to_hex();
    let head = format!("subject = \"{id}\"\n[study]\n");
    let wrong_id = "ab".repeat(32);
    let cases: Vec<(String, Vec<u8>, &str)> = vec![
        (
            format!("{head}kind = \"basin\"\ngrid = 0\n"),
            bytes.clone(),
            "study.grid",
        ),
        (
            format!("{head}kind = \"basin\"\ngrid = 400\n"),
            bytes.clone(),
            "study.grid",
        ),
        (
            format!("{head}kind = \"basin\"\nq = [0.5, 0.5]\n"),
            bytes.clone(),
            "study.q",
        ),
        (
            format!("{head}kind = \"basin\"\ndrive_face = 30\n"),
            bytes.clone(),
            "study.drive_face",
        ),
        (
            format!("{head}kind = \"faces\"\nfaces = [4, 4]\n"),
            bytes.clone(),
            "study.faces",
        ),
        (
            format!("{head}kind = \"faces\"\nsteps = 1\n"),
            bytes.clone(),
            "study.steps",
        ),
        (
            format!("{head}kind = \"region_map\"\n"),
            bytes.clone(),
            "study.kind",
        ),
        (
            format!("{head}kind = \"faces\"\ncolour = 1\n"),
            bytes.clone(),
            "study.colour",
        ),
        (
            format!(
                "{head}kind = \"switch\"\npushes = [{{ step = 5, node = 12, impulse = [1.0, 0.0, 0.0] }}]\n"
            ),
            bytes.clone(),
            "study.pushes[0].node",
        ),
        (
            format!(
                "{head}kind = \"persistence\"\nstiffness = {{ passive = -1.0, actuator = 375.0 }}\n"
            ),
            bytes.clone(),
            "study.stiffness.passive",
        ),
        (
            format!("{head}kind = \"continuation\"\nsweep_step = 0.0\n"),
            bytes.clone(),
            "study.sweep_step",
        ),
        (
            format!("{head}kind = \"continuation\"\ntail = 0\n"),
            bytes.clone(),
            "study.tail",
        ),
        (format!("{head}kind = \"faces\"\n"), Vec::new(), "subject"),
        (
            format!("{head}kind = \"faces\"\n"),
            b"not a subject".to_vec(),
            "subject",
        ),
        (
            format!("{head}kind = \"faces\"\n"),
            bytes[..bytes.len() - 3].to_vec(),
            "subject",
        ),
        (
            format!("subject = \"{wrong_id}\"\n[study]\nkind = \"faces\"\n"),
            bytes.clone(),
            "subject",
        ),
        (
            "subject = \"xyz\"\n[study]\nkind = \"faces\"\n".into(),
            bytes.clone(),
            "subject",
        ),
        (
            "[evolution]\ngenerations = 2\n".into(),
            bytes.clone(),
            "subject",
        ),
    ];
    for (spec_toml, subject, field) in cases {
        let e = cl
            .submit_run(pb::SubmitRunRequest {
                spec_toml: spec_toml.clone(),
                subject,
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{spec_toml}: {e:?}");
        assert!(
            e.message().contains(&format!("`{field}`")),
            "{spec_toml}: expected `{field}` in {:?}",
            e.message()
        );
    }
    let runs = cl
        .list_runs(pb::ListRunsRequest {})
        .await
        .unwrap()
        .into_inner()
        .runs;
    assert!(runs.is_empty(), "nothing is stored: {runs:?}");
    // A good study is accepted.
    let ok = cl
        .submit_run(pb::SubmitRunRequest {
            spec_toml: format!("{head}kind = \"faces\"\nfaces = [1]\nsteps = 10\n"),
            subject: bytes,
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner()
        .run
        .unwrap();
    assert_eq!(ok.evaluations_total, 1);
}

#[test]
fn a_candidate_of_an_evolve_output_is_a_subject() {
    let scratch = Scratch::new("candidate");
    let spec = scratch.path("spec.toml");
    std::fs::write(
        &spec,
        "[evolution]\npopulation_size = 4\ngenerations = 1\n\
         [evaluation]\nkind = \"mfprc\"\nopen_loop_steps = 300\nclosed_loop_steps = 300\n",
    )
    .unwrap();
    let evolved = scratch.path("evolve");
    let output = Command::new(MFPRC)
        .arg("evolve")
        .arg(&spec)
        .arg("--out")
        .arg(&evolved)
        .env_remove("MFPRC_TOKEN")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(evolved.join("results.json")).unwrap())
            .unwrap();
    let genes: Vec<f64> = results["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["candidate_id"] == 5)
        .map(|e| serde_json::from_value(e["genes"].clone()).unwrap())
        .expect("candidate 5 was evaluated");
    let out = scratch.path("study");
    let source = format!("{}:5", evolved.display());
    study(&[
        "persistence",
        "--subject",
        &source,
        "--steps",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    // Trained with the run's own config (T = 300) on candidate 5's genes.
    let subject = std::fs::read(out.join("subject.subject")).unwrap();
    let subject = Subject::decode(&subject).unwrap();
    assert_eq!(subject.config.open_loop_steps, 300);
    assert_eq!(subject.phenotype.to_genes().to_vec(), genes);
    assert_eq!(subject.source, source);
    // An unknown candidate is a clear error.
    let output = Command::new(MFPRC)
        .args(["study", "persistence", "--subject"])
        .arg(format!("{}:999", evolved.display()))
        .output()
        .unwrap();
    assert!(!output.status.success());
    assert!(
        String::from_utf8_lossy(&output.stderr).contains("has no candidate 999"),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stiffness_bifurcation_and_region_studies_match_on_a_cluster() {
    let scratch = Scratch::new("stiffness");
    let c = start_default_coordinator(&scratch).await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let kinds: [&[&str]; 3] = [
        &["stiffness", "--grid", "3"],
        &[
            "bifurcation",
            "--k-pas",
            "375",
            "--k-act",
            "360,390,7.5",
            "--examples",
            "365,390",
        ],
        &["region", "--grid", "2"],
    ];
    for (kind, jobs, figure) in [
        (kinds[0], 18, "stiffness"),
        (kinds[1], 10, "bifurcation"),
        (kinds[2], 8, "stiffness"),
    ] {
        let embedded = scratch.path(&format!("{}-embedded", kind[0]));
        let mut args: Vec<&str> = kind.to_vec();
        args.extend(SHORT);
        args.extend(["--workers", "2", "--out", embedded.to_str().unwrap()]);
        let output = study(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains("cost estimate"), "{stderr}");
        // A map says where it is multifunctional, over all its stiffness points.
        let stdout = String::from_utf8_lossy(&output.stdout);
        let points = match kind[0] {
            "stiffness" => Some(9),
            "region" => Some(4),
            _ => None,
        };
        if let Some(points) = points {
            assert!(
                stdout.contains("multifunctional")
                    && stdout.contains(&format!("{points} stiffness points")),
                "{stdout}"
            );
        }
        let expected = std::fs::read_to_string(embedded.join("study.csv")).unwrap();
        assert_eq!(
            expected.lines().count(),
            jobs + 1,
            "{}: a row per job",
            kind[0]
        );
        // Every row names its stiffness, A then B at each point.
        let rows: Vec<Vec<&str>> = expected
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        assert!(
            rows.iter()
                .all(|r| !r[r.len() - 1].is_empty() && !r[r.len() - 2].is_empty())
        );
        assert_eq!((rows[0][2], rows[1][2]), ("A", "B"));
        for ext in ["png", "svg"] {
            assert!(embedded.join(format!("{figure}.{ext}")).is_file());
        }
        let cluster = scratch.path(&format!("{}-cluster", kind[0]));
        let mut args: Vec<&str> = kind.to_vec();
        args.extend(SHORT);
        args.extend(["--coordinator", &c.addr, "--out", cluster.to_str().unwrap()]);
        study(&args);
        assert_eq!(
            std::fs::read_to_string(cluster.join("study.csv")).unwrap(),
            expected,
            "{}: cluster and embedded study.csv differ",
            kind[0]
        );
    }
    // The bifurcation's k_act values are 360, 367.5, 375, 382.5, 390 at k_pas 375.
    let csv = std::fs::read_to_string(scratch.path("bifurcation-embedded/study.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (k_pas, k_act) = (column("k_pas"), column("k_act"));
    let values: Vec<String> = csv_rows(&csv)
        .iter()
        .step_by(2)
        .map(|r| r[k_act].clone())
        .collect();
    assert_eq!(values, ["360", "367.5", "375", "382.5", "390"]);
    for ext in ["png", "svg"] {
        let figure = scratch.path(&format!("bifurcation-embedded/bifurcation-examples.{ext}"));
        assert!(figure.is_file(), "{} written", figure.display());
    }
    // The region retrains at the paper's Fig. 9 corners, 175 and 575 N/m.
    let csv = std::fs::read_to_string(scratch.path("region-embedded/study.csv")).unwrap();
    let last = csv_rows(&csv).pop().unwrap();
    assert_eq!(
        (last[k_pas].as_str(), last[k_act].as_str()),
        ("575", "575"),
        "{last:?}"
    );
}

/// The cells of a CSV's data lines.
fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn touch_and_spectra_studies_match_on_a_cluster() {
    let scratch = Scratch::new("touch");
    let c = start_default_coordinator(&scratch).await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let touch = [
        "touch",
        "--grid",
        "3",
        "--drive-steps",
        "700",
        "--touch-windows",
        "0..100,100..600,600..700",
        "--train-steps",
        "300",
    ];
    let mut outputs = Vec::new();
    // The same study embedded (two in-process workers) or on the test's cluster.
    let at = |place: &str| {
        if place == "embedded" {
            ["--workers", "2"]
        } else {
            ["--coordinator", c.addr.as_str()]
        }
    };
    for place in ["embedded", "cluster"] {
        let out = scratch.path(&format!("touch-{place}"));
        let mut args = touch.to_vec();
        args.extend(["--out", out.to_str().unwrap()]);
        args.extend(at(place));
        study(&args);
        outputs.push(out);
    }
    for file in ["study.csv", "touch.csv"] {
        assert_eq!(
            std::fs::read_to_string(outputs[0].join(file)).unwrap(),
            std::fs::read_to_string(outputs[1].join(file)).unwrap(),
            "touch: cluster and embedded {file} differ"
        );
    }
    let study_rows = csv_rows(&std::fs::read_to_string(outputs[0].join("study.csv")).unwrap());
    assert_eq!(study_rows.len(), 9);
    // Open loops only: no closed-loop steps, labelled by the drive's bottom face.
    assert!(
        study_rows
            .iter()
            .all(|r| r[6] == "0" && r[13].starts_with("open_loop@"))
    );
    let touch_rows = csv_rows(&std::fs::read_to_string(outputs[0].join("touch.csv")).unwrap());
    assert_eq!(touch_rows.len(), 27, "9 drives x 3 windows");
    let windows: Vec<(&str, &str)> = touch_rows[..3]
        .iter()
        .map(|r| (r[3].as_str(), r[4].as_str()))
        .collect();
    assert_eq!(windows, [("0", "100"), ("100", "600"), ("600", "700")]);
    for r in &touch_rows {
        let rates: Vec<f64> = r[6..].iter().map(|v| v.parse().unwrap()).collect();
        assert_eq!(rates.len(), 12);
        assert!(rates.iter().all(|v| (0.0..=1.0).contains(v)), "{r:?}");
        // Something always touches the floor under gravity.
        assert!(rates.iter().sum::<f64>() >= 1.0, "{r:?}");
    }
    for ext in ["png", "svg"] {
        assert!(outputs[0].join(format!("touch.{ext}")).is_file());
    }

    // Spectra of a faces study's distinct attractors, embedded and on the cluster.
    let faces = scratch.path("faces");
    let mut args = vec!["faces", "--faces", "1,7,19,20"];
    args.extend(SHORT);
    args.extend(["--workers", "2", "--out", faces.to_str().unwrap()]);
    study(&args);
    assert!(faces.join("study.toml").is_file());
    let mut spectra = Vec::new();
    for place in ["embedded", "cluster"] {
        let out = scratch.path(&format!("spectra-{place}"));
        let mut args = vec!["spectra", "--of", faces.to_str().unwrap()];
        args.extend(["--out", out.to_str().unwrap()]);
        args.extend(at(place));
        study(&args);
        spectra.push(std::fs::read_to_string(out.join("spectra.csv")).unwrap());
        for file in [
            "spectra.png",
            "spectra.svg",
            "spectra-acf.csv",
            "spectra-power.csv",
        ] {
            assert!(out.join(file).is_file(), "{file} written");
        }
    }
    assert_eq!(
        spectra[0], spectra[1],
        "cluster and embedded spectra.csv differ"
    );
    // One line per distinct attractor, whose ACF peak is the one the classifier used.
    let source = csv_rows(&std::fs::read_to_string(faces.join("study.csv")).unwrap());
    let mut labels: Vec<&str> = source
        .iter()
        .map(|r| r[13].as_str())
        .filter(|l| *l != "diverged" && *l != "unclassified")
        .collect();
    labels.sort_unstable();
    labels.dedup();
    let lines = csv_rows(&spectra[0]);
    assert_eq!(lines.len(), labels.len(), "{}", spectra[0]);
    for line in &lines {
        let job: usize = line[1].parse().unwrap();
        assert_eq!(line[0], source[job][13], "the label of source job {job}");
        assert_eq!(line[3], source[job][17], "ACF peak of source job {job}");
        assert_eq!(line[4], source[job][18], "ACF lag of source job {job}");
    }
}
