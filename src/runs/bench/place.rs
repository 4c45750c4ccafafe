//! Table states of the scenarios: a library of generated objects opened once, the scene a round
//! draws its objects into, and the three ways objects are put on the table (alone at a random
//! pose, stood on a tight grid, dropped into a pile), each settled by the physics before anyone
//! looks at it.

use crate::objects::ObjectMeta;
use crate::runs::authoring::{
    MeshObjectText, TABLE_HEIGHT_M, placed_scene_text, relative_to, scene_text,
};
use crate::scene::{LoadedScene, PoseSpec, View, parse_scene};
use crate::sim::SimWorld;
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// Isolated: how far from the table's centre an object is put, at most, m.
pub const ISOLATED_RADIUS_M: f64 = 0.05;
/// Packed: the gaps between neighbours on the grid, m (drawn per gap).
pub const PACKED_GAP_M: (f64, f64) = (0.01, 0.02);
/// Pile: the side of the square region objects are dropped over, m.
pub const PILE_REGION_M: f64 = 0.20;
/// Pile: how high above the table an object's lowest point starts, m (drawn per object; raised
/// to 1 cm above what already lies there when the pile is taller).
pub const PILE_DROP_M: (f64, f64) = (0.10, 0.25);
/// Settling ends when no object moves faster than this, m/s...
pub const SETTLED_SPEED_M_S: f64 = 0.005;
/// ...checked every this much simulated time, s, from the first check on...
pub const SETTLE_CHECK_S: f64 = 0.1;
/// ...and at the latest after this long, s.
pub const MAX_SETTLE_S: f64 = 3.0;
/// The settle of a table state's render and trial, s (a scene file's default is 0.5 s): every
/// state is settled by [`settle`] before anyone looks at it, so the render and the trial, which
/// each settle the same state for this long, need only a moment more.
pub const STATE_SETTLE_S: f64 = 0.1;
/// The angular damping of objects while they are placed and settled between attempts (a stand-in
/// for the rolling resistance rapier lacks), 1/s: a roll slows to 5% in a second.
pub const PLACING_ANGULAR_DAMPING_PER_S: f64 = 3.0;

/// One object of a library, ready to place.
#[derive(Debug, Clone)]
pub struct LibraryObject {
    /// Its metadata (`NNNN_KIND.json`).
    pub meta: ObjectMeta,
    /// Its mesh file.
    pub mesh_path: PathBuf,
    /// The mesh's vertices, object frame, m (for bounds), at `scale`.
    vertices: Vec<Vector3<f64>>,
    /// The scale the object is placed at (1: as generated; [`ObjectLibrary::varied`]).
    pub scale: f64,
}

