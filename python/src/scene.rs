//! `simgrasp.load_scene` and what a scene does from Python: `render` (settle, render, optionally
//! through the sensor models), `project` (a rectangle to a 7-D gripper pose, or why not) and
//! `trial` (the lift in physics). Each runs with the GIL released.

use crate::convert;
use crate::errors::{bad, to_py};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use simgrasp::grasp::{GraspLimits, ProjectedGrasp, Projection, ProjectionConfig, Rejection};
use simgrasp::gripper::GripperModel;
use simgrasp::perception::rgbd::Rgbd;
use simgrasp::perception::sensor::SensorModel;
use simgrasp::runs::batch::PerturbPolicy;
use simgrasp::scene::{LoadedScene, View};
use simgrasp::sim::Trial;
use simgrasp::{Grasp5, Pose7};

/// A named choice (`view`, `perturb`, `sensor`, ...) read as its serde name; the error lists the
/// choices.
pub fn choice<T: serde::de::DeserializeOwned>(
    name: &str,
    value: &str,
    choices: &str,
) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(value.to_string()))
        .map_err(|_| bad(name, format!("`{value}` is not one of {choices}")))
}

/// `view=`.
pub fn view(value: &str) -> PyResult<View> {
    choice("view", value, "top, tilted")
}

/// `perturb=` (None: the scene as written).
pub fn policy(value: Option<&str>) -> PyResult<PerturbPolicy> {
    value.map_or(Ok(PerturbPolicy::None), |v| {
        choice("perturb", v, "none, standard")
    })
}

/// `sensor=`: which streams pass through the sensor models (None or "none": neither).
fn sensor(value: Option<&str>) -> PyResult<SensorModel> {
    let (rgb, depth) = match value.unwrap_or("none") {
        "none" => (false, false),
        "rgb" => (true, false),
        "depth" => (false, true),
        "both" => (true, true),
        other => {
            return Err(bad(
                "sensor",
                format!("`{other}` is not one of none, rgb, depth, both"),
            ));
        }
    };
    Ok(SensorModel::of_streams(rgb, depth))
}

/// Where a render or a plan came from: the view, the perturbation and its seed, so that a trial
/// runs in the very scene that was seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Origin {
    view: View,
    policy: PerturbPolicy,
    seed: u64,
}

impl Origin {
    /// A render of the scene as written from `view` (a bench table state: its seed recorded).
    pub fn of_view(view: View, seed: u64) -> Self {
        Self {
            view,
            policy: PerturbPolicy::None,
            seed,
        }
    }
}

/// A scene file loaded and checked, with its gripper.
#[pyclass(module = "simgrasp", frozen)]
pub struct Scene {
    loaded: LoadedScene,
    gripper: GripperModel,
}

/// The RGB-D image a scene's camera sees after it settles.
#[pyclass(module = "simgrasp", frozen)]
pub struct Observation {
    pub(crate) image: Rgbd,
    origin: Origin,
    rgb: Py<PyAny>,
    depth: Py<PyAny>,
    camera: Py<PyAny>,
}

/// A rectangle projected to a gripper pose, or the projection's reason for refusing it.
#[pyclass(module = "simgrasp", frozen)]
pub struct Plan {
    rectangle: Option<Grasp5>,
    pose: Option<Pose7>,
    projected: Option<ProjectedGrasp>,
    rejection: Option<Rejection>,
    origin: Origin,
}

/// Loads a scene file (`scenes/*.ron`) with its gripper: the scene file's (None), a gripper of
/// robots/ by name, or a URDF file.
#[pyfunction]
#[pyo3(signature = (path, gripper=None))]
pub fn load_scene(
    py: Python<'_>,
    path: std::path::PathBuf,
    gripper: Option<&str>,
) -> PyResult<Scene> {
    py.detach(|| -> simgrasp::Result<Scene> {
        let mut loaded = simgrasp::scene::load_scene(&path)?;
        if let Some(name) = gripper {
            loaded = loaded.with_gripper(&simgrasp::gripper::resolve(name)?);
        }
        let gripper = GripperModel::load(&loaded.gripper_urdf)?;
        Ok(Scene { loaded, gripper })
    })
    .map_err(to_py)
}

