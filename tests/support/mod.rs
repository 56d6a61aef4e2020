//! Helpers of the end-to-end tests: real `mfprc-coordinator` / `mfprc-worker` / `mfprc`
//! processes on 127.0.0.1 (port 0 or a port from an earlier run), readiness by the address
//! file and the gRPC health service, never by fixed sleeps.

#![allow(dead_code)]

pub mod browser;
pub mod faults;
pub mod studies;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mfprc_nsga2::{Engine, Outcome, run_serial};
use mfprc_proto::client::{ClientTls, connect};
use mfprc_proto::convert::evaluation_from_pb;
use mfprc_proto::{CoordinatorClient, WorkerHubClient, pb};
use mfprc_runs::{EvaluationRecord, EvaluationSpec, RunSpec, RunSummary, population_digest};

pub const COORDINATOR: &str = env!("CARGO_BIN_EXE_mfprc-coordinator");
pub const WORKER: &str = env!("CARGO_BIN_EXE_mfprc-worker");
pub const MFPRC: &str = env!("CARGO_BIN_EXE_mfprc");

/// A child process killed (SIGKILL) when dropped.
#[derive(Debug)]
pub struct Proc {
    pub child: Child,
    pub name: String,
}

impl Proc {
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM, then waits for the exit; returns whether it exited successfully.
    pub fn terminate(&mut self, timeout: Duration) -> bool {
        let _ = Command::new("kill")
            .arg("-TERM")
            .arg(self.pid().to_string())
            .status();
        let start = Instant::now();
        while start.elapsed() < timeout {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status.success();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        self.kill();
        false
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

/// A scratch folder kept when the test fails (its path is printed).
pub struct Scratch {
    pub dir: tempfile::TempDir,
}

impl Scratch {
    pub fn new(name: &str) -> Scratch {
        let dir = tempfile::Builder::new()
            .prefix(&format!("mfprc-e2e-{name}-"))
            .tempdir()
            .expect("a temporary folder");
        Scratch { dir }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let kept = self.dir.path().to_path_buf();
            eprintln!("test failed; logs kept in {}", kept.display());
            std::mem::forget(std::mem::replace(
                &mut self.dir,
                tempfile::tempdir().expect("a temporary folder"),
            ));
        }
    }
}

/// Options of a coordinator process.
#[derive(Clone, Debug)]
pub struct CoordinatorOptions {
    pub token: Option<String>,
    pub lease_timeout_s: f64,
    pub heartbeat_interval_s: f64,
    /// 0: any free port.
    pub port: u16,
    /// Serve TLS with this certificate and key; clients trust `ca`.
    pub tls: Option<TlsFiles>,
    /// With `tls`: require client certificates signed by its CA (mutual TLS).
    pub require_client_cert: bool,
    /// Serve metrics on this port of 127.0.0.1.
    pub metrics_port: Option<u16>,
    /// Serve the dashboard on a free port of 127.0.0.1 (`CoordinatorProc::http`).
    pub http: bool,
}

/// PEM files of a test PKI.
#[derive(Clone, Debug)]
pub struct TlsFiles {
    pub ca: PathBuf,
    pub cert: PathBuf,
    pub key: PathBuf,
    /// A client certificate the CA signed (for mutual TLS), and its key.
    pub client_cert: PathBuf,
    pub client_key: PathBuf,
}

impl TlsFiles {
    pub fn client(&self) -> ClientTls {
        ClientTls {
            ca_cert: self.ca.clone(),
            ..ClientTls::default()
        }
    }

    /// Trusting the CA and presenting the client certificate (mutual TLS).
    pub fn client_with_cert(&self) -> ClientTls {
        ClientTls {
            cert: Some(self.client_cert.clone()),
            key: Some(self.client_key.clone()),
            ..self.client()
        }
    }
}

/// A CA and a certificate it signed for localhost and 127.0.0.1, written to `scratch`.
pub fn make_pki(scratch: &Scratch) -> TlsFiles {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, IsCa, Issuer, KeyPair, KeyUsagePurpose,
    };
    let ca_key = KeyPair::generate().unwrap();
    let mut ca_params = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    // Names of their own: with rcgen's one default name for both, OpenSSL (Python's `ssl`)
    // takes the leaf for self-signed.
    ca_params
        .distinguished_name
        .push(DnType::CommonName, "mfprc test CA");
    ca_params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    let ca_cert = ca_params.self_signed(&ca_key).unwrap();
    let issuer = Issuer::new(ca_params, &ca_key);
    let key = KeyPair::generate().unwrap();
    let mut params =
        CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()]).unwrap();
    params
        .distinguished_name
        .push(DnType::CommonName, "localhost");
    let cert = params.signed_by(&key, &issuer).unwrap();
    let client_key = KeyPair::generate().unwrap();
    let client_cert = CertificateParams::new(vec!["mfprc-worker".to_string()])
        .unwrap()
        .signed_by(&client_key, &issuer)
        .unwrap();
    let files = TlsFiles {
        ca: scratch.path("ca.pem"),
        cert: scratch.path("coordinator.pem"),
        key: scratch.path("coordinator.key"),
        client_cert: scratch.path("client.pem"),
        client_key: scratch.path("client.key"),
    };
    std::fs::write(&files.ca, ca_cert.pem()).unwrap();
    std::fs::write(&files.cert, cert.pem()).unwrap();
    std::fs::write(&files.key, key.serialize_pem()).unwrap();
    std::fs::write(&files.client_cert, client_cert.pem()).unwrap();
    std::fs::write(&files.client_key, client_key.serialize_pem()).unwrap();
    files
}

