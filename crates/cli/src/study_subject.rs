//! The trained system of `mfprc study` (`--subject`, with `--plan` or a plan's candidate for a
//! training plan's subject): trained once here before any job, and written beside the study
//! as `subject.subject` (its bytes) and `subject.json` (for people).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use mfprc_attractor::{StudyKind, StudySpec, Subject};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype, Readout, Target};
use serde::Serialize;

use mfprc_client::connect::ConnectArgs;

/// The flags of `mfprc study` that name its subject.
pub(crate) struct SubjectArgs {
    /// `--subject`.
    pub(crate) subject: String,
    /// `--config`.
    pub(crate) config: Option<PathBuf>,
    /// `--robot`.
    pub(crate) robot: Option<PathBuf>,
    /// `--train-steps`.
    pub(crate) train_steps: Option<usize>,
    /// `--plan`.
    pub(crate) plan: Option<PathBuf>,
    /// `--coordinator` and its credentials, for `RUN_ID:CANDIDATE`.
    pub(crate) connect: Option<ConnectArgs>,
}

fn read_config(path: &Path) -> anyhow::Result<EvalConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("in {}", path.display()))
}

/// What to train: a phenotype, or a plan's free genes (the plan is the config's).
enum Genes {
    Phenotype(Phenotype),
    Plan(Vec<f64>),
}

/// The trained system the flags name.
pub(crate) async fn resolve_subject(args: &SubjectArgs) -> anyhow::Result<Subject> {
    let source = args.subject.clone();
    if source.ends_with(".subject") {
        let bytes = std::fs::read(&source).with_context(|| format!("reading {source}"))?;
        if args.config.is_some()
            || args.train_steps.is_some()
            || args.plan.is_some()
            || args.robot.is_some()
        {
            bail!(
                "a .subject file is already trained: --config, --robot, --train-steps and --plan do not apply"
            );
        }
        return Subject::decode(&bytes).map_err(|e| anyhow::anyhow!("{source}: {e}"));
    }
    let plan = args
        .plan
        .as_deref()
        .map(crate::plan_file::load_plan)
        .transpose()?;
    let (genes, run_config) = if mfprc_client::candidate::split(&source).is_some() {
        if plan.is_some() {
            bail!("a candidate carries its run's plan: --plan does not apply");
        }
        if args.robot.is_some() {
            bail!("a candidate carries its run's robot: --robot does not apply");
        }
        let c = mfprc_client::candidate::resolve(&source, args.connect.as_ref()).await?;
        let genes = match c.phenotype {
            Some(p) => Genes::Phenotype(p),
            None => Genes::Plan(c.genes),
        };
        (genes, Some(c.config))
    } else if let Some(plan) = &plan {
        let path = (source != "table2").then(|| Path::new(&source));
        (
            Genes::Plan(crate::cmd_reproduce_plan::plan_genes(plan, path)?),
            None,
        )
    } else if source == "table2" {
        (Genes::Phenotype(Phenotype::table2()), None)
    } else {
        let text = std::fs::read_to_string(&source)
            .with_context(|| format!("reading the phenotype file {source}"))?;
        let p: Phenotype = serde_json::from_str(&text).with_context(|| format!("in {source}"))?;
        (Genes::Phenotype(p), None)
    };
    let mut config = match &args.config {
        Some(path) => read_config(path)?,
        None => run_config.unwrap_or_default(),
    };
    if let Some(path) = &args.robot {
        let file = crate::robot_file::load_robot_file(Some(path))?;
        config.set_body(&file.body);
    }
    if let Some(plan) = plan {
        config.plan = Some(plan);
    }
    if let Some(steps) = args.train_steps {
        config.open_loop_steps = steps;
        config.closed_loop_steps = steps;
    }
    // A study's closed loops identify their attractors with its own `--early-stop`; an
    // evolution's setting would only make the same phenotype a different subject.
    config.early_stop = None;
    config
        .validate()
        .map_err(|e| anyhow::anyhow!("training config: {e}"))?;
    match (&genes, &config.plan) {
        (Genes::Phenotype(_), Some(_)) => bail!(
            "the training config has a training plan: give the plan's genes (--plan FILE \
             --subject GENES, or a plan run's candidate DIR:ID)"
        ),
        (Genes::Phenotype(p), None) => {
            p.validate(&config.bounds)
                .map_err(|e| anyhow::anyhow!("phenotype of {source}: {e}"))?;
            eprintln!(
                "training {source}: 2 open loops of {} steps and the ridge readout",
                config.open_loop_steps
            );
        }
        (Genes::Plan(_), None) => unreachable!("plan genes come with a plan"),
        (Genes::Plan(_), Some(plan)) => {
            let steps = plan
                .total_steps(config.open_loop_steps, 0)
                .map_err(|e| anyhow::anyhow!("training plan: {e}"))?;
            eprintln!(
                "training {source} with its plan: {} segments, {steps} open-loop steps, and the \
                 ridge readout",
                plan.train.len()
            );
        }
    }
    // A plan's subject is named by its plan and its genes, as the user gave them.
    let source = match &args.plan {
        Some(plan) => format!("{source} by {}", plan.display()),
        None => source,
    };
    let t = Instant::now();
    let subject = tokio::task::spawn_blocking(move || match genes {
        Genes::Phenotype(phenotype) => {
            // One-off, before any job: the two open loops side by side when two cores are free.
            let parallel = crate::parallel::default_threads() >= 2;
            let mut evaluator = Evaluator::new().with_parallel_targets(parallel);
            Subject::train(source, &phenotype, &config, &mut evaluator, &mut ())
        }
        Genes::Plan(genes) => Subject::train_plan(source, &genes, &config, &mut Evaluator::new()),
    })
    .await
    .context("training thread")?
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    eprintln!("trained in {:.1} s", t.elapsed().as_secs_f64());
    Ok(subject)
}

