//! Predictors across the boundary: a Python callable as a [`Predictor`] (called with the GIL
//! held, one image at a time or gathered into batches), and the built-in predictors as Python
//! callables with the same signature, `predict(rgb, depth, camera, gripper)`.

use crate::convert;
use crate::errors::{Raised, to_py};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use simgrasp::grasp::GraspLimits;
use simgrasp::perception::rgbd::Rgbd;
use simgrasp::{Grasp5, Predictor};
use std::collections::HashMap;
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// A gripper a run may meet, as its limits identify it, with the dict its predictor receives.
pub struct KnownGripper {
    /// What the closed loop passes to the predictor.
    pub limits: GraspLimits,
    /// What Python receives.
    pub dict: Py<PyDict>,
}

/// A Python callable as a predictor.
pub struct PyPredictor {
    call: Py<PyAny>,
    batched: bool,
    batch: usize,
    name: String,
    fingerprint: String,
    grippers: Vec<KnownGripper>,
    raised: std::sync::Arc<Raised>,
    gather: Mutex<Gather>,
    arrived: Condvar,
}

/// Images waiting for a batched call, and the answers not yet taken.
#[derive(Default)]
struct Gather {
    waiting: Vec<(u64, Rgbd, GraspLimits)>,
    answers: HashMap<u64, Result<Vec<Grasp5>, String>>,
    next_id: u64,
    leading: bool,
}

/// How long the first image of a batch waits for others to join it.
const GATHER_WINDOW: Duration = Duration::from_millis(5);

impl PyPredictor {
    /// `call(rgb, depth, camera, gripper)` (or, `batched`, `call(rgbs, depths, cameras,
    /// gripper)` on lists of up to `batch` images, returning a list of rectangle lists), named
    /// `name` in records and fingerprinted `fingerprint`; its exceptions are kept in `raised`.
    pub fn new(
        call: Py<PyAny>,
        batched: Option<usize>,
        name: String,
        fingerprint: String,
        grippers: Vec<KnownGripper>,
        raised: std::sync::Arc<Raised>,
    ) -> Self {
        Self {
            call,
            batched: batched.is_some(),
            batch: batched.unwrap_or(1).max(1),
            name,
            fingerprint,
            grippers,
            raised,
            gather: Mutex::new(Gather::default()),
            arrived: Condvar::new(),
        }
    }

    fn gripper<'py>(&self, py: Python<'py>, limits: &GraspLimits) -> PyResult<Bound<'py, PyAny>> {
        match self.grippers.iter().find(|g| g.limits == *limits) {
            Some(g) => Ok(g.dict.bind(py).clone().into_any()),
            None => {
                let d = PyDict::new(py);
                d.set_item("limits", convert::limits_dict(py, limits)?)?;
                Ok(d.into_any())
            }
        }
    }

    /// One call of the callable, on one image.
    fn call_one(
        &self,
        py: Python<'_>,
        image: &Rgbd,
        limits: &GraspLimits,
    ) -> PyResult<Vec<Grasp5>> {
        let (rgb, depth) = convert::image_arrays(py, image)?;
        let camera = camera_of(py, image)?;
        let out = self
            .call
            .bind(py)
            .call1((rgb, depth, camera, self.gripper(py, limits)?))?;
        convert::rectangles(&out, &self.name)
    }

    /// One call of the batched callable; images of one gripper at a time.
    fn call_many(
        &self,
        py: Python<'_>,
        images: &[(u64, Rgbd, GraspLimits)],
    ) -> PyResult<Vec<Vec<Grasp5>>> {
        let mut out = vec![Vec::new(); images.len()];
        let mut done = vec![false; images.len()];
        for first in 0..images.len() {
            if done[first] {
                continue;
            }
            let limits = images[first].2;
            let group: Vec<usize> = (first..images.len())
                .filter(|&i| !done[i] && images[i].2 == limits)
                .collect();
            let (rgbs, depths, cameras) = (PyList::empty(py), PyList::empty(py), PyList::empty(py));
            for &i in &group {
                let (rgb, depth) = convert::image_arrays(py, &images[i].1)?;
                rgbs.append(rgb)?;
                depths.append(depth)?;
                cameras.append(camera_of(py, &images[i].1)?)?;
            }
            let answers =
                self.call
                    .bind(py)
                    .call1((rgbs, depths, cameras, self.gripper(py, &limits)?))?;
            let answers: Vec<Bound<'_, PyAny>> = answers.try_iter()?.collect::<PyResult<_>>()?;
            if answers.len() != group.len() {
                return Err(crate::errors::bad(
                    "predict_batch",
                    format!(
                        "{}: returned {} answers for {} images",
                        self.name,
                        answers.len(),
                        group.len()
                    ),
                ));
            }
            for (&i, answer) in group.iter().zip(&answers) {
                out[i] = convert::rectangles(answer, &self.name)?;
                done[i] = true;
            }
        }
        Ok(out)
    }

    /// The error the run sees when Python raised (the exception itself is kept for the caller).
    fn failed(&self, err: PyErr) -> simgrasp::Error {
        let message = err.to_string();
        self.raised.keep(err);
        simgrasp::Error::Predictor {
            predictor: self.name.clone(),
            image: String::new(),
            message,
        }
    }

    /// A batched prediction: the image waits up to [`GATHER_WINDOW`] for others (from the run's
    /// other threads) to fill a batch; whichever thread waits first calls Python for all.
    fn gathered(&self, image: &Rgbd, limits: &GraspLimits) -> simgrasp::Result<Vec<Grasp5>> {
        let lock = || self.gather.lock().unwrap_or_else(|p| p.into_inner());
        let mut g = lock();
        let id = g.next_id;
        g.next_id += 1;
        g.waiting.push((id, image.clone(), *limits));
        self.arrived.notify_all();
        loop {
            if let Some(answer) = g.answers.remove(&id) {
                return answer.map_err(|message| simgrasp::Error::Predictor {
                    predictor: self.name.clone(),
                    image: String::new(),
                    message,
                });
            }
            if g.leading {
                g = self.arrived.wait(g).unwrap_or_else(|p| p.into_inner());
                continue;
            }
            g.leading = true;
            let deadline = Instant::now() + GATHER_WINDOW;
            while g.waiting.len() < self.batch {
                let now = Instant::now();
                if now >= deadline {
                    break;
                }
                g = (self.arrived.wait_timeout(g, deadline - now))
                    .unwrap_or_else(|p| p.into_inner())
                    .0;
            }
            let take = g.waiting.len().min(self.batch);
            let batch: Vec<_> = g.waiting.drain(..take).collect();
            drop(g);
            let answers = Python::attach(|py| self.call_many(py, &batch));
            g = lock();
            match answers {
                Ok(answers) => {
                    for ((id, ..), a) in batch.iter().zip(answers) {
                        g.answers.insert(*id, Ok(a));
                    }
                }
                Err(err) => {
                    let message = err.to_string();
                    self.raised.keep(err);
                    for (id, ..) in &batch {
                        g.answers.insert(*id, Err(message.clone()));
                    }
                }
            }
            g.leading = false;
            self.arrived.notify_all();
        }
    }
}