/// A port of 127.0.0.1 that was free a moment ago.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `GET http://127.0.0.1:port/path` with a plain TCP exchange; returns (status, body).
pub async fn http_get(port: u16, path: &str) -> (u16, String) {
    try_http_get(port, path)
        .await
        .expect("the metrics endpoint accepts")
}

/// Like [`http_get`]; None while nothing listens on the port (a process still starting).
pub async fn try_http_get(port: u16, path: &str) -> Option<(u16, String)> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = tokio::net::TcpStream::connect(("127.0.0.1", port))
        .await
        .ok()?;
    s.write_all(format!("GET {path} HTTP/1.1\r\nHost: localhost\r\n\r\n").as_bytes())
        .await
        .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).await.unwrap();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = text.split_once("\r\n\r\n").map_or("", |b| b.1).to_string();
    Some((status, body))
}

/// The Prometheus page served on `port` of 127.0.0.1 (asserting 200).
pub async fn scrape_metrics(port: u16) -> String {
    let (status, body) = http_get(port, "/metrics").await;
    assert_eq!(status, 200, "{body}");
    body
}

/// The value of an unlabelled sample `name` in a Prometheus exposition.
pub fn metric(text: &str, name: &str) -> Option<f64> {
    text.lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.trim().parse().ok())
}

impl Default for CoordinatorOptions {
    fn default() -> CoordinatorOptions {
        CoordinatorOptions {
            token: None,
            lease_timeout_s: 1.0,
            heartbeat_interval_s: 0.2,
            port: 0,
            tls: None,
            require_client_cert: false,
            metrics_port: None,
            http: false,
        }
    }
}

/// A running coordinator.
pub struct CoordinatorProc {
    pub proc: Proc,
    pub addr: String,
    pub port: u16,
    pub tls: Option<ClientTls>,
    /// The dashboard's host:port, when it serves one.
    pub http: Option<String>,
}

