//! Rerun recordings of a trial (the `rerun` cargo feature; `trial --rerun FILE.rrd`, `batch --rerun
//! DIR`), written with the Rerun SDK's file sink and read back with its own decoder.
//!
//! Entities (world frame Z up, metres; the timeline `sim_time` is the simulated time):
//! - `world/table`, `world/objects/NAME`, `world/gripper/LINK`: meshes (static), each body's pose
//!   over time as its transform;
//! - `world/camera`: the scene camera's pose and pinhole (static), with `rgb`, `depth` (metres,
//!   0 where there was no reading) and `rgb/rectangle` (the rectangle tried) under it;
//! - `world/grasp`: the 7-D grasp pose (static): its frame, the approach and closing axes as
//!   arrows, and the two fingertip targets as points;
//! - `plots/grip_force_n`, `plots/object_height_m`, `plots/finger_opening_m`: time series;
//!   `phase`: a text log entry at each phase change.

use crate::grasp::{Grasp5, Pose7};
use crate::perception::rgbd::Rgbd;
use crate::scene::LoadedScene;
use crate::sim::{BodyMeshes, TrialMeshes, TrialSample};
use crate::util::error::{Error, Result};
use nalgebra::{Isometry3, Point3};
use std::collections::BTreeMap;
use std::path::Path;

/// The names this module uses, from the SDK crates themselves (what the `rerun` umbrella crate
/// re-exports under the same names).
mod rerun {
    pub use re_sdk::{RecordingStream, RecordingStreamBuilder, log};
    pub use re_sdk_types::archetypes::{
        Arrows3D, DepthImage, Image, LineStrips2D, Mesh3D, Pinhole, Points3D, Scalars, TextLog,
        Transform3D, ViewCoordinates,
    };
    pub use re_sdk_types::datatypes::{ChannelDatatype, Quaternion};
    pub use re_sdk_types::{AsComponents, components};
    pub mod external {
        pub use re_log_encoding;
    }
}

/// What one recording holds.
pub struct RerunTrial<'a> {
    /// The recording's name (the scene's, or the trial's).
    pub name: &'a str,
    /// The trial's meshes.
    pub meshes: &'a TrialMeshes,
    /// The scene (its camera).
    pub scene: &'a LoadedScene,
    /// What the predictor saw and the rectangle it tried (closed loop only).
    pub input: Option<(&'a Rgbd, &'a Grasp5)>,
    /// The grasp tried.
    pub grasp: &'a Pose7,
    /// The recorded samples.
    pub samples: &'a [TrialSample],
    /// The object whose height is plotted.
    pub focus: usize,
}

fn write_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        cause: std::io::Error::other(e.to_string()),
    }
}

fn f32s(p: Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// One mesh of all of a body's parts, in the body frame.
fn mesh_of(body: &BodyMeshes) -> rerun::Mesh3D {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for (body_from_part, g) in &body.parts {
        let offset = positions.len() as u32;
        positions.extend(g.vertices.iter().map(|v| {
            f32s(body_from_part * Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])))
        }));
        triangles.extend(g.triangles.iter().map(|t| t.map(|i| i + offset)));
    }
    let [r, g, b] = body
        .colour
        .map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
    rerun::Mesh3D::new(positions)
        .with_triangle_indices(triangles)
        .with_albedo_factor([r, g, b, 255])
}

