//! The coordinator client commands: `mfprc submit`, `watch`, `runs`, `show`, `cancel`,
//! `export`; and the pieces `mfprc evolve` shares with them (run spec flags, the live
//! progress display, the exported files).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::cli_error::{
    EXIT_DISCONNECTED, EXIT_RUN_CANCELLED, EXIT_RUN_FAILED, exit, status_error,
};
pub use crate::watch::{directions, generation_line, watch};
use mfprc_nsga2::{GenerationStats, Individual};
use mfprc_proto::client::{ClientTls, connect};
use mfprc_proto::convert::evaluation_from_pb;
use mfprc_proto::{CoordinatorClient, RunResults, RunState, RunSummary, pb};
use serde::Serialize;

/// How to reach the coordinator.
#[derive(Debug, Clone, clap::Args)]
pub struct ConnectArgs {
    /// Coordinator address (http://host:port, https://host:port or host:port).
    #[arg(
        long,
        env = "MFPRC_COORDINATOR",
        default_value = "http://127.0.0.1:50051"
    )]
    pub coordinator: String,
    /// Shared token, if the coordinator requires one.
    #[arg(long, env = "MFPRC_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// CA certificate (PEM) of the coordinator's TLS certificate.
    #[arg(long, env = "MFPRC_TLS_CA")]
    pub tls_ca: Option<PathBuf>,
    /// Name to check in the coordinator's certificate.
    #[arg(long, requires = "tls_ca")]
    pub tls_domain: Option<String>,
    /// Client certificate (PEM) for a coordinator that requires one (mutual TLS).
    #[arg(long, env = "MFPRC_TLS_CERT", requires_all = ["tls_key", "tls_ca"])]
    pub tls_cert: Option<PathBuf>,
    /// The client certificate's private key (PEM).
    #[arg(long, env = "MFPRC_TLS_KEY", requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
    /// File whose first line is the shared token (instead of --token).
    #[arg(long, env = "MFPRC_TOKEN_FILE", conflicts_with = "token")]
    pub token_file: Option<PathBuf>,
}

impl ConnectArgs {
    /// The TLS settings the flags ask for.
    pub fn tls(&self) -> Option<ClientTls> {
        self.tls_ca.as_ref().map(|ca| ClientTls {
            ca_cert: ca.clone(),
            domain: self.tls_domain.clone(),
            cert: self.tls_cert.clone(),
            key: self.tls_key.clone(),
        })
    }

    /// The token from --token or --token-file.
    pub fn token(&self) -> anyhow::Result<Option<String>> {
        if let Some(path) = &self.token_file {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the token file {}", path.display()))?;
            let token = text.lines().next().unwrap_or("").trim().to_string();
            if token.is_empty() {
                bail!("the token file {} is empty", path.display());
            }
            return Ok(Some(token));
        }
        Ok(self.token.clone())
    }

    pub async fn client(&self) -> anyhow::Result<CoordinatorClient> {
        let channel = connect(
            &self.coordinator,
            self.token()?.as_deref(),
            self.tls().as_ref(),
        )
        .await?;
        Ok(mfprc_proto::client::coordinator_client(channel))
    }
}

