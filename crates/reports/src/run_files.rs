//! A run's results as files (`mfprc export`, `mfprc evolve`): `front.csv`, `population.csv`,
//! `evaluations.csv`, `results.json`, the front's phenotypes, a study's CSVs, and the
//! evolution figures.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use mfprc_nsga2::{GenerationStats, Individual};
use mfprc_runs::RunResults;
use serde::Serialize;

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
    /// `mfprc evolve`: the estimate printed before it started and the wall time measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<RunTiming>,
}

/// How long an embedded run took against its estimate (`results.json`'s `timing`).
#[derive(Debug, Clone, Serialize)]
pub struct RunTiming {
    /// Evaluations this command ran (a resumed run: those not yet stored).
    pub evaluations: u64,
    /// Evaluations at once.
    pub slots: u32,
    /// Estimated wall seconds of those evaluations (None: a test problem, no model).
    pub estimate_s: Option<f64>,
    /// Measured wall seconds of this command, from submission to the last result.
    pub wall_s: f64,
    /// Whether the run resumed from evaluations already stored.
    pub resumed: bool,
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
    pub classes: Option<Vec<Option<String>>>,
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
                    classes: s
                        .is_mfprc()
                        .then(|| closed_loop_classes(&e.diagnostics_json)),
                })
                .collect(),
            timing: None,
        }
    }
}

fn write_individuals(path: &Path, inds: &[Individual], r: &RunResults) -> anyhow::Result<()> {
    let mut f = crate::files::create_file(path)?;
    let n = inds.first().map_or(0, |i| i.genes.len());
    let mfprc = r.summary.is_mfprc();
    let mut header = vec!["candidate_id".to_string(), "rank".into(), "crowding".into()];
    header.extend(r.summary.objective_names.iter().cloned());
    let columns = class_columns(r);
    header.extend(columns.iter().cloned());
    header.extend(mfprc_figures::gene_names(n, mfprc));
    writeln!(f, "{}", header.join(","))?;
    // An individual's classes are its evaluation's (the columns the header names).
    let classes: std::collections::HashMap<u64, Vec<Option<String>>> = if mfprc {
        r.evaluations
            .iter()
            .map(|e| (e.candidate_id.0, closed_loop_classes(&e.diagnostics_json)))
            .collect()
    } else {
        Default::default()
    };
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
        let own = classes.get(&i.id.0);
        row.extend((0..columns.len()).map(|k| {
            own.and_then(|c| c.get(k).cloned().flatten())
                .unwrap_or_default()
        }));
        row.extend(i.genes.iter().map(f64::to_string));
        writeln!(f, "{}", row.join(","))?;
    }
    f.flush()?;
    Ok(())
}

/// Writes front.csv, population.csv, evaluations.csv and results.json (with `timing` when
/// given) into `out`.
pub fn write_results(r: &RunResults, out: &Path, timing: Option<RunTiming>) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_individuals(&out.join("front.csv"), &r.pareto_front, r)?;
    write_individuals(&out.join("population.csv"), &r.population, r)?;
    let path = out.join("evaluations.csv");
    let mut f = crate::files::create_file(&path)?;
    let n = r.evaluations.first().map_or(0, |e| e.genes.len());
    let mfprc = r.summary.is_mfprc();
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
    let columns = class_columns(r);
    header.extend(columns.iter().cloned());
    header.extend(mfprc_figures::gene_names(n, mfprc));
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
            let classes = closed_loop_classes(&e.diagnostics_json);
            row.extend(
                (0..columns.len()).map(|k| classes.get(k).cloned().flatten().unwrap_or_default()),
            );
        }
        row.extend(e.genes.iter().map(f64::to_string));
        writeln!(f, "{}", row.join(","))?;
    }
    f.flush()?;
    let json = serde_json::to_string_pretty(&ResultsJson {
        timing,
        ..ResultsJson::new(r)
    })?;
    std::fs::write(out.join("results.json"), json)
        .with_context(|| format!("writing {}", out.join("results.json").display()))?;
    if mfprc {
        write_front_phenotypes(r, out)?;
    }
    mfprc_figures::run_evolution_figures(out, r)?;
    Ok(())
}

/// The class columns of a run's CSVs: `class_a`, `class_b` for the paper's procedure,
/// `class_CHECK` per closed-loop check of a training plan, none for a test problem.
fn class_columns(r: &RunResults) -> Vec<String> {
    if !r.summary.is_mfprc() {
        return Vec::new();
    }
    let plan = mfprc_runs::RunSpec::from_toml_str(&r.summary.spec_toml)
        .ok()
        .and_then(|spec| match spec.evaluation {
            mfprc_runs::EvaluationSpec::Mfprc(config) => config.plan,
            mfprc_runs::EvaluationSpec::TestProblem(_) => None,
        });
    match plan {
        Some(plan) => plan
            .closed_loop
            .iter()
            .map(|c| format!("class_{}", c.name))
            .collect(),
        None => ["class_a", "class_b"].map(String::from).to_vec(),
    }
}

/// The closed-loop classes an MF-PRC evaluation's diagnostics report, e.g. `A`, `periodic`:
/// A's and B's for the paper's procedure, one per check (named as the plan names its targets)
/// for a training plan; None where not classified.
pub fn closed_loop_classes(diagnostics_json: &str) -> Vec<Option<String>> {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(diagnostics_json) else {
        return vec![None, None];
    };
    if let Some(checks) = v["checks"].as_array() {
        return checks
            .iter()
            .map(|c| c["class"].as_str().map(String::from))
            .collect();
    }
    [0, 1]
        .map(|i| {
            let class = &v["closed_loop"][i]["classification"]["class"];
            let c: mfprc_reservoir::AttractorClass = serde_json::from_value(class.clone()).ok()?;
            Some(c.to_string())
        })
        .to_vec()
}

/// Each front member's phenotype as `phenotypes/candidate-ID.json` (what `mfprc reproduce
/// --phenotype` and `mfprc study --subject` read) and the run's evaluation config as
/// `phenotypes/config.toml` (`--config`), so a member can be looked at without copying genes.
fn write_front_phenotypes(r: &RunResults, out: &Path) -> anyhow::Result<()> {
    let dir = out.join("phenotypes");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let config = mfprc_runs::RunSpec::from_toml_str(&r.summary.spec_toml)
        .ok()
        .and_then(|spec| match spec.evaluation {
            mfprc_runs::EvaluationSpec::Mfprc(config) => Some(config),
            mfprc_runs::EvaluationSpec::TestProblem(_) => None,
        });
    let plan = config.as_ref().and_then(|c| c.plan.as_ref());
    for member in &r.pareto_front {
        // A plan's member is its free targets by name; the paper's, the 16-gene phenotype.
        let text = match plan {
            Some(plan) => match plan.named_genes(&member.genes) {
                Some(named) => serde_json::to_string_pretty(&named)?,
                None => continue,
            },
            None => match mfprc_reservoir::Phenotype::try_from_gene_slice(&member.genes) {
                Ok(p) => serde_json::to_string_pretty(&p)?,
                Err(_) => continue,
            },
        };
        let path = dir.join(format!("candidate-{}.json", member.id.0));
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(plan) = plan {
        let path = dir.join("plan.toml");
        std::fs::write(&path, plan.to_toml_string())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(config) = &config {
        let path = dir.join("config.toml");
        std::fs::write(&path, toml::to_string(config.as_ref())?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
