//! Multi-process figures of the coordinator/worker system (benchmarks, not assertions).
//!
//! ```sh
//! cargo build --release --bins --example cluster_bench
//! target/release/examples/cluster_bench throughput --workers 1
//! target/release/examples/cluster_bench throughput --workers 50
//! target/release/examples/cluster_bench speedup
//! target/release/examples/cluster_bench rss
//! ```
//!
//! * `throughput`: a cheap test problem (ZDT1, no artificial cost) through one coordinator
//!   process and N worker processes (capacity 1 each): evaluations per second, and the
//!   coordinator's own CPU time per evaluation (gRPC, scheduling, NSGA-II, SQLite commits).
//! * `speedup`: a real MF-PRC run (the `--quick` preset unless overridden) with 1 worker
//!   process, then with 2, each on its own database: wall times and their ratio.
//! * `rss`: peak resident memory of a worker process during a full-length (paper) MF-PRC
//!   evaluation.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use mfprc_proto::client::connect;
use mfprc_proto::{CoordinatorClient, pb};

#[derive(Debug, Parser)]
struct Args {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    Throughput {
        #[arg(long, default_value_t = 1)]
        workers: usize,
        #[arg(long, default_value_t = 100)]
        population: usize,
        #[arg(long, default_value_t = 49)]
        generations: u32,
    },
    Speedup {
        #[arg(long, default_value_t = 16)]
        population: usize,
        #[arg(long, default_value_t = 8)]
        generations: u32,
        #[arg(long, default_value_t = 1000)]
        steps: usize,
    },
    Rss {
        #[arg(long, default_value_t = 20000)]
        steps: usize,
    },
}

fn bin(name: &str) -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe()?;
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .context("the example runs from target/<profile>/examples")?;
    let p = dir.join(name);
    if !p.exists() {
        bail!("{} is missing: cargo build --release --bins", p.display());
    }
    Ok(p)
}

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// User + system CPU seconds of a process (Linux /proc).
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Fields after the name: state is 0, utime 11, stime 12.
    (ticks(11) + ticks(12)) / 100.0
}

/// A /proc/<pid>/status value in kB.
fn status_kb(pid: u32, key: &str) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| {
            l.strip_prefix(key)
                .map(|v| v.trim().trim_end_matches(" kB").trim().parse().unwrap_or(0))
        })
        .unwrap_or(0)
}

struct Cluster {
    coordinator: Killed,
    workers: Vec<Killed>,
    addr: String,
    _dir: tempfile::TempDir,
}

