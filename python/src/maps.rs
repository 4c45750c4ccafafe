//! `simgrasp.predictors.MapNetwork`: a grasp-map network that runs in Python (a PyTorch
//! GR-ConvNet or GG-CNN, no export needed) fed and read by the very code that feeds and reads a
//! TorchScript module (`--model FILE.pt --input-preset grconvnet`): the same crop and
//! normalisation in, the same peak finding and width reading out. Only the network runs in
//! Python, with the GIL held.

use crate::convert;
use crate::errors::{Raised, bad};
use pyo3::prelude::*;
use pyo3::types::PyList;
use simgrasp::grasp::GraspLimits;
use simgrasp::perception::rgbd::Rgbd;
use simgrasp::predict::learned::maps::GraspMaps;
use simgrasp::predict::learned::maps::decode::{DecodeConfig, WidthReading, checked_threshold};
use simgrasp::predict::learned::maps::input::InputPreset;
use simgrasp::predict::learned::{Modality, ScriptInput, map_rectangles, script_input};
use simgrasp::{Grasp5, Predictor};

/// A map network in Python: `forward(x)` takes the input as a float32 numpy array [1, C, S, S]
/// and returns the four maps (quality, cos 2θ, sin 2θ, width / 150 px): a tuple of four
/// [1, 1, S, S] arrays or tensors, or one [1, 4, S, S].
#[pyclass(module = "simgrasp", frozen)]
pub struct MapNetwork {
    forward: Py<PyAny>,
    input: ScriptInput,
    decoding: DecodeConfig,
    name: String,
    fingerprint: String,
}

impl MapNetwork {
    /// Rectangles for one image, best first (Python's exception as it is).
    fn rectangles_py(&self, py: Python<'_>, image: &Rgbd) -> PyResult<Vec<Grasp5>> {
        let (planes, shape, frame) = script_input(image, &self.input);
        let np = py.import("numpy")?;
        let bytes = pyo3::types::PyByteArray::new(py, bytemuck::cast_slice(&planes));
        let shape: Vec<usize> = shape.iter().map(|&d| d as usize).collect();
        let x = np
            .call_method1("frombuffer", (bytes, "float32"))?
            .call_method1("reshape", (shape.clone(),))?;
        let out = self.forward.bind(py).call1((x,))?;
        let maps = self.maps(py, &out, shape[2], shape[3])?;
        Ok(map_rectangles(&maps, &self.decoding, frame.as_ref()))
    }

    /// The four maps from what `forward` returned.
    fn maps<'py>(
        &self,
        py: Python<'py>,
        out: &Bound<'py, PyAny>,
        h: usize,
        w: usize,
    ) -> PyResult<GraspMaps> {
        let np = py.import("numpy")?;
        let as_array = |v: &Bound<'py, PyAny>| -> PyResult<Bound<'py, PyAny>> {
            // A tensor: detached and on the CPU first.
            let v = if v.hasattr("detach")? {
                v.call_method0("detach")?
                    .call_method0("cpu")?
                    .call_method0("numpy")?
            } else {
                v.clone()
            };
            np.call_method1("ascontiguousarray", (v, "float32"))
        };
        let parts: Vec<Bound<'_, PyAny>> =
            if out.is_instance_of::<pyo3::types::PyTuple>() || out.is_instance_of::<PyList>() {
                out.try_iter()?
                    .map(|v| as_array(&v?))
                    .collect::<PyResult<_>>()?
            } else {
                vec![as_array(out)?]
            };
        let mut planes: Vec<f32> = Vec::with_capacity(4 * h * w);
        for p in &parts {
            let bytes: Vec<u8> = p.call_method0("tobytes")?.extract()?;
            planes.extend(bytemuck::pod_collect_to_vec::<u8, f32>(&bytes));
        }
        let shapes: Vec<Vec<usize>> = parts
            .iter()
            .map(|p| p.getattr("shape")?.extract())
            .collect::<PyResult<_>>()?;
        let (mh, mw) = match shapes.last() {
            Some(s) if s.len() >= 2 => (s[s.len() - 2], s[s.len() - 1]),
            _ => (0, 0),
        };
        let fits = (parts.len() == 4 || parts.len() == 1) && planes.len() == 4 * mh * mw;
        GraspMaps::from_planes(&planes, mw, mh)
            .filter(|_| fits)
            .ok_or_else(|| {
                bad(
                    "forward",
                    format!(
                        "{}: must return four [1, 1, H, W] maps (quality, cos, sin, width) or one [1, 4, H, W]; returned shapes {shapes:?}",
                        self.name
                    ),
                )
            })
    }
}

