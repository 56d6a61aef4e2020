//! `mfprc reproduce` for a structure (`--robot FILE` with a `[structure]`, or a candidate
//! of an evolution on one): the paper's procedure on that body, resting on its hull face 1,
//! with `summary.json`, the CSV series of the open loops (command, centre of mass, reservoir
//! channels) and of the closed loops (output, target, centre of mass), the printed summary
//! and, for a candidate, whether its stored objectives came back bit for bit, and with
//! `--replay` its 3D replay (the four simulations, drawn from the structure's own topology).
//! The closed loops' reservoir channels are not kept by the evaluator (a worker would hold
//! them for nothing), so their CSVs have none; the six-bar's figures are not drawn for a
//! structure yet.

use crate::candidate::FromJson;
use crate::robot_file::StructureBody;
use anyhow::Context;
use mfprc_reservoir::structure_evaluate::STRUCTURE_RESTING_FACE as RESTING_FACE;
use mfprc_reservoir::{
    EvalConfig, Evaluation, Phenotype, StructureEvaluator, StructureTrace, Target,
};
use mfprc_tensegrity::structure::MemberDefaults;
use mfprc_tensegrity::structure::form_finding::{FormFinding, find_form};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// What to reproduce besides the config: the body's name for people, its form if the robot
/// file's was found already, and the candidate it came from.
pub(crate) struct StructureRun {
    /// The robot file as given, or where the structure came from.
    pub(crate) name: String,
    /// The structure with its form, when read from `--robot`.
    pub(crate) body: Option<StructureBody>,
    /// `(source, candidate id, stored objectives)` with `--from`.
    pub(crate) from: Option<(String, u64, Option<Vec<f64>>)>,
    /// Whether --config, --robot, --steps or --closed-loop-steps changed the candidate's
    /// procedure.
    pub(crate) overridden: bool,
    /// `--replay FILE.html` and its settings.
    pub(crate) replay: Option<(std::path::PathBuf, mfprc_replay::ReplayConfig)>,
    /// The reservoir channels the open loops' CSVs carry (`--all-channels`: all of them).
    pub(crate) channels: Vec<usize>,
}

/// What `summary.json` holds for a structure.
#[derive(Serialize)]
struct StructureSummary<'a> {
    /// The robot file, as given.
    robot: &'a str,
    bars: usize,
    cables: usize,
    reservoir_channels: usize,
    faces: usize,
    resting_face: usize,
    from: Option<FromJson>,
    phenotype: &'a Phenotype,
    config: &'a EvalConfig,
    evaluation: &'a Evaluation,
    total_wall_s: f64,
    physics_steps_per_s: f64,
}

