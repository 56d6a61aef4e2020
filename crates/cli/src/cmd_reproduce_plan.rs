//! `mfprc reproduce` with a training plan (`--plan FILE`, or a candidate of a plan's
//! evolution): the plan's segments, readout and checks, with summary.json, checks.csv, one
//! CSV per segment and check, and the figures of `mfprc_figures::plan_figures`.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use mfprc_figures::{EvaluationTrace, PlanTrace};
use mfprc_reservoir::plan::{PlanEvaluation, PlanObserver, TargetGenes, TrainingPlan};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype, Target};
use mfprc_tensegrity::BodyObservation;
use serde::Serialize;

use crate::evaluation_report::FromJson;
use crate::run_output::face;
use mfprc_reports::traces::{write_trace_csv, written_channels};

/// The genes of a plan's free targets: a phenotype file's targets by name
/// (`{"A": {"a": [..2], "omega": [..], "phi": [..], "b": [..]}, ...}`), or a 16-gene phenotype
/// (`{"a": [..4], ...}`) for a plan with exactly two free targets (d_A the first, d_B the
/// second, as the genome orders them).
pub fn plan_genes(plan: &TrainingPlan, path: Option<&Path>) -> anyhow::Result<Vec<f64>> {
    let two_free = plan.gene_count() == 16;
    let Some(path) = path else {
        if two_free {
            return Ok(Phenotype::table2().to_genes().to_vec());
        }
        bail!(
            "this plan has {} free targets: give their genes with --phenotype FILE (JSON: each \
             free target's name with its a, omega, phi and b, two values each)",
            plan.free_targets().len()
        );
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    if let Ok(named) = serde_json::from_str::<BTreeMap<String, TargetGenes>>(&text) {
        return plan
            .genome_from_named(&named)
            .with_context(|| format!("in {}", path.display()));
    }
    match serde_json::from_str::<Phenotype>(&text) {
        Ok(p) if two_free => Ok(p.to_genes().to_vec()),
        Ok(_) => bail!(
            "{} is a 16-gene phenotype, but the plan has {} free targets: give each by name",
            path.display(),
            plan.free_targets().len()
        ),
        Err(e) => Err(anyhow::anyhow!(
            "{} is neither the plan's free targets by name nor a phenotype: {e}",
            path.display()
        )),
    }
}

struct Recorder {
    segments: Vec<EvaluationTrace>,
    checks: Vec<EvaluationTrace>,
    progress: ProgressBar,
}

impl PlanObserver for Recorder {
    fn segment_started(&mut self, segment: usize) {
        self.progress
            .set_message(format!("training segment {}", segment + 1));
    }
    fn segment_step(
        &mut self,
        segment: usize,
        step: u64,
        observation: &BodyObservation,
        u: [f64; 2],
    ) {
        self.segments[segment].push(
            step,
            observation.com,
            &observation.measurement,
            u,
            [f64::NAN; 2],
        );
        self.progress.inc(1);
    }
    fn training(&mut self) {
        self.progress.set_message("readout".to_string());
    }
    fn check_started(&mut self, check: usize) {
        // A rerun (clipped after a divergence) replaces the first run's record.
        self.checks[check] = EvaluationTrace::default();
        self.progress
            .set_message(format!("closed loop {}", check + 1));
    }
    fn check_step(
        &mut self,
        check: usize,
        step: u64,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        self.checks[check].push(step, observation.com, &observation.measurement, u, y);
        self.progress.inc(1);
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    from: Option<FromJson>,
    plan: &'a TrainingPlan,
    /// The free targets' genes by name.
    genes: BTreeMap<String, TargetGenes>,
    config: &'a EvalConfig,
    evaluation: &'a PlanEvaluation,
    total_wall_s: f64,
    physics_steps_per_s: f64,
}

/// Runs the plan and writes the folder; prints what a person wants to know.
pub fn run(
    plan: &TrainingPlan,
    config: &EvalConfig,
    genes: &[f64],
    out: &Path,
    from: Option<(String, u64, Option<Vec<f64>>)>,
    all_channels: bool,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let total = plan
        .total_steps(config.open_loop_steps, config.closed_loop_steps)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let targets = plan
        .targets_for(genes, &config.bounds)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let progress = ProgressBar::new(total);
    progress.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps  {msg}",
        )
        .expect("valid template"),
    );
    let mut recorder = Recorder {
        segments: (0..plan.train.len())
            .map(|_| EvaluationTrace::default())
            .collect(),
        checks: (0..plan.closed_loop.len())
            .map(|_| EvaluationTrace::default())
            .collect(),
        progress,
    };
    let started = Instant::now();
    let evaluation = Evaluator::new().evaluate_plan(plan, genes, config, &mut recorder);
    let wall = started.elapsed().as_secs_f64();
    recorder.progress.finish_and_clear();

    let from = from.map(|(source, candidate_id, stored)| {
        FromJson::new(source, candidate_id, stored, &evaluation.fitness.to_array())
    });
    let summary = Summary {
        from,
        plan,
        genes: plan.named_genes(genes).unwrap_or_default(),
        config,
        evaluation: &evaluation,
        total_wall_s: wall,
        physics_steps_per_s: evaluation.physics_steps as f64 / wall,
    };
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", path.display()))?;
    std::fs::write(out.join("plan.toml"), plan.to_toml_string())
        .with_context(|| format!("writing {}", out.join("plan.toml").display()))?;
    write_checks_csv(&out.join("checks.csv"), plan, &evaluation)?;

    let target_of = |name: &str| plan.target_index(name).map(|k| (k, &targets[k]));
    let dim = config
        .body_model()
        .map_or(0, |model| model.measurement_dim());
    let channels = written_channels(dim, all_channels);
    for (segment, trace) in plan.train.iter().zip(&recorder.segments) {
        write_trace_csv(
            &out.join(format!("train_{}.csv", segment.name)),
            trace,
            target_of(&segment.target).map(|(_, t)| t),
            &channels,
        )?;
    }
    for (check, trace) in plan.closed_loop.iter().zip(&recorder.checks) {
        write_trace_csv(
            &out.join(format!("closed_loop_{}.csv", check.name)),
            trace,
            check.expect.as_deref().and_then(target_of).map(|(_, t)| t),
            &channels,
        )?;
    }
    let segment_traces: Vec<PlanTrace> = plan
        .train
        .iter()
        .zip(&recorder.segments)
        .map(|(s, trace)| PlanTrace {
            name: &s.name,
            trace,
            target: target_of(&s.target),
            class: None,
        })
        .collect();
    let check_traces: Vec<PlanTrace> = plan
        .closed_loop
        .iter()
        .zip(&recorder.checks)
        .enumerate()
        .map(|(k, (c, trace))| PlanTrace {
            name: &c.name,
            trace,
            target: c.expect.as_deref().and_then(target_of),
            class: evaluation.checks.get(k).map(|s| s.class.as_str()),
        })
        .collect();
    let named: Vec<(&str, Target)> = plan
        .targets
        .iter()
        .zip(&targets)
        .map(|(t, d)| (t.name.as_str(), *d))
        .collect();
    mfprc_figures::plan_figures(out, &segment_traces, &check_traces, &named)?;
    print_summary(&evaluation, wall, out);
    if let Some(from) = &summary.from {
        match from.reproduced_bit_for_bit {
            Some(true) => println!(
                "candidate {} of {}: stored objectives reproduced bit for bit",
                from.candidate_id, from.source
            ),
            Some(false) => println!(
                "candidate {} of {}: stored objectives differ from these",
                from.candidate_id, from.source
            ),
            None => println!(
                "candidate {} of {}: its stored evaluation failed; nothing to compare",
                from.candidate_id, from.source
            ),
        }
    }
    Ok(())
}