/// A run spec from a file and flags (flags win).
#[derive(Debug, Clone, clap::Args)]
pub struct SpecArgs {
    /// Run spec (TOML); omitted: the paper's run (64 x 100 generations, full MF-PRC).
    pub spec: Option<PathBuf>,
    /// Small settings for a laptop: population 16, 8 generations, T = Tc = 1000 steps.
    #[arg(long)]
    pub quick: bool,
    /// Run name.
    #[arg(long)]
    pub name: Option<String>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Population size (even).
    #[arg(long)]
    pub population: Option<i64>,
    /// Generations after the initial population.
    #[arg(long)]
    pub generations: Option<i64>,
    /// NSGA-II preset: paper or default.
    #[arg(long)]
    pub preset: Option<String>,
    /// Open-loop and closed-loop steps (T = Tc).
    #[arg(long)]
    pub steps: Option<i64>,
    /// Robot spec (TOML, see robots/default.toml), inlined into the run spec.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Evaluate a test problem (zdt1 .. dtlz7) instead of MF-PRC.
    #[arg(long)]
    pub problem: Option<String>,
    /// Objectives of a DTLZ problem.
    #[arg(long, requires = "problem")]
    pub n_obj: Option<i64>,
    /// Artificial cost of a test-problem evaluation, ms.
    #[arg(long, requires = "problem")]
    pub cost_ms: Option<i64>,
    /// Any key, e.g. `--set evaluation.ridge.beta=0.02` (the value is TOML; bare words are strings).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

fn table_at<'a>(table: &'a mut toml::Table, key: &str) -> anyhow::Result<&'a mut toml::Table> {
    let v = table
        .entry(key.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    v.as_table_mut()
        .with_context(|| format!("`{key}` in the run spec is not a table"))
}

impl SpecArgs {
    /// The spec as a TOML table: the file, the `--quick` preset, then the flags.
    pub fn table(&self) -> anyhow::Result<toml::Table> {
        let mut t: toml::Table = match &self.spec {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
            }
            None => toml::Table::new(),
        };
        if self.quick {
            let evo = table_at(&mut t, "evolution")?;
            evo.insert("population_size".into(), 16.into());
            evo.insert("generations".into(), 8.into());
            let ev = table_at(&mut t, "evaluation")?;
            if !ev.contains_key("kind") {
                ev.insert("kind".into(), "mfprc".into());
            }
            if ev.get("kind").and_then(|k| k.as_str()) == Some("mfprc") {
                ev.insert("open_loop_steps".into(), 1000.into());
                ev.insert("closed_loop_steps".into(), 1000.into());
            }
        }
        if let Some(v) = &self.name {
            t.insert("name".into(), v.clone().into());
        }
        if let Some(v) = self.seed {
            let v = i64::try_from(v).context("--seed must fit a TOML integer (below 2^63)")?;
            t.insert("seed".into(), v.into());
        }
        if let Some(v) = self.population {
            table_at(&mut t, "evolution")?.insert("population_size".into(), v.into());
        }
        if let Some(v) = self.generations {
            table_at(&mut t, "evolution")?.insert("generations".into(), v.into());
        }
        if let Some(v) = &self.preset {
            table_at(&mut t, "evolution")?.insert("preset".into(), v.clone().into());
        }
        if let Some(p) = &self.problem {
            let ev = table_at(&mut t, "evaluation")?;
            ev.clear();
            ev.insert("kind".into(), "test_problem".into());
            ev.insert("problem".into(), p.clone().into());
            if let Some(m) = self.n_obj {
                ev.insert("n_obj".into(), m.into());
            }
            if let Some(c) = self.cost_ms {
                ev.insert("cost_ms".into(), c.into());
            }
        }
        if let Some(v) = self.steps {
            let ev = table_at(&mut t, "evaluation")?;
            ev.entry("kind").or_insert_with(|| "mfprc".into());
            ev.insert("open_loop_steps".into(), v.into());
            ev.insert("closed_loop_steps".into(), v.into());
        }
        if let Some(path) = &self.robot {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the robot spec {}", path.display()))?;
            let robot: toml::Table = toml::from_str(&text)
                .with_context(|| format!("parsing the robot spec {}", path.display()))?;
            let ev = table_at(&mut t, "evaluation")?;
            ev.entry("kind").or_insert_with(|| "mfprc".into());
            ev.insert("robot".into(), toml::Value::Table(robot));
        }
        for set in &self.sets {
            let (key, value) = set
                .split_once('=')
                .with_context(|| format!("--set {set}: expected KEY=VALUE"))?;
            let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
                .map(|mut t| t.remove("v").expect("parsed"))
                .unwrap_or_else(|_| toml::Value::String(value.to_string()));
            let mut parts: Vec<&str> = key.split('.').collect();
            let last = parts.pop().context("--set with an empty key")?;
            let mut cur = &mut t;
            for p in parts {
                cur = table_at(cur, p)?;
            }
            cur.insert(last.to_string(), value);
        }
        Ok(t)
    }

    /// The spec as TOML text.
    pub fn text(&self) -> anyhow::Result<String> {
        Ok(toml::to_string(&self.table()?)?)
    }
}