pub(crate) fn run(
    run: StructureRun,
    config: &EvalConfig,
    phenotype: &Phenotype,
    out: &Path,
) -> anyhow::Result<()> {
    let body = match run.body {
        Some(body) => body,
        None => {
            let structure = config
                .structure
                .clone()
                .context("a config with a structure")?;
            let form = find_form(
                &structure,
                &MemberDefaults::of(&config.robot),
                &FormFinding::default(),
            )
            .with_context(|| format!("in {}", run.name))?;
            StructureBody { structure, form }
        }
    };
    let mut replay = match &run.replay {
        Some(_) => Some(mfprc_replay::EvaluationReplay::new(
            mfprc_replay::ReplayRobot::for_structure(&config.robot, &body.structure, &body.form)
                .with_context(|| format!("drawing {}", run.name))?,
            run.replay
                .as_ref()
                .map(|(_, c)| c.clone())
                .unwrap_or_default(),
            phenotype,
            config.open_loop_steps,
        )),
        None => None,
    };
    let started = Instant::now();
    let mut evaluator = StructureEvaluator::new();
    let structure_body = mfprc_reservoir::StructureBody {
        structure: &body.structure,
        form: &body.form,
        face: RESTING_FACE,
    };
    let evaluation = match &mut replay {
        Some(r) => evaluator.evaluate_observed(phenotype, config, structure_body, r),
        None => evaluator.evaluate(phenotype, config, structure_body),
    };
    let wall = started.elapsed().as_secs_f64();
    let got = evaluation.fitness.to_array();
    let summary = StructureSummary {
        robot: &run.name,
        bars: body.structure.bars.len(),
        cables: body.structure.cables.len(),
        reservoir_channels: 2 * body.structure.cables.len(),
        faces: body.form.faces.len(),
        resting_face: RESTING_FACE,
        from: run
            .from
            .map(|(source, id, stored)| FromJson::new(source, id, stored, &got)),
        phenotype,
        config,
        evaluation: &evaluation,
        total_wall_s: wall,
        physics_steps_per_s: evaluation.physics_steps as f64 / wall,
    };
    let dim = 2 * body.structure.cables.len();
    write_traces(
        out,
        &evaluator.traces(),
        &run.channels,
        dim,
        phenotype,
        config,
    )?;
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "{}: {} bars, {} cables ({} reservoir channels), resting on face {RESTING_FACE} of {}",
        summary.robot, summary.bars, summary.cables, summary.reservoir_channels, summary.faces
    );
    crate::evaluation_report::print_evaluation(&evaluation, wall, 1, out);
    if let (Some((path, _)), Some(r)) = (&run.replay, replay) {
        crate::replay_file::write_replay(
            path,
            &r.finish(),
            &format!(
                "mfprc reproduce: {}, T = {} and Tc = {} steps",
                run.name, config.open_loop_steps, config.closed_loop_steps
            ),
        )?;
    }
    if let Some(from) = &summary.from {
        crate::evaluation_report::print_from(from, run.overridden, &got);
    }
    Ok(())
}

/// `open_loop_{a,b}.csv` and `closed_loop_{a,b}.csv`: every control step's global step,
/// time, command or output, target and centre of mass, and in the open loops the reservoir
/// `channels` of the `dim` recorded each step (`r1` is the first cable's length, `r(C + 1)`
/// its rate).
fn write_traces(
    out: &Path,
    traces: &[StructureTrace<'_>; 2],
    channels: &[usize],
    dim: usize,
    phenotype: &Phenotype,
    config: &EvalConfig,
) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    let targets = Target::pair(phenotype);
    let period = config.robot.control_period();
    for (k, name) in ["a", "b"].into_iter().enumerate() {
        let (trace, target) = (&traces[k], &targets[k]);
        let path = out.join(format!("open_loop_{name}.csv"));
        let mut csv = String::from("step,time_s,u1,u2,com_x,com_y,com_z");
        for c in channels {
            write!(csv, ",r{}", c + 1)?;
        }
        csv.push('\n');
        for (t, c) in trace.open_com.iter().enumerate() {
            let u = target.at_step(t as i64);
            let time = t as f64 * period;
            write!(
                csv,
                "{t},{time:.2},{},{},{},{},{}",
                u[0], u[1], c[0], c[1], c[2]
            )?;
            let r = &trace.open_r[t * dim..(t + 1) * dim];
            for &ch in channels {
                write!(csv, ",{}", r[ch])?;
            }
            csv.push('\n');
        }
        std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
        let path = out.join(format!("closed_loop_{name}.csv"));
        let mut csv = String::from("step,time_s,y1,y2,d1,d2,com_x,com_y,com_z\n");
        let first = config.open_loop_steps;
        for (i, (y, c)) in trace.y.iter().zip(trace.closed_com).enumerate() {
            let t = first + i;
            let d = target.at_step(t as i64);
            let time = t as f64 * period;
            csv += &format!(
                "{t},{time:.2},{},{},{},{},{},{},{}\n",
                y[0], y[1], d[0], d[1], c[0], c[1], c[2]
            );
        }
        std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
