//! `simgrasp scene new`: a complete scene from one or more mesh files.
//!
//! - **Size**: meshes are taken in metres unless a scale or the longest side is given; a mesh more
//!   than 1 m or less than 5 mm across is warned about (a unit mistake is likelier than such an
//!   object), and one more than [`MAX_ACROSS_M`] or less than [`MIN_ACROSS_M`] across is refused,
//!   naming the likely mistake.
//! - **Mass** (`super::mass`): given, or the density (default
//!   [`DEFAULT_DENSITY_KG_M3`](super::DEFAULT_DENSITY_KG_M3)) times the volume the mesh bounds,
//!   which only a closed, consistently oriented mesh has (else `--mass-kg` is asked for); the
//!   mass, the density and the friction are checked against the scene's ranges and refused by
//!   their flag's name.
//! - **Resting pose**: each object is dropped from just above the table in up to twelve
//!   orientations (each of the mesh's axes and of its principal axes of inertia pointing down) and
//!   left to settle for [`SETTLE_S`] in the same physics as a trial; the pose whose centre of mass
//!   ends lowest is kept (ties: the first), so the object rests on its most stable face.
//! - **Layout**: the objects side by side along X, [`GAP_M`](super::GAP_M) apart, centred on the
//!   table; the table is the library's 0.8 m square, or longer when the row needs it (10 cm beyond
//!   the row at each end, to the decimetre).
//! - **Views**: `top` straight down from at least 0.6 m above the table, higher when needed so the
//!   objects fill at most 60% of the image; `tilted` from the front, as the library's scenes, at the
//!   same scale.
//! - The mesh and the gripper are referenced (not copied), relative to the scene file's folder.

use super::mass::{MassSpec, mass_of};
use super::paths::{relative_to, scene_text};
use super::row::{as_written, bounds, side_by_side};
use super::text::{MeshObjectText, SceneText, ViewText};
use crate::objects::mesh::load_mesh;
use crate::scene::{LoadedScene, is_snake_case, parse_scene};
use crate::sim::{SimWorld, convert::from_pose, decomposed_mesh};
use crate::util::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// The friction used when none is given.
pub const DEFAULT_FRICTION: f64 = 0.6;
/// How long a candidate resting pose settles, s.
pub const SETTLE_S: f64 = 2.0;
/// The largest a placed mesh may be across, m (the largest box a scene may hold).
pub const MAX_ACROSS_M: f64 = 10.0;
/// The smallest, m: below a millimetre the table-top camera cannot see the object and a grasp
/// has nothing to close on (a 0.02 mm screw weighed 29 mg).
pub const MIN_ACROSS_M: f64 = 0.001;
/// The table top's height, m (as the library's scenes).
pub const TABLE_HEIGHT_M: f64 = 0.72;

/// How big a mesh is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeshSize {
    /// File units to metres (1: the file is in metres).
    Scale(f64),
    /// Scale it so its longest side is this long, m.
    LongestSideM(f64),
}

impl MeshSize {
    /// From `--scale` and `--size-m` (the length wins; neither: the file is in metres).
    pub fn from_flags(scale: Option<f64>, longest_side_m: Option<f64>) -> Self {
        match (scale, longest_side_m) {
            (_, Some(l)) => MeshSize::LongestSideM(l),
            (s, None) => MeshSize::Scale(s.unwrap_or(1.0)),
        }
    }
}

/// One object to place.
#[derive(Debug, Clone, PartialEq)]
pub struct NewObject {
    /// The mesh file (OBJ or STL).
    pub mesh: PathBuf,
    /// Its size.
    pub size: MeshSize,
    /// Its mass.
    pub mass: MassSpec,
    /// Its friction coefficient.
    pub friction: f64,
}

/// What to make.
#[derive(Debug, Clone, PartialEq)]
pub struct NewSceneConfig {
    /// The scene's name (snake_case).
    pub name: String,
    /// The objects, placed left to right.
    pub objects: Vec<NewObject>,
    /// The gripper URDF.
    pub gripper_urdf: PathBuf,
    /// Where the scene file will be written (its folder must exist: paths are made relative to it).
    pub out: PathBuf,
}

