//! Reading a robot spec from a file, or the built-in default.

use anyhow::Context;
use mfprc_tensegrity::RobotSpec;
use std::path::Path;

/// The spec in `path`, or the built-in default robot.
pub fn load_robot_spec(path: Option<&Path>) -> anyhow::Result<RobotSpec> {
    let Some(path) = path else {
        return Ok(RobotSpec::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    RobotSpec::from_toml_str(&text).with_context(|| format!("in {}", path.display()))
}
