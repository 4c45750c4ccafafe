//! The package's exceptions: `simgrasp.BadInput` for what the command line exits 2 on (with the
//! same message), `simgrasp.Error` (its base) for anything else; and the slot a Python
//! predictor's own exception waits in until the run that called it returns.

use pyo3::prelude::*;
use std::sync::Mutex;

pyo3::create_exception!(
    simgrasp,
    Error,
    pyo3::exceptions::PyException,
    "A run failed for a reason other than its input (the command line's exit 1)."
);
pyo3::create_exception!(
    simgrasp,
    BadInput,
    Error,
    "Bad input: a file, field or argument that is not what was expected (the command line's exit 2); the message names it."
);

/// A library error as the Python exception of its kind.
pub fn to_py(e: simgrasp::Error) -> PyErr {
    if e.is_user_input() {
        BadInput::new_err(e.to_string())
    } else {
        Error::new_err(e.to_string())
    }
}

/// `BadInput` naming an argument.
pub fn bad(name: &str, message: impl std::fmt::Display) -> PyErr {
    to_py(simgrasp::Error::invalid(name, message.to_string()))
}

/// The first exception a Python callable raised during a run, kept so the run re-raises it (with
/// its traceback) instead of the library error that stopped the run.
#[derive(Default)]
pub struct Raised(Mutex<Option<PyErr>>);

impl Raised {
    /// Keeps `err` unless an earlier one is kept.
    pub fn keep(&self, err: PyErr) {
        let mut slot = self.0.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(err);
        }
    }

    /// The run's result as Python sees it: a kept exception first, else the library's error.
    pub fn result<T>(&self, result: simgrasp::Result<T>) -> PyResult<T> {
        let kept = self.0.lock().unwrap_or_else(|p| p.into_inner()).take();
        match (kept, result) {
            (Some(err), _) => Err(err),
            (None, r) => r.map_err(to_py),
        }
    }
}