/// How one object was placed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedObject {
    /// Its name in the scene.
    pub name: String,
    /// File units to metres.
    pub scale: f64,
    /// kg.
    pub mass_kg: f64,
    /// The volume the mesh bounds, m^3.
    pub volume_m3: f64,
    /// Size along world X, Y, Z as placed, m.
    pub extent_m: [f64; 3],
    /// Orientations tried.
    pub orientations_tried: usize,
    /// Height of its centre of mass above the table top, as placed, m.
    pub com_height_m: f64,
}

/// The scene made.
#[derive(Debug, Clone, PartialEq)]
pub struct NewScene {
    /// The scene file's text (it loads: checked).
    pub text: String,
    /// The objects, as placed.
    pub objects: Vec<PlacedObject>,
    /// What may be a mistake (units, a pose that did not settle).
    pub warnings: Vec<String>,
}

/// A snake_case object name from a file name: `025_mug.obj` -> `o025_mug`.
fn object_name(mesh: &Path) -> String {
    let stem = mesh
        .file_stem()
        .map(|s| s.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let mut name: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    name = name.trim_matches('_').to_string();
    while name.contains("__") {
        name = name.replace("__", "_");
    }
    if !name.starts_with(|c: char| c.is_ascii_lowercase()) {
        name = format!("o{name}");
    }
    name
}

/// The rotation that points `down` (object frame) at world -Z.
fn pointing_down(down: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(down, &-Vector3::z()).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// One object's geometry, read once.
struct Prepared {
    name: String,
    mesh_text: String,
    scale: f64,
    mass_kg: f64,
    volume_m3: f64,
    friction: f64,
    points: Vec<Point3<f64>>,
    local_com: Point3<f64>,
    principal: UnitQuaternion<f64>,
}

/// The scale that makes `object` (`longest` across in its file's units) its size in metres:
/// refused by its flag's name when it is not positive, or the object would be less than
/// [`MIN_ACROSS_M`] or more than [`MAX_ACROSS_M`] across; warned about past 1 m or under 5 mm.
fn scale_of(object: &NewObject, longest: f64, warnings: &mut Vec<String>) -> Result<f64> {
    let (scale, size_flag) = match object.size {
        MeshSize::Scale(s) => (s, "--scale"),
        MeshSize::LongestSideM(l) => (l / longest, "--size-m"),
    };
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::invalid(
            size_flag,
            format!("must make a positive scale, found {scale}"),
        ));
    }
    let across_m = longest * scale;
    if across_m < MIN_ACROSS_M {
        return Err(Error::invalid(
            size_flag,
            format!(
                "{} would be {:.4} mm across, less than the {} mm a scene object may be",
                object.mesh.display(),
                across_m * 1000.0,
                MIN_ACROSS_M * 1000.0
            ),
        ));
    }
    if across_m > MAX_ACROSS_M {
        // Refused here, with the likely unit mistake named, rather than later by a camera placed
        // too far away to frame it.
        return Err(Error::invalid(
            size_flag,
            format!(
                "{} is {across_m:.3} m across, more than the {MAX_ACROSS_M} m a scene object may be: if it is in millimetres, use --scale 0.001 (or --size-m)",
                object.mesh.display()
            ),
        ));
    }
    if across_m > 1.0 {
        warnings.push(format!(
            "{} is {across_m:.3} m across: if it is in millimetres, use --scale 0.001 (or --size-m)",
            object.mesh.display()
        ));
    } else if across_m < 0.005 {
        warnings.push(format!(
            "{} is {:.2} mm across: if it is in metres already this is right, else check --scale",
            object.mesh.display(),
            across_m * 1000.0
        ));
    }
    Ok(scale)
}