/// The camera dict of `image` (None when it has no camera).
fn camera_of<'py>(py: Python<'py>, image: &Rgbd) -> PyResult<Bound<'py, PyAny>> {
    match &image.camera {
        Some(c) => Ok(convert::camera_dict(py, c)?.into_any()),
        None => Ok(py.None().into_bound(py)),
    }
}

impl Predictor for PyPredictor {
    fn name(&self) -> &str {
        &self.name
    }

    fn fingerprint(&self) -> String {
        self.fingerprint.clone()
    }

    /// For a caller that names no gripper: the run's first (a run always has one).
    fn predict(&self, rgbd: &Rgbd) -> simgrasp::Result<Vec<Grasp5>> {
        let Some(first) = self.grippers.first() else {
            return Err(simgrasp::Error::invalid(
                "predict",
                "a Python predictor needs the run's gripper, and this run has none",
            ));
        };
        self.predict_for(rgbd, &first.limits)
    }

    fn predict_for(&self, rgbd: &Rgbd, limits: &GraspLimits) -> simgrasp::Result<Vec<Grasp5>> {
        if self.batched {
            return self.gathered(rgbd, limits);
        }
        Python::attach(|py| self.call_one(py, rgbd, limits)).map_err(|e| self.failed(e))
    }
}

/// A built-in predictor (`simgrasp.predictors.analytic`, `.center`, `.learned`) as a callable:
/// `predict(rgb, depth, camera, gripper)` returns its rectangles best first, as 5-tuples.
#[pyclass(module = "simgrasp", frozen)]
pub struct Builtin {
    kind: String,
    predictor: Box<dyn Predictor>,
}

impl Builtin {
    /// The Rust predictor behind it (what `batch` and `bench` run when given this callable).
    pub fn predictor(&self) -> &dyn Predictor {
        self.predictor.as_ref()
    }
}

#[pymethods]
impl Builtin {
    /// The built-in predictor `kind`: "analytic", "center" or (with libtorch) "learned", the
    /// committed default network.
    #[new]
    fn new(py: Python<'_>, kind: String) -> PyResult<Self> {
        let chosen = match kind.as_str() {
            "analytic" => simgrasp::predict::PredictorKind::Analytic,
            "center" => simgrasp::predict::PredictorKind::Center,
            "learned" => simgrasp::predict::PredictorKind::Learned,
            other => {
                return Err(crate::errors::bad(
                    "predictor",
                    format!("`{other}` is not one of analytic, center, learned"),
                ));
            }
        };
        let flags = simgrasp::predict::PredictorFlags {
            predictor: Some(chosen),
            ..Default::default()
        };
        let predictor = py.detach(|| flags.load(chosen)).map_err(to_py)?;
        Ok(Self { kind, predictor })
    }

    /// Its name in records.
    #[getter]
    fn name(&self) -> &str {
        self.predictor.name()
    }

    /// What identifies its rectangles in results files.
    #[getter]
    fn fingerprint(&self) -> String {
        self.predictor.fingerprint()
    }

    /// Rectangles for one image, best first: (x_px, y_px, angle_rad, opening_px, plate_px).
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        rgb: &Bound<'py, PyAny>,
        depth: &Bound<'py, PyAny>,
        camera: &Bound<'py, PyAny>,
        gripper: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyList>> {
        let image = convert::image_from_arrays(rgb, depth, camera)?;
        let limits = convert::limits_from_gripper(gripper)?;
        let rects = py
            .detach(|| self.predictor.predict_for(&image, &limits))
            .map_err(to_py)?;
        convert::rectangle_list(py, &rects)
    }

    fn __repr__(&self) -> String {
        format!("simgrasp.predictors.{}", self.kind)
    }
}
