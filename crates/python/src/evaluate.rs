//! `mfprc.evaluate`: the whole MF-PRC procedure on one phenotype, as `mfprc reproduce` runs it
//! (the same `Evaluator`, so the same bits), with Ctrl-C stopping it between control steps.

use std::path::PathBuf;

use mfprc_reservoir::{EvalObserver, Evaluator, Stage, TargetId};
use mfprc_tensegrity::Observation;
use pyo3::prelude::*;

use crate::errors::OrPyErr;
use crate::inputs::{config_arg, phenotype_arg, shaped_config};
use crate::interrupt::{Stop, interruptible};
use crate::json::to_py;

/// An observer that only lets Ctrl-C stop the evaluation: at every stage and, when the
/// targets run one after the other, at every control step. Side by side, B's steps would be
/// buffered for the observer (about 1 KB a step), so then it stops at stages only.
pub struct StopObserver<'a, 'b> {
    pub stop: &'a Stop<'b>,
    pub steps: bool,
}

impl EvalObserver for StopObserver<'_, '_> {
    fn stage(&mut self, _stage: Stage) {
        self.stop.check();
    }

    fn open_loop_step(&mut self, _: TargetId, _: u64, _: &Observation, _: [f64; 2]) {
        self.stop.check();
    }

    fn closed_loop_step(&mut self, _: TargetId, _: u64, _: &Observation, _: [f64; 2], _: [f64; 2]) {
        self.stop.check();
    }

    fn wants_steps(&self) -> bool {
        self.steps
    }
}

/// Evaluates a phenotype: `(objectives, evaluation)`, the evaluation as `summary.json`'s
/// `evaluation` (JSON-shaped Python objects).
#[pyfunction]
#[pyo3(signature = (phenotype=None, config=None, steps=None, robot=None, threads=1))]
pub fn evaluate<'py>(
    py: Python<'py>,
    phenotype: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    steps: Option<usize>,
    robot: Option<PathBuf>,
    threads: usize,
) -> PyResult<(Vec<f64>, Bound<'py, PyAny>)> {
    let (phenotype, _) = phenotype_arg(phenotype)?;
    let config = shaped_config(config_arg(config)?, steps, robot)?;
    if config.plan.is_some() {
        return Err(crate::errors::MfprcError::new_err(
            "config: evaluate runs the paper's procedure; a training plan is not supported here yet (use `mfprc reproduce --plan`)",
        ));
    }
    phenotype.validate(&config.bounds).or_py()?;
    let parallel = threads >= 2;
    let evaluation = interruptible(py, |stop| {
        let mut observer = StopObserver {
            stop,
            steps: !parallel,
        };
        Evaluator::new().with_parallel_targets(parallel).evaluate(
            &phenotype,
            &config,
            &mut observer,
        )
    })?;
    Ok((
        evaluation.fitness.to_array().to_vec(),
        to_py(py, &evaluation)?,
    ))
}
