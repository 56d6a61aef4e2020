//! End-to-end tests of the coordinator/worker system: real processes on 127.0.0.1.
//!
//! The property that matters most is determinism: the same spec and seed give a
//! bit-identical final population (compared through `population_digest`, a SHA-256 over
//! ids, genes, objectives, ranks and crowding distances) whether evaluated by `mfprc
//! evolve`, by one or several worker processes, with workers SIGKILLed mid-generation, with
//! the coordinator SIGKILLed and restarted, or with a worker reporting garbage.

mod support;

use std::collections::HashMap;
use std::process::Command;
use std::time::{Duration, Instant};

use mfprc_proto::pb;
use support::*;
use tonic::Code;

fn mfprc_spec(seed: u64) -> String {
    format!(
        "name = \"mfprc-e2e\"\nseed = {seed}\n[evolution]\npopulation_size = 8\ngenerations = 3\n\
         [evaluation]\nkind = \"mfprc\"\nopen_loop_steps = 300\nclosed_loop_steps = 300\n"
    )
}

fn evolve(scratch: &Scratch, spec: &str, workers: u32, tag: &str) -> serde_json::Value {
    let spec_path = scratch.path(&format!("spec-{tag}.toml"));
    std::fs::write(&spec_path, spec).unwrap();
    let out = scratch.path(&format!("evolve-{tag}"));
    let output = Command::new(MFPRC)
        .arg("evolve")
        .arg(&spec_path)
        .arg("--out")
        .arg(&out)
        .arg("--workers")
        .arg(workers.to_string())
        .env_remove("MFPRC_TOKEN")
        .output()
        .expect("mfprc evolve runs");
    assert!(
        output.status.success(),
        "mfprc evolve failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn json_objectives(front: &serde_json::Value) -> Vec<(u64, Vec<u64>)> {
    let mut v: Vec<(u64, Vec<u64>)> = front
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            let objs: Vec<f64> = i["outcome"]["objectives"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            (i["id"].as_u64().unwrap(), bits(&objs))
        })
        .collect();
    v.sort();
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cluster_of_two_workers_matches_evolve_bit_for_bit() {
    let scratch = Scratch::new("mfprc");
    let spec = mfprc_spec(5);
    let evolved = evolve(&scratch, &spec, 2, "a");
    assert_eq!(evolved["state"], "finished");

    let c = start_default_coordinator(&scratch).await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let mut client = client(&c.addr, None).await;
    let run_id = submit(&mut client, &spec).await;
    let end = follow(&mut client, run_id, |_, _| {}).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(
        end.population_digest,
        evolved["population_digest"].as_str().unwrap()
    );
    let (front, evals) = results(&mut client, run_id).await;
    assert_eq!(evals.len(), 32);
    let mut cluster_front: Vec<(u64, Vec<u64>)> = front
        .iter()
        .map(|i| (i.candidate_id, bits(&i.objectives)))
        .collect();
    cluster_front.sort();
    assert_eq!(cluster_front, json_objectives(&evolved["pareto_front"]));
    let workers: std::collections::BTreeSet<&str> = evals
        .iter()
        .filter(|e| !e.cached)
        .map(|e| e.worker_id.as_str())
        .collect();
    assert_eq!(workers.len(), 2, "both workers took part: {workers:?}");
    // `mfprc export` draws the same figures as `evolve`, and a candidate of the run on the
    // coordinator reproduces its stored objectives bit for bit.
    let out = scratch.path("export");
    let export = Command::new(MFPRC)
        .args([
            "export",
            &run_id.to_string(),
            "--coordinator",
            &c.addr,
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        export.status.success(),
        "{}",
        String::from_utf8_lossy(&export.stderr)
    );
    for stem in ["objectives", "hypervolume", "front", "genes"] {
        assert!(out.join(format!("{stem}.png")).exists(), "{stem}.png");
        assert!(out.join(format!("{stem}.svg")).exists(), "{stem}.svg");
    }
    let member = front[0].candidate_id;
    assert!(
        out.join(format!("phenotypes/candidate-{member}.json"))
            .exists()
    );
    let rep = Command::new(MFPRC)
        .args([
            "reproduce",
            "--from",
            &format!("{run_id}:{member}"),
            "--coordinator",
            &c.addr,
            "--out",
        ])
        .arg(scratch.path("reproduce"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&rep.stdout);
    assert!(
        stdout.contains("reproduced bit for bit"),
        "{stdout}{}",
        String::from_utf8_lossy(&rep.stderr)
    );
}

/// Another body on the cluster: a run spec whose evaluation carries a structure (the
/// triangular prism of robots/prism3.toml) runs on a worker process and ends with the same
/// population as `mfprc evolve`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_structures_run_on_the_cluster_matches_evolve_bit_for_bit() {
    let scratch = Scratch::new("structure");
    let spec = prism_run_spec("prism-e2e", 3, 2);
    let evolved = evolve(&scratch, &spec, 2, "p");
    assert_eq!(evolved["state"], "finished");

    let c = start_default_coordinator(&scratch).await;
    let _w = start_worker(&scratch, &c.addr, None, 2, "w");
    let mut client = client(&c.addr, None).await;
    let run_id = submit(&mut client, &spec).await;
    let end = follow(&mut client, run_id, |_, _| {}).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(
        end.population_digest,
        evolved["population_digest"].as_str().unwrap()
    );
    let (_, evals) = results(&mut client, run_id).await;
    assert_eq!(evals.len(), 12);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_worker_four_workers_and_evolve_agree() {
    let scratch = Scratch::new("counts");
    let spec = test_problem_spec("zdt1", 16, 4, 9, 0);
    let expected = reference_digest(&spec);
    assert_eq!(
        evolve(&scratch, &spec, 3, "z")["population_digest"],
        expected.as_str()
    );
    for (n, tag) in [(1usize, "one"), (4, "four")] {
        let c = start_coordinator(
            &scratch,
            &scratch.path(&format!("db-{tag}.sqlite")),
            &CoordinatorOptions::default(),
            tag,
        )
        .await;
        let _workers: Vec<Proc> = (0..n)
            .map(|i| start_worker(&scratch, &c.addr, None, 1, &format!("{tag}{i}")))
            .collect();
        let mut client = client(&c.addr, None).await;
        let run_id = submit(&mut client, &spec).await;
        let end = follow(&mut client, run_id, |_, _| {}).await;
        assert_eq!(end.population_digest, expected, "{n} workers");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkilled_worker_mid_generation_changes_nothing() {
    let scratch = Scratch::new("killworker");
    let spec = test_problem_spec("zdt1", 8, 3, 4, 40);
    let expected = reference_digest(&spec);
    let c = start_default_coordinator(&scratch).await;
    let mut victim = start_worker(&scratch, &c.addr, None, 2, "victim");
    let _survivor = start_worker(&scratch, &c.addr, None, 1, "survivor");
    let mut client = client(&c.addr, None).await;
    let run_id = submit(&mut client, &spec).await;
    let mut killed = false;
    let end = follow(&mut client, run_id, |generation, done| {
        if !killed && generation == 1 && done >= 2 {
            victim.kill();
            killed = true;
        }
    })
    .await;
    assert!(killed, "the worker was killed mid-generation");
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(end.population_digest, expected);
    let (_, evals) = results(&mut client, run_id).await;
    assert_eq!(evals.len(), 32);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkilled_coordinator_resumes_from_its_database() {
    let scratch = Scratch::new("killcoord");
    let spec = test_problem_spec("zdt2", 8, 4, 12, 30);
    let expected = reference_digest(&spec);
    let db = scratch.path("db.sqlite");
    // Long leases: nothing may expire and be dispatched twice (the test counts dispatches).
    let opts = CoordinatorOptions {
        lease_timeout_s: 10.0,
        heartbeat_interval_s: 0.5,
        ..CoordinatorOptions::default()
    };
    let mut c = start_coordinator(&scratch, &db, &opts, "first").await;
    let _w1 = start_worker(&scratch, &c.addr, None, 1, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 1, "w2");
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    let mut stream = cl
        .watch_run(pb::WatchRunRequest { run_id })
        .await
        .unwrap()
        .into_inner();
    while let Some(event) = stream.message().await.unwrap() {
        if let Some(pb::run_event::Event::Progress(p)) = event.event
            && p.generation == 2
            && p.done >= 3
        {
            break;
        }
    }
    c.proc.kill();
    drop(stream);
    // What the dead coordinator had stored.
    let before = {
        let store = mfprc_coordinator::Store::open(&db, mfprc_coordinator::StoreOptions::default())
            .unwrap();
        store.evaluations(run_id).unwrap()
    };
    assert!(
        before.len() >= 8 + 8 + 3,
        "stored before the kill: {}",
        before.len()
    );
    assert!(before.len() < 40);

    let restarted = CoordinatorOptions {
        port: c.port,
        ..opts
    };
    let c2 = start_coordinator(&scratch, &db, &restarted, "second").await;
    let end = wait_finished(&c2.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(end.population_digest, expected);
    let mut cl = client(&c2.addr, None).await;
    let (_, after) = results(&mut cl, run_id).await;
    assert_eq!(after.len(), 40);
    let after_by_id: HashMap<u64, _> = after.iter().map(|e| (e.candidate_id.0, e)).collect();
    for b in &before {
        let a = after_by_id[&b.candidate_id.0];
        assert_eq!(
            a, b,
            "candidate {} was stored before the kill and is unchanged",
            b.candidate_id
        );
        assert_eq!(a.lease_id, b.lease_id);
    }
    let dispatched_after = end.dispatched;
    let fresh_after = after
        .iter()
        .filter(|e| !before.iter().any(|b| b.candidate_id == e.candidate_id) && !e.cached)
        .count() as u64;
    assert_eq!(
        dispatched_after, fresh_after,
        "the restarted coordinator dispatched only what was not stored"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn calls_without_the_token_are_refused() {
    let scratch = Scratch::new("token");
    let opts = CoordinatorOptions {
        token: Some("correct horse".into()),
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    for token in [None, Some("wrong")] {
        let mut cl = client(&c.addr, token).await;
        let e = cl.list_runs(pb::ListRunsRequest {}).await.unwrap_err();
        assert_eq!(e.code(), Code::Unauthenticated);
        let e = cl
            .submit_run(pb::SubmitRunRequest {
                spec_toml: test_problem_spec("zdt1", 8, 1, 1, 0),
                subject: Vec::new(),
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::Unauthenticated);
        let e = cl
            .watch_run(pb::WatchRunRequest { run_id: 1 })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::Unauthenticated);
        let mut wc = worker_client(&c.addr, token).await;
        let e = wc
            .register(pb::RegisterRequest {
                name: "intruder".into(),
                capacity: 1,
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::Unauthenticated);
        let e = wc
            .report_result(pb::ReportResultRequest::default())
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::Unauthenticated);
    }
    // A worker without the token gives up (exit code 1) instead of retrying forever.
    let mut intruder = start_worker(&scratch, &c.addr, None, 1, "intruder");
    let status = intruder.child.wait().unwrap();
    assert!(!status.success());
    // With the token everything works and nothing was stored by the refused calls.
    let mut cl = client(&c.addr, Some("correct horse")).await;
    assert!(
        cl.list_runs(pb::ListRunsRequest {})
            .await
            .unwrap()
            .into_inner()
            .runs
            .is_empty()
    );
    // A worker built from other evaluation code is refused even with the token.
    let mut wc = worker_client(&c.addr, Some("correct horse")).await;
    let e = wc
        .register(pb::RegisterRequest {
            name: "other build".into(),
            capacity: 1,
            evaluator_id: "mfprc-evaluator/0.0.0/0000000000000000".into(),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    let _w = start_worker(&scratch, &c.addr, Some("correct horse"), 1, "w");
    let run_id = submit(&mut cl, &test_problem_spec("zdt1", 8, 1, 1, 0)).await;
    let end = follow(&mut cl, run_id, |_, _| {}).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_run_specs_are_refused_and_nothing_is_stored() {
    let scratch = Scratch::new("specs");
    let c = start_default_coordinator(&scratch).await;
    let mut cl = client(&c.addr, None).await;
    let mfprc = "[evaluation]\nkind = \"mfprc\"\n";
    let table: Vec<(String, &str)> = vec![
        ("this is = = not toml".into(), "spec"),
        ("bogus_key = 1".into(), "bogus_key"),
        ("seed = \"one\"".into(), "seed"),
        (
            "[evolution]\npopulation_size = 0".into(),
            "evolution.population_size",
        ),
        (
            "[evolution]\npopulation_size = -8".into(),
            "evolution.population_size",
        ),
        (
            "[evolution]\npopulation_size = 7".into(),
            "evolution.population_size",
        ),
        (
            "[evolution]\ngenerations = 0".into(),
            "evolution.generations",
        ),
        (
            "[evolution]\npopulation_size = 100000\ngenerations = 100000".into(),
            "evolution.generations",
        ),
        ("[evolution]\npreset = \"fancy\"".into(), "evolution.preset"),
        (
            "[evolution]\nreference_point = [0.0]".into(),
            "evolution.reference_point",
        ),
        (
            "[evolution]\nmutation_rate = 0.1".into(),
            "evolution.mutation_rate",
        ),
        (
            format!("{mfprc}open_loop_steps = 1"),
            "evaluation.open_loop_steps",
        ),
        (
            format!("{mfprc}closed_loop_steps = 100000000000"),
            "evaluation.closed_loop_steps",
        ),
        (
            format!("{mfprc}[evaluation.bounds.a]\nlow = 0.3\nhigh = 0.01"),
            "evaluation.bounds.a",
        ),
        (
            format!("{mfprc}[evaluation.robot.bars]\nlength = -0.9"),
            "evaluation.robot",
        ),
        (
            format!("{mfprc}[evaluation.robot]\nwheels = 4"),
            "evaluation.robot.wheels",
        ),
        (
            format!("{mfprc}[evaluation.ridge]\nbeta = -1.0"),
            "evaluation.ridge.beta",
        ),
        ("[evaluation]\nkind = \"teleport\"".into(), "evaluation"),
        (
            "[evaluation]\nkind = \"test_problem\"\nproblem = \"zdt99\"".into(),
            "evaluation.problem",
        ),
        (
            "[evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\nn_obj = 3".into(),
            "evaluation.n_obj",
        ),
    ];
    assert!(table.len() >= 10);
    for (spec, field) in &table {
        let e = cl
            .submit_run(pb::SubmitRunRequest {
                spec_toml: spec.clone(),
                subject: Vec::new(),
                ..Default::default()
            })
            .await
            .expect_err(spec);
        assert_eq!(e.code(), Code::InvalidArgument, "{spec}: {}", e.message());
        assert!(
            e.message().contains(&format!("`{field}")),
            "{spec:?}: the message {:?} names {field}",
            e.message()
        );
    }
    let runs = cl
        .list_runs(pb::ListRunsRequest {})
        .await
        .unwrap()
        .into_inner()
        .runs;
    assert!(runs.is_empty(), "a refused spec left a run behind");
    let store = mfprc_coordinator::Store::open(
        &scratch.path("db.sqlite"),
        mfprc_coordinator::StoreOptions::default(),
    )
    .unwrap();
    assert!(store.load_runs().unwrap().is_empty());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_reporting_garbage_does_not_change_the_outcome() {
    let scratch = Scratch::new("garbage");
    let spec = test_problem_spec("dtlz2", 8, 3, 3, 20);
    let expected = reference_digest(&spec);
    let c = start_default_coordinator(&scratch).await;
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    // The saboteur registers first, so it gets work before the honest worker exists.
    let mut bad = worker_client(&c.addr, None).await;
    let me = bad
        .register(pb::RegisterRequest {
            name: "saboteur".into(),
            capacity: 2,
            evaluator_id: mfprc_runs::EVALUATOR_ID.into(),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner()
        .worker_id;
    let _honest = start_worker(&scratch, &c.addr, None, 1, "honest");
    let mut refused = 0;
    let mut n = 0u32;
    let start = Instant::now();
    loop {
        let state = cl
            .get_run(pb::GetRunRequest { run_id })
            .await
            .unwrap()
            .into_inner()
            .state;
        if state != pb::RunState::Running as i32 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run does not finish"
        );
        let items = match bad
            .acquire_work(pb::AcquireWorkRequest {
                worker_id: me.clone(),
                max_jobs: 2,
                wait_ms: 100,
            })
            .await
        {
            Ok(r) => r.into_inner().items,
            // Forgotten for not heartbeating: come back under a new id.
            Err(e) if e.code() == Code::NotFound => {
                break;
            }
            Err(e) => panic!("{e}"),
        };
        for item in items {
            n += 1;
            let garbage = match n % 5 {
                0 => pb::JobResult {
                    objectives: vec![f64::NAN, 0.5, 0.5],
                    ..Default::default()
                },
                1 => pb::JobResult {
                    objectives: vec![0.1],
                    ..Default::default()
                },
                2 => pb::JobResult {
                    objectives: vec![0.0, f64::INFINITY, 0.0],
                    ..Default::default()
                },
                3 => pb::JobResult {
                    objectives: vec![0.0; 3],
                    duration_s: f64::NAN,
                    ..Default::default()
                },
                _ => pb::JobResult {
                    unsupported: true,
                    ..Default::default()
                },
            };
            let r = bad
                .report_result(pb::ReportResultRequest {
                    worker_id: me.clone(),
                    lease_id: item.lease_id,
                    result: Some(garbage),
                })
                .await;
            match r {
                Err(e) => {
                    assert_eq!(e.code(), Code::InvalidArgument);
                    refused += 1;
                }
                Ok(r) => assert!(!r.into_inner().accepted),
            }
            // Reports for leases that are not its own, or do not exist, are harmless too.
            let r = bad
                .report_result(pb::ReportResultRequest {
                    worker_id: me.clone(),
                    lease_id: item.lease_id ^ 0xdead_beef,
                    result: Some(pb::JobResult {
                        objectives: vec![0.0; 3],
                        ..Default::default()
                    }),
                })
                .await
                .unwrap();
            assert!(!r.into_inner().accepted);
        }
    }
    assert!(refused > 0, "the saboteur got work");
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.population_digest, expected);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_hands_back_running_work() {
    let scratch = Scratch::new("sigterm");
    // Long leases: the hand-back, not an expiry, must be what frees the job.
    let opts = CoordinatorOptions {
        lease_timeout_s: 60.0,
        heartbeat_interval_s: 1.0,
        ..CoordinatorOptions::default()
    };
    let spec = test_problem_spec("zdt1", 4, 1, 2, 1500);
    let expected = reference_digest(&spec);
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let mut leaving = start_worker(&scratch, &c.addr, None, 4, "leaving");
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    // Wait until the leaving worker holds all four jobs.
    let start = Instant::now();
    loop {
        let run = cl
            .get_run(pb::GetRunRequest { run_id })
            .await
            .unwrap()
            .into_inner();
        if run.dispatched >= 4 {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(20));
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let t = Instant::now();
    assert!(
        leaving.terminate(Duration::from_secs(10)),
        "the worker exits cleanly on SIGTERM"
    );
    assert!(
        t.elapsed() < Duration::from_millis(1400),
        "it did not wait for the evaluations"
    );
    let _other = start_worker(&scratch, &c.addr, None, 4, "other");
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.population_digest, expected);
    assert!(
        t.elapsed() < Duration::from_secs(30),
        "handed-back work was re-queued at once"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_and_token_end_to_end() {
    let scratch = Scratch::new("tls");
    let pki = make_pki(&scratch);
    let token = "tls-token";
    let opts = CoordinatorOptions {
        token: Some(token.into()),
        tls: Some(pki.clone()),
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    assert!(c.addr.starts_with("https://"));
    let ca = pki.ca.to_str().unwrap();
    let _w = start_worker_with(&scratch, &c.addr, Some(token), 2, "w", &["--tls-ca", ca]);
    let tls = c.tls.clone().unwrap();
    let mut cl = client_tls(&c.addr, Some(token), &tls).await;
    let spec = test_problem_spec("zdt3", 8, 2, 6, 0);
    let run_id = submit(&mut cl, &spec).await;
    let end = follow(&mut cl, run_id, |_, _| {}).await;
    assert_eq!(end.population_digest, reference_digest(&spec));
    // Plain HTTP/2 to a TLS port gets nowhere.
    let plain = c.addr.replacen("https://", "http://", 1);
    if let Ok(channel) = mfprc_proto::client::connect(&plain, Some(token), None).await {
        let mut cl = mfprc_proto::CoordinatorClient::new(channel);
        assert!(cl.list_runs(pb::ListRunsRequest {}).await.is_err());
    }
    // TLS without the token is still refused.
    let mut cl = client_tls(&c.addr, None, &tls).await;
    let e = cl.list_runs(pb::ListRunsRequest {}).await.unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated);
}

/// The services a reflection service of version `$v` (`v1`, `v1alpha`) lists at `$channel`.
macro_rules! reflected_services {
    ($v:ident, $channel:expr) => {{
        use tonic_reflection::pb::$v::ServerReflectionRequest;
        use tonic_reflection::pb::$v::server_reflection_client::ServerReflectionClient;
        use tonic_reflection::pb::$v::server_reflection_request::MessageRequest;
        use tonic_reflection::pb::$v::server_reflection_response::MessageResponse;
        let request = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::ListServices(String::new())),
        };
        let mut responses = ServerReflectionClient::new($channel)
            .server_reflection_info(tokio_stream::iter(vec![request]))
            .await
            .unwrap()
            .into_inner();
        let response = responses.message().await.unwrap().unwrap();
        let Some(MessageResponse::ListServicesResponse(list)) = response.message_response else {
            panic!("not a service list");
        };
        list.service
            .into_iter()
            .map(|s| s.name)
            .collect::<Vec<String>>()
    }};
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reflection_lists_the_services_as_grpcurl_sees_them() {
    let scratch = Scratch::new("reflection");
    let opts = CoordinatorOptions {
        token: Some("t".into()),
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let channel = mfprc_proto::client::endpoint(&c.addr, None)
        .unwrap()
        .connect()
        .await
        .unwrap();
    // v1 (grpcurl) and v1alpha (Python's grpcio-reflection, older tools) list the same.
    let v1 = reflected_services!(v1, channel.clone());
    let v1alpha = reflected_services!(v1alpha, channel);
    for names in [&v1, &v1alpha] {
        for expected in [
            "mfprc.v1.Coordinator",
            "mfprc.v1.WorkerHub",
            "grpc.health.v1.Health",
        ] {
            assert!(
                names.iter().any(|n| n == expected),
                "{expected} in {names:?}"
            );
        }
    }
    // The health service answers without the token (for probes); the mfprc services do not.
    let out = Command::new(MFPRC)
        .args(["health", "--coordinator", &c.addr])
        .env_remove("MFPRC_TOKEN")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "SERVING");
}
