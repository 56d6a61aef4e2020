//! Load: many worker processes (a test problem with `cost_ms`, capacity 1 each) against one
//! coordinator, with random worker SIGKILLs and restarts, two coordinator SIGKILLs and
//! restarts, and many `WatchRun` streams held at once. The run ends with the digest of a
//! serial run in this process and every evaluation stored once; the figures are printed.
//!
//! The sizes come from the environment so one test serves CI (the defaults: 12 workers,
//! about 20 s) and the documented campaign of docs/cluster.md ("Load"):
//! `MFPRC_LOAD_WORKERS=200 MFPRC_LOAD_SECONDS=600 MFPRC_LOAD_WATCHERS=500
//! cargo test --release -p mfprc-cli --test load -- --nocapture`.

mod support;

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use mfprc_proto::pb;
use support::*;

fn knob(name: &str, default: u64) -> u64 {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("{name} must be a whole number, got {v}")),
        Err(_) => default,
    }
}

/// A deterministic draw (xorshift), so a campaign kills the same workers at the same beats.
struct Draw(u64);

impl Draw {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// CPU seconds and peak resident memory of a live process, from /proc.
fn cpu_and_peak_rss(pid: u32) -> (f64, u64) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // Fields after the command's closing parenthesis: utime and stime are the 12th and 13th.
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let hwm_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap();
    // Linux reports times in clock ticks of 1/100 s (USER_HZ).
    (ticks / 100.0, hwm_kb * 1024)
}

/// The cumulative `mfprc_lease_seconds` buckets of one scrape: (upper bound, count).
fn lease_buckets(text: &str, name: &str) -> Vec<(f64, f64)> {
    let prefix = format!("{name}_bucket{{le=\"");
    text.lines()
        .filter_map(|l| l.strip_prefix(prefix.as_str()))
        .filter_map(|l| {
            let (le, rest) = l.split_once("\"}")?;
            let le = if le == "+Inf" {
                f64::INFINITY
            } else {
                le.parse().ok()?
            };
            Some((le, rest.trim().parse().ok()?))
        })
        .collect()
}

/// The upper bound of the bucket holding quantile `q` of cumulative `buckets`.
fn quantile(buckets: &[(f64, f64)], q: f64) -> f64 {
    let total = buckets.last().map_or(0.0, |b| b.1);
    buckets
        .iter()
        .find(|(_, n)| *n >= q * total)
        .map_or(f64::NAN, |b| b.0)
}

/// One coordinator process's figures, taken just before it is killed or at the end.
#[derive(Default)]
struct CoordinatorFigures {
    cpu_s: f64,
    peak_rss: u64,
    /// `mfprc_lease_seconds` and `mfprc_lease_wait_seconds`.
    lease: [Vec<(f64, f64)>; 2],
}

impl CoordinatorFigures {
    async fn take(&mut self, c: &CoordinatorProc, metrics_port: u16) {
        let (cpu, rss) = cpu_and_peak_rss(c.proc.pid());
        self.cpu_s += cpu;
        self.peak_rss = self.peak_rss.max(rss);
        let text = scrape_metrics(metrics_port).await;
        for (sums, name) in self
            .lease
            .iter_mut()
            .zip(["mfprc_lease_seconds", "mfprc_lease_wait_seconds"])
        {
            let buckets = lease_buckets(&text, name);
            if sums.is_empty() {
                *sums = buckets;
            } else {
                for (sum, b) in sums.iter_mut().zip(buckets) {
                    sum.1 += b.1;
                }
            }
        }
    }
}

