//! `mfprc study KIND` (`mfprc_attractor::StudyKind`, and `catalog`):
//! the paper's attractor and body-parameter studies of a trained system as study runs, embedded (a coordinator and in-process workers, like `mfprc evolve`)
//! or on a cluster (`--coordinator`). Writes the subject, a CSV per study level with only
//! deterministic columns (so 1 worker, N workers and embedded give the same bytes), the full
//! results as JSON, the job log, and the figures.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use mfprc_attractor::{Stiffness, StudyKind, StudySpec, Subject, SweepParam, zoom_box};
use mfprc_reservoir::TargetId;
use mfprc_runs::{EncodedSubject, StudyRun};

use crate::study_flags::{default_touch_windows, pair, parse_clip, parse_push, parse_windows};
use crate::study_kind_arg::StudyKindArg;
use crate::study_level::{Cluster, clipping_note, run_level, timing_line};
use crate::study_subject::{SubjectArgs, resolve_subject, write_subject};
use mfprc_client::connect::ConnectArgs;
use mfprc_client::embedded::Embedded;
use mfprc_figures::BasinLevel;
use mfprc_reports::catalog_store::{CatalogStore, ids_by_class};
use mfprc_reports::files::write_study_files;
use mfprc_reports::level::Level;
use mfprc_reports::report::basin_level;

