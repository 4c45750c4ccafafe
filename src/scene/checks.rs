//! What the scene loader checks, one part of a scene at a time: every number within its range
//! (with the field named), the objects and their mesh files, the table, room, lighting, views,
//! trial settings and reference grasps.

use super::schema::{CameraPose, CameraSpec, Object, Scene, Shape, TrialConfig, View, is_unset};
use crate::perception::camera::Camera;
use crate::util::error::{Error, Result};
use crate::util::frames::look_at;
use nalgebra::{
    Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The number checks every field shares, naming the scene file and the field.
pub(super) struct Checks<'a> {
    pub(super) path: &'a Path,
}

impl Checks<'_> {
    pub(super) fn fail(&self, field: impl Into<String>, message: impl Into<String>) -> Error {
        Error::field(self.path, field, message)
    }

    /// Finite and within the documented range of `key` (see [`super::limits::LIMITS`]); the
    /// message names `field` (the key with its indices filled in) and the range.
    pub(super) fn limited(&self, value: f64, key: &str, field: impl Into<String>) -> Result<()> {
        let limit = super::limits::limit(key);
        if limit.admits(value) {
            Ok(())
        } else {
            Err(self.fail(
                field,
                format!(
                    "must be a finite number in {}, found {}",
                    limit.describe(),
                    super::limits::show(value)
                ),
            ))
        }
    }

    /// Each of `values` (the components of a tuple field) within the range of `key`, named
    /// `field.0`, `field.1`...
    pub(super) fn limited_all(&self, values: &[f64], key: &str, field: &str) -> Result<()> {
        for (i, v) in values.iter().enumerate() {
            self.limited(*v, key, format!("{field}.{i}"))?;
        }
        Ok(())
    }

    /// A texture's scale and contrast, under the limits keyed `{key}.scale_m` and so on.
    pub(super) fn texture(
        &self,
        t: &crate::perception::texture::Texture,
        key: &str,
        field: &str,
    ) -> Result<()> {
        self.limited(
            t.scale_m,
            &format!("{key}.scale_m"),
            format!("{field}.scale_m"),
        )?;
        self.limited(
            t.contrast,
            &format!("{key}.contrast"),
            format!("{field}.contrast"),
        )
    }

    /// A file the scene names, relative to its folder, must exist.
    pub(super) fn file(&self, resolved: &Path, field: impl Into<String>, what: &str) -> Result<()> {
        if resolved.is_file() {
            Ok(())
        } else {
            Err(self.fail(
                field,
                format!(
                    "the {what} {} does not exist (paths are relative to the scene file's folder)",
                    resolved.display()
                ),
            ))
        }
    }
}

pub(super) fn check_object(
    c: &Checks,
    dir: &Path,
    index: usize,
    object: &mut Object,
) -> Result<Option<MeshFile>> {
    let field = |name: &str| format!("objects[{index}].{name}");
    let key = |name: &str| format!("objects[].{name}");
    let urdf = match &object.shape {
        Shape::Urdf { path: urdf } => {
            let resolved = dir.join(urdf);
            c.file(&resolved, field("shape.path"), "object URDF")?;
            let read = super::urdf_object::read_urdf_object(&resolved)?;
            fill(&mut object.mass_kg, read.mass_kg);
            fill(&mut object.friction, read.friction);
            if is_unset(object.colour.0) {
                object.colour = read.colour.unwrap_or(DEFAULT_OBJECT_COLOUR);
            }
            Some(read)
        }
        _ => None,
    };
    if is_unset(object.colour.0) {
        object.colour = DEFAULT_OBJECT_COLOUR;
    }
    for (value, name) in [(object.mass_kg, "mass_kg"), (object.friction, "friction")] {
        if is_unset(value) {
            return Err(c.fail(
                field(name),
                if urdf.is_some() {
                    format!(
                        "is not in the object URDF (no {}): give it in the scene",
                        if name == "mass_kg" {
                            "<inertial> mass"
                        } else {
                            "<contact><lateral_friction>"
                        }
                    )
                } else {
                    "is required (only a Urdf object may take it from its file)".to_string()
                },
            ));
        }
    }
    for (value, name) in [
        (object.mass_kg, "mass_kg"),
        (object.friction, "friction"),
        (object.restitution, "restitution"),
    ] {
        c.limited(value, &key(name), field(name))?;
    }
    let (r, g, b) = object.colour;
    c.limited_all(&[r, g, b], &key("colour"), &field("colour"))?;
    c.texture(&object.texture, &key("texture"), &field("texture"))?;
    let (x, y, z) = object.pose.position_m;
    c.limited_all(
        &[x, y, z],
        &key("pose.position_m"),
        &field("pose.position_m"),
    )?;
    let (ro, pi, ya) = object.pose.rpy_rad;
    c.limited_all(&[ro, pi, ya], &key("pose.rpy_rad"), &field("pose.rpy_rad"))?;
    check_shape(c, dir, index, &object.shape, urdf)
}