impl LibraryObject {
    /// The lowest and highest corner of its vertices at `pose`, world, m.
    pub fn bounds(&self, pose: &Isometry3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for v in &self.vertices {
            let p = pose * nalgebra::Point3::from(*v);
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        (lo, hi)
    }
}

/// A library of generated objects (`simgrasp objects`) and the gripper that grasps them.
#[derive(Debug, Clone)]
pub struct ObjectLibrary {
    /// The library's folder.
    pub dir: PathBuf,
    /// Its objects, in the library's order.
    pub objects: Vec<LibraryObject>,
    /// The gripper URDF every state names.
    pub gripper_urdf: PathBuf,
    /// FNV-1a of the library's index, metadata and mesh bytes, as hex.
    pub content_hash: String,
}

impl ObjectLibrary {
    /// Reads the library in `dir` (its `library.json`, each object's metadata and mesh).
    pub fn open(dir: &Path, gripper_urdf: &Path) -> Result<Self> {
        let metas = crate::objects::read_library(dir)?;
        if metas.is_empty() {
            return Err(Error::dataset(
                dir.join("library.json"),
                "lists no objects: make a library with `simgrasp objects`",
            ));
        }
        let index_path = dir.join("library.json");
        let mut bytes = std::fs::read(&index_path).map_err(|e| Error::io(&index_path, e))?;
        let mut objects = Vec::with_capacity(metas.len());
        for meta in metas {
            let mesh_path = dir.join(&meta.mesh);
            let mesh = crate::objects::mesh::load_mesh(&mesh_path, [1.0; 3])?;
            bytes.extend(std::fs::read(&mesh_path).map_err(|e| Error::io(&mesh_path, e))?);
            bytes.extend(
                serde_json::to_vec(&meta)
                    .map_err(|e| Error::serialise(mesh_path.display().to_string(), e))?,
            );
            objects.push(LibraryObject {
                vertices: mesh.vertices.iter().map(|v| Vector3::from(*v)).collect(),
                meta,
                mesh_path,
                scale: 1.0,
            });
        }
        let gripper_urdf =
            std::path::absolute(gripper_urdf).map_err(|e| Error::io(gripper_urdf, e))?;
        if !gripper_urdf.is_file() {
            return Err(Error::invalid(
                "gripper",
                format!(
                    "{} is not a file: give the gripper URDF",
                    gripper_urdf.display()
                ),
            ));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            objects,
            gripper_urdf,
            content_hash: format!("{:016x}", crate::util::rng::fnv1a(bytes)),
        })
    }

    /// Refuses a table of `per_table` distinct objects (packed, pile) when the library holds
    /// fewer, naming `flag`.
    pub fn check_table_size(
        &self,
        scenario: super::Scenario,
        per_table: usize,
        flag: &str,
    ) -> Result<()> {
        if scenario != super::Scenario::Isolated && self.objects.len() < per_table {
            return Err(Error::invalid(
                flag,
                format!(
                    "{} holds {} objects, fewer than the {per_table} a {} table places",
                    self.dir.display(),
                    self.objects.len(),
                    scenario.as_str()
                ),
            ));
        }
        Ok(())
    }

    /// The library with each of `scales`' objects (library index, scale) scaled (its mass with
    /// the volume, by the cube) and, with `friction`, every object's friction coefficient set to
    /// it: what a benchmark preset places (`--protocol`).
    pub fn varied(&self, scales: &[(usize, f64)], friction: Option<f64>) -> ObjectLibrary {
        let mut out = self.clone();
        for &(member, scale) in scales {
            let o = &mut out.objects[member];
            o.vertices.iter_mut().for_each(|v| *v *= scale / o.scale);
            o.meta.mass_kg *= (scale / o.scale).powi(3);
            o.scale = scale;
        }
        if let Some(mu) = friction {
            out.objects.iter_mut().for_each(|o| o.meta.friction = mu);
        }
        out
    }

    /// The scene of `members` (library indices; distinct) at `poses`, in `view`; its name names
    /// it in errors (`DIR/NAME.ron`, not written).
    pub fn scene(
        &self,
        name: &str,
        members: &[usize],
        poses: &[Isometry3<f64>],
        view: View,
    ) -> Result<LoadedScene> {
        let objects = members
            .iter()
            .zip(poses)
            .map(|(&m, pose)| self.object_text(m, pose))
            .collect();
        let gripper = scene_text(&relative_to(&self.gripper_urdf, &self.dir)?)?;
        let text = placed_scene_text(
            name,
            &format!("a `simgrasp bench` table state from {}", self.dir.display()),
            &gripper,
            objects,
        );
        let path = self.dir.join(format!("{name}.ron"));
        let mut scene = parse_scene(&text, &path)?.with_view(view)?;
        scene.scene.trial.settle_s = STATE_SETTLE_S;
        Ok(scene)
    }