/// Arguments of `mfprc study`.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// The study.
    #[arg(value_enum)]
    pub kind: StudyKindArg,
    /// The trained system: `table2`, a phenotype JSON file, a subject file (`.subject`, as
    /// written by this command), `DIR:CANDIDATE` of an `mfprc evolve` output, or
    /// `RUN_ID:CANDIDATE` of a run on `--coordinator`.
    #[arg(long, default_value = "table2")]
    pub subject: String,
    /// A training plan (`plans/*.toml`, docs/plans.md): the subject is trained by it, and
    /// `--subject` gives its free targets' genes (a JSON file of them by name, or a phenotype
    /// for a plan with two free targets; `table2` for Table 1's). A plan run's candidate
    /// (`DIR:ID`) carries its plan already.
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// Gravity of every rest or drive start, m/s^2 (`faces`, `basin`, `touch`, `sweep`; the
    /// body is built with it and its resting state found anew).
    #[arg(long)]
    pub gravity: Option<f64>,
    /// Ground friction coefficient of every rest or drive start (as --gravity).
    #[arg(long)]
    pub friction: Option<f64>,
    /// A label offset `C1,C2` on both motor commands of every rest or drive start (a plan's
    /// `command_offset`, docs/plans.md): `u = clip(W r) + c`.
    #[arg(long, value_name = "C1,C2")]
    pub command_offset: Option<String>,
    /// `stability`: random initial conditions drawn (default 100; the fractions are reported
    /// at 100, 400, 1 600, ... below it too); `continuation`: draws at each value (default 16).
    #[arg(long)]
    pub samples: Option<usize>,
    /// `stability`, `continuation`: the sampler's seed (the same seed gives the same draws,
    /// and the first N of more samples are the draws of N).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// `sweep`, `continuation`: the parameter varied: `gravity`, `friction`, `k_pas` or
    /// `k_act`.
    #[arg(long, default_value = "gravity")]
    pub param: String,
    /// `sweep`, `continuation`: its values `LO,HI,STEP` (default 1.62,9.81,0.5 for gravity).
    #[arg(long)]
    pub range: Option<String>,
    /// Training procedure (an `EvalConfig` TOML); default: the run's own for a candidate,
    /// else the paper's.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The body to train on: a robot file (`robots/*.toml`); one with a `[structure]` makes a
    /// structure's subject (docs/bodies.md). Default: the config's robot, the six-bar.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Shorten training: T = Tc = this many steps.
    #[arg(long)]
    pub train_steps: Option<usize>,
    /// Closed-loop steps of every job.
    #[arg(long, default_value_t = 80_000)]
    pub steps: usize,
    /// Final window of every job's distance, speed, path and bottom face, steps (the paper's
    /// Fig. 8(c) uses 1000).
    #[arg(long, default_value_t = 1000)]
    pub final_window: usize,
    /// Command clipping: `off`, `MIN,MAX` (always) or `after:MIN,MAX` (raw, rerun clipped if
    /// the closed loop diverges; the MuJoCo reference's policy).
    #[arg(long, default_value = "after:0.2,2.0")]
    pub clip: String,
    /// Stiffness after training, `K_PAS,K_ACT` in N/m (default unchanged).
    #[arg(long)]
    pub stiffness: Option<String>,
    /// `faces`: the faces (default all 20), e.g. `1,5,17`.
    #[arg(long)]
    pub faces: Option<String>,
    /// `stiffness`: range of the passive stiffness `LO,HI` (default 350,400 N/m);
    /// `bifurcation`: its one value (default 375).
    #[arg(long)]
    pub k_pas: Option<String>,
    /// `stiffness`: range of the actuator stiffness `LO,HI` (default 350,400 N/m);
    /// `bifurcation`: `LO,HI,STEP` (default 350,400,0.5).
    #[arg(long)]
    pub k_act: Option<String>,
    /// `basin`: range of p, `LO,HI`.
    #[arg(long, default_value = "0,1")]
    pub p: String,
    /// `basin`: range of q, `LO,HI`.
    #[arg(long, default_value = "0,1")]
    pub q: String,
    /// `basin`: points per axis.
    #[arg(long, default_value_t = 12)]
    pub grid: usize,
    /// `basin`: further zoom levels, each the black box of the one before.
    #[arg(long, default_value_t = 0)]
    pub zoom: usize,
    /// `basin`: each zoom level's side is the previous one's divided by this.
    #[arg(long, default_value_t = 4)]
    pub zoom_factor: usize,
    /// `basin`: drive length.
    #[arg(long, default_value_t = 20_000)]
    pub drive_steps: usize,
    /// `basin`: resting face the drives start from (default: the subject robot's).
    #[arg(long)]
    pub drive_face: Option<u8>,
    /// `touch` (and `basin`): windows of drive steps `START..END,...` over which the touch
    /// sensors' rates and bottom face are reported; `touch` defaults to 0..50, 50..100,
    /// 100..200, 200..400, 400..600, 600..1000 and the final 1000 steps.
    #[arg(long)]
    pub touch_windows: Option<String>,
    /// `spectra`, `lyapunov`: the folder of a finished study (as written by `mfprc study`);
    /// `catalog`: one or more.
    #[arg(long, num_args = 1..)]
    pub of: Vec<PathBuf>,
    /// `bifurcation`: k_act values `K1,K2,...` whose attractors are drawn in the (y1, y2)
    /// plane (Fig. 8d; the nearest value of the slice is used).
    #[arg(long)]
    pub examples: Option<String>,
    /// `switch`, `shock`: the trained initial condition, `a` or `b`.
    #[arg(long, default_value = "b")]
    pub from: String,
    /// `switch`: a push `STEP:NODE:X,Y,Z` (impulse in N s on a node of the body, 0..11 on the
    /// six-bar, before closed-loop step STEP); repeat for a script.
    #[arg(long = "push")]
    pub pushes: Vec<String>,
    /// Trace decimation in steps (default 10 for persistence and switch, else none).
    #[arg(long)]
    pub trace_every: Option<usize>,
    /// Stop each closed loop as soon as its attractor is identified (a fixed point or an
    /// orbit recurring in the body's frame, its final windows computed from it; or final-window
    /// statistics that have stopped changing, its own windows kept); off by default
    /// (docs/studies.md, "Early attractor identification"). Loops with a trace run their full
    /// length.
    #[arg(long)]
    pub early_stop: bool,
    /// Classify each loop by the strict rule: every output channel's error under the
    /// threshold, not only their mean (docs/studies.md, "Judging each channel"). The strict
    /// class is in the files either way; this makes it the class the report counts.
    #[arg(long)]
    pub strict_classes: bool,
    /// Output folder (default `study-out/KIND`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The subject's catalogue folder (as `mfprc study catalog --out DIR` writes it; begun if
    /// absent): the study's loops are filed in it, and its CSVs and figures name each
    /// attractor by the catalogue's number (docs/studies.md, "The catalogue of distinct
    /// attractors"). A catalogue of another subject is refused before anything runs.
    #[arg(long, value_name = "DIR")]
    pub catalog: Option<PathBuf>,
    /// Embedded: jobs at once (default one per core).
    #[arg(long)]
    pub workers: Option<u32>,
    /// Run on this coordinator instead of an embedded one.
    #[arg(long)]
    pub coordinator: Option<String>,
    /// Shared token of `--coordinator`.
    #[arg(long, env = "MFPRC_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// CA certificate (PEM) of `--coordinator`'s TLS certificate.
    #[arg(long)]
    pub tls_ca: Option<PathBuf>,
    /// Log coordinator and worker events.
    #[arg(long)]
    pub verbose: bool,
    #[command(flatten)]
    pub shock: crate::study_shock::ShockArgs,
    #[command(flatten)]
    pub lyapunov: crate::study_lyapunov::LyapunovArgs,
    #[command(flatten)]
    pub replay: crate::replay_file::ReplayArgs,
    /// With --replay: which job of the study (of its last level) to replay.
    #[arg(long, default_value_t = 0)]
    pub replay_job: usize,
}

