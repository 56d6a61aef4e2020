//! `mfprc evolve`: a whole NSGA-II run in one process, with an embedded coordinator (on
//! 127.0.0.1, a random token, its SQLite database in the output folder) and in-process
//! workers: the same code paths as the cluster, no daemons to start. Running the same
//! command again resumes an interrupted run from its database (or just re-exports a
//! finished one).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use mfprc_attractor::{evaluation_seconds, plan_evaluation_seconds};
use mfprc_proto::pb;
use mfprc_runs::{EvaluationSpec, RunSpec, RunState};

use crate::body_cost::step_cost;
use crate::run_output::print_summary;
use crate::run_spec_args::SpecArgs;
use crate::watch::watch;
use mfprc_client::connect::fetch_results;
use mfprc_client::embedded::{Embedded, find_or_submit};
use mfprc_reports::report::human_seconds;
use mfprc_reports::run_files::{RunTiming, write_results};

/// Arguments of `mfprc evolve`.
#[derive(Debug, clap::Args)]
pub struct EvolveArgs {
    #[command(flatten)]
    pub spec: SpecArgs,
    /// Output folder: front.csv, population.csv, evaluations.csv, results.json, run.sqlite.
    #[arg(long, default_value = "evolve-out")]
    pub out: PathBuf,
    /// Evaluations at once (default: one per core).
    #[arg(long)]
    pub workers: Option<u32>,
    /// Database (default: OUT/run.sqlite); an unfinished identical run in it is resumed.
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Log coordinator and worker events (as `RUST_LOG`, e.g. `info`).
    #[arg(long)]
    pub verbose: bool,
    /// Serve the web dashboard of the embedded coordinator at http://ADDR/ while it runs.
    #[arg(long, value_name = "ADDR")]
    pub http: Option<std::net::SocketAddr>,
}

pub fn run(args: EvolveArgs) -> anyhow::Result<()> {
    let text = args.spec.text()?;
    let spec = RunSpec::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{e}"))?;
    if args.verbose {
        crate::logging::init(false);
    }
    let db = args
        .db
        .clone()
        .unwrap_or_else(|| args.out.join("run.sqlite"));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let start = Instant::now();
    mfprc_client::connect::runtime()?.block_on(async {
        let embedded = Embedded::start(db.clone(), args.workers).await?;
        let dashboard = match args.http {
            Some(addr) => Some(embedded.dashboard(addr).await?),
            None => None,
        };
        let capacity = embedded.capacity;
        let mut client = embedded.client.clone();
        let (run_id, resumed) = find_or_submit(
            &mut client,
            |s| RunSpec::from_toml_str(&s.spec_toml).is_ok_and(|s| s == spec),
            pb::SubmitRunRequest {
                spec_toml: text,
                subject: Vec::new(),
                ..Default::default()
            },
        )
        .await?;
        let stored = resumed.as_ref().map_or(0, |s| s.evaluations);
        if let Some(s) = &resumed {
            eprintln!(
                "resuming run {run_id} from the database ({}/{} evaluations stored)",
                s.evaluations, s.evaluations_total
            );
        }
        let remaining = spec.total_evaluations().saturating_sub(stored);
        let (per_evaluation, what) = match &spec.evaluation {
            EvaluationSpec::Mfprc(config) => match &config.plan {
                Some(plan) => (
                    Some(plan_evaluation_seconds(
                        plan,
                        config.open_loop_steps,
                        config.closed_loop_steps,
                    )),
                    format!(
                        "the plan's {} training segments and {} closed loops each",
                        plan.train.len(),
                        plan.closed_loop.len()
                    ),
                ),
                None => (
                    Some(evaluation_seconds(
                        config.open_loop_steps,
                        config.closed_loop_steps,
                        config.early_stop.is_some(),
                    )),
                    if config.early_stop.is_some() {
                        "two open and two closed loops each, the closed loops stopping early"
                            .to_string()
                    } else {
                        "two open and two closed loops each".to_string()
                    },
                ),
            },
            EvaluationSpec::TestProblem(_) => (None, String::new()),
        };
        // The model's rates are the six-bar's: another body's are scaled by its measured
        // step cost (`crate::body_cost`).
        let (ratio, note) = match &spec.evaluation {
            EvaluationSpec::Mfprc(c) if remaining > 0 => {
                let cost = step_cost(c);
                (cost.factor, cost.note)
            }
            _ => (1.0, String::new()),
        };
        let estimate_s =
            per_evaluation.map(|s| ratio * remaining as f64 * s / f64::from(capacity.max(1)));
        if let (Some(e), true) = (estimate_s, remaining > 0) {
            eprintln!(
                "cost estimate: {remaining} evaluations / {capacity} at once = ~{} ({what}, at the rates measured on a 2-core machine){note}",
                human_seconds(e)
            );
        }
        eprintln!(
            "evolving run {run_id}: population {}, {} generations, {} evaluations, {capacity} at once; database {}",
            spec.evolution.population_size,
            spec.evolution.generations,
            spec.total_evaluations(),
            db.display()
        );
        let watched = tokio::select! {
            r = watch(&mut client, run_id, crate::watch::DEFAULT_RECONNECT) => r,
            _ = tokio::signal::ctrl_c() => {
                eprintln!("interrupted: the run stays in {} and resumes when the same command runs again", db.display());
                Err(anyhow::anyhow!("interrupted"))
            }
        };
        let results = match &watched {
            Ok(_) => Some(fetch_results(&mut client, run_id, true).await?),
            Err(_) => None,
        };
        drop(dashboard);
        embedded.shutdown().await?;
        let end = watched?;
        let results = results.expect("fetched when the watch succeeded");
        let wall_s = start.elapsed().as_secs_f64();
        let timing = RunTiming {
            evaluations: remaining,
            slots: capacity,
            estimate_s,
            wall_s,
            resumed: resumed.is_some(),
        };
        write_results(&results, &args.out, Some(timing))?;
        eprintln!(
            "measured {}{}",
            human_seconds(wall_s),
            estimate_s.map_or_else(String::new, |e| format!(
                " against an estimate of ~{}",
                human_seconds(e)
            ))
        );
        print_summary(&end);
        println!(
            "wrote {} in {:.1} s (front: {} members)",
            args.out.display(),
            start.elapsed().as_secs_f64(),
            results.pareto_front.len()
        );
        if end.state != RunState::Finished {
            bail!("the run ended {}", end.state.as_str());
        }
        Ok(())
    })
}
