//! The `mfprc._native` extension module: the Rust engine behind the Python package in
//! `python/` (`python/mfprc` wraps it with docstrings and type hints). Thin, like the CLI: the
//! robot (`robot`), the evaluation (`evaluate`), trained subjects and their closed loops
//! (`subject`), the cluster client (`client`) and the command line (`cli`) call the same library functions as `mfprc`,
//! so results have the CLI's bits and errors its messages (`errors`). Every long call
//! releases the GIL and stops on Ctrl-C (`interrupt`); values cross as numpy arrays or as
//! JSON-shaped objects (`json`); arguments are read as the CLI reads them (`inputs`).

mod cli;
mod client;
mod errors;
mod evaluate;
mod inputs;
mod interrupt;
mod json;
mod robot;
mod subject;

use pyo3::prelude::*;

/// The version of the engine (the workspace's).
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// The evaluator id: a fingerprint of the evaluation sources and Cargo.lock (results of
/// another id are not reused, and workers of another id are refused).
#[pyfunction]
fn evaluator_id() -> &'static str {
    mfprc_runs::EVALUATOR_ID
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<subject::PySubject>()?;
    m.add_class::<client::PyClient>()?;
    m.add_class::<client::RunWatch>()?;
    m.add_function(wrap_pyfunction!(cli::cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(evaluator_id, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(robot::target_signal, m)?)?;
    Ok(())
}
