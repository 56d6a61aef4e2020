//! The coordinator client commands: `mfprc submit`, `watch`, `runs`, `show`, `cancel`,
//! `delete`, `export`, `health`. The connection is `connect`, the spec flags
//! `run_spec_args`, what they print `run_output`, the files they write `mfprc_reports::run_files`.

use std::path::PathBuf;

use anyhow::{Context, bail};
use mfprc_proto::pb;
use mfprc_runs::RunSummary;

use crate::run_output::{print_front, print_study, print_summary};
use crate::run_spec_args::SpecArgs;
use crate::watch::watch;
use mfprc_client::connect::{ConnectArgs, fetch_results, runtime};
use mfprc_client::exit::status_error;
use mfprc_client::submit::{ended_ok, health, new_request_id, submit};
use mfprc_reports::run_files::{ResultsJson, write_results};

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
    /// With --watch: how long to keep reconnecting when the coordinator is lost.
    #[arg(long, default_value_t = 300.0, value_name = "SECONDS")]
    pub reconnect_for: f64,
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

/// Arguments of `mfprc watch`.
#[derive(Debug, clap::Args)]
pub struct WatchArgs {
    /// Run id.
    pub run_id: u64,
    #[command(flatten)]
    pub connect: ConnectArgs,
    /// How long to keep reconnecting when the coordinator is lost (a network fault, a
    /// restart) before giving up with exit status 5.
    #[arg(long, default_value_t = 300.0, value_name = "SECONDS")]
    pub reconnect_for: f64,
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

/// `--reconnect-for` as a duration (refused unless finite and not negative).
fn reconnect_for(seconds: f64) -> anyhow::Result<std::time::Duration> {
    if !(seconds.is_finite() && seconds >= 0.0) {
        anyhow::bail!("--reconnect-for must be a number of seconds, 0 or more; got {seconds}");
    }
    Ok(std::time::Duration::from_secs_f64(seconds))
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
        let run = submit(&mut client, request).await?;
        if args.quiet {
            println!("{}", run.run_id);
        } else {
            println!(
                "submitted run {} ({} evaluations)",
                run.run_id, run.evaluations_total
            );
        }
        if args.watch {
            let end = watch(&mut client, run.run_id, reconnect_for(args.reconnect_for)?).await?;
            print_summary(&end);
            ended_ok(&end)?;
        }
        Ok(())
    })
}

/// Exits 0 only when the run finished (the codes are `mfprc_client::exit`).
pub fn run_watch(args: WatchArgs) -> anyhow::Result<()> {
    let window = reconnect_for(args.reconnect_for)?;
    runtime()?.block_on(async {
        let mut client = args.connect.client().await?;
        let end = watch(&mut client, args.run_id, window).await?;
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
            RunSummary::try_from(&run)?.is_study()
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
        let status = health(&args.connect, args.service.clone()).await?;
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
        if results.summary.is_study() {
            let rows = mfprc_reports::files::write_study_files(&results, &args.out, None)?;
            println!(
                "wrote {} (study: {} {})",
                args.out.display(),
                rows.len(),
                results.summary.job_noun()
            );
            return Ok(());
        }
        write_results(&results, &args.out, None)?;
        println!(
            "wrote {} (front: {}, evaluations: {})",
            args.out.display(),
            results.pareto_front.len(),
            results.evaluations.len()
        );
        Ok(())
    })
}
