//! What the Python API takes, read as the CLI reads it: a phenotype (`table2`, a JSON file, a
//! dict of its four gene groups, or 16 genes), an evaluation config (a TOML file or a dict of
//! `EvalConfig` fields) and a robot file, with the CLI's messages naming the file and field.

use std::path::PathBuf;

use anyhow::Context;
use mfprc_reservoir::plan::TrainingPlan;
use mfprc_reservoir::{EvalConfig, Phenotype};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::errors::OrPyErr;
use crate::json::from_py;

/// A phenotype and the name a subject records for it (`table2`, the file, `python`).
pub fn phenotype_arg(value: Option<&Bound<'_, PyAny>>) -> PyResult<(Phenotype, String)> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok((Phenotype::table2(), "table2".into()));
    };
    if value.is_instance_of::<PyDict>() {
        return Ok((from_py(value, "phenotype")?, "python".into()));
    }
    if value.is_instance_of::<PyString>() || value.hasattr("__fspath__")? {
        let path: PathBuf = value.extract()?;
        let source = path.display().to_string();
        if source == "table2" {
            return Ok((Phenotype::table2(), source));
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading the phenotype file {source}"))
            .or_py()?;
        let p: Phenotype = serde_json::from_str(&text)
            .with_context(|| format!("in {source}"))
            .or_py()?;
        return Ok((p, source));
    }
    let genes: Vec<f64> = value.extract().map_err(|_| {
        crate::errors::MfprcError::new_err(
            "phenotype: give None (Table 1), a JSON file, a dict {\"a\", \"omega\", \"phi\", \"b\"} or 16 genes",
        )
    })?;
    let p = Phenotype::try_from_gene_slice(&genes)
        .context("phenotype")
        .or_py()?;
    Ok((p, "python".into()))
}

/// An evaluation config: the paper's procedure, a TOML file, or a dict of its fields.
pub fn config_arg(value: Option<&Bound<'_, PyAny>>) -> PyResult<EvalConfig> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(EvalConfig::default());
    };
    if value.is_instance_of::<PyDict>() {
        return from_py(value, "config");
    }
    let path: PathBuf = value.extract().map_err(|_| {
        crate::errors::MfprcError::new_err("config: give None, a TOML file or a dict of fields")
    })?;
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("reading {}", path.display()))
        .or_py()?;
    toml::from_str(&text)
        .with_context(|| format!("in {}", path.display()))
        .or_py()
}

/// `config` with `T = Tc = steps` if given (the CLI's `--steps`), and a robot file if given
/// (`--robot`: the six-bar's, or a structure's), checked.
pub fn shaped_config(
    mut config: EvalConfig,
    steps: Option<usize>,
    robot: Option<PathBuf>,
) -> PyResult<EvalConfig> {
    if let Some(path) = robot {
        // A structure's file sets the config's structure too, as `mfprc reproduce --robot`.
        let file = mfprc_cli::robot_file::load_robot_file(Some(&path)).or_py()?;
        config.set_body(&file.body);
    }
    if let Some(steps) = steps {
        config.open_loop_steps = steps;
        config.closed_loop_steps = steps;
    }
    config.validate().or_py()?;
    Ok(config)
}

/// `config` with the training plan of the TOML file `plan` if given (`--plan`), checked.
pub fn planned_config(mut config: EvalConfig, plan: Option<PathBuf>) -> PyResult<EvalConfig> {
    if let Some(path) = plan {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading the training plan {}", path.display()))
            .or_py()?;
        let plan = TrainingPlan::from_toml_str(&text)
            .with_context(|| format!("in {}", path.display()))
            .or_py()?;
        config.plan = Some(plan);
        config.validate().or_py()?;
    }
    Ok(config)
}

/// The genes of `plan`'s free targets: `genes` if given, else the phenotype's 16 when the
/// plan has two free targets (its first two targets are then d_A and d_B).
pub fn plan_genes(
    plan: &TrainingPlan,
    phenotype: &Phenotype,
    genes: Option<Vec<f64>>,
) -> PyResult<Vec<f64>> {
    let count = plan.gene_count();
    let genes = match genes {
        Some(g) => g,
        None if count == 16 => phenotype.to_genes().to_vec(),
        None => {
            return Err(crate::errors::MfprcError::new_err(format!(
                "genes: this plan has {} free targets, so give their {count} genes",
                plan.free_targets().len()
            )));
        }
    };
    if genes.len() != count {
        return Err(crate::errors::MfprcError::new_err(format!(
            "genes: the plan's free targets take {count} genes, got {}",
            genes.len()
        )));
    }
    Ok(genes)
}