/// Arguments of `mfprc submit`.
#[derive(Debug, clap::Args)]
pub struct SubmitArgs {
    #[command(flatten)]
    pub spec: SpecArgs,
    #[command(flatten)]
    pub connect: ConnectArgs,
    /// Watch the run after submitting it.
    #[arg(long)]
    pub watch: bool,
    /// Print only the run id.
    #[arg(long)]
    pub quiet: bool,
    /// A study's trained subject (a `.subject` file written by `mfprc study`), sent with a
    /// study spec (one with a `[study]` table naming the subject's SHA-256).
    #[arg(long)]
    pub subject: Option<PathBuf>,
    /// Idempotency key: submitting again with the same key and spec answers the run the
    /// first submit created (default: a fresh key, reused for this command's retries).
    #[arg(long)]
    pub idempotency_key: Option<String>,
}

/// Arguments naming a run.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Run id.
    pub run_id: u64,
    #[command(flatten)]
    pub connect: ConnectArgs,
}

/// Arguments of `mfprc runs`.
#[derive(Debug, clap::Args)]
pub struct RunsArgs {
    #[command(flatten)]
    pub connect: ConnectArgs,
}

/// Arguments of `mfprc show`.
#[derive(Debug, clap::Args)]
pub struct ShowArgs {
    /// Run id.
    pub run_id: u64,
    #[command(flatten)]
    pub connect: ConnectArgs,
    /// Print the run's results as JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `mfprc health`.
#[derive(Debug, clap::Args)]
pub struct HealthArgs {
    #[command(flatten)]
    pub connect: ConnectArgs,
    /// Service to ask about (empty: the whole server).
    #[arg(long, default_value = "")]
    pub service: String,
}

/// Arguments of `mfprc export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Run id.
    pub run_id: u64,
    #[command(flatten)]
    pub connect: ConnectArgs,
    /// Output folder (front.csv, population.csv, evaluations.csv, results.json).
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
}

/// Ok when the watched run finished; otherwise an error with the run's exit code.
pub fn ended_ok(end: &RunSummary) -> anyhow::Result<()> {
    let why = end
        .error
        .as_deref()
        .map_or(String::new(), |e| format!(": {e}"));
    match end.state {
        RunState::Finished => Ok(()),
        RunState::Failed => Err(exit(
            EXIT_RUN_FAILED,
            format!("run {} failed{why}", end.run_id),
        )),
        RunState::Cancelled => Err(exit(
            EXIT_RUN_CANCELLED,
            format!("run {} was cancelled", end.run_id),
        )),
        RunState::Running => Err(exit(
            EXIT_DISCONNECTED,
            format!("run {} is still running", end.run_id),
        )),
    }
}

/// A fresh idempotency key: 128 bits from the process's randomly keyed hasher, the time
/// and the process id (no global state; unique per invocation).
fn new_request_id() -> String {
    use std::hash::{BuildHasher, Hasher};
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut halves = [0u64; 2];
    for (i, h) in halves.iter_mut().enumerate() {
        let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
        hasher.write_u128(nanos);
        hasher.write_u32(std::process::id());
        hasher.write_usize(i);
        *h = hasher.finish();
    }
    format!("mfprc-{:016x}{:016x}", halves[0], halves[1])
}

