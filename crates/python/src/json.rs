//! Values between serde and Python through JSON text, which keeps every double's bits
//! (serde_json's `float_roundtrip` and Python's correctly rounded `float()`): a result in
//! Python is the result the CLI writes.

use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::errors::OrPyErr;

/// `value` as Python objects (dicts, lists, floats, ...).
pub fn to_py<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).or_py()?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A serde value from Python objects; `what` names it in the error.
pub fn from_py<T: DeserializeOwned>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let text: String = value
        .py()
        .import("json")?
        .call_method1("dumps", (value,))?
        .extract()?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{what}: {e}"))
        .or_py()
}