async fn start(workers: usize, capacity: u32) -> anyhow::Result<Cluster> {
    let dir = tempfile::tempdir()?;
    let addr_file = dir.path().join("addr");
    let coordinator = Killed(
        Command::new(bin("mfprc-coordinator")?)
            .args(["--listen", "127.0.0.1:0", "--log-format", "json"])
            .arg("--database")
            .arg(dir.path().join("db.sqlite"))
            .arg("--addr-file")
            .arg(&addr_file)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()?,
    );
    let start = Instant::now();
    let addr = loop {
        if let Ok(a) = std::fs::read_to_string(&addr_file) {
            break format!("http://{a}");
        }
        if start.elapsed() > Duration::from_secs(20) {
            bail!("the coordinator did not start");
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    let mut ws = Vec::new();
    for i in 0..workers {
        ws.push(Killed(
            Command::new(bin("mfprc-worker")?)
                .args(["--coordinator", &addr, "--capacity", &capacity.to_string()])
                .args(["--name", &format!("bench{i}")])
                .env("RUST_LOG", "warn")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()?,
        ));
    }
    Ok(Cluster {
        coordinator,
        workers: ws,
        addr,
        _dir: dir,
    })
}

async fn client(addr: &str) -> anyhow::Result<CoordinatorClient> {
    Ok(CoordinatorClient::new(connect(addr, None, None).await?))
}

async fn submit_and_wait(
    c: &mut CoordinatorClient,
    spec: String,
) -> anyhow::Result<(pb::Run, Duration)> {
    let t = Instant::now();
    let run_id = c
        .submit_run(pb::SubmitRunRequest {
            spec_toml: spec,
            subject: Vec::new(),
            ..Default::default()
        })
        .await?
        .into_inner()
        .run
        .context("no run")?
        .run_id;
    let mut stream = c
        .watch_run(pb::WatchRunRequest { run_id })
        .await?
        .into_inner();
    while let Some(e) = stream.message().await? {
        if let Some(pb::run_event::Event::Ended(run)) = e.event {
            return Ok((run, t.elapsed()));
        }
    }
    bail!("the stream ended early")
}

/// Waits until `n` workers are registered (a one-job warm-up run finishes only then).
async fn warm_up(c: &mut CoordinatorClient) -> anyhow::Result<()> {
    let spec = "[evolution]\npopulation_size = 4\ngenerations = 1\n[evaluation]\nkind = \"test_problem\"\nproblem = \"zdt2\"\n";
    submit_and_wait(c, spec.into()).await?;
    Ok(())
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> anyhow::Result<()> {
    match Args::parse().command {
        Cmd::Throughput {
            workers,
            population,
            generations,
        } => {
            let cluster = start(workers, 1).await?;
            let mut c = client(&cluster.addr).await?;
            warm_up(&mut c).await?;
            // Give every worker time to connect before timing.
            tokio::time::sleep(Duration::from_millis(500 + 20 * workers as u64)).await;
            let pid = cluster.coordinator.0.id();
            let cpu0 = cpu_seconds(pid);
            let spec = format!(
                "[evolution]\npopulation_size = {population}\ngenerations = {generations}\npreset = \"default\"\n\
                 [evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\n"
            );
            let (run, wall) = submit_and_wait(&mut c, spec).await?;
            let cpu = cpu_seconds(pid) - cpu0;
            let n = run.dispatched.max(1);
            println!(
                "throughput: {workers} worker processes, {} evaluations ({} dispatched, {} cached) in {:.3} s: {:.0} evaluations/s; coordinator CPU {:.3} s = {:.1} us per dispatched evaluation",
                run.evaluations,
                run.dispatched,
                run.cache_hits,
                wall.as_secs_f64(),
                run.evaluations as f64 / wall.as_secs_f64(),
                cpu,
                cpu / n as f64 * 1e6
            );
            drop(cluster.workers);
        }
        Cmd::Speedup {
            population,
            generations,
            steps,
        } => {
            let spec = format!(
                "seed = 3\n[evolution]\npopulation_size = {population}\ngenerations = {generations}\n\
                 [evaluation]\nkind = \"mfprc\"\nopen_loop_steps = {steps}\nclosed_loop_steps = {steps}\n"
            );
            let mut walls = Vec::new();
            let mut digests = Vec::new();
            for workers in [1usize, 2] {
                let cluster = start(workers, 1).await?;
                let mut c = client(&cluster.addr).await?;
                warm_up(&mut c).await?;
                let (run, wall) = submit_and_wait(&mut c, spec.clone()).await?;
                let busy: f64 = c
                    .get_results(pb::GetResultsRequest {
                        run_id: run.run_id,
                        include_evaluations: true,
                    })
                    .await?
                    .into_inner()
                    .evaluations
                    .iter()
                    .filter(|e| !e.cached)
                    .map(|e| e.duration_s)
                    .sum();
                println!(
                    "speedup: {workers} worker process(es): {} evaluations ({} dispatched) in {:.2} s; \
                     evaluation time {busy:.2} s; worker utilisation {:.1} %",
                    run.evaluations,
                    run.dispatched,
                    wall.as_secs_f64(),
                    100.0 * busy / (workers as f64 * wall.as_secs_f64())
                );
                walls.push(wall.as_secs_f64());
                digests.push(run.population_digest);
            }
            println!(
                "speedup: 2 workers vs 1: {:.2}x; digests equal: {}",
                walls[0] / walls[1],
                digests[0] == digests[1]
            );
        }
        Cmd::Rss { steps } => {
            let cluster = start(1, 1).await?;
            let mut c = client(&cluster.addr).await?;
            warm_up(&mut c).await?;
            let wpid = cluster.workers[0].0.id();
            let idle = status_kb(wpid, "VmRSS:");
            let spec = format!(
                "[evolution]\npopulation_size = 4\ngenerations = 1\n\
                 [evaluation]\nkind = \"mfprc\"\nopen_loop_steps = {steps}\nclosed_loop_steps = {steps}\n"
            );
            let run_id = c
                .submit_run(pb::SubmitRunRequest {
                    spec_toml: spec,
                    subject: Vec::new(),
                    ..Default::default()
                })
                .await?
                .into_inner()
                .run
                .context("no run")?
                .run_id;
            let t = Instant::now();
            let mut peak = 0;
            loop {
                peak = peak.max(status_kb(wpid, "VmRSS:"));
                let run = c.get_run(pb::GetRunRequest { run_id }).await?.into_inner();
                if run.evaluations >= 1 {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            let hwm = status_kb(wpid, "VmHWM:");
            println!(
                "rss: worker idle {:.1} MiB; during a T = Tc = {steps} evaluation ({:.1} s): sampled peak {:.1} MiB, VmHWM {:.1} MiB",
                idle as f64 / 1024.0,
                t.elapsed().as_secs_f64(),
                peak as f64 / 1024.0,
                hwm as f64 / 1024.0
            );
            c.cancel_run(pb::CancelRunRequest { run_id }).await?;
        }
    }
    Ok(())
}