#[pymethods]
impl MapNetwork {
    /// `forward` fed as `preset` says ("grconvnet": the 224 px centre crop, depth then RGB;
    /// "ggcnn": 300 px, depth alone by default; "simgrasp": the whole image), its maps read with
    /// `width_reading` ("reference" or "conditional") and peaks `peak_distance` px apart whose
    /// quality is above `peak_threshold` (0 up to but not including 1; the reference's 0.2 by
    /// default, `--peak-threshold`); `fingerprint` goes into the records' settings beside the
    /// callable's name.
    #[new]
    #[pyo3(signature = (forward, preset="grconvnet", modality=None, width_reading="reference", peak_distance=20, peak_threshold=0.2, fingerprint=""))]
    fn new(
        forward: Py<PyAny>,
        preset: &str,
        modality: Option<&str>,
        width_reading: &str,
        peak_distance: usize,
        peak_threshold: f32,
        fingerprint: &str,
    ) -> PyResult<Self> {
        let preset = match preset {
            "grconvnet" => InputPreset::Grconvnet,
            "ggcnn" => InputPreset::Ggcnn,
            "simgrasp" => InputPreset::Simgrasp,
            other => {
                return Err(bad(
                    "preset",
                    format!("`{other}` is not one of grconvnet, ggcnn, simgrasp"),
                ));
            }
        };
        let modality = match modality {
            None => None,
            Some("depth") => Some(Modality::Depth),
            Some("rgbd") => Some(Modality::Rgbd),
            Some(other) => {
                return Err(bad(
                    "modality",
                    format!("`{other}` is not one of depth, rgbd"),
                ));
            }
        };
        if preset == InputPreset::Simgrasp && modality.is_some() {
            return Err(bad(
                "modality",
                "applies to the ggcnn and grconvnet presets",
            ));
        }
        let reading = match width_reading {
            "reference" => WidthReading::Reference,
            "conditional" => WidthReading::Conditional,
            other => {
                return Err(bad(
                    "width_reading",
                    format!("`{other}` is not one of reference, conditional"),
                ));
            }
        };
        if peak_distance == 0 {
            return Err(bad("peak_distance", "must be at least 1 px"));
        }
        let peak_threshold =
            checked_threshold(peak_threshold).map_err(|e| bad("peak_threshold", e))?;
        let decoding = DecodeConfig {
            min_distance_px: peak_distance,
            threshold: peak_threshold,
            ..DecodeConfig::reading(reading)
        };
        let qualname = Python::attach(|py| crate::runs::qualified_name(forward.bind(py)))?;
        let name = format!("python-maps[{}]:{qualname}", preset.as_str());
        let mut fp = format!("{name}:width-{}:peaks-{peak_distance}", reading.as_str());
        // As the command line's fingerprints: the threshold named only where it is not the reference's.
        if peak_threshold != DecodeConfig::default().threshold {
            fp = format!("{fp}:above-{peak_threshold}");
        }
        if !fingerprint.is_empty() {
            fp = format!("{fp}:{fingerprint}");
        }
        Ok(Self {
            forward,
            input: ScriptInput { preset, modality },
            decoding,
            name,
            fingerprint: fp,
        })
    }

    /// Its name in records.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Its fingerprint in records' settings.
    #[getter]
    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// Rectangles for one image, best first (the predictor signature; `gripper` is unused).
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        rgb: &Bound<'py, PyAny>,
        depth: &Bound<'py, PyAny>,
        camera: &Bound<'py, PyAny>,
        gripper: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyList>> {
        let _ = gripper;
        let image = convert::image_from_arrays(rgb, depth, camera)?;
        let rects = self.rectangles_py(py, &image)?;
        convert::rectangle_list(py, &rects)
    }

    fn __repr__(&self) -> String {
        format!("MapNetwork({})", self.name)
    }
}

/// A map network in a run: its exceptions kept for the run's caller.
pub struct MapRun<'a> {
    /// The network.
    pub net: &'a MapNetwork,
    /// Where its exceptions go.
    pub raised: std::sync::Arc<Raised>,
}

impl Predictor for MapRun<'_> {
    fn name(&self) -> &str {
        &self.net.name
    }

    fn fingerprint(&self) -> String {
        self.net.fingerprint.clone()
    }

    fn predict(&self, rgbd: &Rgbd) -> simgrasp::Result<Vec<Grasp5>> {
        Python::attach(|py| self.net.rectangles_py(py, rgbd)).map_err(|err| {
            let message = err.to_string();
            self.raised.keep(err);
            simgrasp::Error::Predictor {
                predictor: self.net.name.clone(),
                image: String::new(),
                message,
            }
        })
    }

    fn predict_for(&self, rgbd: &Rgbd, _: &GraspLimits) -> simgrasp::Result<Vec<Grasp5>> {
        self.predict(rgbd)
    }
}
