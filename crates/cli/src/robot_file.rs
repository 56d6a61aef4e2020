//! Reading a robot file: the six-bar's spec (robots/default.toml and its variants), or any
//! structure with a `[structure]` (robots/prism3.toml, ...) together with its form.

use anyhow::Context;
use mfprc_tensegrity::structure::parse_robot_file;
use mfprc_tensegrity::{BodyModel, RobotSpec};
use std::path::Path;

/// The spec in `path`, or the built-in default robot. A structure's file is refused with what
/// runs it: the six-bar's commands only take the six-bar.
pub fn load_robot_spec(path: Option<&Path>) -> anyhow::Result<RobotSpec> {
    let Some(path) = path else {
        return Ok(RobotSpec::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    if mfprc_tensegrity::structure::has_structure(&text) {
        anyhow::bail!(
            "{} has a [structure] of its own: `mfprc simulate`, `mfprc reproduce` and `mfprc \
             evolve` take it with --robot, but this runs the six-bar only so far",
            path.display()
        );
    }
    RobotSpec::from_toml_str(&text).with_context(|| format!("in {}", path.display()))
}

/// What a robot file holds: its robot sections and the body they make.
#[derive(Debug, Clone)]
pub struct RobotFile {
    /// The robot sections: the six-bar's whole spec, or a structure's member defaults, floor
    /// and simulation settings.
    pub spec: RobotSpec,
    /// The body: the paper's six-bar, or the file's `[structure]` with its form found.
    pub body: BodyModel,
}

/// The robot file at `path` (a structure's form found, or the refusal saying why none
/// exists), or the built-in six-bar.
pub fn load_robot_file(path: Option<&Path>) -> anyhow::Result<RobotFile> {
    let Some(path) = path else {
        let spec = RobotSpec::default();
        return Ok(RobotFile {
            body: BodyModel::six_bar(&spec),
            spec,
        });
    };
    let name = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
    let (spec, structure) = parse_robot_file(&text).with_context(|| format!("in {name}"))?;
    let body = BodyModel::new(&spec, structure.as_ref()).with_context(|| format!("in {name}"))?;
    Ok(RobotFile { spec, body })
}
