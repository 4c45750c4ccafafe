//! simgrasp from Python: the native half of the `simgrasp` package (`simgrasp._native`).
//!
//! The Python package (`python/simgrasp/`) is the surface users call; this module holds what runs
//! in Rust: scenes and their renders, the projection, trials, batches and benches with a Python
//! predictor, the built-in predictors as callables, and the episode stepper behind
//! `simgrasp.GraspEnv`. Physics, rendering and projection run with the GIL released; Python is
//! called only to predict.

mod convert;
mod episode;
mod errors;
mod maps;
mod predictor;
mod runs;
mod scene;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
mod _native {
    #[pymodule_export]
    use super::episode::Episode;
    #[pymodule_export]
    use super::errors::{BadInput, Error};
    #[pymodule_export]
    use super::maps::MapNetwork;
    #[pymodule_export]
    use super::predictor::Builtin;
    #[pymodule_export]
    use super::runs::{batch, bench};
    #[pymodule_export]
    use super::scene::{Observation, Plan, Scene, load_scene};
    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