fn prepare(
    object: &NewObject,
    name: String,
    out_dir: &Path,
    warnings: &mut Vec<String>,
) -> Result<Prepared> {
    let raw = load_mesh(&object.mesh, [1.0; 3])?;
    let raw_points: Vec<Point3<f64>> = raw.vertices.iter().map(|v| Point3::from(*v)).collect();
    let (lo, hi) = bounds(&raw_points, &Isometry3::identity());
    let longest = (hi - lo).max();
    let scale = scale_of(object, longest, warnings)?;
    let shape = decomposed_mesh(&object.mesh, [scale; 3])?;
    let volume_m3 = f64::from(shape.unit_mass.mass());
    let mass_kg = mass_of(object.mass, &object.mesh, &raw, volume_m3)?;
    let friction = crate::scene::limit("objects[].friction");
    if !friction.admits(object.friction) {
        return Err(Error::invalid(
            "--friction",
            format!("{} is not in {}", object.friction, friction.describe()),
        ));
    }
    let com = shape.unit_mass.local_com;
    let frame = from_pose(&rapier3d::math::Pose::from_parts(
        rapier3d::math::Vector::ZERO,
        shape.unit_mass.principal_inertia_local_frame,
    ));
    Ok(Prepared {
        name,
        mesh_text: scene_text(&relative_to(&object.mesh, out_dir)?)?,
        scale,
        mass_kg,
        volume_m3,
        friction: object.friction,
        points: raw_points.iter().map(|p| p * scale).collect(),
        local_com: Point3::new(f64::from(com.x), f64::from(com.y), f64::from(com.z)),
        principal: frame.rotation,
    })
}

fn object_text(p: &Prepared, pose: &Isometry3<f64>, comment: String) -> MeshObjectText {
    let (r, pi, y) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    MeshObjectText {
        name: p.name.clone(),
        mesh: p.mesh_text.clone(),
        scale: p.scale,
        position_m: [t.x, t.y, t.z],
        rpy_rad: [r, pi, y],
        mass_kg: p.mass_kg,
        friction: p.friction,
        colour: [0.75, 0.55, 0.35],
        comment,
    }
}

/// The table's side when the objects fit on it, m (as the library's scenes).
pub const TABLE_SIDE_M: f64 = 0.8;

/// The table side for objects spanning +-`half_m` along it: [`TABLE_SIDE_M`], or the span and
/// 10 cm beyond it on each side, rounded up to a decimetre.
fn table_side_m(half_m: f64) -> f64 {
    let needed = 2.0 * half_m + 0.2;
    if needed <= TABLE_SIDE_M {
        TABLE_SIDE_M
    } else {
        (needed * 10.0 - 1e-9).ceil() / 10.0
    }
}

/// The views framed to objects spanning +-`half_m` (x, y) and `height_m` above the table.
fn views(half_m: (f64, f64), height_m: f64) -> (ViewText, ViewText) {
    let needed = (525.0 * half_m.0 / (0.6 * 320.0)).max(525.0 * half_m.1 / (0.6 * 240.0));
    let above = (height_m + needed).max(0.6);
    let k = above / 0.6;
    let top = TABLE_HEIGHT_M;
    (
        ViewText {
            eye_m: [0.0, 0.0, top + above],
            target_m: [0.0, 0.0, top],
            up: [0.0, 1.0, 0.0],
            far_m: (above + 2.0).ceil(),
        },
        ViewText {
            eye_m: [0.0, -0.45 * k, top + 0.63 * k],
            target_m: [0.0, 0.0, top],
            up: [0.0, 0.0, 1.0],
            far_m: (0.78 * k + 2.0).ceil(),
        },
    )
}

fn scene_of(config: &NewSceneConfig, gripper: &str, objects: Vec<MeshObjectText>) -> SceneText {
    let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
    let (top, tilted) = views((0.2, 0.15), 0.2);
    SceneText {
        name: config.name.clone(),
        description: format!(
            "{} on the table, placed by `simgrasp scene new`",
            names.join(", ")
        ),
        table_height_m: TABLE_HEIGHT_M,
        table_size_m: (TABLE_SIDE_M, TABLE_SIDE_M),
        objects,
        top,
        tilted,
        gripper: gripper.to_string(),
    }
}

/// The text of a scene holding `objects` as given (neither settled nor checked here) on the
/// library's table, with its `top` and `tilted` views framed to the middle 40 x 30 cm: what the
/// benchmark scenarios build their table states from. `gripper` is the URDF as the scene names it.
pub fn placed_scene_text(
    name: &str,
    description: &str,
    gripper: &str,
    objects: Vec<MeshObjectText>,
) -> String {
    let config = NewSceneConfig {
        name: name.to_string(),
        objects: Vec::new(),
        gripper_urdf: PathBuf::new(),
        out: PathBuf::new(),
    };
    let mut scene = scene_of(&config, gripper, objects);
    scene.description = description.to_string();
    scene.render()
}

