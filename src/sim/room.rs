//! The room around the table ([`crate::scene::Room`]) as things to draw: a floor slab whose top
//! is z = 0, four walls standing on its edges, and four legs from the floor to the underside of
//! the table's top at its corners. None of it is simulated, and only the legs cast shadows: the
//! key light's shadow map covers what casts, so leaving the room's metres of floor and wall out
//! keeps its texels small where the grasps are.

use crate::perception::snapshot::{Geometry, Instance};
use crate::scene::Scene;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rapier3d::parry::shape::Cuboid;
use rapier3d::prelude::Vector;
use std::sync::Arc;

/// The floor's and walls' thickness, m.
pub const ROOM_SLAB_M: f64 = 0.05;
/// The side of a table leg's square section, m.
pub const LEG_SIDE_M: f64 = 0.05;
/// How far in from the table's edges a leg's centre stands, m.
pub const LEG_INSET_M: f64 = 0.06;

fn rgb(c: (f64, f64, f64)) -> [f32; 3] {
    [c.0 as f32, c.1 as f32, c.2 as f32]
}

/// An axis-aligned box of `size_m` centred at `centre_m` (world), drawn in `colour`.
fn slab(
    size_m: [f64; 3],
    centre_m: [f64; 3],
    colour: [f32; 3],
    texture: crate::perception::texture::Texture,
    casts_shadow: bool,
) -> Option<Instance> {
    if !size_m.iter().all(|s| *s > 0.0) {
        return None;
    }
    let half = Vector::new(
        size_m[0] as f32 / 2.0,
        size_m[1] as f32 / 2.0,
        size_m[2] as f32 / 2.0,
    );
    let (vertices, triangles) = Cuboid::new(half).to_trimesh();
    Some(Instance {
        geometry: Arc::new(Geometry {
            vertices: vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
            triangles,
        }),
        world_from_geometry: Isometry3::from_parts(
            Translation3::new(centre_m[0], centre_m[1], centre_m[2]),
            UnitQuaternion::identity(),
        ),
        colour,
        texture,
        casts_shadow,
    })
}

/// The room's instances (none when it is not shown).
pub fn room_instances(scene: &Scene) -> Vec<Instance> {
    let room = &scene.room;
    if !room.shown {
        return Vec::new();
    }
    let (x, y) = room.size_m;
    let (h, t) = (room.wall_height_m, ROOM_SLAB_M);
    let (floor, wall) = (rgb(room.floor_colour), rgb(room.wall_colour));
    let mut out = vec![slab(
        [x + 2.0 * t, y + 2.0 * t, t],
        [0.0, 0.0, -t / 2.0],
        floor,
        room.floor_texture,
        false,
    )];
    for sign in [-1.0, 1.0] {
        out.push(slab(
            [t, y + 2.0 * t, h],
            [sign * (x + t) / 2.0, 0.0, h / 2.0],
            wall,
            room.wall_texture,
            false,
        ));
        out.push(slab(
            [x, t, h],
            [0.0, sign * (y + t) / 2.0, h / 2.0],
            wall,
            room.wall_texture,
            false,
        ));
    }
    let table = &scene.table;
    let leg_top = table.height_m - table.thickness_m;
    let reach = |side: f64| (side / 2.0 - LEG_INSET_M).max(0.0);
    for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        out.push(slab(
            [LEG_SIDE_M, LEG_SIDE_M, leg_top],
            [
                sx * reach(table.size_m.0),
                sy * reach(table.size_m.1),
                leg_top / 2.0,
            ],
            rgb(table.colour),
            table.texture,
            true,
        ));
    }
    out.into_iter().flatten().collect()
}