impl Scene {
    /// The scene seen from `origin`'s view, perturbed as it says.
    fn state(&self, origin: Origin) -> simgrasp::Result<LoadedScene> {
        let viewed = self.loaded.with_view(origin.view)?;
        simgrasp::runs::batch::perturb(&viewed, origin.policy, origin.seed)
    }

    /// The origin of a render (`sensor`: whether its sensor models are on) or of a plan made from
    /// a pose (`sensor` None: no sensor models to seed). A non-zero seed that seeds nothing is
    /// refused.
    fn origin(
        view_name: &str,
        seed: u64,
        perturb: Option<&str>,
        sensor: Option<bool>,
    ) -> PyResult<Origin> {
        let origin = Origin {
            view: view(view_name)?,
            policy: policy(perturb)?,
            seed,
        };
        if seed != 0 && sensor != Some(true) && origin.policy == PerturbPolicy::None {
            let message = match sensor {
                Some(_) => {
                    "seeds the sensor models and the perturbation: give sensor= or perturb= with it"
                }
                None => "seeds the perturbation: give perturb= with it",
            };
            return Err(bad("seed", message));
        }
        Ok(origin)
    }

    /// The gripper dict under the default projection.
    pub fn gripper_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let geometry = self.gripper.geometry();
        let limits = GraspLimits::new(&geometry, ProjectionConfig::default().opening_margin_m);
        convert::gripper_dict(
            py,
            &self.gripper.name,
            &self.loaded.gripper_urdf,
            &geometry,
            &limits,
        )
    }
}