/// Settles `scene` for `seconds`; each object's pose at the end.
fn settle(scene: &LoadedScene, seconds: f64) -> Result<Vec<Isometry3<f64>>> {
    let mut world = SimWorld::build(scene)?;
    world.run_for(seconds);
    Ok((0..scene.scene.objects.len())
        .map(|i| world.object_pose(i))
        .collect())
}

/// The object's most stable resting pose with its footprint centred at the origin: (pose,
/// orientations tried, centre-of-mass height above the table).
fn rest(
    config: &NewSceneConfig,
    gripper: &str,
    p: &Prepared,
) -> Result<(Isometry3<f64>, usize, f64)> {
    let mut downs: Vec<Vector3<f64>> = Vec::new();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    for axis in axes.iter().chain(&axes.map(|a| p.principal * a)) {
        for d in [-axis, *axis] {
            if downs.iter().all(|e| e.angle(&d) > 10f64.to_radians()) {
                downs.push(d);
            }
        }
    }
    let mut best: Option<(Isometry3<f64>, f64)> = None;
    for d in &downs {
        let rotation = pointing_down(d);
        let (lo, hi) = bounds(
            &p.points,
            &Isometry3::from_parts(Translation3::identity(), rotation),
        );
        let centre = (lo + hi) / 2.0;
        let start = as_written(&Isometry3::from_parts(
            Translation3::new(-centre.x, -centre.y, TABLE_HEIGHT_M - lo.z + 0.001),
            rotation,
        ));
        if start.translation.z < TABLE_HEIGHT_M {
            // The loader wants an object's origin at or above the table top.
            continue;
        }
        let text = scene_of(config, gripper, vec![object_text(p, &start, String::new())]).render();
        let scene = parse_scene(&text, &config.out)?;
        let mut settled = settle(&scene, SETTLE_S)?[0];
        // The loader wants the object's origin at or above the table top: a mesh whose origin
        // is on its bottom face sinks a few micrometres into the contact; one whose origin ends
        // further down is not written in that pose.
        if settled.translation.z < TABLE_HEIGHT_M - 0.001 {
            continue;
        }
        settled.translation.z = settled.translation.z.max(TABLE_HEIGHT_M);
        let com_height = (settled * p.local_com).z - TABLE_HEIGHT_M;
        if !com_height.is_finite() {
            continue;
        }
        if best.as_ref().is_none_or(|(_, h)| com_height < h - 0.001) {
            best = Some((settled, com_height));
        }
    }
    let (pose, com_height) = best.ok_or_else(|| Error::Mesh {
        path: p.mesh_text.clone().into(),
        message: "no resting pose settled with finite numbers".into(),
    })?;
    // Centre the footprint on the origin, keep the settled height and turn.
    let (lo, hi) = bounds(&p.points, &pose);
    let centre = (lo + hi) / 2.0;
    let centred = Isometry3::from_parts(
        Translation3::new(
            pose.translation.x - centre.x,
            pose.translation.y - centre.y,
            pose.translation.z,
        ),
        pose.rotation,
    );
    Ok((centred, downs.len(), com_height))
}

