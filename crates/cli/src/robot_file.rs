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
    if mfprc_tensegrity::structure::has_structure(&text) {
        anyhow::bail!(
            "{} has a [structure] of its own: `mfprc structure {}` checks it and finds its form, \
             but simulating bodies other than the six-bar is not built yet",
            path.display(),
            path.display()
        );
    }
    RobotSpec::from_toml_str(&text).with_context(|| format!("in {}", path.display()))
}