/// A human-readable description of the subject, written beside its bytes.
#[derive(Serialize)]
struct SubjectJson<'a> {
    id: String,
    source: &'a str,
    phenotype: &'a Phenotype,
    open_loop_steps: usize,
    readout: &'a Readout,
    initial_bottom_faces: [Option<u8>; 2],
    teacher_forced_nrmse: [[f64; 2]; 2],
    #[serde(skip_serializing_if = "Option::is_none")]
    plan: Option<PlanJson>,
}

/// A plan's subject's targets and segment ends, for people.
#[derive(Serialize)]
struct PlanJson {
    targets: Vec<NamedTarget>,
    genes: Vec<f64>,
    segments: Vec<SegmentJson>,
}

#[derive(Serialize)]
struct NamedTarget {
    name: String,
    target: Target,
}

#[derive(Serialize)]
struct SegmentJson {
    index: usize,
    name: String,
    target: String,
    /// The global control step after its last.
    end_step: u64,
    bottom_face: Option<u8>,
}

pub(crate) fn write_subject(out: &Path, subject: &Subject, bytes: &[u8]) -> anyhow::Result<()> {
    std::fs::write(out.join("subject.subject"), bytes)
        .with_context(|| format!("writing {}", out.join("subject.subject").display()))?;
    let names = subject.target_names();
    let plan = subject.plan.as_ref().map(|part| PlanJson {
        targets: names
            .iter()
            .zip(&part.targets)
            .map(|(name, target)| NamedTarget {
                name: name.clone(),
                target: *target,
            })
            .collect(),
        genes: part.genes.clone(),
        segments: part
            .segments
            .iter()
            .enumerate()
            .map(|(index, s)| SegmentJson {
                index,
                name: s.name.clone(),
                target: names[s.target].clone(),
                end_step: s.step,
                bottom_face: s.bottom_face,
            })
            .collect(),
    });
    let json = SubjectJson {
        id: mfprc_attractor::SubjectId::of(bytes).to_hex(),
        source: &subject.source,
        phenotype: &subject.phenotype,
        open_loop_steps: subject.config.open_loop_steps,
        readout: &subject.readout,
        initial_bottom_faces: subject.initial_bottom_faces,
        teacher_forced_nrmse: subject.teacher_forced_nrmse,
        plan,
    };
    std::fs::write(
        out.join("subject.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    Ok(())
}

/// `spec` made for `subject`: a plan's subject's `persistence` runs from the end of each
/// target's first training segment (K loops, not two); the `faces` are all the body's (the
/// six-bar's 20, a structure's hull's) unless `--faces` named them (`faces_given`), and its
/// faces, drive face and push nodes are checked against its body.
pub(crate) fn for_subject(
    mut spec: StudySpec,
    subject: &Subject,
    faces_given: bool,
) -> anyhow::Result<StudySpec> {
    if !faces_given {
        let (faces, _) = subject.faces_and_nodes();
        spec.faces = (1..=u8::try_from(faces).unwrap_or(u8::MAX)).collect();
    }
    spec.check_body(subject)
        .map_err(|e| anyhow::anyhow!("invalid study of {}: {e}", subject.source))?;
    if let Some(plan) = &subject.config.plan
        && spec.kind == StudyKind::Persistence
        && spec.segments.is_empty()
    {
        spec.segments = plan.first_segments();
        spec.validate()
            .map_err(|e| anyhow::anyhow!("invalid study: {e}"))?;
    }
    Ok(spec)
}

/// Whether the flags may name another body than the six-bar: a robot file or a config
/// (`robot_or_config`), a trained subject or a run's candidate.
pub(crate) fn may_be_a_structure(robot_or_config: (bool, bool), subject: &str) -> bool {
    robot_or_config.0
        || robot_or_config.1
        || subject.ends_with(".subject")
        || mfprc_client::candidate::split(subject).is_some()
}