    fn object_text(&self, member: usize, pose: &Isometry3<f64>) -> MeshObjectText {
        let object = &self.objects[member];
        let (r, p, y) = pose.rotation.euler_angles();
        let t = pose.translation.vector;
        MeshObjectText {
            name: object.meta.name.clone(),
            mesh: object.meta.mesh.clone(),
            scale: object.scale,
            // Written at least at the table top (the loader's rule); the settle finds the rest.
            position_m: [t.x, t.y, t.z.max(TABLE_HEIGHT_M)],
            rpy_rad: [r, p, y],
            mass_kg: object.meta.mass_kg,
            friction: object.meta.friction,
            colour: colour(member),
            comment: format!("{} (library object {member})", object.meta.kind.as_str()),
        }
    }
}

/// A colour per library object, from a palette of ten that tell neighbours apart.
fn colour(member: usize) -> [f64; 3] {
    const PALETTE: [[f64; 3]; 10] = [
        [0.80, 0.25, 0.20],
        [0.20, 0.45, 0.80],
        [0.25, 0.65, 0.30],
        [0.85, 0.65, 0.15],
        [0.55, 0.30, 0.70],
        [0.15, 0.65, 0.65],
        [0.85, 0.45, 0.60],
        [0.45, 0.35, 0.25],
        [0.60, 0.60, 0.60],
        [0.90, 0.50, 0.20],
    ];
    PALETTE[member % PALETTE.len()]
}

/// `scene` with only the objects `keep` (indices into its objects, in order) at `poses`: a state
/// of the same round (same meshes, table, cameras and gripper; nothing reloaded).
pub fn with_objects(scene: &LoadedScene, keep: &[usize], poses: &[Isometry3<f64>]) -> LoadedScene {
    let mut next = scene.clone();
    next.scene.objects = keep
        .iter()
        .zip(poses)
        .map(|(&i, pose)| {
            let mut object = scene.scene.objects[i].clone();
            object.pose = pose_spec(pose);
            object
        })
        .collect();
    next.meshes = keep.iter().map(|&i| scene.meshes[i].clone()).collect();
    next
}

/// A pose as a scene writes it.
pub fn pose_spec(pose: &Isometry3<f64>) -> PoseSpec {
    let (r, p, y) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    PoseSpec {
        position_m: (t.x, t.y, t.z),
        rpy_rad: (r, p, y),
    }
}

/// Every object's pose once `scene` has settled: stepped until no object moves faster than
/// [`SETTLED_SPEED_M_S`] (checked every [`SETTLE_CHECK_S`]) or [`MAX_SETTLE_S`] passed.
pub fn settle(scene: &LoadedScene) -> Result<Vec<Isometry3<f64>>> {
    settle_within(scene, None)
}

/// [`settle`], with four fixed walls [`PILE_WALL_HEIGHT_M`] high standing on the table around the
/// square of side `walls_m` centred on the table, when given (the pile's box).
fn settle_within(scene: &LoadedScene, walls_m: Option<f64>) -> Result<Vec<Isometry3<f64>>> {
    let mut world = SimWorld::build(scene)?;
    // rapier has no rolling resistance: a bottle on its side would roll off the table. While
    // placing (never in a trial) the objects' spin is damped instead.
    for object in &world.objects {
        if let Some(body) = world.physics.bodies.get_mut(object.body) {
            body.set_angular_damping(PLACING_ANGULAR_DAMPING_PER_S as f32);
        }
    }
    if let Some(side) = walls_m {
        add_walls(&mut world, side, scene.scene.table.height_m);
    }
    let checks = (MAX_SETTLE_S / SETTLE_CHECK_S).round() as usize;
    for _ in 0..checks {
        world.run_for(SETTLE_CHECK_S);
        // What fell off the table keeps falling: it is left out (and removed by the caller).
        let speed = world.max_speed_on(Some(&scene.scene.table));
        if speed.is_nan() {
            return Err(Error::invalid(
                "scene",
                format!(
                    "{}: the physics went unstable while the objects settled",
                    scene.path.display()
                ),
            ));
        }
        if speed < SETTLED_SPEED_M_S {
            break;
        }
    }
    Ok((0..scene.scene.objects.len())
        .map(|i| world.object_pose(i))
        .collect())
}