/// The study the flags describe (validated).
fn study_spec(args: &StudyArgs) -> anyhow::Result<StudySpec> {
    let kind = match args.kind {
        StudyKindArg::Study(StudyKind::Spectra) => {
            bail!("`spectra` is planned from its source study (--of)")
        }
        StudyKindArg::Study(kind) => kind,
        StudyKindArg::Catalog => bail!("`catalog` runs no study"),
    };
    let mut spec = StudySpec::new(kind);
    spec.steps = args.steps;
    spec.final_window = args.final_window;
    spec.clipping = parse_clip(&args.clip)?;
    if let Some(s) = &args.stiffness {
        let [passive, actuator] = pair("stiffness", s)?;
        spec.stiffness = Some(Stiffness { passive, actuator });
    }
    if let Some(f) = &args.faces {
        spec.faces = f
            .split(',')
            .map(|s| s.trim().parse::<u8>())
            .collect::<Result<_, _>>()
            .map_err(|_| anyhow::anyhow!("--faces must be face labels like `1,5,17`, got `{f}`"))?;
    }
    spec.p = pair("p", &args.p)?;
    spec.q = pair("q", &args.q)?;
    spec.grid = args.grid;
    if kind == StudyKind::Region {
        // The paper's Fig. 9 range.
        spec.k_pas = [175.0, 575.0];
        spec.k_act = [175.0, 575.0];
    }
    match kind {
        StudyKind::Stiffness | StudyKind::Region => {
            if let Some(k) = &args.k_pas {
                spec.k_pas = pair("k-pas", k)?;
            }
            if let Some(k) = &args.k_act {
                spec.k_act = pair("k-act", k)?;
            }
        }
        StudyKind::Bifurcation => {
            if let Some(k) = &args.k_pas {
                spec.bifurcation_k_pas = k.trim().parse().map_err(|_| {
                    anyhow::anyhow!("--k-pas of `bifurcation` is one number (N/m), got `{k}`")
                })?;
            }
            if let Some(k) = &args.k_act {
                let v: Vec<f64> = k
                    .split(',')
                    .map(|s| s.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        anyhow::anyhow!("--k-act must be `LO,HI` or `LO,HI,STEP`, got `{k}`")
                    })?;
                match v.as_slice() {
                    [lo, hi] => spec.k_act = [*lo, *hi],
                    [lo, hi, step] => {
                        spec.k_act = [*lo, *hi];
                        spec.k_act_step = *step;
                    }
                    _ => bail!("--k-act must be `LO,HI` or `LO,HI,STEP`, got `{k}`"),
                }
            }
        }
        _ => {
            if args.k_pas.is_some() || args.k_act.is_some() {
                bail!("--k-pas and --k-act are for `stiffness` and `bifurcation`");
            }
        }
    }
    spec.drive_steps = args.drive_steps;
    spec.drive_face = args.drive_face;
    match kind {
        StudyKind::Stability => spec.samples = args.samples.unwrap_or(100),
        StudyKind::Continuation => spec.samples = args.samples.unwrap_or(16),
        _ if args.samples.is_some() || args.seed != 1 => {
            bail!("--samples and --seed are for `stability` and `continuation`")
        }
        _ => {}
    }
    spec.seed = args.seed;
    spec.touch_windows = match (&args.touch_windows, kind) {
        (Some(w), _) => parse_windows(w)?,
        (None, StudyKind::Touch) => default_touch_windows(args.drive_steps),
        (None, _) => Vec::new(),
    };
    if args.examples.is_some() && kind != StudyKind::Bifurcation {
        bail!("--examples is for `bifurcation`");
    }
    if !args.of.is_empty() {
        bail!("--of is for `spectra`, `lyapunov` and `catalog`");
    }
    if let Some(l) = args.lyapunov.lyapunov(kind)? {
        spec.lyapunov = l;
    }
    spec.overrides.gravity = args.gravity;
    spec.overrides.friction = args.friction;
    if let Some(c) = &args.command_offset {
        spec.overrides.command_offset = Some(pair("command-offset", c)?);
    }
    if matches!(kind, StudyKind::Sweep | StudyKind::Continuation) {
        spec.sweep_param = match args.param.as_str() {
            "gravity" => SweepParam::Gravity,
            "friction" => SweepParam::Friction,
            "k_pas" | "k-pas" => SweepParam::KPas,
            "k_act" | "k-act" => SweepParam::KAct,
            other => bail!("--param must be gravity, friction, k_pas or k_act, got `{other}`"),
        };
        if let Some(r) = &args.range {
            let v: Vec<f64> = r
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| anyhow::anyhow!("--range must be `LO,HI,STEP`, got `{r}`"))?;
            let [lo, hi, step] = v.as_slice() else {
                bail!("--range must be `LO,HI,STEP`, got `{r}`");
            };
            spec.sweep_range = [*lo, *hi];
            spec.sweep_step = *step;
        } else if spec.sweep_param != SweepParam::Gravity {
            bail!(
                "--range LO,HI,STEP is needed for a {} of {}",
                kind.as_str(),
                spec.sweep_param.as_str()
            );
        }
    } else if args.range.is_some() || args.param != "gravity" {
        bail!("--param and --range are for `sweep` and `continuation`");
    }
    spec.from = match args.from.to_ascii_lowercase().as_str() {
        "a" => TargetId::A,
        "b" => TargetId::B,
        other => bail!("--from must be `a` or `b`, got `{other}`"),
    };
    spec.pushes = args
        .pushes
        .iter()
        .map(|p| parse_push(p))
        .collect::<anyhow::Result<_>>()?;
    spec.trace_every = args.trace_every.unwrap_or(match kind {
        StudyKind::Persistence | StudyKind::Switch => 10,
        _ => 0,
    });
    if kind == StudyKind::Switch && spec.pushes.is_empty() {
        bail!("`mfprc study switch` needs at least one --push STEP:NODE:X,Y,Z");
    }
    if kind == StudyKind::Shock && !spec.pushes.is_empty() {
        bail!("--push is for `switch`; `shock` pushes the grid of --nodes and --directions");
    }
    if let Some(grid) = args.shock.grid(kind, spec.steps)? {
        spec = crate::study_shock::first_level(spec, &grid);
    }
    if args.zoom > 0 && (kind != StudyKind::Basin || args.zoom_factor < 2) {
        bail!("--zoom is for `basin`, with --zoom-factor of at least 2");
    }
    if args.early_stop {
        if kind == StudyKind::Touch {
            bail!("--early-stop is for closed loops; a `touch` study runs open-loop drives only");
        }
        if spec.trace_every > 0 {
            eprintln!(
                "note: with a trace (--trace-every {}) every loop runs its full length; --trace-every 0 lets them stop early",
                spec.trace_every
            );
        }
        spec.early_stop = Some(mfprc_attractor::EarlyStop::default());
    }
    spec.strict_classes |= args.strict_classes;
    // Checked against the six-bar's faces and nodes at once when the subject is surely the
    // six-bar; a subject that may be another body is checked once trained (`for_subject`).
    let maybe = (args.robot.is_some(), args.config.is_some());
    let bounds = if crate::study_subject::may_be_a_structure(maybe, &args.subject) {
        mfprc_attractor::BodyBounds::WIDEST
    } else {
        mfprc_attractor::BodyBounds::SIX_BAR
    };
    spec.validate_for(bounds)
        .map_err(|e| anyhow::anyhow!("invalid study: {e}"))?;
    Ok(spec)
}