/// Makes the scene (see the module docs); nothing is written.
pub fn new_scene(config: &NewSceneConfig) -> Result<NewScene> {
    if !is_snake_case(&config.name) {
        return Err(Error::invalid(
            "name",
            format!(
                "`{}` must be snake_case (a-z, 0-9, _; starting with a letter)",
                config.name
            ),
        ));
    }
    if config.objects.is_empty() {
        return Err(Error::invalid("mesh", "give at least one --mesh"));
    }
    let out_dir = config
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let gripper = scene_text(&relative_to(&config.gripper_urdf, out_dir)?)?;
    let mut warnings = Vec::new();
    let prepared = prepare_all(&config.objects, out_dir, &mut warnings)?;
    // Each object at rest, then side by side along X.
    let mut rests = Vec::new();
    for p in &prepared {
        rests.push(rest(config, &gripper, p)?);
    }
    let poses = side_by_side(prepared.iter().map(|p| p.points.as_slice()), &rests);
    // Frame the views to everything placed.
    let (mut half, mut height) = ((0.0f64, 0.0f64), 0.0f64);
    let mut placed = Vec::new();
    let mut texts = Vec::new();
    for ((p, pose), (_, tried, com_height)) in prepared.iter().zip(&poses).zip(&rests) {
        let (lo, hi) = bounds(&p.points, pose);
        half = (
            half.0.max(lo.x.abs()).max(hi.x.abs()),
            half.1.max(lo.y.abs()).max(hi.y.abs()),
        );
        height = height.max(hi.z - TABLE_HEIGHT_M);
        placed.push(PlacedObject {
            name: p.name.clone(),
            scale: p.scale,
            mass_kg: p.mass_kg,
            volume_m3: p.volume_m3,
            extent_m: [hi.x - lo.x, hi.y - lo.y, hi.z - lo.z],
            orientations_tried: *tried,
            com_height_m: *com_height,
        });
        texts.push(object_text(
            p,
            pose,
            format!(
                "{:.1} x {:.1} x {:.1} mm, resting on its most stable face of {tried} tried (centre of mass {:.1} mm up)",
                (hi.x - lo.x) * 1000.0,
                (hi.y - lo.y) * 1000.0,
                (hi.z - lo.z) * 1000.0,
                com_height * 1000.0
            ),
        ));
    }
    let mut scene = scene_of(config, &gripper, texts);
    (scene.top, scene.tilted) = views(half, height);
    // A row longer than the table would push objects off it: the table grows to the row.
    scene.table_size_m = (table_side_m(half.0), table_side_m(half.1));
    let text = scene.render();
    let loaded = parse_scene(&text, &config.out)?;
    // What was written must stay where it is.
    let names = prepared.iter().map(|p| p.name.as_str());
    warnings.extend(moved_while_settling(&loaded, names, &poses)?);
    Ok(NewScene {
        text,
        objects: placed,
        warnings,
    })
}

/// Every object prepared, each named for its mesh file (`_2`, `_3` ... after a name taken).
fn prepare_all(
    objects: &[NewObject],
    out_dir: &Path,
    warnings: &mut Vec<String>,
) -> Result<Vec<Prepared>> {
    let mut prepared: Vec<Prepared> = Vec::new();
    for object in objects {
        let mut name = object_name(&object.mesh);
        let base = name.clone();
        let mut k = 2;
        while prepared.iter().any(|p| p.name == name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        prepared.push(prepare(object, name, out_dir, warnings)?);
    }
    Ok(prepared)
}

/// A warning for each object (`names`, placed at `poses`) that moves more than 5 mm while the
/// written scene settles.
fn moved_while_settling<'a>(
    loaded: &LoadedScene,
    names: impl Iterator<Item = &'a str>,
    poses: &[Isometry3<f64>],
) -> Result<Vec<String>> {
    let end = settle(loaded, SETTLE_S)?;
    Ok(names
        .zip(poses)
        .zip(&end)
        .filter_map(|((name, start), end)| {
            let moved = (end.translation.vector - start.translation.vector).norm();
            (moved > 0.005).then(|| {
                format!(
                    "`{name}` moved {:.1} mm while settling in the written scene: it may not rest where placed",
                    moved * 1000.0
                )
            })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_names_are_snake_case() {
        assert_eq!(
            object_name(Path::new("a/025_Mug-Large.obj")),
            "o025_mug_large"
        );
        assert_eq!(object_name(Path::new("Banana.OBJ")), "banana");
        assert!(is_snake_case(&object_name(Path::new("__x  y__.stl"))));
    }

    #[test]
    fn the_table_grows_to_a_long_row() {
        // Objects within +-0.3 m fit the 0.8 m table (0.6 + 2 x 0.1); +-0.55 m need 1.3 m, and
        // +-0.51 m 1.3 m too (1.22, to the decimetre above).
        assert_eq!(table_side_m(0.1), 0.8);
        assert_eq!(table_side_m(0.3), 0.8);
        assert_eq!(table_side_m(0.55), 1.3);
        assert_eq!(table_side_m(0.51), 1.3);
        let mut scene = scene_of(
            &NewSceneConfig {
                name: "row".into(),
                objects: Vec::new(),
                gripper_urdf: "g.urdf".into(),
                out: "row.ron".into(),
            },
            "\"g.urdf\"",
            Vec::new(),
        );
        scene.table_size_m = (table_side_m(0.55), table_side_m(0.1));
        assert!(
            scene
                .render()
                .contains("table: (size_m: (1.3, 0.8), height_m: 0.72")
        );
    }
}
