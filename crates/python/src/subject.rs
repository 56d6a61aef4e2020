//! `mfprc.Subject`: a trained MF-PRC system (phenotype, config, readout `W`, the trained
//! states `s_A^I`, `s_B^I`), trained here or read from a `.subject` file `mfprc study`
//! wrote, and its closed loops run as the studies run them (`run_closed_loop`), with the
//! outputs, commands and centre of mass of every step recorded for plotting.

use std::path::PathBuf;

use anyhow::Context;
use mfprc_attractor::{
    ClosedLoopObserver, ClosedLoopScratch, ClosedLoopSpec, Subject, SubjectId, attractor_label,
    run_closed_loop_observed,
};
use mfprc_reservoir::Evaluator;
use mfprc_tensegrity::BodyObservation;
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::errors::{MfprcError, OrPyErr};
use crate::evaluate::StopObserver;
use crate::inputs::{config_arg, phenotype_arg, plan_genes, planned_config, shaped_config};
use crate::interrupt::{Stop, interruptible};
use crate::json::{from_py, to_py};

/// A trained system (`mfprc.Subject` wraps it).
#[pyclass(module = "mfprc._native", name = "Subject", frozen)]
#[derive(Debug)]
pub struct PySubject {
    subject: Subject,
    bytes: Vec<u8>,
}

impl PySubject {
    fn new(subject: Subject) -> Self {
        let bytes = subject.encode();
        PySubject { subject, bytes }
    }
}

/// Every closed-loop step of the loop that counts (a clipped rerun replaces the raw loop).
struct LoopRecorder<'a, 'b> {
    stop: &'a Stop<'b>,
    y: Vec<f64>,
    u: Vec<f64>,
    com: Vec<f64>,
    rerun: bool,
}

impl ClosedLoopObserver for LoopRecorder<'_, '_> {
    fn drive_step(&mut self, _: usize, _: &BodyObservation, _: [f64; 2]) {
        self.stop.check();
    }

    fn closed_loop_start(&mut self, rerun: bool) {
        self.y.clear();
        self.u.clear();
        self.com.clear();
        self.rerun = rerun;
    }

    fn closed_loop_step(
        &mut self,
        _: usize,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        self.stop.check();
        self.y.extend_from_slice(&y);
        self.u.extend_from_slice(&u);
        self.com.extend_from_slice(&observation.com);
    }
}

#[pymethods]
impl PySubject {
    /// Trains a phenotype (stages 1-2 of the procedure), or a training plan's free targets:
    /// `W` has `evaluate`'s bits.
    #[staticmethod]
    #[pyo3(signature = (phenotype=None, config=None, steps=None, robot=None, source=None, threads=1, plan=None, genes=None))]
    #[allow(clippy::too_many_arguments)]
    fn train(
        py: Python<'_>,
        phenotype: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        steps: Option<usize>,
        robot: Option<PathBuf>,
        source: Option<String>,
        threads: usize,
        plan: Option<PathBuf>,
        genes: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let (phenotype, named) = phenotype_arg(phenotype)?;
        let config = shaped_config(config_arg(config)?, steps, robot)
            .and_then(|c| planned_config(c, plan))
            .map_err(|e| MfprcError::new_err(format!("training config: {e}")))?;
        let source = source.unwrap_or_else(|| named.clone());
        if let Some(plan) = &config.plan {
            let genes = plan_genes(plan, &phenotype, genes)?;
            let subject = interruptible(py, |_| {
                Subject::train_plan(source, &genes, &config, &mut Evaluator::new())
            })?
            .or_py()?;
            return Ok(PySubject::new(subject));
        }
        phenotype
            .validate(&config.bounds)
            .map_err(|e| MfprcError::new_err(format!("phenotype of {named}: {e}")))?;
        let parallel = threads >= 2;
        let subject = interruptible(py, |stop| {
            let mut evaluator = Evaluator::new().with_parallel_targets(parallel);
            let mut observer = StopObserver {
                stop,
                steps: !parallel,
            };
            Subject::train(source, &phenotype, &config, &mut evaluator, &mut observer)
        })?
        .or_py()?;
        Ok(PySubject::new(subject))
    }

