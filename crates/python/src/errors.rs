//! The exceptions the package raises, and how an engine or CLI error becomes one: the message
//! is the line `mfprc` prints after `error:` (the causes joined by `: `), and a watched run's
//! end has the class of the CLI's exit code.

use mfprc_client::exit::{EXIT_DISCONNECTED, EXIT_RUN_CANCELLED, EXIT_RUN_FAILED, Exit};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    mfprc,
    MfprcError,
    PyException,
    "An error of the mfprc engine, its files or its cluster, with the CLI's message."
);
create_exception!(
    mfprc,
    RunFailed,
    MfprcError,
    "The watched run failed (the CLI's exit status 3)."
);
create_exception!(
    mfprc,
    RunCancelled,
    MfprcError,
    "The watched run was cancelled (the CLI's exit status 4)."
);
create_exception!(
    mfprc,
    Disconnected,
    MfprcError,
    "The watch was cut off before the run ended and could not reconnect (exit status 5)."
);

/// The Python exception for an error, with the CLI's message.
pub fn py_error(e: anyhow::Error) -> PyErr {
    // A TOML error ends its snippet with a newline; an exception's message does not.
    let message = format!("{e:#}").trim_end().to_string();
    match e.downcast_ref::<Exit>().map(|x| x.code) {
        Some(EXIT_RUN_FAILED) => RunFailed::new_err(message),
        Some(EXIT_RUN_CANCELLED) => RunCancelled::new_err(message),
        Some(EXIT_DISCONNECTED) => Disconnected::new_err(message),
        _ => MfprcError::new_err(message),
    }
}

/// `?` on an engine result inside a Python function.
pub trait OrPyErr<T> {
    /// The value, or the error as a Python exception.
    fn or_py(self) -> PyResult<T>;
}

impl<T, E: Into<anyhow::Error>> OrPyErr<T> for Result<T, E> {
    fn or_py(self) -> PyResult<T> {
        self.map_err(|e| py_error(e.into()))
    }
}

/// Registers the exceptions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("MfprcError", py.get_type::<MfprcError>())?;
    m.add("RunFailed", py.get_type::<RunFailed>())?;
    m.add("RunCancelled", py.get_type::<RunCancelled>())?;
    m.add("Disconnected", py.get_type::<Disconnected>())?;
    Ok(())
}