/// Object `index`'s shape: its sizes in range, and a mesh (given, or the one its URDF names)
/// read now, so a mesh that bounds no solid (or cannot be read) fails when the scene loads,
/// naming the mesh file, instead of inside the physics engine later. The mesh file, if any.
fn check_shape(
    c: &Checks,
    dir: &Path,
    index: usize,
    shape: &Shape,
    urdf: Option<super::urdf_object::UrdfObject>,
) -> Result<Option<MeshFile>> {
    let field = |name: &str| format!("objects[{index}].{name}");
    let key = |name: &str| format!("objects[].{name}");
    match shape {
        Shape::Box { size_m } => {
            let (sx, sy, sz) = *size_m;
            c.limited_all(&[sx, sy, sz], &key("shape.size_m"), &field("shape.size_m"))?;
        }
        Shape::Cylinder { radius_m, height_m } => {
            c.limited(*radius_m, &key("shape.radius_m"), field("shape.radius_m"))?;
            c.limited(*height_m, &key("shape.height_m"), field("shape.height_m"))?;
        }
        Shape::Sphere { radius_m } => {
            c.limited(*radius_m, &key("shape.radius_m"), field("shape.radius_m"))?
        }
        Shape::Capsule { radius_m, length_m } => {
            c.limited(*radius_m, &key("shape.radius_m"), field("shape.radius_m"))?;
            c.limited(*length_m, &key("shape.length_m"), field("shape.length_m"))?;
        }
        Shape::Mesh { path: mesh, scale } => {
            c.limited(*scale, &key("shape.scale"), field("shape.scale"))?;
            let resolved = dir.join(mesh);
            c.file(&resolved, field("shape.path"), "mesh file")?;
            crate::objects::mesh::load_mesh(&resolved, [*scale; 3])?;
            return Ok(Some(MeshFile {
                path: resolved,
                scale: *scale,
            }));
        }
        Shape::Urdf { .. } => {
            let read = urdf.expect("read above");
            c.limited(read.scale, &key("shape.scale"), field("shape.scale"))?;
            crate::objects::mesh::load_mesh(&read.mesh, [read.scale; 3])?;
            return Ok(Some(MeshFile {
                path: read.mesh,
                scale: read.scale,
            }));
        }
    }
    Ok(None)
}

/// A value the scene left out ([`super::schema::UNSET`]) taken from the object's file, when the
/// file has it.
pub(super) fn fill(value: &mut f64, from_file: Option<f64>) {
    if is_unset(*value)
        && let Some(v) = from_file
    {
        *value = v;
    }
}

/// Every number of a camera pose within `cameras.pose`'s range (before the pose's geometry is
/// checked, so a NaN is named as such rather than as a camera that sees nothing).
pub(super) fn check_pose_numbers(c: &Checks, field: &str, pose: &CameraPose) -> Result<()> {
    match pose {
        CameraPose::LookAt {
            eye_m,
            target_m,
            up,
        } => {
            for (name, (x, y, z)) in [("eye_m", eye_m), ("target_m", target_m), ("up", up)] {
                c.limited_all(
                    &[*x, *y, *z],
                    "cameras.pose",
                    &format!("{field}.pose.{name}"),
                )?;
            }
        }
        CameraPose::Transform { world_from_camera } => {
            for (r, row) in world_from_camera.iter().enumerate() {
                c.limited_all(
                    row,
                    "cameras.pose",
                    &format!("{field}.pose.world_from_camera.{r}"),
                )?;
            }
        }
    }
    Ok(())
}