    /// A subject from its bytes (a `.subject` file's contents).
    #[staticmethod]
    fn from_bytes(bytes: Vec<u8>) -> PyResult<Self> {
        let subject = Subject::decode(&bytes).context("subject").or_py()?;
        Ok(PySubject { subject, bytes })
    }

    /// A subject from a `.subject` file (as `mfprc study` writes one).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let source = path.display().to_string();
        let bytes = std::fs::read(&path)
            .with_context(|| format!("reading {source}"))
            .or_py()?;
        let subject = Subject::decode(&bytes)
            .map_err(|e| anyhow::anyhow!("{source}: {e}"))
            .or_py()?;
        Ok(PySubject { subject, bytes })
    }

    /// The subject's bytes (what a `.subject` file holds; their SHA-256 is its id).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.bytes)
    }

    /// The SHA-256 of the subject's bytes, in hex: its id in studies and on the cluster.
    #[getter]
    fn sha256(&self) -> String {
        SubjectId::of(&self.bytes).to_hex()
    }

    /// What the subject is, as Python objects: source, phenotype, config, readout, faces,
    /// teacher-forced errors and target names.
    fn describe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.subject;
        let out = PyDict::new(py);
        out.set_item("source", &s.source)?;
        out.set_item("phenotype", to_py(py, &s.phenotype)?)?;
        out.set_item("config", to_py(py, &s.config)?)?;
        let weights: Vec<f64> = s.readout.weights.iter().flatten().copied().collect();
        out.set_item(
            "weights",
            Array2::from_shape_vec((2, weights.len() / 2), weights)
                .or_py()?
                .into_pyarray(py),
        )?;
        out.set_item("bias", s.readout.bias.to_vec())?;
        out.set_item("initial_bottom_faces", s.initial_bottom_faces.to_vec())?;
        out.set_item("teacher_forced_nrmse", to_py(py, &s.teacher_forced_nrmse)?)?;
        out.set_item("target_names", s.target_names())?;
        Ok(out)
    }

    /// Runs one closed loop of `spec` (a dict of `ClosedLoopSpec` fields, as a study's jobs
    /// have them): the result as the study records it, its attractor label, and the outputs,
    /// commands and COM of every closed-loop step.
    fn closed_loop<'py>(
        &self,
        py: Python<'py>,
        spec: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let spec: ClosedLoopSpec = from_py(spec, "closed loop")?;
        spec.validate_for(self.subject.bounds()).or_py()?;
        let subject = &self.subject;
        let (result, recorder) = interruptible(py, |stop| {
            let mut recorder = LoopRecorder {
                stop,
                y: Vec::new(),
                u: Vec::new(),
                com: Vec::new(),
                rerun: false,
            };
            let mut scratch = ClosedLoopScratch::default();
            let result = run_closed_loop_observed(subject, &spec, &mut scratch, &mut recorder);
            (
                result,
                (recorder.y, recorder.u, recorder.com, recorder.rerun),
            )
        })?;
        let result = result.or_py()?;
        let (y, u, com, rerun) = recorder;
        let n = y.len() / 2;
        let out = PyDict::new(py);
        out.set_item("label", attractor_label(&result))?;
        out.set_item("result", to_py(py, &result)?)?;
        out.set_item(
            "y",
            Array2::from_shape_vec((n, 2), y).or_py()?.into_pyarray(py),
        )?;
        out.set_item(
            "u",
            Array2::from_shape_vec((n, 2), u).or_py()?.into_pyarray(py),
        )?;
        out.set_item(
            "com",
            Array2::from_shape_vec((n, 3), com)
                .or_py()?
                .into_pyarray(py),
        )?;
        out.set_item("rerun", rerun)?;
        Ok(out)
    }
}