/// The pile box's walls: height and thickness, m.
pub const PILE_WALL_HEIGHT_M: f64 = 0.3;
const PILE_WALL_THICKNESS_M: f64 = 0.01;

fn add_walls(world: &mut SimWorld, side_m: f64, table_top_m: f64) {
    use rapier3d::prelude::{ColliderBuilder, RigidBodyBuilder, Vector};
    let (h, t) = (PILE_WALL_HEIGHT_M as f32, PILE_WALL_THICKNESS_M as f32);
    let reach = side_m as f32 / 2.0 + t / 2.0;
    let z = table_top_m as f32 + h / 2.0;
    for (x, y, hx, hy) in [
        (reach, 0.0, t / 2.0, reach + t / 2.0),
        (-reach, 0.0, t / 2.0, reach + t / 2.0),
        (0.0, reach, reach + t / 2.0, t / 2.0),
        (0.0, -reach, reach + t / 2.0, t / 2.0),
    ] {
        let physics = &mut world.physics;
        let body = physics.bodies.insert(
            RigidBodyBuilder::fixed()
                .translation(Vector::new(x, y, z))
                .build(),
        );
        physics.colliders.insert_with_parent(
            ColliderBuilder::cuboid(hx, hy, h / 2.0)
                .friction(0.5)
                .build(),
            body,
            &mut physics.bodies,
        );
    }
}

/// Whether a pose is off the table of `scene` ([`crate::scene::Table::is_off`]).
pub fn off_table(scene: &LoadedScene, pose: &Isometry3<f64>) -> bool {
    scene.scene.table.is_off(&pose.translation.vector)
}

/// A rotation drawn uniformly over all orientations (Shoemake's method).
pub fn random_rotation(rng: &mut SplitMix64) -> UnitQuaternion<f64> {
    let (u1, u2, u3) = (rng.unit_f64(), rng.unit_f64(), rng.unit_f64());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// A uniform draw in `[lo, hi)`.
fn uniform(rng: &mut SplitMix64, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * rng.unit_f64()
}

/// `rotation` placed so that its bounds' centre is at (`x`, `y`) and its lowest point at `z`.
fn placed(
    object: &LibraryObject,
    rotation: UnitQuaternion<f64>,
    x: f64,
    y: f64,
    z: f64,
) -> Isometry3<f64> {
    let turned = Isometry3::from_parts(Translation3::identity(), rotation);
    let (lo, hi) = object.bounds(&turned);
    let centre = (lo + hi) / 2.0;
    Isometry3::from_parts(
        Translation3::new(x - centre.x, y - centre.y, z - lo.z),
        rotation,
    )
}

/// Isolated: the object alone, turned any way, its centre within [`ISOLATED_RADIUS_M`] of the
/// table's centre, let fall from 1 cm onto whichever face it comes to rest on.
pub fn isolated_poses(
    library: &ObjectLibrary,
    member: usize,
    rng: &mut SplitMix64,
) -> Vec<Isometry3<f64>> {
    let rotation = random_rotation(rng);
    let r = ISOLATED_RADIUS_M * rng.unit_f64().sqrt();
    let a = std::f64::consts::TAU * rng.unit_f64();
    vec![placed(
        &library.objects[member],
        rotation,
        r * a.cos(),
        r * a.sin(),
        TABLE_HEIGHT_M + 0.01,
    )]
}

/// Packed: the objects stood as generated (upright), each turned about the vertical, on a grid
/// of ceil(sqrt(n)) columns in the table's middle, neighbours [`PACKED_GAP_M`] apart (drawn per
/// gap), 1 mm above the table.
pub fn packed_poses(
    library: &ObjectLibrary,
    members: &[usize],
    rng: &mut SplitMix64,
) -> Vec<Isometry3<f64>> {
    let n = members.len();
    let columns = (n as f64).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(columns);
    let turns: Vec<UnitQuaternion<f64>> = (0..n)
        .map(|_| {
            UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                std::f64::consts::TAU * rng.unit_f64(),
            )
        })
        .collect();
    let extent = |k: usize| {
        let (lo, hi) = library.objects[members[k]]
            .bounds(&Isometry3::from_parts(Translation3::identity(), turns[k]));
        hi - lo
    };
    let mut column_width = vec![0.0f64; columns];
    let mut row_depth = vec![0.0f64; rows];
    for k in 0..n {
        let e = extent(k);
        column_width[k % columns] = column_width[k % columns].max(e.x);
        row_depth[k / columns] = row_depth[k / columns].max(e.y);
    }
    let x_gaps: Vec<f64> = (1..columns).map(|_| uniform(rng, PACKED_GAP_M)).collect();
    let y_gaps: Vec<f64> = (1..rows).map(|_| uniform(rng, PACKED_GAP_M)).collect();
    let centres = |sizes: &[f64], gaps: &[f64]| -> Vec<f64> {
        let total = sizes.iter().sum::<f64>() + gaps.iter().sum::<f64>();
        let mut at = -total / 2.0;
        sizes
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let c = at + s / 2.0;
                at += s + gaps.get(i).copied().unwrap_or(0.0);
                c
            })
            .collect()
    };
    let xs = centres(&column_width, &x_gaps);
    let ys = centres(&row_depth, &y_gaps);
    (0..n)
        .map(|k| {
            placed(
                &library.objects[members[k]],
                turns[k],
                xs[k % columns],
                ys[k / columns],
                TABLE_HEIGHT_M + 0.001,
            )
        })
        .collect()
}

