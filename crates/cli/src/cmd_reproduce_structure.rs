//! `mfprc reproduce --robot FILE` for a structure (a robot file with a `[structure]`): the
//! paper's procedure on that body (`StructureEvaluator`), resting on its hull face 1, with
//! `summary.json` and the printed summary; the six-bar's CSV series, figures and replay are
//! not written for a structure yet.

use crate::robot_file::StructureBody;
use anyhow::Context;
use mfprc_reservoir::{EvalConfig, Evaluation, Phenotype, StructureEvaluator};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The face every structure's evaluation rests on.
const RESTING_FACE: usize = 1;

/// What `summary.json` holds for a structure.
#[derive(Serialize)]
struct StructureSummary<'a> {
    /// The robot file, as given.
    robot: String,
    bars: usize,
    cables: usize,
    reservoir_channels: usize,
    faces: usize,
    resting_face: usize,
    phenotype: &'a Phenotype,
    config: &'a EvalConfig,
    evaluation: &'a Evaluation,
    total_wall_s: f64,
    physics_steps_per_s: f64,
}

pub(crate) fn run(
    robot: &Path,
    config: &EvalConfig,
    body: &StructureBody,
    phenotype: &Phenotype,
    out: &Path,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let evaluation = StructureEvaluator::new().evaluate(
        phenotype,
        config,
        mfprc_reservoir::StructureBody {
            structure: &body.structure,
            form: &body.form,
            face: RESTING_FACE,
        },
    );
    let wall = started.elapsed().as_secs_f64();
    let summary = StructureSummary {
        robot: robot.display().to_string(),
        bars: body.structure.bars.len(),
        cables: body.structure.cables.len(),
        reservoir_channels: 2 * body.structure.cables.len(),
        faces: body.form.faces.len(),
        resting_face: RESTING_FACE,
        phenotype,
        config,
        evaluation: &evaluation,
        total_wall_s: wall,
        physics_steps_per_s: evaluation.physics_steps as f64 / wall,
    };
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "{}: {} bars, {} cables ({} reservoir channels), resting on face {RESTING_FACE} of {}",
        summary.robot, summary.bars, summary.cables, summary.reservoir_channels, summary.faces
    );
    crate::evaluation_report::print_evaluation(&evaluation, wall, 1, out);
    Ok(())
}
