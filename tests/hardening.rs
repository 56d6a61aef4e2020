//! End-to-end tests of the cluster's failure model with real processes on 127.0.0.1: a
//! paused (SIGSTOP) coordinator or worker changes no result; a job every worker refuses
//! ends its run failed with the reason; mutual TLS; the workers' refusal exit; the CLI's exit
//! codes, idempotent submits and deletion; metrics scraped over HTTP.

mod support;

use std::process::{Command, Output};
use std::time::{Duration, Instant};

use mfprc_proto::pb;
use support::*;
use tonic::Code;

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{sig} {pid}");
}

/// `mfprc ARGS` with RUST_BACKTRACE=1 (as many Rust users have it set).
fn mfprc(args: &[&str]) -> Output {
    Command::new(MFPRC)
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .env_remove("MFPRC_TOKEN")
        .env_remove("MFPRC_COORDINATOR")
        .output()
        .expect("mfprc runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_coordinator_paused_six_times_past_the_lease_timeout_changes_nothing() {
    let scratch = Scratch::new("pause-coordinator");
    // Evaluations of 1.5 s outlast the 1.3 s pauses; the lease timeout is 1 s.
    let spec = test_problem_spec("dtlz2", 8, 9, 11, 1500);
    let expected = reference_digest(&spec);
    let metrics_port = free_port();
    let opts = CoordinatorOptions {
        metrics_port: Some(metrics_port),
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let _w1 = start_worker(&scratch, &c.addr, None, 4, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 4, "w2");
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    tokio::time::sleep(Duration::from_millis(600)).await;
    for _ in 0..6 {
        signal(c.proc.pid(), "STOP");
        std::thread::sleep(Duration::from_millis(1300));
        signal(c.proc.pid(), "CONT");
        tokio::time::sleep(Duration::from_millis(400)).await;
    }
    let during = cl
        .get_run(pb::GetRunRequest { run_id })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(
        during.state,
        pb::RunState::Running as i32,
        "every pause hit the running run"
    );
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(
        end.population_digest, expected,
        "the same population as evolve"
    );
    let (_, evals) = results(&mut cl, run_id).await;
    assert_eq!(evals.len(), 8 * 10);
    let evaluated = evals.iter().filter(|e| !e.cached).count() as f64;
    assert!(
        evals
            .iter()
            .all(|e| e.outcome.is_valid() && e.failure.is_none()),
        "no candidate failed"
    );
    let m = scrape_metrics(metrics_port).await;
    assert_eq!(metric(&m, "mfprc_leases_expired_total"), Some(0.0), "{m}");
    assert!(
        metric(&m, "mfprc_driver_stalls_total").unwrap() >= 6.0,
        "{m}"
    );
    assert_eq!(
        metric(&m, "mfprc_evaluations_total"),
        Some(evaluated),
        "{m}"
    );
    assert_eq!(metric(&m, "mfprc_workers"), Some(2.0), "{m}");
    assert!(m.contains("mfprc_runs{state=\"finished\"} 1"), "{m}");
    assert!(
        m.contains("# TYPE mfprc_evaluation_seconds histogram"),
        "{m}"
    );
    assert_eq!(
        metric(&m, "mfprc_evaluation_seconds_count"),
        Some(evaluated),
        "{m}"
    );
    let (status, body) = http_get(metrics_port, "/healthz").await;
    assert_eq!((status, body.as_str()), (200, "ok\n"));
    assert_eq!(http_get(metrics_port, "/nothing").await.0, 404);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_paused_past_its_lease_is_refused_and_changes_nothing() {
    let scratch = Scratch::new("pause-worker");
    let spec = test_problem_spec("zdt2", 8, 2, 12, 800);
    let expected = reference_digest(&spec);
    let metrics_port = free_port();
    let worker_metrics = free_port();
    let opts = CoordinatorOptions {
        metrics_port: Some(metrics_port),
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let port_flag = format!("127.0.0.1:{worker_metrics}");
    let mut sleeper = start_worker_with(
        &scratch,
        &c.addr,
        None,
        4,
        "sleeper",
        &["--metrics-listen", &port_flag],
    );
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    // The sleeper holds four leases once its slots are busy.
    let start = Instant::now();
    loop {
        let body = try_http_get(worker_metrics, "/metrics")
            .await
            .map(|r| r.1)
            .unwrap_or_default();
        if metric(&body, "mfprc_worker_busy_slots") == Some(4.0) {
            assert_eq!(metric(&body, "mfprc_worker_capacity"), Some(4.0), "{body}");
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "{body}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    signal(sleeper.pid(), "STOP");
    let _awake = start_worker(&scratch, &c.addr, None, 4, "awake");
    std::thread::sleep(Duration::from_millis(2500));
    signal(sleeper.pid(), "CONT");
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.population_digest, expected);
    let m = scrape_metrics(metrics_port).await;
    assert!(
        metric(&m, "mfprc_leases_expired_total").unwrap() >= 1.0,
        "the sleeper's leases expired: {m}"
    );
    // Its late reports were refused: the log says so.
    let start = Instant::now();
    loop {
        let log = std::fs::read_to_string(scratch.path("worker-sleeper.log")).unwrap();
        if log.contains("result not accepted") {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "{log}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (_, evals) = results(&mut cl, run_id).await;
    assert!(
        evals
            .iter()
            .all(|e| e.worker_id.is_empty() || e.outcome.is_valid())
    );
    assert!(sleeper.terminate(Duration::from_secs(10)));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_every_worker_refuses_ends_the_run_failed_with_the_reason() {
    let scratch = Scratch::new("refused");
    let c = start_default_coordinator(&scratch).await;
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &test_problem_spec("zdt1", 4, 2, 1, 0)).await;
    // Two workers that cannot run anything: both answer `unsupported` and keep heartbeating.
    let mut workers = Vec::new();
    for name in ["old-a", "old-b"] {
        let mut w = worker_client(&c.addr, None).await;
        let id = w
            .register(pb::RegisterRequest {
                name: name.into(),
                capacity: 4,
                evaluator_id: mfprc_runs::EVALUATOR_ID.into(),
                ..Default::default()
            })
            .await
            .unwrap()
            .into_inner()
            .worker_id;
        workers.push((w, id));
    }
    let start = Instant::now();
    let end = loop {
        let run = cl
            .get_run(pb::GetRunRequest { run_id })
            .await
            .unwrap()
            .into_inner();
        if run.state != pb::RunState::Running as i32 {
            break run;
        }
        assert!(
            start.elapsed() < Duration::from_secs(15),
            "the run still runs after 15 s"
        );
        for (w, id) in &mut workers {
            w.heartbeat(pb::HeartbeatRequest {
                worker_id: id.clone(),
                lease_ids: Vec::new(),
            })
            .await
            .unwrap();
            let items = w
                .acquire_work(pb::AcquireWorkRequest {
                    worker_id: id.clone(),
                    max_jobs: 4,
                    wait_ms: 50,
                })
                .await
                .unwrap()
                .into_inner()
                .items;
            for item in items {
                let r = w
                    .report_result(pb::ReportResultRequest {
                        worker_id: id.clone(),
                        lease_id: item.lease_id,
                        result: Some(pb::JobResult {
                            unsupported: true,
                            failure: "unknown job kind".into(),
                            ..Default::default()
                        }),
                    })
                    .await;
                assert_eq!(r.unwrap_err().code(), Code::InvalidArgument);
            }
        }
    };
    assert_eq!(end.state, pb::RunState::Failed as i32);
    assert!(
        end.error.contains("refused") && end.error.contains("cannot run this job kind"),
        "{}",
        end.error
    );
    // The CLI says so and exits 3.
    let out = mfprc(&["watch", &run_id.to_string(), "--coordinator", &c.addr]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    let t = text(&out);
    assert!(t.contains(&format!("error: run {run_id} failed")), "{t}");
    assert!(!t.contains("stack backtrace"), "{t}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutual_tls_end_to_end() {
    let scratch = Scratch::new("mtls");
    let pki = make_pki(&scratch);
    let opts = CoordinatorOptions {
        tls: Some(pki.clone()),
        require_client_cert: true,
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let (ca, cert, key) = (
        pki.ca.to_str().unwrap(),
        pki.client_cert.to_str().unwrap(),
        pki.client_key.to_str().unwrap(),
    );
    let _w = start_worker_with(
        &scratch,
        &c.addr,
        None,
        2,
        "w",
        &["--tls-ca", ca, "--tls-cert", cert, "--tls-key", key],
    );
    let mut cl = client_tls(&c.addr, None, &pki.client_with_cert()).await;
    let spec = test_problem_spec("zdt1", 8, 2, 3, 0);
    let run_id = submit(&mut cl, &spec).await;
    let end = follow(&mut cl, run_id, |_, _| {}).await;
    assert_eq!(end.population_digest, reference_digest(&spec));
    // Without a client certificate the handshake (or the first call) fails.
    let refused = match mfprc_proto::client::connect(&c.addr, None, Some(&pki.client())).await {
        Err(_) => true,
        Ok(channel) => mfprc_proto::client::coordinator_client(channel)
            .list_runs(pb::ListRunsRequest {})
            .await
            .is_err(),
    };
    assert!(refused, "a client without a certificate got in");
    // The CLI presents one with --tls-cert / --tls-key.
    let out = mfprc(&[
        "watch",
        &run_id.to_string(),
        "--coordinator",
        &c.addr,
        "--tls-ca",
        ca,
        "--tls-cert",
        cert,
        "--tls-key",
        key,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let out = mfprc(&["runs", "--coordinator", &c.addr, "--tls-ca", ca]);
    assert_ne!(out.status.code(), Some(0), "{}", text(&out));
}

/// A stand-in coordinator that refuses every registration as a different build would.
#[derive(Debug, Default)]
struct RefusingHub;

#[tonic::async_trait]
impl pb::worker_hub_server::WorkerHub for RefusingHub {
    async fn register(
        &self,
        _: tonic::Request<pb::RegisterRequest>,
    ) -> Result<tonic::Response<pb::RegisterResponse>, tonic::Status> {
        Err(tonic::Status::failed_precondition(
            "the worker's evaluation code (x) differs from the coordinator's (y): run the same build",
        ))
    }
    async fn acquire_work(
        &self,
        _: tonic::Request<pb::AcquireWorkRequest>,
    ) -> Result<tonic::Response<pb::AcquireWorkResponse>, tonic::Status> {
        Err(tonic::Status::unimplemented(""))
    }
    async fn heartbeat(
        &self,
        _: tonic::Request<pb::HeartbeatRequest>,
    ) -> Result<tonic::Response<pb::HeartbeatResponse>, tonic::Status> {
        Err(tonic::Status::unimplemented(""))
    }
    async fn report_result(
        &self,
        _: tonic::Request<pb::ReportResultRequest>,
    ) -> Result<tonic::Response<pb::ReportResultResponse>, tonic::Status> {
        Err(tonic::Status::unimplemented(""))
    }
    async fn release_work(
        &self,
        _: tonic::Request<pb::ReleaseWorkRequest>,
    ) -> Result<tonic::Response<pb::ReleaseWorkResponse>, tonic::Status> {
        Err(tonic::Status::unimplemented(""))
    }
    async fn deregister(
        &self,
        _: tonic::Request<pb::DeregisterRequest>,
    ) -> Result<tonic::Response<pb::DeregisterResponse>, tonic::Status> {
        Err(tonic::Status::unimplemented(""))
    }
    async fn get_subject(
        &self,
        _: tonic::Request<pb::GetSubjectRequest>,
    ) -> Result<tonic::Response<pb::GetSubjectResponse>, tonic::Status> {
        Err(tonic::Status::unimplemented(""))
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refused_worker_exits_non_zero_with_the_reason_and_empty_ids_are_refused() {
    let scratch = Scratch::new("refused-worker");
    // The worker must give up at once, not retry for ever.
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = format!("http://{}", listener.local_addr().unwrap());
    let incoming = tonic::transport::server::TcpIncoming::from(listener);
    tokio::spawn(
        tonic::transport::Server::builder()
            .add_service(pb::worker_hub_server::WorkerHubServer::new(RefusingHub))
            .serve_with_incoming(incoming),
    );
    let mut w = start_worker(&scratch, &addr, None, 1, "other-build");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = w.child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "still retrying");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert_eq!(status.code(), Some(1));
    let log = std::fs::read_to_string(scratch.path("worker-other-build.log")).unwrap();
    assert!(
        log.contains("error: the coordinator refused this worker"),
        "{log}"
    );
    assert!(log.contains("run the same build"), "{log}");
    // A real coordinator refuses a registration without an evaluator id.
    let c = start_default_coordinator(&scratch).await;
    let e = worker_client(&c.addr, None)
        .await
        .register(pb::RegisterRequest {
            name: "anonymous".into(),
            capacity: 1,
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition, "{e}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exit_codes_idempotent_submits_and_deletion() {
    let scratch = Scratch::new("exit-codes");
    let c = start_default_coordinator(&scratch).await;
    let spec_path = scratch.path("spec.toml");
    std::fs::write(&spec_path, test_problem_spec("zdt1", 4, 1, 2, 0)).unwrap();
    let spec = spec_path.to_str().unwrap();
    let submit = |key: &str| {
        mfprc(&[
            "submit",
            spec,
            "--coordinator",
            &c.addr,
            "--quiet",
            "--idempotency-key",
            key,
        ])
    };
    // A retried submit (same key, same spec) answers the same run.
    let first = submit("key-1");
    assert_eq!(first.status.code(), Some(0), "{}", text(&first));
    let again = submit("key-1");
    assert_eq!(
        String::from_utf8_lossy(&again.stdout),
        String::from_utf8_lossy(&first.stdout)
    );
    let run_id: u64 = String::from_utf8_lossy(&first.stdout)
        .trim()
        .parse()
        .unwrap();
    let mut cl = client(&c.addr, None).await;
    let runs = cl
        .list_runs(pb::ListRunsRequest {})
        .await
        .unwrap()
        .into_inner()
        .runs;
    assert_eq!(runs.len(), 1);
    // Cancelled: watch exits 4.
    let out = mfprc(&["cancel", &run_id.to_string(), "--coordinator", &c.addr]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let out = mfprc(&["watch", &run_id.to_string(), "--coordinator", &c.addr]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out));
    // Finished: submit --watch exits 0.
    let _w = start_worker(&scratch, &c.addr, None, 2, "w");
    let out = mfprc(&["submit", spec, "--coordinator", &c.addr, "--watch"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    // User errors: one line, no backtrace although RUST_BACKTRACE=1.
    for (args, says) in [
        (
            vec!["watch", "999", "--coordinator", c.addr.as_str()],
            "run 999 does not exist",
        ),
        (
            vec![
                "submit",
                "/no/such/spec.toml",
                "--coordinator",
                c.addr.as_str(),
            ],
            "error:",
        ),
        (
            vec!["delete", "999", "--coordinator", c.addr.as_str()],
            "not found",
        ),
    ] {
        let out = mfprc(&args);
        let t = text(&out);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {t}");
        assert!(t.contains(says), "{args:?}: {t}");
        assert!(
            !t.contains("stack backtrace") && !t.contains("Some("),
            "{args:?}: {t}"
        );
        assert!(t.trim().starts_with("error:"), "{args:?}: {t}");
    }
    // Deleting an ended run: it is gone.
    let out = mfprc(&["delete", &run_id.to_string(), "--coordinator", &c.addr]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let out = mfprc(&["show", &run_id.to_string(), "--coordinator", &c.addr]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    // The coordinator stops under a watch: it reconnects for --reconnect-for, then exit 5.
    let _slow = start_worker(&scratch, &c.addr, None, 1, "slow");
    std::fs::write(&spec_path, test_problem_spec("zdt2", 4, 50, 2, 200)).unwrap();
    let mut watcher = Command::new(MFPRC)
        .args(["submit", spec, "--coordinator", &c.addr, "--watch"])
        .args(["--reconnect-for", "2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let mut c = c;
    c.proc.kill();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = watcher.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "watch hangs");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert_eq!(status.code(), Some(5));
}
