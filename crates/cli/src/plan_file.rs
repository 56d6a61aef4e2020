//! Reading a training plan from a file (`--plan`), with the file and the field in its errors.

use anyhow::Context;
use mfprc_reservoir::plan::TrainingPlan;
use std::path::Path;

/// The plan in `path`, parsed and validated.
pub fn load_plan(path: &Path) -> anyhow::Result<TrainingPlan> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the training plan {}", path.display()))?;
    TrainingPlan::from_toml_str(&text).with_context(|| format!("in {}", path.display()))
}
