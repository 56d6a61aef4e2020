//! `mfprc.evaluate`: the whole MF-PRC procedure on one phenotype, as `mfprc reproduce` runs it
//! (the same `Evaluator`, so the same bits), with Ctrl-C stopping it between control steps.

use std::path::PathBuf;

use mfprc_reservoir::plan::PlanObserver;
use mfprc_reservoir::{EvalObserver, Evaluator, Stage, TargetId};
use mfprc_tensegrity::BodyObservation;
use pyo3::prelude::*;

use crate::errors::OrPyErr;
use crate::inputs::{config_arg, phenotype_arg, plan_genes, planned_config, shaped_config};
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

    fn open_loop_step(&mut self, _: TargetId, _: u64, _: &BodyObservation, _: [f64; 2]) {
        self.stop.check();
    }

    fn closed_loop_step(
        &mut self,
        _: TargetId,
        _: u64,
        _: &BodyObservation,
        _: [f64; 2],
        _: [f64; 2],
    ) {
        self.stop.check();
    }

    fn wants_steps(&self) -> bool {
        self.steps
    }
}

impl PlanObserver for StopObserver<'_, '_> {
    fn segment_started(&mut self, _: usize) {
        self.stop.check();
    }

    fn segment_step(&mut self, _: usize, _: u64, _: &BodyObservation, _: [f64; 2]) {
        self.stop.check();
    }

    fn check_started(&mut self, _: usize) {
        self.stop.check();
    }

    fn check_step(&mut self, _: usize, _: u64, _: &BodyObservation, _: [f64; 2], _: [f64; 2]) {
        self.stop.check();
    }
}

/// Evaluates a phenotype, or a training plan's free targets: `(objectives, evaluation)`,
/// the evaluation as `summary.json`'s `evaluation` (JSON-shaped Python objects).
#[pyfunction]
#[pyo3(signature = (phenotype=None, config=None, steps=None, robot=None, threads=1, plan=None, genes=None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate<'py>(
    py: Python<'py>,
    phenotype: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    steps: Option<usize>,
    robot: Option<PathBuf>,
    threads: usize,
    plan: Option<PathBuf>,
    genes: Option<Vec<f64>>,
) -> PyResult<(Vec<f64>, Bound<'py, PyAny>)> {
    let (phenotype, _) = phenotype_arg(phenotype)?;
    let config = planned_config(shaped_config(config_arg(config)?, steps, robot)?, plan)?;
    if let Some(plan) = &config.plan {
        let genes = plan_genes(plan, &phenotype, genes)?;
        let evaluation = interruptible(py, |stop| {
            let mut observer = StopObserver { stop, steps: true };
            Evaluator::new().evaluate_plan(plan, &genes, &config, &mut observer)
        })?;
        return Ok((
            evaluation.fitness.to_array().to_vec(),
            to_py(py, &evaluation)?,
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
