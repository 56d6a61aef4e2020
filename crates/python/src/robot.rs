//! `mfprc.Robot`: the live rapier3d tensegrity, driven by a `(T, 2)` array of motor commands,
//! and the Lissajous targets that drive it in the paper. A simulation records what `mfprc
//! simulate` writes, in the same order: the state before each command acts, then the step.

use std::path::PathBuf;

use anyhow::Context;
use mfprc_reservoir::{Target, TargetId};
use mfprc_tensegrity::{Face, NODE_COUNT, Observation, Robot, RobotSnapshot, bottom_face};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::errors::{MfprcError, OrPyErr};
use crate::inputs::phenotype_arg;
use crate::interrupt::interruptible;

/// Control steps over which a simulation's bottom face is taken (the CSV's trailing 100).
const FACE_WINDOW: usize = 100;

/// The robot (`mfprc.Robot` wraps it).
#[pyclass(module = "mfprc._native", name = "Robot")]
pub struct PyRobot {
    robot: Robot,
}

impl std::fmt::Debug for PyRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Robot at control step {}", self.robot.control_step())
    }
}

/// What one `simulate` call recorded, before it becomes numpy arrays.
#[derive(Default)]
struct Recorded {
    step: Vec<u64>,
    r: Vec<f64>,
    com: Vec<f64>,
    touch: Vec<bool>,
    face: Vec<u8>,
    diverged: Option<String>,
}

#[pymethods]
impl PyRobot {
    /// The robot at rest on its spec's face (or `face`), from a robot file or the default.
    #[staticmethod]
    #[pyo3(signature = (path=None, face=None))]
    fn resting(py: Python<'_>, path: Option<PathBuf>, face: Option<u8>) -> PyResult<Self> {
        let mut spec = mfprc_cli::robot_file::load_robot_spec(path.as_deref()).or_py()?;
        if let Some(label) = face {
            spec.resting.face = Face::from_label(label)
                .with_context(|| format!("face {label} is not in 1..=20"))
                .or_py()?;
        }
        let robot = interruptible(py, |_| Robot::resting(&spec))?
            .context("building the resting state")
            .or_py()?;
        Ok(PyRobot { robot })
    }

    /// Drives the robot with `u` (T rows of two commands) from where it is.
    fn simulate<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (rows, columns) = u.as_array().dim();
        if columns != 2 {
            return Err(MfprcError::new_err(format!(
                "u: expected a (T, 2) array of motor commands, got shape ({rows}, {columns})"
            )));
        }
        let commands: Vec<[f64; 2]> = u
            .as_array()
            .rows()
            .into_iter()
            .map(|row| [row[0], row[1]])
            .collect();
        if let Some(t) = commands
            .iter()
            .position(|c| !c.iter().all(|v| v.is_finite()))
        {
            return Err(MfprcError::new_err(format!(
                "u: row {t} is not finite: ({}, {})",
                commands[t][0], commands[t][1]
            )));
        }
        let robot = &mut self.robot;
        let rec = interruptible(py, |stop| {
            let n = commands.len();
            let mut rec = Recorded {
                step: Vec::with_capacity(n),
                r: Vec::with_capacity(n * 48),
                com: Vec::with_capacity(n * 3),
                touch: Vec::with_capacity(n * NODE_COUNT),
                face: Vec::with_capacity(n),
                diverged: None,
            };
            let mut touches: Vec<[bool; NODE_COUNT]> = Vec::with_capacity(n);
            let mut obs = Observation::default();
            for &command in &commands {
                stop.check();
                rec.step.push(robot.control_step());
                robot.observe(&mut obs);
                rec.r.extend_from_slice(obs.measurement.as_slice());
                rec.com.extend_from_slice(&obs.com);
                rec.touch.extend_from_slice(&obs.touch);
                touches.push(obs.touch);
                rec.face
                    .push(bottom_face(&touches, FACE_WINDOW).map_or(0, Face::label));
                if let Err(e) = robot.step(command) {
                    rec.diverged = Some(e.to_string());
                    break;
                }
            }
            rec
        })?;
        let t = rec.step.len();
        let out = PyDict::new(py);
        let period = self.robot.spec().control_period();
        let time: Vec<f64> = rec.step.iter().map(|&s| s as f64 * period).collect();
        out.set_item("step", rec.step.into_pyarray(py))?;
        out.set_item("time", time.into_pyarray(py))?;
        let applied: Vec<f64> = commands[..t].iter().flatten().copied().collect();
        out.set_item("u", matrix(applied, t, 2)?.into_pyarray(py))?;
        out.set_item("r", matrix(rec.r, t, 48)?.into_pyarray(py))?;
        out.set_item("com", matrix(rec.com, t, 3)?.into_pyarray(py))?;
        out.set_item(
            "touch",
            Array2::from_shape_vec((t, NODE_COUNT), rec.touch)
                .or_py()?
                .into_pyarray(py),
        )?;
        out.set_item("face", rec.face.into_pyarray(py))?;
        out.set_item("diverged", rec.diverged)?;
        Ok(out)
    }

    /// The robot's whole dynamic state as bytes.
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.robot.snapshot().bytes)
    }

    /// Puts the robot back in a state `snapshot` returned; it then continues bit for bit.
    fn restore(&mut self, state: Vec<u8>) -> PyResult<()> {
        self.robot = Robot::restore(&RobotSnapshot { bytes: state }).or_py()?;
        Ok(())
    }

    /// Control steps taken since the robot was built (its clock).
    #[getter]
    fn control_step(&self) -> u64 {
        self.robot.control_step()
    }

    /// Seconds per control step.
    #[getter]
    fn control_period(&self) -> f64 {
        self.robot.spec().control_period()
    }

    /// The robot's spec as TOML (a robot file).
    #[getter]
    fn spec_toml(&self) -> String {
        self.robot.spec().to_toml_string()
    }
}

fn matrix(values: Vec<f64>, rows: usize, columns: usize) -> PyResult<Array2<f64>> {
    Array2::from_shape_vec((rows, columns), values).or_py()
}

/// A phenotype's target `d_A` or `d_B` at control steps `start..start + steps`, as the
/// open loops of `evaluate` and `mfprc simulate --target` drive the robot.
#[pyfunction]
#[pyo3(signature = (target, steps, start=0, phenotype=None))]
pub fn target_signal<'py>(
    py: Python<'py>,
    target: &str,
    steps: usize,
    start: i64,
    phenotype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let id = match target.to_ascii_lowercase().as_str() {
        "a" => TargetId::A,
        "b" => TargetId::B,
        other => {
            return Err(MfprcError::new_err(format!(
                "target must be a or b, got `{other}`"
            )));
        }
    };
    let (phenotype, _) = phenotype_arg(phenotype)?;
    let signal = Target::from_phenotype(&phenotype, id);
    let values: Vec<f64> = (0..steps as i64)
        .flat_map(|t| signal.at_step(start + t))
        .collect();
    Ok(matrix(values, steps, 2)?.into_pyarray(py))
}