pub(super) fn check_table(c: &Checks, t: &super::schema::Table) -> Result<()> {
    c.limited_all(&[t.size_m.0, t.size_m.1], "table.size_m", "table.size_m")?;
    c.limited(t.height_m, "table.height_m", "table.height_m")?;
    c.limited(t.thickness_m, "table.thickness_m", "table.thickness_m")?;
    c.limited(t.friction, "table.friction", "table.friction")?;
    let (r, g, b) = t.colour;
    c.limited_all(&[r, g, b], "table.colour", "table.colour")?;
    c.texture(&t.texture, "table.texture", "table.texture")
}

/// The room's numbers, and that its floor holds the table.
pub(super) fn check_room(
    c: &Checks,
    room: &super::schema::Room,
    table: &super::schema::Table,
) -> Result<()> {
    let (x, y) = room.size_m;
    c.limited_all(&[x, y], "room.size_m", "room.size_m")?;
    c.limited(
        room.wall_height_m,
        "room.wall_height_m",
        "room.wall_height_m",
    )?;
    for (name, (r, g, b)) in [("floor", room.floor_colour), ("wall", room.wall_colour)] {
        let key = format!("room.{name}_colour");
        c.limited_all(&[r, g, b], &key, &key)?;
    }
    c.texture(
        &room.floor_texture,
        "room.floor_texture",
        "room.floor_texture",
    )?;
    c.texture(&room.wall_texture, "room.wall_texture", "room.wall_texture")?;
    if room.shown && (x < table.size_m.0 || y < table.size_m.1) {
        return Err(c.fail(
            "room.size_m",
            format!(
                "the floor ({x} x {y} m) must hold the table ({} x {} m)",
                table.size_m.0, table.size_m.1
            ),
        ));
    }
    Ok(())
}

/// The lights' numbers.
pub(super) fn check_lighting(c: &Checks, l: &crate::perception::render::Lighting) -> Result<()> {
    for (name, direction) in [("key", l.key_direction), ("fill", l.fill_direction)] {
        let key = format!("lighting.{name}_direction");
        c.limited_all(&direction, &key, &key)?;
        if direction.iter().map(|v| v * v).sum::<f64>() < 1e-12 {
            return Err(c.fail(key, "must be a direction, not zero"));
        }
    }
    for (name, value) in [
        ("key_intensity", l.key_intensity),
        ("fill_intensity", l.fill_intensity),
        ("ambient", l.ambient),
        ("specular", l.specular),
        ("roughness", l.roughness),
    ] {
        let key = format!("lighting.{name}");
        c.limited(value, &key, key.clone())?;
    }
    Ok(())
}

/// Each object checked, names unique, none below the table; their resolved mesh paths.
pub(super) fn check_objects(
    c: &Checks,
    dir: &Path,
    scene: &mut Scene,
) -> Result<Vec<Option<MeshFile>>> {
    if scene.objects.is_empty() {
        return Err(c.fail("objects", "a scene needs at least one object"));
    }
    let table_top = scene.table.height_m;
    let mut names = HashSet::new();
    let mut meshes = Vec::new();
    for (i, object) in scene.objects.iter_mut().enumerate() {
        if !names.insert(object.name.clone()) {
            return Err(c.fail(
                format!("objects[{i}].name"),
                format!("`{}` is used twice", object.name),
            ));
        }
        meshes.push(check_object(c, dir, i, object)?);
        if object.pose.position_m.2 < table_top - 1e-6 {
            return Err(c.fail(
                format!("objects[{i}].pose.position_m"),
                format!(
                    "z = {} is below the table top at {table_top}",
                    object.pose.position_m.2
                ),
            ));
        }
    }
    Ok(meshes)
}

/// One of `camera` or `cameras`, with a `top` view; every view's camera checked.
pub(super) fn check_views(c: &Checks, scene: &Scene) -> Result<Vec<View>> {
    let views = scene.views();
    if scene.camera.is_some() && !scene.cameras.is_empty() {
        return Err(c.fail(
            "cameras",
            "write either `camera` (a one-camera scene: its `top` view) or `cameras` (named views), not both",
        ));
    }
    if views.is_empty() {
        return Err(c.fail(
            "cameras",
            "a scene needs a camera: `camera: (...)`, or `cameras: {top: (...), tilted: (...)}`",
        ));
    }
    if !views.contains(&View::Top) {
        return Err(c.fail(
            "cameras",
            "the named views must include `top` (the default view)",
        ));
    }
    for v in &views {
        build_camera(
            c.path,
            &scene.table,
            v.field(scene.camera.is_some()),
            scene.view_spec(*v).expect("listed"),
        )?;
    }
    Ok(views)
}