fn print_summary(evaluation: &PlanEvaluation, wall: f64, dir: &Path) {
    let f = &evaluation.fitness;
    println!("results in {}", dir.display());
    println!(
        "F1 = {:.4} m   F2 = {:.4}   F3 = {:.4}",
        f.locomotion, f.behavior_difference, f.reconstruction
    );
    for s in &evaluation.segments {
        println!(
            "training {} (target {}): distance {:.3} m, speed {:.4} m/s, bottom face {}",
            s.name,
            s.target,
            s.distance,
            s.speed,
            face(s.bottom_face)
        );
    }
    for c in &evaluation.checks {
        let error = match (&c.expect, &c.reconstruction) {
            (Some(e), Some(r)) => format!("error against {e} {:.4}, ", r.error),
            _ => String::new(),
        };
        let expected = c
            .expect
            .as_ref()
            .map_or(String::new(), |e| format!(" (expects {e})"));
        println!(
            "closed loop {}{expected}: {error}class {}, distance {:.3} m, bottom face {}",
            c.name,
            c.class,
            c.distance,
            face(c.bottom_face)
        );
        if let Some(r) = &c.reconstruction {
            println!("  {}", crate::evaluation_report::channels_line(r));
        }
        if let Some(strict) = &c.strict_class {
            println!("  strict class (each channel under the threshold): {strict}");
        }
    }
    for failure in &evaluation.failures {
        println!("failure: {failure}");
    }
    println!(
        "{} physics steps in {wall:.2} s ({:.0} steps/s)",
        evaluation.physics_steps,
        evaluation.physics_steps as f64 / wall
    );
}

fn write_checks_csv(path: &Path, plan: &TrainingPlan, e: &PlanEvaluation) -> anyhow::Result<()> {
    let mut f = mfprc_reports::files::create_file(path)?;
    let mut header = vec![
        "check".to_string(),
        "expect".into(),
        "class".into(),
        "first_step".into(),
        "steps".into(),
    ];
    header.extend(plan.targets.iter().map(|t| format!("error_{}", t.name)));
    header.extend(
        [
            "output_range",
            "acf",
            "distance_m",
            "bottom_face",
            "clipped",
            // Against the expected target, each channel alone (empty without one).
            "strict_class",
            "e1",
            "e2",
            "y1_range",
            "y2_range",
            "d1_range",
            "d2_range",
        ]
        .map(String::from),
    );
    writeln!(f, "{}", header.join(","))?;
    for c in &e.checks {
        let mut row = vec![
            c.name.clone(),
            c.expect.clone().unwrap_or_default(),
            c.class.clone(),
            c.first_step.to_string(),
            c.steps.to_string(),
        ];
        match &c.classification {
            Some(k) => {
                row.extend(k.errors.iter().map(|e| e.error.to_string()));
                row.push(k.output_range.to_string());
                row.push(k.acf.value.to_string());
            }
            None => row.extend((0..plan.targets.len() + 2).map(|_| String::new())),
        }
        row.push(c.distance.to_string());
        row.push(c.bottom_face.map_or(String::new(), |f| f.to_string()));
        row.push(c.clipped.to_string());
        row.push(c.strict_class.clone().unwrap_or_default());
        let e = c.reconstruction.as_ref();
        let channels = e.and_then(|e| e.channels);
        let cell = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        row.extend((0..2).map(|i| cell(e.map(|e| e.per_channel[i]))));
        row.extend((0..2).map(|i| cell(channels.map(|c| c[i].output_range))));
        row.extend((0..2).map(|i| cell(channels.map(|c| c[i].target_range))));
        writeln!(f, "{}", row.join(","))?;
    }
    f.flush()?;
    Ok(())
}