pub fn run_submit(args: SubmitArgs) -> anyhow::Result<()> {
    let text = args.spec.text()?;
    let subject = match &args.subject {
        Some(path) => std::fs::read(path).with_context(|| format!("reading {}", path.display()))?,
        None => Vec::new(),
    };
    let request = pb::SubmitRunRequest {
        spec_toml: text,
        subject,
        request_id: args.idempotency_key.clone().unwrap_or_else(new_request_id),
    };
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        // A lost reply is retried with the same key: the coordinator answers the run the
        // first attempt created instead of starting a second one.
        let mut attempt = 0;
        let run = loop {
            match client.submit_run(request.clone()).await {
                Ok(r) => break r.into_inner(),
                Err(s) if s.code() == tonic::Code::Unavailable && attempt < 3 => {
                    attempt += 1;
                    tokio::time::sleep(std::time::Duration::from_millis(500 << attempt)).await;
                }
                Err(s) => return Err(status_error(s)),
            }
        }
        .run
        .context("the coordinator answered without a run")?;
        if args.quiet {
            println!("{}", run.run_id);
        } else {
            println!(
                "submitted run {} ({} evaluations)",
                run.run_id, run.evaluations_total
            );
        }
        if args.watch {
            let end = watch(&mut client, run.run_id).await?;
            print_summary(&end);
            ended_ok(&end)?;
        }
        Ok(())
    })
}

/// Exits 0 only when the run finished (see `cli_error` for the codes).
pub fn run_watch(args: RunArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        let end = watch(&mut client, args.run_id).await?;
        print_summary(&end);
        ended_ok(&end)
    })
}

pub fn run_runs(args: RunsArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        let runs = client
            .list_runs(pb::ListRunsRequest {})
            .await
            .map_err(status_error)?
            .into_inner()
            .runs;
        println!(
            "{:>6}  {:<10}  {:>9}  {:>15}  {:>10}  name",
            "run", "state", "gen", "evaluations", "hv"
        );
        for r in &runs {
            let r = RunSummary::try_from(r)?;
            let hv = r
                .history
                .last()
                .and_then(|h| h.hypervolume)
                .map_or("-".into(), |h| format!("{h:.4}"));
            println!(
                "{:>6}  {:<10}  {:>4}/{:<4}  {:>7}/{:<7}  {:>10}  {}",
                r.run_id,
                r.state.as_str(),
                r.generation,
                r.generations,
                r.evaluations,
                r.evaluations_total,
                hv,
                r.name
            );
        }
        Ok(())
    })
}

pub fn run_show(args: ShowArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        let study = {
            let run = client
                .get_run(pb::GetRunRequest {
                    run_id: args.run_id,
                })
                .await
                .map_err(status_error)?
                .into_inner();
            is_study(&RunSummary::try_from(&run)?)
        };
        let results = fetch_results(&mut client, args.run_id, args.json || study).await?;
        if study && !args.json {
            print_study(&results);
        } else if args.json {
            println!(
                "{}",
                serde_json::to_string_pretty(&ResultsJson::new(&results))?
            );
        } else {
            print_summary(&results.summary);
            print_front(&results);
        }
        Ok(())
    })
}

pub fn run_cancel(args: RunArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        let run = client
            .cancel_run(pb::CancelRunRequest {
                run_id: args.run_id,
            })
            .await
            .map_err(status_error)?
            .into_inner();
        println!(
            "run {} cancelled at generation {}",
            run.run_id, run.generation
        );
        Ok(())
    })
}

pub fn run_delete(args: RunArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        client
            .delete_run(pb::DeleteRunRequest {
                run_id: args.run_id,
            })
            .await
            .map_err(status_error)?;
        println!("run {} deleted", args.run_id);
        Ok(())
    })
}

/// Exits 0 when the coordinator's grpc.health.v1 service answers SERVING.
pub fn run_health(args: HealthArgs) -> anyhow::Result<()> {
    use tonic_health::pb::health_check_response::ServingStatus;
    runtime()?.block_on(async {
        let tls = args.connect.tls();
        let channel = mfprc_proto::client::endpoint(&args.connect.coordinator, tls.as_ref())?
            .connect()
            .await
            .with_context(|| format!("connecting to {}", args.connect.coordinator))?;
        let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
        let status = health
            .check(tonic_health::pb::HealthCheckRequest {
                service: args.service.clone(),
            })
            .await
            .map_err(status_error)?
            .into_inner()
            .status();
        println!("{}", status.as_str_name());
        if status != ServingStatus::Serving {
            bail!("not serving");
        }
        Ok(())
    })
}