#[pymethods]
impl Scene {
    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.loaded.scene.name
    }

    /// The scene file.
    #[getter]
    fn path(&self) -> std::path::PathBuf {
        self.loaded.path.clone()
    }

    /// The gripper: name, opening range, finger and pad geometry (metres), and what the
    /// projection executes (`limits`).
    #[getter]
    fn gripper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.gripper_dict(py)
    }

    /// Settles the scene and renders it from `view`. `sensor` ("rgb", "depth", "both") passes
    /// the streams through the sensor models; `perturb` ("standard") varies the scene as a batch
    /// does; `seed` seeds both (a non-zero seed with neither is refused: it would change nothing).
    #[pyo3(signature = (view="top", seed=0, sensor=None, perturb=None))]
    fn render(
        &self,
        py: Python<'_>,
        view: &str,
        seed: u64,
        sensor: Option<&str>,
        perturb: Option<&str>,
    ) -> PyResult<Observation> {
        let model = self::sensor(sensor)?;
        let origin = Self::origin(view, seed, perturb, Some(model.is_active()))?;
        let image = py
            .detach(|| -> simgrasp::Result<Rgbd> {
                let state = self.state(origin)?;
                let trial = Trial::new(&state, &self.gripper);
                let image = simgrasp::sim::capture::render_world(&state, trial.settled()?)?;
                if model.is_active() {
                    return model.apply(&image, seed);
                }
                Ok(image)
            })
            .map_err(to_py)?;
        Observation::new(py, image, origin)
    }

    /// Projects `rect` (a `Rect` or a 5-tuple) with the observation's depth and camera: a
    /// `Plan` with the 7-D pose, or with the projection's reason for refusing it.
    fn project(
        &self,
        py: Python<'_>,
        rect: &Bound<'_, PyAny>,
        obs: &Observation,
    ) -> PyResult<Plan> {
        let rects = convert::rectangles(&pyo3::types::PyList::new(py, [rect])?.into_any(), "rect")?;
        let rectangle = rects[0];
        let geometry = self.gripper.geometry();
        let projected = py
            .detach(|| {
                simgrasp::grasp::project(
                    &rectangle,
                    &obs.image,
                    &geometry,
                    &ProjectionConfig::default(),
                )
            })
            .map_err(to_py)?;
        Ok(match projected {
            Projection::Grasp(g) => Plan {
                rectangle: Some(rectangle),
                pose: Some(g.pose),
                projected: Some(g),
                rejection: None,
                origin: obs.origin,
            },
            Projection::Rejected(r) => Plan {
                rectangle: Some(rectangle),
                pose: None,
                projected: None,
                rejection: Some(r),
                origin: obs.origin,
            },
        })
    }

    /// Runs the lift trial of `plan`'s pose in the scene it was seen in (its view, perturbation
    /// and seed; `seed`, when given, must be that seed). A refused plan is not run: its result
    /// is the rejection, as a batch counts it.
    #[pyo3(signature = (plan, seed=None))]
    fn trial<'py>(
        &self,
        py: Python<'py>,
        plan: &Plan,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let origin = plan.origin;
        if let Some(s) = seed
            && s != origin.seed
            && origin.policy != PerturbPolicy::None
        {
            return Err(bad(
                "seed",
                format!(
                    "the plan was made in the scene perturbed with seed {}; seed {s} is another scene",
                    origin.seed
                ),
            ));
        }
        let d = PyDict::new(py);
        let Some(pose) = plan.pose else {
            let r = plan
                .rejection
                .as_ref()
                .expect("a plan without a pose is a rejection");
            let outcome: simgrasp::grasp::outcome::OutcomeKind = r.kind.into();
            d.set_item("outcome", convert::to_python(py, &outcome)?)?;
            d.set_item("success", false)?;
            d.set_item("lift_height_m", py.None())?;
            d.set_item("slip_m", py.None())?;
            d.set_item("reason", &r.reason)?;
            d.set_item("grip_force_n", py.None())?;
            return Ok(d);
        };
        let result = py
            .detach(|| -> simgrasp::Result<_> {
                let state = self.state(origin)?;
                Trial::new(&state, &self.gripper).run(&pose, None)
            })
            .map_err(to_py)?;
        let full = convert::to_python(py, &result)?;
        d.set_item("outcome", full.get_item("outcome")?)?;
        d.set_item("success", result.success)?;
        d.set_item("lift_height_m", result.lift_height_m)?;
        d.set_item("slip_m", result.slip_m)?;
        d.set_item("reason", &result.reason)?;
        d.set_item("grip_force_n", result.final_grip_force_n)?;
        d.set_item("peak_grip_force_n", result.peak_grip_force_n)?;
        d.set_item("fingers_in_contact", result.fingers_in_contact)?;
        d.set_item("steps", result.steps)?;
        d.set_item("record", full)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, gripper={:?})",
            self.loaded.path.display().to_string(),
            self.gripper.name
        )
    }
}

impl Observation {
    /// Wraps `image`, making its arrays and camera dict once.
    pub fn new(py: Python<'_>, image: Rgbd, origin: Origin) -> PyResult<Self> {
        let (rgb, depth) = convert::image_arrays(py, &image)?;
        let camera = match &image.camera {
            Some(c) => convert::camera_dict(py, c)?.into_any().unbind(),
            None => py.None(),
        };
        Ok(Self {
            rgb: rgb.unbind(),
            depth: depth.unbind(),
            camera,
            image,
            origin,
        })
    }
}

#[pymethods]
impl Observation {
    /// Colour, (H, W, 3) uint8.
    #[getter]
    fn rgb(&self, py: Python<'_>) -> Py<PyAny> {
        self.rgb.clone_ref(py)
    }

    /// Depth, (H, W) float32, camera-frame Z in metres; NaN where nothing was measured.
    #[getter]
    fn depth(&self, py: Python<'_>) -> Py<PyAny> {
        self.depth.clone_ref(py)
    }