fn connect_args(args: &StudyArgs) -> Option<ConnectArgs> {
    args.coordinator.as_ref().map(|c| ConnectArgs {
        coordinator: c.clone(),
        token: args.token.clone(),
        tls_ca: args.tls_ca.clone(),
        tls_domain: None,
        tls_cert: None,
        tls_key: None,
        token_file: None,
    })
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    if args.kind == StudyKindArg::Catalog {
        let out = match (&args.catalog, &args.out) {
            (Some(c), Some(o)) if c != o => bail!(
                "`mfprc study catalog` writes one catalogue: --catalog {} and --out {} differ",
                c.display(),
                o.display()
            ),
            (c, o) => c.as_ref().or(o.as_ref()),
        };
        return mfprc_reports::folders::run(
            &args.of,
            out.map(PathBuf::as_path),
            &mut std::io::stdout(),
        );
    }
    let mut catalog = args
        .catalog
        .as_deref()
        .map(CatalogStore::open)
        .transpose()?;
    let spectra = match args.kind {
        StudyKindArg::Study(StudyKind::Spectra) => {
            let of = match args.of.as_slice() {
                [of] => of,
                [] => bail!("`mfprc study spectra` needs --of DIR, the folder of a finished study"),
                _ => bail!("`mfprc study spectra` takes one --of DIR"),
            };
            if args.subject != "table2" || args.config.is_some() || args.train_steps.is_some() {
                bail!(
                    "`spectra` studies the subject of --of: --subject, --config and --train-steps do not apply"
                );
            }
            Some(mfprc_reports::spectra::plan(of, &mut std::io::stderr())?)
        }
        StudyKindArg::Study(StudyKind::Lyapunov) if !args.of.is_empty() => {
            let [of] = args.of.as_slice() else {
                bail!("`mfprc study lyapunov` takes one --of DIR");
            };
            if args.subject != "table2" || args.config.is_some() || args.train_steps.is_some() {
                bail!(
                    "`lyapunov --of` studies the subject of --of: --subject, --config and --train-steps do not apply"
                );
            }
            let mut plan = mfprc_reports::spectra::plan(of, &mut std::io::stderr())?;
            let mut spec = StudySpec::new(StudyKind::Lyapunov);
            spec.cases = std::mem::take(&mut plan.spec.cases);
            spec.drive_steps = args.drive_steps;
            spec.drive_face = args.drive_face;
            if let Some(l) = args.lyapunov.lyapunov(StudyKind::Lyapunov)? {
                spec.lyapunov = l;
            }
            spec.validate()
                .map_err(|e| anyhow::anyhow!("invalid study: {e}"))?;
            plan.spec = spec;
            Some(plan)
        }
        _ => None,
    };
    let spec = match &spectra {
        Some(plan) => plan.spec.clone(),
        None => study_spec(&args)?,
    };
    if args.replay.replay.is_none() && args.replay_job != 0 {
        bail!("--replay-job needs --replay FILE.html");
    }
    if args.replay.replay.is_some() && args.replay_job >= spec.job_count() {
        bail!(
            "--replay-job {}: the study has jobs 0..{}",
            args.replay_job,
            spec.job_count().saturating_sub(1)
        );
    }
    if args.verbose {
        crate::logging::init(false);
    }
    let out = match (&args.out, args.of.first()) {
        (Some(out), _) => out.clone(),
        (None, Some(of)) if spectra.is_some() => of.join(spec.kind.as_str()),
        _ => PathBuf::from("study-out").join(spec.kind.as_str()),
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let start = Instant::now();
    mfprc_client::connect::runtime()?.block_on(async {
        let (subject, bytes, sources) = match spectra {
            Some(plan) => {
                eprintln!(
                    "{} of {} distinct attractors of {}",
                    spec.kind.as_str(),
                    plan.sources.len(),
                    plan.source_name
                );
                (plan.subject, plan.bytes, plan.sources)
            }
            None => {
                let subject = resolve_subject(&SubjectArgs {
                    subject: args.subject.clone(),
                    config: args.config.clone(),
                    robot: args.robot.clone(),
                    train_steps: args.train_steps,
                    plan: args.plan.clone(),
                    connect: connect_args(&args),
                })
                .await?;
                let bytes = subject.encode();
                (subject, bytes, Vec::new())
            }
        };
        write_subject(&out, &subject, &bytes)?;
        let spec =
            crate::study_subject::for_subject(spec.clone(), &subject, args.faces.is_some())?;
        let encoded = std::sync::Arc::new(EncodedSubject::new(bytes));
        if let Some(c) = &mut catalog {
            c.check_subject(&encoded.id.to_hex(), &out.display().to_string())?;
        }
        let cluster = match connect_args(&args) {
            Some(c) => Cluster::Remote(c.client().await?),
            None => {
                let db = out.join("study.sqlite");
                let e = Embedded::start(db.clone(), args.workers).await?;
                eprintln!(
                    "embedded coordinator, {} closed loops at once; database {}",
                    e.capacity,
                    db.display()
                );
                Cluster::Embedded(e)
            }
        };
        let outcome = tokio::select! {
            r = run_all(&cluster, &spec, &encoded, &subject, &sources, &args, &out, catalog.as_mut()) => r,
            _ = tokio::signal::ctrl_c() => {
                eprintln!("interrupted: the study resumes when the same command runs again");
                Err(anyhow::anyhow!("interrupted"))
            }
        };
        cluster.close().await?;
        outcome?;
        println!(
            "wrote {} in {:.1} s",
            out.display(),
            start.elapsed().as_secs_f64()
        );
        Ok(())
    })
}

/// Runs every level of the study and writes its files and figures; `sources` are the
/// source jobs and labels of a `spectra` study's cases; each level's loops are filed in
/// `catalog`, whose numbers the figures and CSVs then name.
#[allow(clippy::too_many_arguments)]
async fn run_all(
    cluster: &Cluster,
    spec: &StudySpec,
    encoded: &std::sync::Arc<EncodedSubject>,
    subject: &Subject,
    sources: &[(u64, String)],
    args: &StudyArgs,
    out: &Path,
    mut catalog: Option<&mut CatalogStore>,
) -> anyhow::Result<()> {
    let source = subject.source.as_str();
    let train_steps = subject.config.open_loop_steps;
    let note = match spec.kind {
        StudyKind::Touch => format!(
            "open-loop drives of {} steps from rest on face {}, subject {source}",
            spec.drive_steps,
            spec.drive_face.unwrap_or_else(|| subject.resting_face())
        ),
        StudyKind::Spectra => format!(
            "final {} outputs of each closed loop as its source ran it, subject {source}",
            subject.config.classifier.acf_window
        ),
        _ => format!(
            "{}, {} closed-loop steps, subject {source}",
            clipping_note(&spec.clipping),
            spec.steps,
        ),
    };
    if let Some(grid) = args.shock.grid(spec.kind, spec.steps)? {
        let last = crate::study_shock::run_shock(
            cluster, spec, grid, encoded, subject, out, &note, catalog,
        )
        .await?;
        return write_replay(args, subject, &last).await;
    }
    let levels = if spec.kind == StudyKind::Basin {
        args.zoom + 1
    } else {
        1
    };
    let mut level_spec = spec.clone();
    let mut basin_levels: Vec<BasinLevel> = Vec::new();
    for level in 0..levels {
        let name = format!(
            "{} of {source}{}",
            spec.kind.as_str(),
            if levels > 1 {
                format!(", level {level}")
            } else {
                String::new()
            }
        );
        let run = StudyRun::new(name, level_spec.clone(), encoded.clone())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let dir = if levels > 1 {
            out.join(format!("level-{level}"))
        } else {
            out.to_path_buf()
        };
        let label = if levels > 1 {
            format!(
                "level {level}: p {}..{}, q {}..{}",
                level_spec.p[0], level_spec.p[1], level_spec.q[0], level_spec.q[1]
            )
        } else {
            spec.kind.as_str().to_string()
        };
        let (_, results, timing) = run_level(cluster, &run, &label, train_steps).await?;
        let rows = write_study_files(&results, &dir, Some(&timing))?;
        eprintln!("{}", timing_line(&timing, &rows));
        // What `spectra --of` and people read back: the study exactly as submitted.
        std::fs::write(dir.join("study.toml"), run.to_toml_string())
            .with_context(|| format!("writing {}", dir.join("study.toml").display()))?;
        let report = Level {
            dir: &dir,
            spec: &level_spec,
            subject,
            rows: &rows,
            sources,
            note: &note,
            examples: args.examples.as_deref(),
        };
        mfprc_reports::level::print_summary(&report, &mut std::io::stdout())?;
        // Each row's catalogue number (empty without --catalog), and by class for legends.
        let ids = match catalog.as_deref_mut() {
            Some(c) => c.file_level(&dir, &rows, &mut std::io::stdout())?,
            None => Vec::new(),
        };
        let with_result = rows.iter().filter(|r| r.result.is_some()).count();
        if with_result < rows.len() {
            eprintln!(
                "{} of {} jobs have no result; the figures leave them out",
                rows.len() - with_result,
                rows.len()
            );
        }
        mfprc_reports::level::write_report(
            &report,
            catalog.as_deref(),
            &ids,
            &mut std::io::stdout(),
            &mut std::io::stderr(),
        )?;
        // A basin level's figure is drawn with the levels before it, and its classes decide
        // the zoom into the next.
        if spec.kind == StudyKind::Basin {
            let mut b = basin_level(&level_spec, &rows);
            b.targets = subject.target_names();
            b.catalog = ids_by_class(&rows, &ids);
            b.next_box = if level + 1 < levels {
                zoom_box(&b.classes, &b.ps, &b.qs, args.zoom_factor)
            } else {
                None
            };
            let next = b.next_box;
            basin_levels.push(b);
            mfprc_figures::basin_figures(out, &basin_levels, &note)?;
            match next {
                Some((p, q)) => {
                    level_spec.p = p;
                    level_spec.q = q;
                }
                None if level + 1 < levels => {
                    eprintln!("level {level} has no class boundary to zoom into; stopping here");
                    break;
                }
                None => {}
            }
        }
    }
    write_replay(args, subject, &level_spec).await
}

/// `--replay FILE.html`: job `--replay-job` of the study's last level, replayed in 3D.
async fn write_replay(args: &StudyArgs, subject: &Subject, spec: &StudySpec) -> anyhow::Result<()> {
    if let Some(path) = &args.replay.replay {
        let (path, replay, subject, spec) = (
            path.clone(),
            args.replay.clone(),
            subject.clone(),
            spec.clone(),
        );
        let job = args.replay_job;
        tokio::task::spawn_blocking(move || {
            crate::study_replay::write_study_replay(&path, &replay, &subject, &spec, job)
        })
        .await
        .context("replay thread")??;
    }
    Ok(())
}