pub fn run_export(args: ExportArgs) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        let results = fetch_results(&mut client, args.run_id, true).await?;
        if is_study(&results.summary) {
            let rows = crate::study_files::write_study_files(&results, &args.out)?;
            println!(
                "wrote {} (study: {} closed loops)",
                args.out.display(),
                rows.len()
            );
            return Ok(());
        }
        write_results(&results, &args.out)?;
        println!(
            "wrote {} (front: {}, evaluations: {})",
            args.out.display(),
            results.pareto_front.len(),
            results.evaluations.len()
        );
        Ok(())
    })
}

/// Whether a run is a study (its objectives are a closed loop's).
pub fn is_study(summary: &RunSummary) -> bool {
    summary.objective_names == mfprc_proto::StudyRun::objective_names()
}

pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// The run's results (with every evaluation if asked).
pub async fn fetch_results(
    client: &mut CoordinatorClient,
    run_id: u64,
    include_evaluations: bool,
) -> anyhow::Result<RunResults> {
    let r = client
        .get_results(pb::GetResultsRequest {
            run_id,
            include_evaluations,
        })
        .await
        .map_err(status_error)?
        .into_inner();
    let mut results = RunResults::try_from(&r)?;
    results.evaluations = r
        .evaluations
        .iter()
        .map(|e| evaluation_from_pb(run_id, e))
        .collect();
    Ok(results)
}

/// Directions of a run's objectives (from its spec).
/// A study run for people: state, progress, digest, and how many loops reached each attractor.
fn print_study(r: &RunResults) {
    let s = &r.summary;
    println!(
        "study run {} {:?}: {}, {}/{} closed loops ({} from the cache)",
        s.run_id,
        s.name,
        s.state.as_str(),
        s.evaluations,
        s.evaluations_total,
        s.cache_hits
    );
    if let Some(e) = &s.error {
        println!("error: {e}");
    }
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for row in crate::study_files::study_rows(r) {
        *counts.entry(row.attractor).or_default() += 1;
    }
    for (label, n) in &counts {
        println!("  {label:<20} {n:>6}");
    }
    if s.state == RunState::Finished {
        println!("result digest {}", s.population_digest);
    }
}

pub fn print_summary(s: &RunSummary) {
    println!(
        "run {} {:?}: {} at generation {}/{}, {}/{} evaluations ({} from the cache)",
        s.run_id,
        s.name,
        s.state.as_str(),
        s.generation,
        s.generations,
        s.evaluations,
        s.evaluations_total,
        s.cache_hits
    );
    if let Some(e) = &s.error {
        println!("error: {e}");
    }
    if let Some(h) = s.history.last() {
        println!("{}", generation_line(h, &s.objective_names, &directions(s)));
    }
    if s.state == RunState::Finished {
        println!("population digest {}", s.population_digest);
    }
}

fn print_front(r: &RunResults) {
    println!("Pareto front ({} members):", r.pareto_front.len());
    println!("{:>8}  {}", "id", r.summary.objective_names.join("  "));
    for i in &r.pareto_front {
        let objs: Vec<String> = i
            .outcome
            .objectives()
            .unwrap_or(&[])
            .iter()
            .map(|x| format!("{x:.6}"))
            .collect();
        println!("{:>8}  {}", i.id.0, objs.join("  "));
    }
}