    /// The camera: fx, fy, cx, cy, width, height, world_from_camera (4 x 4).
    #[getter]
    fn camera(&self, py: Python<'_>) -> Py<PyAny> {
        self.camera.clone_ref(py)
    }

    /// The view it was rendered from.
    #[getter]
    fn view(&self) -> &'static str {
        match self.origin.view {
            View::Top => "top",
            View::Tilted => "tilted",
        }
    }

    /// The seed it was rendered with.
    #[getter]
    fn seed(&self) -> u64 {
        self.origin.seed
    }

    fn __repr__(&self) -> String {
        format!(
            "Observation({}x{}, view={:?}, seed={})",
            self.image.width(),
            self.image.height(),
            self.view(),
            self.origin.seed
        )
    }
}

#[pymethods]
impl Plan {
    /// A plan of a given gripper pose (no rectangle): position (m, world), orientation as a
    /// quaternion (x, y, z, w; world from tool), opening (m), in the scene seen from `view`.
    #[staticmethod]
    #[pyo3(signature = (position_m, orientation_xyzw, opening_m, view="top", perturb=None, seed=0))]
    fn from_pose(
        position_m: [f64; 3],
        orientation_xyzw: [f64; 4],
        opening_m: f64,
        view: &str,
        perturb: Option<&str>,
        seed: u64,
    ) -> PyResult<Plan> {
        let [x, y, z, w] = orientation_xyzw;
        let q = nalgebra::Quaternion::new(w, x, y, z);
        if q.norm().is_nan()
            || q.norm() <= 1e-9
            || !opening_m.is_finite()
            || position_m.iter().any(|v| !v.is_finite())
        {
            return Err(bad(
                "pose",
                "needs a finite position, a non-zero quaternion and a finite opening",
            ));
        }
        Ok(Plan {
            rectangle: None,
            pose: Some(Pose7 {
                position_m: nalgebra::Vector3::from(position_m),
                orientation: nalgebra::UnitQuaternion::from_quaternion(q),
                opening_m,
            }),
            projected: None,
            rejection: None,
            origin: Scene::origin(view, seed, perturb, None)?,
        })
    }

    /// The 7-D pose (position_m, orientation_xyzw, opening_m), or None when refused.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = &self.pose else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let v = p.position_m;
        let q = p.orientation.quaternion();
        d.set_item("position_m", (v.x, v.y, v.z))?;
        d.set_item("orientation_xyzw", (q.i, q.j, q.k, q.w))?;
        d.set_item("opening_m", p.opening_m)?;
        Ok(Some(d))
    }

    /// Why the projection refused the rectangle (kind, reason), or None.
    #[getter]
    fn rejection<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.rejection
            .as_ref()
            .map(|r| convert::to_python(py, r))
            .transpose()
    }

    /// The heights and widths behind the pose (the projection's record), or None.
    #[getter]
    fn details<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.projected
            .as_ref()
            .map(|p| convert::to_python(py, p))
            .transpose()
    }

    /// The rectangle projected, as a 5-tuple, or None for a plan made from a pose.
    #[getter]
    fn rectangle(&self) -> Option<(f64, f64, f64, f64, f64)> {
        self.rectangle
            .map(|r| (r.x_px, r.y_px, r.angle_rad, r.opening_px, r.plate_px))
    }

    /// True when it projected to a pose.
    #[getter]
    fn accepted(&self) -> bool {
        self.pose.is_some()
    }

    fn __repr__(&self) -> String {
        match (&self.pose, &self.rejection) {
            (Some(p), _) => format!(
                "Plan(position_m=({:.4}, {:.4}, {:.4}), opening_m={:.4})",
                p.position_m.x, p.position_m.y, p.position_m.z, p.opening_m
            ),
            (None, Some(r)) => format!("Plan(rejected: {r})"),
            (None, None) => "Plan()".into(),
        }
    }
}