/// Starts a coordinator on `db` and waits until its health service says SERVING.
pub async fn start_coordinator(
    scratch: &Scratch,
    db: &Path,
    opts: &CoordinatorOptions,
    tag: &str,
) -> CoordinatorProc {
    let addr_file = scratch.path(&format!("addr-{tag}"));
    let _ = std::fs::remove_file(&addr_file);
    let log = std::fs::File::create(scratch.path(&format!("coordinator-{tag}.log"))).unwrap();
    let mut cmd = Command::new(COORDINATOR);
    cmd.arg("--listen")
        .arg(format!("127.0.0.1:{}", opts.port))
        .arg("--database")
        .arg(db)
        .arg("--addr-file")
        .arg(&addr_file)
        .arg("--lease-timeout-s")
        .arg(opts.lease_timeout_s.to_string())
        .arg("--heartbeat-interval-s")
        .arg(opts.heartbeat_interval_s.to_string())
        .arg("--log-format")
        .arg("json")
        .env_remove("MFPRC_TOKEN")
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(log);
    if let Some(t) = &opts.token {
        cmd.env("MFPRC_TOKEN", t);
    }
    if let Some(tls) = &opts.tls {
        cmd.arg("--tls-cert")
            .arg(&tls.cert)
            .arg("--tls-key")
            .arg(&tls.key);
        if opts.require_client_cert {
            cmd.arg("--tls-client-ca").arg(&tls.ca);
        }
    }
    if let Some(port) = opts.metrics_port {
        cmd.arg("--metrics-listen").arg(format!("127.0.0.1:{port}"));
    }
    let http_file = scratch.path(&format!("http-{tag}"));
    let _ = std::fs::remove_file(&http_file);
    if opts.http {
        cmd.arg("--http")
            .arg("127.0.0.1:0")
            .arg("--http-addr-file")
            .arg(&http_file);
    }
    let mut proc = Proc {
        child: cmd.spawn().expect("the coordinator starts"),
        name: format!("coordinator-{tag}"),
    };
    let start = Instant::now();
    let addr = loop {
        if let Ok(a) = std::fs::read_to_string(&addr_file) {
            break a;
        }
        if let Ok(Some(status)) = proc.child.try_wait() {
            panic!("the coordinator exited early: {status}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "coordinator not ready"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    let port = addr.rsplit(':').next().unwrap().parse().unwrap();
    let scheme = if opts.tls.is_some() { "https" } else { "http" };
    let addr = format!("{scheme}://{addr}");
    let tls = opts.tls.as_ref().map(|t| {
        if opts.require_client_cert {
            t.client_with_cert()
        } else {
            t.client()
        }
    });
    wait_healthy(&addr, tls.as_ref()).await;
    // The dashboard's address file is written before the gRPC one.
    let http = opts
        .http
        .then(|| std::fs::read_to_string(&http_file).expect("the dashboard address"));
    CoordinatorProc {
        proc,
        addr,
        port,
        tls,
        http,
    }
}

/// A coordinator with the default options on `scratch/db.sqlite` (tag `a`).
pub async fn start_default_coordinator(scratch: &Scratch) -> CoordinatorProc {
    start_coordinator(
        scratch,
        &scratch.path("db.sqlite"),
        &CoordinatorOptions::default(),
        "a",
    )
    .await
}

/// Waits until `grpc.health.v1.Health/Check` answers SERVING.
pub async fn wait_healthy(addr: &str, tls: Option<&ClientTls>) {
    let start = Instant::now();
    loop {
        if let Ok(channel) = mfprc_proto::client::endpoint(addr, tls)
            .unwrap()
            .connect()
            .await
        {
            let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
            if let Ok(r) = health
                .check(tonic_health::pb::HealthCheckRequest {
                    service: String::new(),
                })
                .await
                && r.into_inner().status
                    == tonic_health::pb::health_check_response::ServingStatus::Serving as i32
            {
                return;
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "coordinator not healthy"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// Starts a worker process.
pub fn start_worker(
    scratch: &Scratch,
    addr: &str,
    token: Option<&str>,
    capacity: u32,
    tag: &str,
) -> Proc {
    start_worker_with(scratch, addr, token, capacity, tag, &[])
}

/// Starts a worker process with extra flags.
pub fn start_worker_with(
    scratch: &Scratch,
    addr: &str,
    token: Option<&str>,
    capacity: u32,
    tag: &str,
    extra: &[&str],
) -> Proc {
    let log = std::fs::File::create(scratch.path(&format!("worker-{tag}.log"))).unwrap();
    let mut cmd = Command::new(WORKER);
    cmd.arg("--coordinator")
        .arg(addr)
        .arg("--capacity")
        .arg(capacity.to_string())
        .arg("--name")
        .arg(tag)
        .arg("--drain-timeout-s")
        .arg("0")
        .arg("--log-format")
        .arg("json")
        .args(extra)
        .env_remove("MFPRC_TOKEN")
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(log);
    if let Some(t) = token {
        cmd.env("MFPRC_TOKEN", t);
    }
    Proc {
        child: cmd.spawn().expect("the worker starts"),
        name: format!("worker-{tag}"),
    }
}

pub async fn client(addr: &str, token: Option<&str>) -> CoordinatorClient {
    mfprc_proto::client::coordinator_client(connect(addr, token, None).await.expect("connects"))
}

pub async fn client_tls(addr: &str, token: Option<&str>, tls: &ClientTls) -> CoordinatorClient {
    mfprc_proto::client::coordinator_client(
        connect(addr, token, Some(tls)).await.expect("connects"),
    )
}

pub async fn worker_client(addr: &str, token: Option<&str>) -> WorkerHubClient {
    WorkerHubClient::new(connect(addr, token, None).await.expect("connects"))
}

pub async fn submit(client: &mut CoordinatorClient, spec_toml: &str) -> u64 {
    client
        .submit_run(pb::SubmitRunRequest {
            spec_toml: spec_toml.to_string(),
            subject: Vec::new(),
            ..Default::default()
        })
        .await
        .expect("the spec is accepted")
        .into_inner()
        .run
        .unwrap()
        .run_id
}

/// Follows the run's events, calling `on_progress(generation, done)` on each; returns the
/// run when it ends.
pub async fn follow(
    client: &mut CoordinatorClient,
    run_id: u64,
    mut on_progress: impl FnMut(u32, u32),
) -> RunSummary {
    let mut stream = client
        .watch_run(pb::WatchRunRequest { run_id })
        .await
        .expect("watch")
        .into_inner();
    while let Some(event) = stream.message().await.expect("the stream continues") {
        match event.event {
            Some(pb::run_event::Event::Progress(p)) => on_progress(p.generation, p.done),
            Some(pb::run_event::Event::Ended(run)) => {
                return RunSummary::try_from(&run).unwrap();
            }
            _ => {}
        }
    }
    panic!("the watch stream ended before the run");
}

/// Waits for the run to end, reconnecting while the coordinator is away.
pub async fn wait_finished(addr: &str, token: Option<&str>, run_id: u64) -> RunSummary {
    wait_finished_tls(addr, token, None, run_id).await
}

/// [`wait_finished`] over TLS with `tls` (none: plain).
pub async fn wait_finished_tls(
    addr: &str,
    token: Option<&str>,
    tls: Option<&ClientTls>,
    run_id: u64,
) -> RunSummary {
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "run {run_id} did not finish"
        );
        let Ok(channel) = connect(addr, token, tls).await else {
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        let mut c = mfprc_proto::client::coordinator_client(channel);
        let Ok(stream) = c.watch_run(pb::WatchRunRequest { run_id }).await else {
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        let mut stream = stream.into_inner();
        while let Ok(Some(event)) = stream.message().await {
            match event.event {
                Some(pb::run_event::Event::Ended(run)) => {
                    return RunSummary::try_from(&run).unwrap();
                }
                Some(pb::run_event::Event::Snapshot(run))
                    if run.state != pb::RunState::Running as i32 =>
                {
                    return RunSummary::try_from(&run).unwrap();
                }
                _ => {}
            }
        }
    }
}

/// The run's front and evaluations.
pub async fn results(
    client: &mut CoordinatorClient,
    run_id: u64,
) -> (Vec<pb::Individual>, Vec<EvaluationRecord>) {
    let r = client
        .get_results(pb::GetResultsRequest {
            run_id,
            include_evaluations: true,
        })
        .await
        .expect("results")
        .into_inner();
    let evals = r
        .evaluations
        .iter()
        .map(|e| evaluation_from_pb(run_id, e))
        .collect();
    (r.pareto_front, evals)
}

/// The digest of a test-problem run evaluated serially in this process.
pub fn reference_digest(spec_toml: &str) -> String {
    let spec = RunSpec::from_toml_str(spec_toml).unwrap();
    let EvaluationSpec::TestProblem(tp) = &spec.evaluation else {
        panic!("not a test problem");
    };
    let problem = tp.problem().unwrap();
    let mut engine = Engine::new(spec.engine_config()).unwrap();
    run_serial(&mut engine, |x| Outcome::Objectives(problem.evaluate(x))).unwrap();
    population_digest(engine.population())
}

/// An MF-PRC run spec on the triangular prism (`robots/prism3.toml`: its `[structure]` is the
/// evaluation's, the rest its robot) with T = Tc = 300 steps and a population of 4.
pub fn prism_run_spec(name: &str, seed: i64, generations: i64) -> String {
    let file = format!("{}/../../robots/prism3.toml", env!("CARGO_MANIFEST_DIR"));
    let mut robot: toml::Table = std::fs::read_to_string(file).unwrap().parse().unwrap();
    let structure = robot.remove("structure").unwrap();
    let mut evaluation = toml::Table::new();
    evaluation.insert("kind".into(), "mfprc".into());
    evaluation.insert("open_loop_steps".into(), 300.into());
    evaluation.insert("closed_loop_steps".into(), 300.into());
    evaluation.insert("robot".into(), toml::Value::Table(robot));
    evaluation.insert("structure".into(), structure);
    let mut evolution = toml::Table::new();
    evolution.insert("population_size".into(), 4.into());
    evolution.insert("generations".into(), generations.into());
    let mut spec = toml::Table::new();
    spec.insert("name".into(), name.into());
    spec.insert("seed".into(), seed.into());
    spec.insert("evolution".into(), toml::Value::Table(evolution));
    spec.insert("evaluation".into(), toml::Value::Table(evaluation));
    toml::to_string(&spec).unwrap()
}

/// A test-problem spec.
pub fn test_problem_spec(
    problem: &str,
    pop: usize,
    generations: u32,
    seed: u64,
    cost_ms: u32,
) -> String {
    format!(
        "name = \"{problem}-e2e\"\nseed = {seed}\n[evolution]\npopulation_size = {pop}\ngenerations = {generations}\n\
         [evaluation]\nkind = \"test_problem\"\nproblem = \"{problem}\"\ncost_ms = {cost_ms}\n"
    )
}

pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}