/// Pile: the objects dropped one by one, turned any way, over the [`PILE_REGION_M`] square in
/// the table's middle, their lowest point [`PILE_DROP_M`] above the table (at least 1 cm above
/// the pile so far), each settled (see [`settle`]) before the next falls, inside a box of that
/// square (walls [`PILE_WALL_HEIGHT_M`] high), which is then taken away and the heap settled
/// again (as the PyBullet benchmark makes its piles: without the box, round objects roll out of
/// the camera's view). Returns the settled poses.
pub fn pile_poses(
    library: &ObjectLibrary,
    template: &LoadedScene,
    members: &[usize],
    rng: &mut SplitMix64,
) -> Result<Vec<Isometry3<f64>>> {
    let half = PILE_REGION_M / 2.0;
    let mut poses: Vec<Isometry3<f64>> = Vec::with_capacity(members.len());
    for (k, &member) in members.iter().enumerate() {
        let object = &library.objects[member];
        let rotation = random_rotation(rng);
        // The centre drawn so that the object starts inside the box where it fits.
        let (lo, hi) = object.bounds(&Isometry3::from_parts(Translation3::identity(), rotation));
        let room = |extent: f64| (half - extent / 2.0).max(0.0);
        let (rx, ry) = (room(hi.x - lo.x), room(hi.y - lo.y));
        let (x, y) = (
            uniform(rng, (-half, half)) / half * rx,
            uniform(rng, (-half, half)) / half * ry,
        );
        let drop = uniform(rng, PILE_DROP_M);
        let pile_top = (0..k)
            .map(|j| library.objects[members[j]].bounds(&poses[j]).1.z)
            .fold(TABLE_HEIGHT_M, f64::max);
        let z = (TABLE_HEIGHT_M + drop).max(pile_top + 0.01);
        poses.push(placed(object, rotation, x, y, z));
        let keep: Vec<usize> = (0..=k).collect();
        poses = settle_within(&with_objects(template, &keep, &poses), Some(PILE_REGION_M))?;
    }
    let all: Vec<usize> = (0..members.len()).collect();
    settle(&with_objects(template, &all, &poses))
}