/// Holds a `WatchRun` stream on the run until it ends, reopening it when the coordinator
/// goes away. `open` counts streams that have their snapshot now, `peak` the most at once.
async fn watcher(
    mut client: mfprc_proto::CoordinatorClient,
    run_id: u64,
    open: Arc<AtomicUsize>,
    peak: Arc<AtomicUsize>,
) -> u64 {
    let mut events = 0u64;
    loop {
        if let Ok(response) = client.watch_run(pb::WatchRunRequest { run_id }).await {
            let mut stream = response.into_inner();
            let mut counted = false;
            while let Ok(Some(event)) = stream.message().await {
                if !counted {
                    counted = true;
                    let now = open.fetch_add(1, Ordering::SeqCst) + 1;
                    peak.fetch_max(now, Ordering::SeqCst);
                }
                events += 1;
                if matches!(event.event, Some(pb::run_event::Event::Ended(_))) {
                    open.fetch_sub(1, Ordering::SeqCst);
                    return events;
                }
            }
            if counted {
                open.fetch_sub(1, Ordering::SeqCst);
            }
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn many_workers_killed_and_restarted_two_coordinator_restarts_and_many_watchers() {
    let workers = knob("MFPRC_LOAD_WORKERS", 12) as usize;
    let seconds = knob("MFPRC_LOAD_SECONDS", 20);
    let watchers = knob("MFPRC_LOAD_WATCHERS", 50) as usize;
    let cost_ms = knob("MFPRC_LOAD_COST_MS", 200) as u32;
    let kills = knob("MFPRC_LOAD_KILLS", 8).max(1);
    // Two rounds of the workers a generation: about 2 x cost_ms each, so the run takes about
    // `seconds` without faults (population a multiple of 4, as NSGA-II's tournament wants).
    let population = (2 * workers).div_ceil(4) * 4;
    let generations = (seconds * 1000 / (2 * cost_ms as u64 + 100)).max(4) as u32;
    let evaluations = population * (generations as usize + 1);
    let spec = test_problem_spec("dtlz2", population, generations, 11, cost_ms);
    let expected = reference_digest(&spec);
    eprintln!(
        "{workers} workers, population {population}, {generations} generations of {cost_ms} ms \
         evaluations ({evaluations} in all), {watchers} watchers"
    );

    let scratch = Scratch::new("load");
    let db = scratch.path("db.sqlite");
    let metrics_port = free_port();
    let mut opts = CoordinatorOptions {
        lease_timeout_s: 3.0,
        heartbeat_interval_s: 1.0,
        metrics_port: Some(metrics_port),
        ..CoordinatorOptions::default()
    };
    let mut c = start_coordinator(&scratch, &db, &opts, "c0").await;
    opts.port = c.port;
    let mut figures = CoordinatorFigures::default();
    let started = Instant::now();
    let mut fleet: Vec<Proc> = (0..workers)
        .map(|i| start_worker(&scratch, &c.addr, None, 1, &format!("w{i}")))
        .collect();
    let run_id = submit(&mut client(&c.addr, None).await, &spec).await;

    // The watchers, 50 streams to a connection.
    let (open, peak) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let mut watching = tokio::task::JoinSet::new();
    let mut connection = client(&c.addr, None).await;
    for i in 0..watchers {
        if i % 50 == 0 {
            connection = client(&c.addr, None).await;
        }
        watching.spawn(watcher(
            connection.clone(),
            run_id,
            open.clone(),
            peak.clone(),
        ));
    }

    // Chaos: a random worker SIGKILLed and restarted every `kill_every` (about `kills` in the
    // planned time); the coordinator SIGKILLed and restarted at a third and two thirds of it.
    let beat = Duration::from_millis(250);
    let kill_every = Duration::from_millis(seconds * 1000 / kills);
    let mut last_kill = Instant::now();
    let mut draw = Draw(0x2545_F491_4F6C_DD1D);
    let (mut worker_kills, mut coordinator_kills) = (0usize, 0usize);
    let mut watchers_at_once = 0usize;
    let mut direct = client(&c.addr, None).await;
    loop {
        tokio::time::sleep(beat).await;
        watchers_at_once = watchers_at_once.max(open.load(Ordering::SeqCst));
        let run = direct.get_run(pb::GetRunRequest { run_id }).await;
        if let Ok(run) = run
            && run.get_ref().state != pb::RunState::Running as i32
        {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(seconds * 4 + 120),
            "the run did not end"
        );
        let elapsed = started.elapsed().as_secs_f64() / seconds as f64;
        if coordinator_kills < 2 && elapsed > (coordinator_kills + 1) as f64 / 3.0 {
            figures.take(&c, metrics_port).await;
            c.proc.kill();
            coordinator_kills += 1;
            c = start_coordinator(&scratch, &db, &opts, &format!("c{coordinator_kills}")).await;
            direct = client(&c.addr, None).await;
            continue;
        }
        if last_kill.elapsed() < kill_every {
            continue;
        }
        last_kill = Instant::now();
        let victim = draw.below(workers);
        fleet[victim].kill();
        worker_kills += 1;
        fleet[victim] = start_worker(
            &scratch,
            &c.addr,
            None,
            1,
            &format!("w{victim}-{worker_kills}"),
        );
    }
    let wall = started.elapsed();
    figures.take(&c, metrics_port).await;

    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished, "{:?}", end.error);
    assert_eq!(
        end.population_digest, expected,
        "the serial run's population"
    );
    let (_, evals) = results(&mut client(&c.addr, None).await, run_id).await;
    let mut ids: Vec<u64> = evals.iter().map(|e| e.candidate_id.0).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), evaluations, "every evaluation stored once");
    assert_eq!(evals.len(), evaluations, "no evaluation stored twice");

    let mut seen = Vec::new();
    while let Some(events) = watching.join_next().await {
        seen.push(events.expect("a watcher ran"));
    }
    assert_eq!(seen.len(), watchers, "every watcher saw the run end");
    let peak = peak.load(Ordering::SeqCst);
    assert_eq!(peak, watchers, "all watch streams were open at once");
    assert_eq!(coordinator_kills, 2, "the coordinator was killed twice");

    let [queued, waited] = &figures.lease;
    eprintln!(
        "load: {wall:.0?} wall for {evaluations} evaluations ({:.0}/s) with {worker_kills} worker \
         SIGKILLs and restarts and {coordinator_kills} of the coordinator",
        evaluations as f64 / wall.as_secs_f64()
    );
    eprintln!(
        "coordinator: {:.1} CPU s in all, {:.0} us CPU per evaluation, peak RSS {:.1} MiB \
         (the most of its three processes)",
        figures.cpu_s,
        figures.cpu_s * 1e6 / evaluations as f64,
        figures.peak_rss as f64 / (1 << 20) as f64
    );
    for (what, h) in [("jobs queued", queued), ("a long poll waited", waited)] {
        eprintln!(
            "lease request to jobs when {what} ({} requests): p50 <= {} s, p99 <= {} s",
            h.last().map_or(0.0, |b| b.1),
            quantile(h, 0.5),
            quantile(h, 0.99)
        );
    }
    eprintln!(
        "watch streams: {peak} open at once (sampled {watchers_at_once}), {} to {} events each",
        seen.iter().min().unwrap_or(&0),
        seen.iter().max().unwrap_or(&0)
    );
}
