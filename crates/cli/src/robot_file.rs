//! Reading a robot file: the six-bar's spec (robots/default.toml and its variants), or any
//! structure with a `[structure]` (robots/prism3.toml, ...) together with its form.

use anyhow::Context;
use mfprc_tensegrity::RobotSpec;
use mfprc_tensegrity::structure::form_finding::{Form, FormFinding, find_form};
use mfprc_tensegrity::structure::{MemberDefaults, StructureSpec, parse_robot_file};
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

/// What a robot file holds: the robot sections, and a structure if it has one.
#[derive(Debug, Clone)]
pub struct RobotFile {
    /// The robot sections: the six-bar's whole spec, or a structure's member defaults, floor
    /// and simulation settings.
    pub spec: RobotSpec,
    /// Its `[structure]` with the form found; `None`: the paper's six-bar.
    pub structure: Option<StructureBody>,
}

/// A structure read from its robot file, with its form found.
#[derive(Debug, Clone)]
pub struct StructureBody {
    /// Its bars, cables and actuators.
    pub structure: StructureSpec,
    /// Its stable prestressed form.
    pub form: Form,
}

/// The robot file at `path` (a structure's form found, or the refusal saying why none
/// exists), or the built-in six-bar.
pub fn load_robot_file(path: Option<&Path>) -> anyhow::Result<RobotFile> {
    let Some(path) = path else {
        return Ok(RobotFile {
            spec: RobotSpec::default(),
            structure: None,
        });
    };
    let name = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
    let (spec, structure) = parse_robot_file(&text).with_context(|| format!("in {name}"))?;
    let structure = match structure {
        None => None,
        Some(structure) => {
            let form = find_form(
                &structure,
                &MemberDefaults::of(&spec),
                &FormFinding::default(),
            )
            .with_context(|| format!("in {name}"))?;
            Some(StructureBody { structure, form })
        }
    };
    Ok(RobotFile { spec, structure })
}
