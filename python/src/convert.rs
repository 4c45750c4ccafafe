//! Between Rust values and Python ones: images as numpy arrays built once from their buffers,
//! the camera and the gripper as dicts, rectangles from whatever a predictor returns, and
//! serialisable records as plain Python objects (through JSON, as the command line writes them).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict, PyList};
use simgrasp::grasp::{GraspLimits, GripperGeometry};
use simgrasp::perception::rgbd::{DepthImage, DepthKind, Rgbd};
use simgrasp::{Camera, Grasp5, Intrinsics};

/// `image` as numpy arrays: RGB `(H, W, 3)` uint8 and depth `(H, W)` float32 metres (NaN: no
/// reading). Each is one copy of the buffer, as bytes, into a bytearray that numpy then views.
pub fn image_arrays<'py>(
    py: Python<'py>,
    image: &Rgbd,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let np = py.import("numpy")?;
    let (w, h) = (image.width() as usize, image.height() as usize);
    let rgb = PyByteArray::new(py, image.rgb.as_raw());
    let rgb = np
        .call_method1("frombuffer", (rgb, "uint8"))?
        .call_method1("reshape", ((h, w, 3),))?;
    let depth = PyByteArray::new(py, bytemuck::cast_slice(image.depth.as_slice()));
    let depth = np
        .call_method1("frombuffer", (depth, "float32"))?
        .call_method1("reshape", ((h, w),))?;
    Ok((rgb, depth))
}

/// The camera dict: `fx`, `fy`, `cx`, `cy` (pixels), `width`, `height`, and `world_from_camera`,
/// the 4 x 4 rigid transform (numpy float64) from the camera frame (x right, y down, z along
/// the optical axis) to the world (Z up, metres).
pub fn camera_dict<'py>(py: Python<'py>, camera: &Camera) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let k = &camera.intrinsics;
    d.set_item("fx", k.fx)?;
    d.set_item("fy", k.fy)?;
    d.set_item("cx", k.cx)?;
    d.set_item("cy", k.cy)?;
    d.set_item("width", k.width)?;
    d.set_item("height", k.height)?;
    let m = camera.world_from_camera.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect();
    let np = py.import("numpy")?;
    d.set_item("world_from_camera", np.call_method1("array", (rows,))?)?;
    Ok(d)
}

/// A camera from its dict (as [`camera_dict`] writes it); errors name the missing or bad key.
pub fn camera_from_dict(d: &Bound<'_, PyAny>) -> PyResult<Camera> {
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)
            .map_err(|_| crate::errors::bad("camera", format!("has no `{key}`")))
    };
    let number = |key: &str| -> PyResult<f64> {
        get(key)?
            .extract::<f64>()
            .map_err(|_| crate::errors::bad("camera", format!("`{key}` must be a number")))
    };
    let size = |key: &str| -> PyResult<u32> {
        get(key)?.extract::<u32>().map_err(|_| {
            crate::errors::bad(
                "camera",
                format!("`{key}` must be a whole number of pixels"),
            )
        })
    };
    let rows: Vec<Vec<f64>> = get("world_from_camera")?
        .call_method0("tolist")
        .or_else(|_| get("world_from_camera"))?
        .extract()
        .map_err(|_| crate::errors::bad("camera", "`world_from_camera` must be a 4 x 4 matrix"))?;
    if rows.len() != 4 || rows.iter().any(|r| r.len() != 4) {
        return Err(crate::errors::bad(
            "camera",
            "`world_from_camera` must be a 4 x 4 matrix",
        ));
    }
    let r = Matrix3::from_fn(|i, j| rows[i][j]);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
    let t = Translation3::new(rows[0][3], rows[1][3], rows[2][3]);
    Ok(Camera {
        intrinsics: Intrinsics {
            fx: number("fx")?,
            fy: number("fy")?,
            cx: number("cx")?,
            cy: number("cy")?,
            width: size("width")?,
            height: size("height")?,
        },
        world_from_camera: Isometry3::from_parts(t, rotation),
    })
}

/// An RGB-D image from numpy arrays (RGB `(H, W, 3)` uint8, depth `(H, W)` float32 metres,
/// camera-frame Z) and the camera dict.
pub fn image_from_arrays(
    rgb: &Bound<'_, PyAny>,
    depth: &Bound<'_, PyAny>,
    camera: &Bound<'_, PyAny>,
) -> PyResult<Rgbd> {
    let py = rgb.py();
    let np = py.import("numpy")?;
    let rgb = np.call_method1("ascontiguousarray", (rgb, "uint8"))?;
    let depth = np.call_method1("ascontiguousarray", (depth, "float32"))?;
    let shape: Vec<usize> = rgb.getattr("shape")?.extract()?;
    let depth_shape: Vec<usize> = depth.getattr("shape")?.extract()?;
    if shape.len() != 3 || shape[2] != 3 {
        return Err(crate::errors::bad(
            "rgb",
            format!("must be an (H, W, 3) array, not {shape:?}"),
        ));
    }
    if depth_shape != shape[..2] {
        return Err(crate::errors::bad(
            "depth",
            format!(
                "must be an (H, W) array of the RGB image's size {:?}, not {depth_shape:?}",
                &shape[..2]
            ),
        ));
    }
    let (h, w) = (shape[0] as u32, shape[1] as u32);
    let rgb_bytes: Vec<u8> = rgb.call_method0("tobytes")?.extract()?;
    let depth_bytes: Vec<u8> = depth.call_method0("tobytes")?.extract()?;
    let metres: Vec<f32> = bytemuck::pod_collect_to_vec(&depth_bytes);
    let rgb = image::RgbImage::from_raw(w, h, rgb_bytes)
        .ok_or_else(|| crate::errors::bad("rgb", "its buffer does not fill (H, W, 3)"))?;
    let depth = DepthImage::from_vec(w, h, metres)
        .ok_or_else(|| crate::errors::bad("depth", "its buffer does not fill (H, W)"))?;
    Ok(Rgbd {
        rgb,
        depth,
        depth_kind: DepthKind::CameraZ,
        camera: Some(camera_from_dict(camera)?),
    })
}