pub(super) fn check_trial(c: &Checks, trial: &TrialConfig, objects: usize) -> Result<()> {
    for (value, name) in [
        (trial.settle_s, "trial.settle_s"),
        (trial.approach_distance_m, "trial.approach_distance_m"),
        (trial.approach_speed_m_s, "trial.approach_speed_m_s"),
        (trial.close_speed_m_s, "trial.close_speed_m_s"),
        (trial.close_time_s, "trial.close_time_s"),
        (trial.lift_height_m, "trial.lift_height_m"),
        (trial.lift_speed_m_s, "trial.lift_speed_m_s"),
        (trial.hold_s, "trial.hold_s"),
        (trial.dt_s, "trial.dt_s"),
        (trial.solver_iterations as f64, "trial.solver_iterations"),
        (trial.prediction_distance_m, "trial.prediction_distance_m"),
        (trial.contact_frequency_hz, "trial.contact_frequency_hz"),
        (trial.contact_damping_ratio, "trial.contact_damping_ratio"),
        (trial.success_lift_fraction, "trial.success_lift_fraction"),
        (trial.slip_threshold_m, "trial.slip_threshold_m"),
        (trial.runaway_speed_m_s, "trial.runaway_speed_m_s"),
    ] {
        c.limited(value, name, name)?;
    }
    if let Some(effort) = trial.closing_effort_n {
        c.limited(effort, "trial.closing_effort_n", "trial.closing_effort_n")?;
    }
    if let super::schema::SuccessRule::ContactAndOpening {
        min_opening_fraction,
    } = trial.success_rule
        && !(0.0..1.0).contains(&min_opening_fraction)
    {
        return Err(c.fail(
            "trial.success_rule",
            format!(
                "contact_and_opening's min_opening_fraction is {min_opening_fraction}: a fraction of the widest opening in [0, 1) is expected"
            ),
        ));
    }
    let steps = trial_steps(trial);
    if steps > super::limits::MAX_TRIAL_STEPS as f64 {
        return Err(c.fail(
            "trial",
            format!(
                "these settings take {steps:.0} physics steps per trial (settle, approach, close, lift, hold at dt_s = {}); at most {} are allowed: shorten the phases or raise dt_s",
                trial.dt_s,
                super::limits::MAX_TRIAL_STEPS
            ),
        ));
    }
    let bodies = objects + super::limits::GRIPPER_BODIES;
    let work = steps * trial.solver_iterations as f64 * bodies as f64;
    if work > super::limits::MAX_TRIAL_WORK {
        return Err(c.fail(
            "trial",
            format!(
                "these settings are {work:.0} units of work per trial ({steps:.0} steps x solver_iterations {} x {bodies} bodies: {objects} objects and the gripper's {}), more than the {:.0} allowed (about a minute on one core): lower solver_iterations, shorten settle_s or hold_s, or raise dt_s",
                trial.solver_iterations,
                super::limits::GRIPPER_BODIES,
                super::limits::MAX_TRIAL_WORK
            ),
        ));
    }
    Ok(())
}

/// The physics steps one trial takes at most with these settings (as the trial counts them:
/// the lift runs 1.5 x lift_height_m / lift_speed_m_s).
pub(crate) fn trial_steps(t: &super::schema::TrialConfig) -> f64 {
    let seconds = t.settle_s
        + t.approach_distance_m / t.approach_speed_m_s
        + t.close_time_s
        + 1.5 * t.lift_height_m / t.lift_speed_m_s
        + t.hold_s;
    (seconds / t.dt_s).ceil() + 3.0
}

/// Unique snake_case names and poses in range. A scene may have no reference grasps at all; only
/// the library's scenes (`scenes/`), the physics regression suite, must have one expected to
/// succeed and one expected to fail (their own test says so).
pub(super) fn check_references(c: &Checks, scene: &Scene) -> Result<()> {
    let mut names = HashSet::new();
    for (i, g) in scene.reference_grasps.iter().enumerate() {
        let field = format!("reference_grasps[{i}].name");
        if !is_snake_case(&g.name) {
            return Err(c.fail(
                field,
                format!(
                    "`{}` must be snake_case (a-z, 0-9, _; starting with a letter)",
                    g.name
                ),
            ));
        }
        if !names.insert(g.name.as_str()) {
            return Err(c.fail(field, format!("`{}` is used twice", g.name)));
        }
        let field = |name: &str| format!("reference_grasps[{i}].pose.{name}");
        let key = |name: &str| format!("reference_grasps[].pose.{name}");
        let (x, y, z) = g.pose.position_m;
        c.limited_all(&[x, y, z], &key("position_m"), &field("position_m"))?;
        let (r, p, w) = g.pose.rpy_rad;
        c.limited_all(&[r, p, w], &key("rpy_rad"), &field("rpy_rad"))?;
        c.limited(g.pose.opening_m, &key("opening_m"), field("opening_m"))?;
    }
    Ok(())
}

