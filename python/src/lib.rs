//! `casimir._casimir`: the compiled half of the `casimir` Python package.
//! Scenes ([`scene::Scene`]), runs on a thread of their own
//! ([`run::RunHandle`]), the snapshot reader, scan merging and the theory.
//! The pure-Python modules beside it (`casimir/*.py`) build the public API
//! on these.

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod io;
mod run;
mod scene;
mod theory;

pyo3::create_exception!(
    casimir,
    SceneError,
    PyValueError,
    "Bad input: a scene key, a value, a file or an argument. `str(e)` is the \
     command line's one-line message (`key: what is wrong and what is \
     allowed`); `e.key` names what was wrong and `e.message` says why."
);

pyo3::create_exception!(
    casimir,
    RunError,
    PyRuntimeError,
    "A run that could not go on: no GPU adapter, a device lost, an engine \
     failure. `str(e)` says what happened."
);

/// The Python exception of a library error: [`SceneError`] for bad input
/// (with `key` and `message` set), `OSError` for a file that could not be
/// read or written, [`RunError`] for the rest.
pub(crate) fn to_py(err: casimir::error::Error) -> PyErr {
    use casimir::error::Error;
    match err {
        Error::Input(input) => Python::attach(|py| {
            let e = SceneError::new_err(input.to_string());
            let value = e.value(py);
            // Setting attributes on a fresh exception instance cannot fail.
            let _ = value.setattr("key", input.key.as_str());
            let _ = value.setattr("message", input.message.as_str());
            e
        }),
        Error::Io { .. } => PyOSError::new_err(err.to_string()),
        other => RunError::new_err(other.to_string()),
    }
}

/// A [`SceneError`] about `key`.
pub(crate) fn input_error(key: &str, message: impl Into<String>) -> PyErr {
    to_py(casimir::error::Error::input(key, message))
}

/// The version of the `casimir` crate this module was built from.
const VERSION: &str = env!("CARGO_PKG_VERSION");

#[pymodule]
fn _casimir(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", VERSION)?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("PRESET_NAMES", casimir::scene::PRESET_NAMES.to_vec())?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<run::RunHandle>()?;
    m.add_class::<io::SnapshotReader>()?;
    m.add_function(wrap_pyfunction!(run::start, m)?)?;
    m.add_function(wrap_pyfunction!(run::gpu_adapter, m)?)?;
    m.add_function(wrap_pyfunction!(run::default_threads, m)?)?;
    m.add_function(wrap_pyfunction!(io::merge_scan, m)?)?;
    m.add_function(wrap_pyfunction!(theory::mean_field_json, m)?)?;
    m.add_function(wrap_pyfunction!(theory::force, m)?)?;
    m.add_function(wrap_pyfunction!(theory::force_boundary, m)?)?;
    m.add_function(wrap_pyfunction!(theory::force_momentum, m)?)?;
    m.add_function(wrap_pyfunction!(theory::force_layers, m)?)?;
    m.add_function(wrap_pyfunction!(theory::force_drift_free, m)?)?;
    m.add_function(wrap_pyfunction!(theory::drift, m)?)?;
    m.add_function(wrap_pyfunction!(theory::structure, m)?)?;
    m.add_function(wrap_pyfunction!(theory::cold_layers, m)?)?;
    Ok(())
}