/// JSON form of a run's results (floats in shortest round-trip form).
#[derive(Debug, Serialize)]
pub struct ResultsJson {
    pub run_id: u64,
    pub name: String,
    pub state: String,
    pub generation: u32,
    pub generations: u32,
    pub population_digest: String,
    pub objective_names: Vec<String>,
    pub spec_toml: String,
    pub history: Vec<GenerationStats>,
    pub pareto_front: Vec<Individual>,
    pub population: Vec<Individual>,
    pub evaluations: Vec<EvaluationJson>,
}

/// One evaluation in [`ResultsJson`].
#[derive(Debug, Serialize)]
pub struct EvaluationJson {
    pub candidate_id: u64,
    pub generation: u32,
    pub genes: Vec<f64>,
    pub objectives: Option<Vec<f64>>,
    pub failure: Option<String>,
    pub worker_id: String,
    pub duration_s: f64,
    pub cached: bool,
    /// MF-PRC: the closed-loop classes from s_A^I and s_B^I (Appendix C).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub classes: Option<[Option<String>; 2]>,
}

impl ResultsJson {
    pub fn new(r: &RunResults) -> ResultsJson {
        let s = &r.summary;
        ResultsJson {
            run_id: s.run_id,
            name: s.name.clone(),
            state: s.state.as_str().into(),
            generation: s.generation,
            generations: s.generations,
            population_digest: s.population_digest.clone(),
            objective_names: s.objective_names.clone(),
            spec_toml: s.spec_toml.clone(),
            history: s.history.clone(),
            pareto_front: r.pareto_front.clone(),
            population: r.population.clone(),
            evaluations: r
                .evaluations
                .iter()
                .map(|e| EvaluationJson {
                    candidate_id: e.candidate_id.0,
                    generation: e.generation,
                    genes: e.genes.clone(),
                    objectives: e.outcome.objectives().map(<[f64]>::to_vec),
                    failure: e.failure.clone(),
                    worker_id: e.worker_id.clone(),
                    duration_s: e.duration_s,
                    cached: e.cached,
                    classes: (s.objective_names.first().map(String::as_str) == Some("locomotion"))
                        .then(|| closed_loop_classes(&e.diagnostics_json)),
                })
                .collect(),
        }
    }
}

fn gene_names(n: usize, is_mfprc: bool) -> Vec<String> {
    if is_mfprc && n == mfprc_reservoir::GENE_COUNT {
        (0..n)
            .filter_map(mfprc_reservoir::Gene::from_index)
            .map(|g| format!("{}{}", g.kind.symbol(), g.channel))
            .collect()
    } else {
        (1..=n).map(|i| format!("x{i}")).collect()
    }
}

fn write_individuals(path: &Path, inds: &[Individual], r: &RunResults) -> anyhow::Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    let n = inds.first().map_or(0, |i| i.genes.len());
    let mfprc =
        r.summary.objective_names.len() == 3 && r.summary.objective_names[0] == "locomotion";
    let mut header = vec!["candidate_id".to_string(), "rank".into(), "crowding".into()];
    header.extend(r.summary.objective_names.iter().cloned());
    if mfprc {
        header.extend(["class_a", "class_b"].map(String::from));
    }
    header.extend(gene_names(n, mfprc));
    writeln!(f, "{}", header.join(","))?;
    for i in inds {
        let mut row = vec![
            i.id.0.to_string(),
            i.rank.to_string(),
            i.crowding.to_string(),
        ];
        match i.outcome.objectives() {
            Some(o) => row.extend(o.iter().map(f64::to_string)),
            None => row.extend(r.summary.objective_names.iter().map(|_| String::new())),
        }
        row.extend(i.genes.iter().map(f64::to_string));
        writeln!(f, "{}", row.join(","))?;
    }
    f.flush()?;
    Ok(())
}

