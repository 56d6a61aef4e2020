//! `mfprc reproduce`: the whole MF-PRC procedure on the paper's phenotype (its Table 1), with a results folder
//! (summary.json, CSV time series, PNG and SVG figures in the spirit of the paper's Fig. 3).

use crate::evaluation_report::FromJson;
use crate::robot_file::load_robot_file;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use mfprc_figures::EvaluationTrace;
use mfprc_reservoir::{
    EvalConfig, EvalObserver, Evaluation, Evaluator, Phenotype, Stage, Target, TargetId,
};
use mfprc_tensegrity::BodyObservation;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `mfprc reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Results folder (created; default results/table2, or results/candidate-ID with --from).
    #[arg(long)]
    out: Option<PathBuf>,
    /// A candidate of an evolution: `DIR:ID` (an `mfprc evolve` / `mfprc export` folder) or
    /// `RUN_ID:ID` (with --coordinator); evaluated with the run's own config unless --config,
    /// --robot or --steps override it, and compared with its stored objectives.
    #[arg(long, conflicts_with = "phenotype")]
    from: Option<String>,
    #[command(flatten)]
    connect: mfprc_client::connect::ConnectArgs,
    /// Evaluation config (TOML, see `EvalConfig`); default: the paper's procedure.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Robot spec (TOML); overrides the config's robot.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Training plan (TOML, see plans/) in place of the paper's procedure; the results folder
    /// then holds its segments and checks (docs/plans.md).
    #[arg(long)]
    plan: Option<PathBuf>,
    /// Phenotype (JSON `{"a": [..4], "omega": [..], "phi": [..], "b": [..]}`); default Table 2.
    /// With a plan: its free targets by name (`{"A": {"a": [..2], ...}}`), or a phenotype when
    /// the plan has two free targets.
    #[arg(long)]
    phenotype: Option<PathBuf>,
    /// Shorten both T and Tc to this many control steps (a quick look; default the config's).
    #[arg(long)]
    steps: Option<usize>,
    /// Tc alone, after --steps: run the closed loops this long from the same training (the
    /// check that both trained attractors hold, e.g. 80 000 steps).
    #[arg(long)]
    closed_loop_steps: Option<usize>,
    /// Write every reservoir channel to the CSVs (default: the first four lengths and their
    /// rates, r1-r4 and r25-r28 on the six-bar, r1-r4 and r(C+1)-r(C+4) on a body of C
    /// cables).
    #[arg(long)]
    all_channels: bool,
    #[command(flatten)]
    replay: crate::replay_file::ReplayArgs,
    #[command(flatten)]
    threads: crate::parallel::ThreadsArgs,
}

struct Recorder {
    open: [EvaluationTrace; 2],
    closed: [EvaluationTrace; 2],
    replay: Option<mfprc_replay::EvaluationReplay>,
    progress: ProgressBar,
    stage_started: Instant,
    current: Option<Stage>,
    timings: Vec<(String, f64)>,
}

impl Recorder {
    fn tick(&self, step: u64) {
        if step.is_multiple_of(200) {
            self.progress.inc(200);
        }
    }
}

impl EvalObserver for Recorder {
    fn stage(&mut self, stage: Stage) {
        if let Some(previous) = self.current.take() {
            let seconds = self.stage_started.elapsed().as_secs_f64();
            self.timings.push((previous.to_string(), seconds));
        }
        self.stage_started = Instant::now();
        self.current = (stage != Stage::Done).then_some(stage);
        self.progress.set_message(stage.to_string());
    }

    fn open_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        observation: &BodyObservation,
        u: [f64; 2],
    ) {
        let (com, r) = (observation.com, &observation.measurement);
        self.open[target.index()].push(step, com, r, u, [f64::NAN; 2]);
        if let Some(r) = &mut self.replay {
            r.open_loop_step(target, step, observation, u);
        }
        self.tick(step);
    }

    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        let (com, r) = (observation.com, &observation.measurement);
        self.closed[target.index()].push(step, com, r, u, y);
        if let Some(r) = &mut self.replay {
            r.closed_loop_step(target, step, observation, y, u);
        }
        self.tick(step);
    }
}

/// What `summary.json` says of a body other than the six-bar.
#[derive(Serialize)]
struct BodyJson {
    /// The robot file, as given (or where the structure came from).
    robot: String,
    bars: usize,
    cables: usize,
    reservoir_channels: usize,
    faces: usize,
    resting_face: u8,
}

/// The robot file as people gave it, or where the config's body came from.
fn robot_name(args: &ReproduceArgs) -> String {
    args.robot.as_ref().map_or_else(
        || format!("{}'s robot", args.from.as_deref().unwrap_or("the config")),
        |p| p.display().to_string(),
    )
}

#[derive(Serialize)]
struct Summary<'a> {
    /// The body, when it is not the six-bar (the six-bar's summary keeps its fields).
    #[serde(skip_serializing_if = "Option::is_none")]
    body: Option<BodyJson>,
    /// The candidate it came from (`--from`), its stored objectives and whether they were
    /// reproduced bit for bit.
    #[serde(skip_serializing_if = "Option::is_none")]
    from: Option<FromJson>,
    phenotype: &'a Phenotype,
    config: &'a EvalConfig,
    evaluation: &'a Evaluation,
    /// Per stage; with 2 threads the A stage holds both loops and B's is its replay.
    stage_wall_s: Vec<(String, f64)>,
    /// 1: open and closed loops A and B one after the other; 2: side by side.
    threads: usize,
    total_wall_s: f64,
    physics_steps_per_s: f64,
}

pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    let candidate = match &args.from {
        Some(source) => Some(mfprc_client::connect::runtime()?.block_on(
            mfprc_client::candidate::resolve(source, Some(&args.connect)),
        )?),
        None => None,
    };
    let out = args.out.clone().unwrap_or_else(|| match &candidate {
        Some(c) => PathBuf::from(format!("results/candidate-{}", c.id)),
        None => PathBuf::from("results/table2"),
    });
    let mut config: EvalConfig = match (&args.config, &candidate) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            toml::from_str(&text).with_context(|| format!("in {}", path.display()))?
        }
        (None, Some(c)) => c.config.clone(),
        (None, None) => EvalConfig::default(),
    };
    if args.robot.is_some() {
        let file = load_robot_file(args.robot.as_deref())?;
        config.set_body(&file.body);
    }
    if let Some(steps) = args.steps {
        config.open_loop_steps = steps;
        config.closed_loop_steps = steps;
    }
    if let Some(steps) = args.closed_loop_steps {
        config.closed_loop_steps = steps;
    }
    if let Some(path) = &args.plan {
        config.plan = Some(crate::plan_file::load_plan(path)?);
    }
    config.validate()?;
    if let Some(plan) = config.plan.clone() {
        if args.replay.replay.is_some() {
            anyhow::bail!("--replay is not available with a training plan yet (docs/plans.md)");
        }
        let genes = match (&args.phenotype, &candidate) {
            (Some(path), _) => crate::cmd_reproduce_plan::plan_genes(&plan, Some(path))?,
            (None, Some(c)) => c.genes.clone(),
            (None, None) => crate::cmd_reproduce_plan::plan_genes(&plan, None)?,
        };
        let out = match (&args.out, &candidate, &args.plan) {
            (Some(out), _, _) => out.clone(),
            (None, Some(c), _) => PathBuf::from(format!("results/candidate-{}", c.id)),
            (None, None, Some(path)) => PathBuf::from(format!(
                "results/plan-{}",
                path.file_stem()
                    .map_or("plan".into(), |s| s.to_string_lossy())
            )),
            (None, None, None) => PathBuf::from("results/plan"),
        };
        let from = candidate.map(|c| (args.from.clone().unwrap_or_default(), c.id, c.objectives));
        return crate::cmd_reproduce_plan::run(
            &plan,
            &config,
            &genes,
            &out,
            from,
            args.all_channels,
        );
    }
    let overridden = args.config.is_some()
        || args.robot.is_some()
        || args.steps.is_some()
        || args.closed_loop_steps.is_some();
    let phenotype = match (&args.phenotype, &candidate) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str(&text).with_context(|| format!("in {}", path.display()))?
        }
        (None, Some(c)) => c
            .phenotype
            .context("the candidate's run has no phenotype genes")?,
        (None, None) => Phenotype::table2(),
    };
    phenotype.validate(&config.bounds)?;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let model = config
        .body_model()
        .with_context(|| format!("in {}", robot_name(&args)))?;
    let body = model.structure().map(|_| BodyJson {
        robot: robot_name(&args),
        bars: model.bar_count(),
        cables: model.cable_count(),
        reservoir_channels: model.measurement_dim(),
        faces: model.face_count(),
        resting_face: model.resting_face(),
    });
    let total = 2 * (config.open_loop_steps + config.closed_loop_steps) as u64;
    let progress = ProgressBar::new(total);
    progress.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps  {msg}",
        )
        .expect("valid template"),
    );
    let replay = match &args.replay.replay {
        Some(_) => Some(mfprc_replay::EvaluationReplay::new(
            mfprc_replay::ReplayRobot::for_body(&model)
                .map_err(anyhow::Error::msg)
                .context("building the robot for the replay")?,
            args.replay.config()?,
            &phenotype,
            config.open_loop_steps,
        )),
        None => None,
    };
    let mut recorder = Recorder {
        open: Default::default(),
        closed: Default::default(),
        replay,
        progress,
        stage_started: Instant::now(),
        current: None,
        timings: Vec::new(),
    };
    let started = Instant::now();
    let threads = args.threads.threads();
    let evaluation = Evaluator::new()
        .with_parallel_targets(threads >= 2)
        .evaluate(&phenotype, &config, &mut recorder);
    let total_wall = started.elapsed().as_secs_f64();
    recorder.progress.finish_and_clear();

    let from = candidate.as_ref().map(|c| {
        FromJson::new(
            args.from.clone().unwrap_or_default(),
            c.id,
            c.objectives.clone(),
            &evaluation.fitness.to_array(),
        )
    });
    let summary = Summary {
        body,
        from,
        phenotype: &phenotype,
        config: &config,
        evaluation: &evaluation,
        stage_wall_s: recorder.timings.clone(),
        threads,
        total_wall_s: total_wall,
        physics_steps_per_s: evaluation.physics_steps as f64 / total_wall,
    };
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;

    let channels =
        mfprc_reports::traces::written_channels(model.measurement_dim(), args.all_channels);
    let targets = Target::pair(&phenotype);
    // One target's two CSVs.
    let write_csvs = |id: TargetId| -> anyhow::Result<()> {
        let name = match id {
            TargetId::A => "a",
            TargetId::B => "b",
        };
        let i = id.index();
        mfprc_reports::traces::write_trace_csv(
            &out.join(format!("open_loop_{name}.csv")),
            &recorder.open[i],
            Some(&targets[i]),
            &channels,
        )?;
        mfprc_reports::traces::write_trace_csv(
            &out.join(format!("closed_loop_{name}.csv")),
            &recorder.closed[i],
            Some(&targets[i]),
            &channels,
        )
    };
    if threads >= 2 {
        // A's CSVs on a second thread while B's are written and the figures drawn.
        std::thread::scope(|scope| {
            let a = scope.spawn(|| write_csvs(TargetId::A));
            let b = write_csvs(TargetId::B).and_then(|()| {
                Ok(mfprc_figures::reproduce_figures(
                    &out,
                    &recorder.open,
                    &recorder.closed,
                    &targets,
                )?)
            });
            a.join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                .and(b)
        })?;
    } else {
        write_csvs(TargetId::A)?;
        write_csvs(TargetId::B)?;
        mfprc_figures::reproduce_figures(&out, &recorder.open, &recorder.closed, &targets)?;
    }
    if let Some(body) = &summary.body {
        println!(
            "{}: {} bars, {} cables ({} reservoir channels), resting on face {} of {}",
            body.robot,
            body.bars,
            body.cables,
            body.reservoir_channels,
            body.resting_face,
            body.faces
        );
    }
    crate::evaluation_report::print_evaluation(&evaluation, total_wall, threads, &out);
    if let (Some(path), Some(r)) = (&args.replay.replay, recorder.replay.take()) {
        crate::replay_file::write_replay(
            path,
            &r.finish(),
            &format!(
                "mfprc reproduce: {}, T = {} and Tc = {} steps",
                args.from.as_deref().unwrap_or("Table 1's phenotype"),
                config.open_loop_steps,
                config.closed_loop_steps
            ),
        )?;
    }
    if let Some(from) = &summary.from {
        crate::evaluation_report::print_from(from, overridden, &evaluation.fitness.to_array());
    }
    Ok(())
}
