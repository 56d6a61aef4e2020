//! Network faults on loopback (`support::faults`): a fault-injecting proxy between the
//! workers and the coordinator and another between a client and the coordinator adds 200 ms
//! each way, resets connections mid-stream, then blackholes everything for longer than the
//! lease timeout and heals. The run ends with the fault-free digest, no evaluation is stored
//! twice, every worker is working again soon after the heal, and `mfprc watch`, cut off on
//! the way, reconnects by itself and exits 0.

mod support;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mfprc_proto::pb;
use support::faults::{Fault, FaultProxy};
use support::*;

/// How soon after the heal every worker must have a result accepted again: the workers'
/// reconnect backoff is capped at 5 s by default; this leaves room for a loaded machine.
const BACK_TO_WORK: Duration = Duration::from_secs(30);

async fn accepted(port: u16) -> f64 {
    metric(&scrape_metrics(port).await, "mfprc_worker_accepted_total").unwrap_or(0.0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn latency_resets_and_a_blackhole_past_the_lease_change_nothing() {
    let scratch = Scratch::new("network");
    // 8 x 30 evaluations of 150 ms on 4 slots: about 10 s without faults.
    let spec = test_problem_spec("dtlz2", 8, 29, 5, 150);
    let expected = reference_digest(&spec);
    let metrics_port = free_port();
    let opts = CoordinatorOptions {
        metrics_port: Some(metrics_port),
        ..CoordinatorOptions::default()
    };
    let c = start_coordinator(&scratch, &scratch.path("db.sqlite"), &opts, "a").await;
    let to_workers = FaultProxy::start(c.port).await;
    let to_client = FaultProxy::start(c.port).await;
    let worker_ports = [free_port(), free_port()];
    let _workers: Vec<Proc> = worker_ports
        .iter()
        .enumerate()
        .map(|(i, port)| {
            let listen = format!("127.0.0.1:{port}");
            start_worker_with(
                &scratch,
                &to_workers.addr,
                None,
                2,
                &format!("w{i}"),
                &["--metrics-listen", &listen],
            )
        })
        .collect();
    // The test's own client goes straight to the coordinator; the watch goes through a proxy.
    let mut direct = client(&c.addr, None).await;
    let run_id = submit(&mut direct, &spec).await;
    let watch_log = scratch.path("watch.log");
    let mut watch = Command::new(MFPRC)
        .args([
            "watch",
            &run_id.to_string(),
            "--coordinator",
            &to_client.addr,
        ])
        .env_remove("MFPRC_TOKEN")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&watch_log).unwrap())
        .spawn()
        .unwrap();
    let running = |run: &pb::Run| run.state == pb::RunState::Running as i32;
    let get = |mut c: mfprc_proto::CoordinatorClient| async move {
        c.get_run(pb::GetRunRequest { run_id })
            .await
            .unwrap()
            .into_inner()
    };

    // 200 ms each way.
    to_workers.set(Fault::Latency(Duration::from_millis(200)));
    to_client.set(Fault::Latency(Duration::from_millis(200)));
    tokio::time::sleep(Duration::from_secs(2)).await;
    // Resets mid-stream: half of the live connections every 300 ms, and the watch's now.
    to_workers.set(Fault::Resets {
        share: 0.5,
        every: Duration::from_millis(300),
    });
    to_client.set(Fault::None);
    assert!(
        to_client.reset_all() >= 1,
        "the watch's connection was reset"
    );
    tokio::time::sleep(Duration::from_secs(2)).await;
    assert!(to_workers.resets() >= 1, "some worker connection was reset");
    // A blackhole three lease timeouts long, then healed.
    to_workers.set(Fault::Blackhole);
    to_client.set(Fault::Blackhole);
    tokio::time::sleep(Duration::from_secs(3)).await;
    let before = [
        accepted(worker_ports[0]).await,
        accepted(worker_ports[1]).await,
    ];
    assert!(
        running(&get(direct.clone()).await),
        "the run outlasted the faults"
    );
    to_workers.set(Fault::None);
    to_client.set(Fault::None);
    let healed = Instant::now();
    let mut back = [None, None];
    while back.iter().any(Option::is_none) {
        for (i, port) in worker_ports.iter().enumerate() {
            if back[i].is_none() && accepted(*port).await > before[i] {
                back[i] = Some(healed.elapsed());
            }
        }
        let run = get(direct.clone()).await;
        if !running(&run) {
            break;
        }
        assert!(
            healed.elapsed() < BACK_TO_WORK,
            "workers back to work after the heal: {back:?}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    eprintln!("after the heal, each worker had a result accepted within {back:?}");

    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(end.population_digest, expected, "the fault-free population");
    let (_, evals) = results(&mut direct, run_id).await;
    assert_eq!(evals.len(), 8 * 30);
    let mut ids: Vec<u64> = evals.iter().map(|e| e.candidate_id.0).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), 8 * 30, "no evaluation stored twice");
    let m = scrape_metrics(metrics_port).await;
    eprintln!(
        "leases expired {:?}, workers {:?}, proxy connections {} (workers) and {} (watch), resets {}",
        metric(&m, "mfprc_leases_expired_total"),
        metric(&m, "mfprc_workers"),
        to_workers.accepted(),
        to_client.accepted(),
        to_workers.resets(),
    );

    // The watch followed the run to its end by itself, through the reset and the blackhole.
    let start = Instant::now();
    let status = loop {
        if let Some(s) = watch.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the watch did not end"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let log = std::fs::read_to_string(&watch_log).unwrap();
    assert!(status.success(), "{log}");
    assert!(log.contains("lost the coordinator"), "{log}");
    assert!(log.contains("reconnected after"), "{log}");
    assert!(
        log.contains("gen   29"),
        "it saw the last generation: {log}"
    );
}

/// A study's jobs name their subject by its SHA-256; each worker fetches the bytes once and
/// keeps them. Measured through a counting proxy: the bytes sent to the workers per job.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_sends_its_subject_to_each_worker_once() {
    let scratch = Scratch::new("wire-bytes");
    let c = start_default_coordinator(&scratch).await;
    let proxy = FaultProxy::start(c.port).await;
    let ports = [free_port(), free_port()];
    let _workers: Vec<Proc> = ports
        .iter()
        .enumerate()
        .map(|(i, port)| {
            let listen = format!("127.0.0.1:{port}");
            let metrics = ["--metrics-listen", &listen];
            start_worker_with(&scratch, &proxy.addr, None, 1, &format!("w{i}"), &metrics)
        })
        .collect();
    let out = scratch.path("faces");
    let faces = "1,2,3,4,5,6,7,8,9,10,11,12";
    let mut args = vec!["faces", "--faces", faces];
    args.extend(studies::SHORT);
    args.extend(["--coordinator", &c.addr, "--out", out.to_str().unwrap()]);
    studies::study(&args);
    let jobs = 12u64;
    let subject = std::fs::metadata(out.join("subject.subject"))
        .unwrap()
        .len();
    let (up, down) = proxy.bytes();
    let per_job = down / jobs;
    eprintln!(
        "subject {subject} bytes; to the workers {down} bytes ({per_job} a job), from them {up} ({} a job)",
        up / jobs
    );
    let mut fetches = Vec::new();
    for port in ports {
        let m = scrape_metrics(port).await;
        fetches.push(metric(&m, "mfprc_worker_subject_fetches_total").expect("the metric"));
    }
    // Each worker fetched the subject at most once, and the jobs ran on fetched bytes.
    assert!(
        fetches.iter().all(|&n| n <= 1.0) && fetches.iter().sum::<f64>() >= 1.0,
        "fetches per worker: {fetches:?}"
    );
    // Beside the fetches: the jobs' specs, leases and heartbeats.
    assert!(
        down < 2 * subject + jobs * 4096,
        "{down} bytes to the workers for {jobs} jobs of a {subject}-byte subject"
    );
}