/// The gripper dict a predictor receives: the name, its URDF file, the opening range, the finger and pad
/// geometry (metres) and, under `limits`, what the projection can execute with its opening
/// margin (the figures the analytic baseline sizes its rectangles to).
pub fn gripper_dict<'py>(
    py: Python<'py>,
    name: &str,
    urdf: &std::path::Path,
    geometry: &GripperGeometry,
    limits: &GraspLimits,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", name)?;
    d.set_item("urdf", urdf)?;
    d.set_item("min_opening_m", geometry.min_opening_m)?;
    d.set_item("max_opening_m", geometry.max_opening_m)?;
    d.set_item("finger_length_m", geometry.finger_length_m())?;
    d.set_item("finger_thickness_m", geometry.finger_thickness_m())?;
    d.set_item("pad_width_m", geometry.pad_width_m())?;
    d.set_item("limits", limits_dict(py, limits)?)?;
    Ok(d)
}

/// `limits` as a dict.
pub fn limits_dict<'py>(py: Python<'py>, limits: &GraspLimits) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("widest_m", limits.widest_m)?;
    d.set_item("pad_width_m", limits.pad_width_m)?;
    d.set_item("finger_thickness_m", limits.finger_thickness_m)?;
    d.set_item("clearance_per_side_m", limits.clearance_per_side_m)?;
    Ok(d)
}

/// The limits from a gripper dict (its `limits`).
pub fn limits_from_gripper(gripper: &Bound<'_, PyAny>) -> PyResult<GraspLimits> {
    let limits = gripper
        .get_item("limits")
        .map_err(|_| crate::errors::bad("gripper", "has no `limits` (use scene.gripper)"))?;
    let number = |key: &str| -> PyResult<f64> {
        limits
            .get_item(key)
            .and_then(|v| v.extract::<f64>())
            .map_err(|_| crate::errors::bad("gripper", format!("`limits.{key}` must be a number")))
    };
    Ok(GraspLimits {
        widest_m: number("widest_m")?,
        pad_width_m: number("pad_width_m")?,
        finger_thickness_m: number("finger_thickness_m")?,
        clearance_per_side_m: number("clearance_per_side_m")?,
    })
}

/// Rectangles from what a predictor returned: a list of `Rect` or of 5-tuples `(x_px, y_px,
/// angle_rad, opening_px, plate_px)`, or an (N, 5) array; `who` names the predictor in errors.
pub fn rectangles(value: &Bound<'_, PyAny>, who: &str) -> PyResult<Vec<Grasp5>> {
    let py = value.py();
    let np = py.import("numpy")?;
    let bad = |message: String| crate::errors::bad("predict", format!("{who}: {message}"));
    let array = np
        .call_method1("asarray", (value, "float64"))
        .map_err(|e| {
            bad(format!(
                "returned something that is not a list of rectangles ({e})"
            ))
        })?;
    let size: usize = array.getattr("size")?.extract()?;
    if size == 0 {
        return Ok(Vec::new());
    }
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != 5 {
        return Err(bad(format!(
            "must return rectangles as (N, 5) (x_px, y_px, angle_rad, opening_px, plate_px), not shape {shape:?}"
        )));
    }
    let array = np.call_method1("ascontiguousarray", (array,))?;
    let bytes: Vec<u8> = array.call_method0("tobytes")?.extract()?;
    let values: Vec<f64> = bytemuck::pod_collect_to_vec(&bytes);
    values
        .chunks_exact(5)
        .enumerate()
        .map(|(i, v)| {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(bad(format!("rectangle {i} is not finite: {v:?}")));
            }
            Ok(Grasp5 {
                x_px: v[0],
                y_px: v[1],
                angle_rad: v[2],
                opening_px: v[3],
                plate_px: v[4],
            })
        })
        .collect()
}

/// Rectangles as a list of 5-tuples.
pub fn rectangle_list<'py>(py: Python<'py>, rects: &[Grasp5]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(
        py,
        rects
            .iter()
            .map(|r| (r.x_px, r.y_px, r.angle_rad, r.opening_px, r.plate_px)),
    )
}

/// A serialisable value as the plain Python object its JSON reads back as.
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| crate::errors::Error::new_err(format!("serialising: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}
