//! One level of `mfprc study`: the coordinator it runs on (embedded or remote), the run
//! submitted or resumed and watched to its end, its estimate against its measured wall time.

use std::time::Instant;

use anyhow::bail;
use mfprc_proto::{CoordinatorClient, pb};
use mfprc_reservoir::Clipping;
use mfprc_runs::{RunResults, RunState, RunSummary, StudyRun};

use crate::body_cost::step_cost;
use crate::watch::watch;
use mfprc_attractor::StudyKind;
use mfprc_client::connect::fetch_results;
use mfprc_client::embedded::{Embedded, find_or_submit};
use mfprc_reports::files::{StudyRow, StudyTiming};
use mfprc_reports::report::{cost_estimate, human_seconds};

/// How a clipping policy reads in titles and notes.
pub fn clipping_note(c: &Clipping) -> String {
    match c {
        Clipping::Off => "clipping off (u = y)".into(),
        Clipping::Always { min, max } => format!("u clipped to [{min}, {max}]"),
        Clipping::AfterDivergence { min, max } => {
            format!("raw u, rerun clipped to [{min}, {max}] after a divergence")
        }
    }
}

/// A coordinator to run on: embedded or remote.
pub enum Cluster {
    Embedded(Embedded),
    Remote(CoordinatorClient),
}

impl Cluster {
    /// Jobs run at once, when known (an embedded cluster's capacity).
    pub fn slots(&self) -> Option<u32> {
        match self {
            Cluster::Embedded(e) => Some(e.capacity),
            Cluster::Remote(_) => None,
        }
    }

    pub fn client(&self) -> CoordinatorClient {
        match self {
            Cluster::Embedded(e) => e.client.clone(),
            Cluster::Remote(c) => c.clone(),
        }
    }

    pub async fn close(self) -> anyhow::Result<()> {
        match self {
            Cluster::Embedded(e) => e.shutdown().await,
            Cluster::Remote(_) => Ok(()),
        }
    }
}

/// Runs one study level to its end and returns its results and timing.
pub async fn run_level(
    cluster: &Cluster,
    run: &StudyRun,
    label: &str,
    train_steps: usize,
) -> anyhow::Result<(RunSummary, RunResults, StudyTiming)> {
    let mut client = cluster.client();
    let text = run.to_toml_string();
    let started = Instant::now();
    // The model's rate is the six-bar's; another body's is scaled by its measured step cost.
    let cost = mfprc_attractor::Subject::decode(&run.subject.bytes)
        .map(|s| step_cost(&s.config))
        .unwrap_or_default();
    let estimate = cost_estimate(&run.study, cluster.slots(), train_steps, cost.factor);
    eprintln!("{}{}", estimate.text, cost.note);
    let (run_id, resumed) = find_or_submit(
        &mut client,
        |s| s.spec_toml == text,
        pb::SubmitRunRequest {
            spec_toml: text.clone(),
            subject: run.subject.bytes.clone(),
            ..Default::default()
        },
    )
    .await?;
    if let Some(s) = &resumed {
        eprintln!(
            "resuming study run {run_id} ({}/{} {} stored)",
            s.evaluations,
            s.evaluations_total,
            run.study.kind.job_noun()
        );
    }
    match run.study.kind {
        StudyKind::Touch => eprintln!(
            "{label}: study run {run_id}, {} open-loop drives of {} steps",
            run.study.job_count(),
            run.study.drive_steps
        ),
        StudyKind::Spectra => eprintln!(
            "{label}: study run {run_id}, {} closed loops as their source study ran them",
            run.study.job_count()
        ),
        StudyKind::Continuation => {
            let values = run.study.sweep_values().len();
            eprintln!(
                "{label}: study run {run_id}, {} jobs: 4 chains of {values} closed loops, then {} closed loops, each of {} steps ({})",
                run.study.job_count(),
                run.study.job_count() - 4,
                run.study.steps,
                clipping_note(&run.study.clipping)
            )
        }
        _ => eprintln!(
            "{label}: study run {run_id}, {} closed loops of {} steps ({})",
            run.study.job_count(),
            run.study.steps,
            clipping_note(&run.study.clipping)
        ),
    }
    let end = watch(&mut client, run_id, crate::watch::DEFAULT_RECONNECT).await?;
    if end.state != RunState::Finished {
        bail!(
            "study run {run_id} ended {}{}",
            end.state.as_str(),
            end.error
                .as_deref()
                .map(|e| format!(": {e}"))
                .unwrap_or_default()
        );
    }
    let results = fetch_results(&mut client, run_id, true).await?;
    let timing = StudyTiming {
        estimate_s: estimate.wall_seconds,
        estimate_worker_s: estimate.worker_seconds,
        slots: cluster.slots(),
        wall_s: started.elapsed().as_secs_f64(),
        resumed: resumed.is_some(),
        closed_loop_steps: 0,
        simulated_closed_loop_steps: 0,
        early_stopped_jobs: 0,
    };
    Ok((end, results, timing))
}

/// The line after a level: its wall time against the estimate, and what early
/// identification saved.
pub fn timing_line(timing: &StudyTiming, rows: &[StudyRow]) -> String {
    let estimate = match timing.estimate_s {
        Some(e) => format!(" against an estimate of ~{}", human_seconds(e)),
        None => String::new(),
    };
    let resumed = if timing.resumed {
        " (resumed: this command's part)"
    } else {
        ""
    };
    let (closed, simulated, stopped) = StudyTiming::steps_of(rows);
    // A continuation chain's loops count one by one.
    let loops: usize = rows
        .iter()
        .map(|r| 1 + r.result.as_ref().map_or(0, |r| r.continued.len()))
        .sum();
    let early = if stopped > 0 {
        format!(
            "; early identification stopped {stopped} of {loops} closed loops: {simulated} of {closed} closed-loop steps simulated ({:.1}x fewer)",
            closed as f64 / simulated.max(1) as f64
        )
    } else {
        String::new()
    };
    format!(
        "measured {}{estimate}{resumed}{early}",
        human_seconds(timing.wall_s)
    )
}