/// Writes front.csv, population.csv, evaluations.csv and results.json into `out`.
pub fn write_results(r: &RunResults, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_individuals(&out.join("front.csv"), &r.pareto_front, r)?;
    write_individuals(&out.join("population.csv"), &r.population, r)?;
    let path = out.join("evaluations.csv");
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
    );
    let n = r.evaluations.first().map_or(0, |e| e.genes.len());
    let mfprc = r.summary.objective_names.first().map(String::as_str) == Some("locomotion");
    let mut header: Vec<String> = [
        "candidate_id",
        "generation",
        "cached",
        "worker_id",
        "duration_s",
        "failure",
    ]
    .map(String::from)
    .to_vec();
    header.extend(r.summary.objective_names.iter().cloned());
    if mfprc {
        header.extend(["class_a", "class_b"].map(String::from));
    }
    header.extend(gene_names(n, mfprc));
    writeln!(f, "{}", header.join(","))?;
    for e in &r.evaluations {
        let failure = e
            .failure
            .clone()
            .unwrap_or_default()
            .replace(['"', ','], ";");
        let mut row = vec![
            e.candidate_id.0.to_string(),
            e.generation.to_string(),
            e.cached.to_string(),
            e.worker_id.clone(),
            e.duration_s.to_string(),
            format!("\"{failure}\""),
        ];
        match e.outcome.objectives() {
            Some(o) => row.extend(o.iter().map(f64::to_string)),
            None => row.extend(r.summary.objective_names.iter().map(|_| String::new())),
        }
        if mfprc {
            row.extend(closed_loop_classes(&e.diagnostics_json).map(|c| c.unwrap_or_default()));
        }
        row.extend(e.genes.iter().map(f64::to_string));
        writeln!(f, "{}", row.join(","))?;
    }
    f.flush()?;
    let json = serde_json::to_string_pretty(&ResultsJson::new(r))?;
    std::fs::write(out.join("results.json"), json)
        .with_context(|| format!("writing {}", out.join("results.json").display()))?;
    if mfprc {
        write_front_phenotypes(r, out)?;
    }
    let title = if r.summary.name.is_empty() {
        format!("run {}", r.summary.run_id)
    } else {
        format!("run {} {}", r.summary.run_id, r.summary.name)
    };
    let names = gene_names(n, mfprc);
    let dirs = directions(&r.summary);
    crate::study_plots::evolution_figures(
        out,
        &crate::study_plots::EvolutionData {
            title: &title,
            objective_names: &r.summary.objective_names,
            directions: &dirs,
            history: &r.summary.history,
            population: &r.population,
            evaluations: &r.evaluations,
            gene_names: &names,
        },
    )?;
    Ok(())
}

/// The closed-loop classes (A from s_A^I, B from s_B^I) an MF-PRC evaluation's diagnostics
/// report, e.g. `A`, `periodic`; None where not classified.
pub fn closed_loop_classes(diagnostics_json: &str) -> [Option<String>; 2] {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(diagnostics_json) else {
        return [None, None];
    };
    [0, 1].map(|i| {
        let class = &v["closed_loop"][i]["classification"]["class"];
        let c: mfprc_reservoir::AttractorClass = serde_json::from_value(class.clone()).ok()?;
        Some(c.to_string())
    })
}

/// Each front member's phenotype as `phenotypes/candidate-ID.json` (what `mfprc reproduce
/// --phenotype` and `mfprc study --subject` read) and the run's evaluation config as
/// `phenotypes/config.toml` (`--config`), so a member can be looked at without copying genes.
fn write_front_phenotypes(r: &RunResults, out: &Path) -> anyhow::Result<()> {
    let dir = out.join("phenotypes");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for member in &r.pareto_front {
        let Ok(p) = mfprc_reservoir::Phenotype::try_from_gene_slice(&member.genes) else {
            continue;
        };
        let path = dir.join(format!("candidate-{}.json", member.id.0));
        std::fs::write(&path, serde_json::to_string_pretty(&p)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Ok(spec) = mfprc_proto::RunSpec::from_toml_str(&r.summary.spec_toml)
        && let mfprc_proto::EvaluationSpec::Mfprc(config) = &spec.evaluation
    {
        let path = dir.join("config.toml");
        std::fs::write(&path, toml::to_string(config.as_ref())?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