fn transform(pose: &Isometry3<f64>) -> rerun::Transform3D {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

fn log_static(
    rec: &rerun::RecordingStream,
    path: &Path,
    entity: &str,
    what: &impl rerun::AsComponents,
) -> Result<()> {
    rec.log_static(entity.to_string(), what)
        .map_err(|e| write_error(path, e))
}

fn log_input(rec: &rerun::RecordingStream, path: &Path, trial: &RerunTrial) -> Result<()> {
    let camera = &trial.scene.camera;
    let k = &camera.intrinsics;
    log_static(
        rec,
        path,
        "world/camera",
        &transform(&camera.world_from_camera),
    )?;
    log_static(
        rec,
        path,
        "world/camera",
        &rerun::Pinhole::from_focal_length_and_resolution(
            [k.fx as f32, k.fy as f32],
            [k.width as f32, k.height as f32],
        )
        .with_principal_point([k.cx as f32 + 0.5, k.cy as f32 + 0.5])
        .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
        .with_image_plane_distance(0.3_f32),
    )?;
    let Some((rgbd, rectangle)) = trial.input else {
        return Ok(());
    };
    let (w, h) = (rgbd.width(), rgbd.height());
    log_static(
        rec,
        path,
        "world/camera/rgb",
        &rerun::Image::from_rgb24(rgbd.rgb.as_raw().clone(), [w, h]),
    )?;
    let depth: Vec<u8> = rgbd
        .depth
        .as_slice()
        .iter()
        .flat_map(|d| if d.is_finite() { *d } else { 0.0 }.to_le_bytes())
        .collect();
    log_static(
        rec,
        path,
        "world/camera/depth",
        &rerun::DepthImage::from_data_type_and_bytes(depth, [w, h], rerun::ChannelDatatype::F32)
            .with_meter(1.0_f32),
    )?;
    let v = rectangle.vertices();
    // Rerun's pixel coordinates put pixel centres at half-integers; simgrasp's at integers.
    let corner = |i: usize| [v[i].x as f32 + 0.5, v[i].y as f32 + 0.5];
    log_static(
        rec,
        path,
        "world/camera/rgb/rectangle",
        &rerun::LineStrips2D::new([vec![corner(0), corner(1), corner(2), corner(3), corner(0)]]),
    )
}

fn log_grasp(rec: &rerun::RecordingStream, path: &Path, grasp: &Pose7) -> Result<()> {
    let pose = grasp.world_from_tool();
    let origin = pose.translation.vector;
    let approach = grasp.approach_world() * 0.05;
    let closing = pose.rotation * nalgebra::Vector3::x() * (grasp.opening_m / 2.0);
    let o = [origin.x as f32, origin.y as f32, origin.z as f32];
    let v = |d: nalgebra::Vector3<f64>| [d.x as f32, d.y as f32, d.z as f32];
    log_static(
        rec,
        path,
        "world/grasp",
        &rerun::Arrows3D::from_vectors([v(approach), v(closing), v(-closing)])
            .with_origins([o, o, o])
            .with_colors([[40_u8, 90, 220], [220, 60, 40], [220, 60, 40]]),
    )?;
    let tip = |s: f64| f32s(Point3::from(origin + closing * s));
    log_static(
        rec,
        path,
        "world/grasp/fingertips",
        &rerun::Points3D::new([tip(1.0), tip(-1.0)]).with_radii([0.004_f32]),
    )
}

/// Writes the recording of `trial` to `path` (see the module docs).
pub fn record_rerun(path: &Path, trial: &RerunTrial) -> Result<()> {
    let rec = rerun::RecordingStreamBuilder::new("simgrasp")
        .recording_name(format!("simgrasp trial: {}", trial.name))
        .save(path)
        .map_err(|e| write_error(path, e))?;
    rec.set_log_time_enabled(false);
    log_static(
        &rec,
        path,
        "world",
        &rerun::ViewCoordinates::RIGHT_HAND_Z_UP(),
    )?;
    log_static(&rec, path, "world/table", &mesh_of(&trial.meshes.table))?;
    let objects: Vec<String> = trial
        .meshes
        .objects
        .iter()
        .map(|m| format!("world/objects/{}", crate::util::fsutil::safe_name(&m.name)))
        .collect();
    let links: Vec<String> = trial
        .meshes
        .gripper_links
        .iter()
        .map(|m| format!("world/gripper/{}", crate::util::fsutil::safe_name(&m.name)))
        .collect();
    for (entity, mesh) in objects
        .iter()
        .zip(&trial.meshes.objects)
        .chain(links.iter().zip(&trial.meshes.gripper_links))
    {
        log_static(&rec, path, entity, &mesh_of(mesh))?;
    }
    log_input(&rec, path, trial)?;
    log_grasp(&rec, path, trial.grasp)?;
    let start_z = trial
        .samples
        .first()
        .and_then(|s| s.objects.get(trial.focus))
        .map_or(0.0, |o| o.position_m[2]);
    let mut phase = None;
    for s in trial.samples {
        rec.set_duration_secs("sim_time", s.t_s);
        let log = |entity: &str, what: &dyn rerun::AsComponents| {
            rec.log(entity.to_string(), what)
                .map_err(|e| write_error(path, e))
        };
        for (entity, pose) in objects.iter().zip(&s.objects) {
            log(entity, &transform(&crate::sim::sample_pose(pose)))?;
        }
        for (entity, pose) in links.iter().zip(&s.gripper_links) {
            log(entity, &transform(&crate::sim::sample_pose(pose)))?;
        }
        log(
            "plots/grip_force_n",
            &rerun::Scalars::single(s.grip_force_n),
        )?;
        log(
            "plots/finger_opening_m",
            &rerun::Scalars::single(s.tool.opening_m),
        )?;
        if let Some(o) = s.objects.get(trial.focus) {
            log(
                "plots/object_height_m",
                &rerun::Scalars::single(o.position_m[2] - start_z),
            )?;
        }
        if phase != Some(s.phase) {
            phase = Some(s.phase);
            log("phase", &rerun::TextLog::new(s.phase.as_str()))?;
        }
    }
    rec.flush_blocking().map_err(|e| write_error(path, e))?;
    drop(rec);
    Ok(())
}

/// What a recording file holds, read with Rerun's own decoder: for each entity path, the
/// `sim_time` points (nanoseconds) of its temporal rows, sorted, and whether it has static data.
pub fn read_rerun(path: &Path) -> Result<BTreeMap<String, (bool, Vec<i64>)>> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let read_error = |e: &dyn std::fmt::Display| Error::Io {
        path: path.to_path_buf(),
        cause: std::io::Error::other(format!("not a Rerun recording: {e}")),
    };
    let file = std::fs::File::open(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        cause: e,
    })?;
    let mut out: BTreeMap<String, (bool, Vec<i64>)> = BTreeMap::new();
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| read_error(&e))?;
    for message in decoder {
        if let LogMsg::ArrowMsg(_, arrow) = message.map_err(|e| read_error(&e))? {
            let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| read_error(&e))?;
            let entry = out.entry(chunk.entity_path().to_string()).or_default();
            entry.0 |= chunk.is_static();
            for (name, column) in chunk.timelines() {
                if name.as_str() == "sim_time" {
                    entry.1.extend_from_slice(column.times_raw());
                }
            }
        }
    }
    for (_, times) in out.values_mut() {
        times.sort_unstable();
    }
    Ok(out)
}