/// A mesh file an object is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    /// The file, resolved.
    pub path: PathBuf,
    /// File units to metres.
    pub scale: f64,
}

/// The colour of an object that gives none (and whose URDF gives none): a light brown.
pub const DEFAULT_OBJECT_COLOUR: (f64, f64, f64) = (0.75, 0.55, 0.35);

pub(super) fn v3(t: (f64, f64, f64)) -> Vector3<f64> {
    Vector3::new(t.0, t.1, t.2)
}

/// True for non-empty names of lower-case ASCII letters, digits and underscores, starting with a letter.
pub fn is_snake_case(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

pub(super) fn camera_pose(path: &Path, field: &str, pose: &CameraPose) -> Result<Isometry3<f64>> {
    match pose {
        CameraPose::LookAt {
            eye_m,
            target_m,
            up,
        } => look_at(v3(*eye_m), v3(*target_m), v3(*up)).ok_or_else(|| {
            Error::field(
                path,
                format!("{field}.pose"),
                "eye and target must differ and `up` must not lie along the view direction (a camera looking straight down needs an `up` such as (0.0, 1.0, 0.0))",
            )
        }),
        CameraPose::Transform { world_from_camera } => {
            let m = Matrix4::from_fn(|r, c| world_from_camera[r][c]);
            let rot = Matrix3::from_fn(|r, c| m[(r, c)]);
            let orthonormal = (rot.transpose() * rot - Matrix3::identity()).norm() < 1e-6
                && (rot.determinant() - 1.0).abs() < 1e-6;
            let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
            if !orthonormal || bottom != [0.0, 0.0, 0.0, 1.0] {
                return Err(Error::field(
                    path,
                    format!("{field}.pose.world_from_camera"),
                    "must be a rigid transform: an orthonormal rotation with determinant 1 and a last row of (0, 0, 0, 1)",
                ));
            }
            let rotation =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rot));
            Ok(Isometry3::from_parts(
                Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
                rotation,
            ))
        }
    }
}

/// The camera of one view, checked: positive focal lengths and size, a clip range, a rigid pose,
/// and the table's centre in view.
pub(super) fn build_camera(
    path: &Path,
    table: &super::schema::Table,
    field: String,
    c: &CameraSpec,
) -> Result<Camera> {
    let checks = Checks { path };
    for (value, name) in [
        (c.fx, "fx"),
        (c.fy, "fy"),
        (c.cx, "cx"),
        (c.cy, "cy"),
        (f64::from(c.width), "width"),
        (f64::from(c.height), "height"),
        (c.near_m, "near_m"),
        (c.far_m, "far_m"),
    ] {
        checks.limited(value, &format!("cameras.{name}"), format!("{field}.{name}"))?;
    }
    if c.far_m <= c.near_m {
        return Err(Error::field(
            path,
            format!("{field}.far_m"),
            format!(
                "need near_m < far_m, found near {} far {}",
                c.near_m, c.far_m
            ),
        ));
    }
    check_pose_numbers(&checks, &field, &c.pose)?;
    let camera = Camera {
        intrinsics: c.intrinsics(),
        world_from_camera: camera_pose(path, &field, &c.pose)?,
    };
    let table_centre = Point3::new(0.0, 0.0, table.height_m);
    let in_view = camera
        .project_world(&table_centre)
        .is_some_and(|(u, v)| camera.intrinsics.contains(u, v));
    if !in_view {
        return Err(Error::field(
            path,
            format!("{field}.pose"),
            "the camera does not see the table: the centre of the table top must project into the image, in front of the camera",
        ));
    }
    Ok(camera)
}

impl View {
    /// The scene-file field that holds this view (for messages).
    pub(super) fn field(self, single_camera: bool) -> String {
        if single_camera {
            "camera".to_string()
        } else {
            format!("cameras.{}", self.as_str())
        }
    }
}
