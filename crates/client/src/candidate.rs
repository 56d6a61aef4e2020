//! A candidate of an evolution, named `DIR:ID` (a folder written by `mfprc evolve` or
//! `mfprc export`) or `RUN_ID:ID` (a run on a coordinator): its genes, the run's own
//! evaluation config and the objectives stored for it, so that `mfprc reproduce --from` and
//! `mfprc study --subject` can look at any candidate without hand-copying genes.

use std::path::Path;

use anyhow::{Context, bail};
use mfprc_reservoir::{EvalConfig, Phenotype};
use mfprc_runs::{EvaluationSpec, RunSpec};

use crate::connect::{ConnectArgs, fetch_results};

/// What a `DIR:ID` / `RUN_ID:ID` names.
#[derive(Debug, Clone)]
pub struct Candidate {
    pub id: u64,
    /// Its phenotype (None for a training plan's candidate, whose genes are its free targets').
    pub phenotype: Option<Phenotype>,
    /// Its genes as the run evolved them.
    pub genes: Vec<f64>,
    /// The run's evaluation config (steps, robot, ...).
    pub config: EvalConfig,
    /// The objectives stored for it (None: its evaluation failed).
    pub objectives: Option<Vec<f64>>,
}

/// `Some((left, id))` when `source` has the `LEFT:ID` form.
pub fn split(source: &str) -> Option<(&str, u64)> {
    let (left, id) = source.rsplit_once(':')?;
    Some((left, id.parse().ok()?))
}

/// One stored evaluation: candidate id, genes, objectives.
type Row = (u64, Vec<f64>, Option<Vec<f64>>);

/// Resolves `source` (`DIR:ID` or `RUN_ID:ID`; a run id needs `connect`).
pub async fn resolve(source: &str, connect: Option<&ConnectArgs>) -> anyhow::Result<Candidate> {
    let Some((left, id)) = split(source) else {
        bail!("`{source}` is not DIR:CANDIDATE or RUN_ID:CANDIDATE");
    };
    if Path::new(left).is_dir() {
        let path = Path::new(left).join("results.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let json: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("in {}", path.display()))?;
        let spec_toml = json["spec_toml"].as_str().unwrap_or_default().to_string();
        let rows: Vec<Row> = json["evaluations"]
            .as_array()
            .cloned()
            .unwrap_or_default()
            .into_iter()
            .filter_map(|e| {
                let c = e["candidate_id"].as_u64()?;
                let g: Vec<f64> = serde_json::from_value(e["genes"].clone()).ok()?;
                let o: Option<Vec<f64>> = serde_json::from_value(e["objectives"].clone()).ok()?;
                Some((c, g, o))
            })
            .collect();
        return candidate(&spec_toml, rows, id, &path.display().to_string());
    }
    let Ok(run_id) = left.parse::<u64>() else {
        bail!("`{source}`: `{left}` is neither a folder nor a run id");
    };
    let mut client = connect
        .context("`RUN_ID:CANDIDATE` needs --coordinator")?
        .client()
        .await?;
    let results = fetch_results(&mut client, run_id, true).await?;
    let rows = results
        .evaluations
        .iter()
        .map(|e| {
            (
                e.candidate_id.0,
                e.genes.clone(),
                e.outcome.objectives().map(<[f64]>::to_vec),
            )
        })
        .collect();
    candidate(
        &results.summary.spec_toml,
        rows,
        id,
        &format!("run {run_id}"),
    )
}

fn candidate(spec_toml: &str, rows: Vec<Row>, id: u64, what: &str) -> anyhow::Result<Candidate> {
    let (_, genes, objectives) = rows
        .into_iter()
        .find(|(c, _, _)| *c == id)
        .with_context(|| format!("{what} has no candidate {id}"))?;
    let spec = RunSpec::from_toml_str(spec_toml)
        .map_err(|e| anyhow::anyhow!("the spec of {what}: {e}"))?;
    let EvaluationSpec::Mfprc(config) = spec.evaluation else {
        bail!("{what} is not an MF-PRC evolution");
    };
    // A plan's genome is its free targets' genes, not a phenotype.
    let phenotype = match &config.plan {
        Some(_) => None,
        None => Some(
            Phenotype::try_from_gene_slice(&genes)
                .map_err(|e| anyhow::anyhow!("candidate {id} of {what}: {e}"))?,
        ),
    };
    Ok(Candidate {
        id,
        phenotype,
        genes,
        config: *config,
        objectives,
    })
}
