//! The renderer against the physics geometry: rendered depth equals a ray cast into the same
//! colliders within 1 mm away from silhouette edges, pixels back-project to the points the physics
//! has there, frames are deterministic, and objects are not flat silhouettes.

use crate::common::scenes_dir;
use rapier3d::prelude::{Ray, Vector};
use simgrasp::Rgbd;
use simgrasp::perception::render::Renderer;
use simgrasp::scene::{LoadedScene, View, load_scene};
use simgrasp::sim::SimWorld;

/// The scene settled, seen from its tilted view (which shows objects' sides and the table's far
/// edge).
fn settled(name: &str) -> (LoadedScene, SimWorld) {
    settled_in(name, View::Tilted)
}

fn settled_in(name: &str, view: View) -> (LoadedScene, SimWorld) {
    let scene = load_scene(&scenes_dir().join(name))
        .unwrap()
        .with_view(view)
        .unwrap();
    let mut world = SimWorld::build(&scene).unwrap();
    world.run_for(scene.scene.trial.settle_s);
    (scene, world)
}

fn render(scene: &LoadedScene, world: &SimWorld) -> Rgbd {
    let clip = scene.clip();
    Renderer::shared()
        .unwrap()
        .render(&world.snapshot(scene, &[]), &scene.camera, clip)
        .unwrap()
}

/// Distance along a local-frame ray to a Y-axis cylinder (caps included), exactly.
fn cylinder_toi(
    c: &rapier3d::parry::shape::Cylinder,
    o: nalgebra::Vector3<f64>,
    d: nalgebra::Vector3<f64>,
) -> Option<f64> {
    let (r, hh) = (f64::from(c.radius), f64::from(c.half_height));
    let mut best: Option<f64> = None;
    let mut keep = |t: f64| {
        if t > 0.0 && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    let (a, b, cc) = (
        d.x * d.x + d.z * d.z,
        2.0 * (o.x * d.x + o.z * d.z),
        o.x * o.x + o.z * o.z - r * r,
    );
    let disc = b * b - 4.0 * a * cc;
    if a > 0.0 && disc >= 0.0 {
        for t in [
            (-b - disc.sqrt()) / (2.0 * a),
            (-b + disc.sqrt()) / (2.0 * a),
        ] {
            if (o.y + t * d.y).abs() <= hh {
                keep(t);
            }
        }
    }
    for cap in [-hh, hh] {
        if d.y != 0.0 {
            let t = (cap - o.y) / d.y;
            let p = o + d * t;
            if p.x * p.x + p.z * p.z <= r * r {
                keep(t);
            }
        }
    }
    best
}

/// A collider's parts, each placed in the world and ready to be cast against exactly: parry's
/// closed-form casts for boxes and balls, a closed-form cylinder, and the faces of convex parts
/// (exact for polyhedra). parry's own cast for cylinders and convex hulls goes through GJK and was
/// measured up to 3 mm off near rims, which would test parry rather than the renderer.
enum Part {
    Cylinder(rapier3d::parry::shape::Cylinder),
    Faces(Box<rapier3d::parry::shape::TriMesh>),
    Closed(rapier3d::parry::shape::SharedShape),
}

/// Every collider of a world split into [`Part`]s once (a convex part's faces become a mesh here,
/// not once per ray).
struct Casters(Vec<Placed>);

/// A part, where it is in the world, and the collider it belongs to.
type Placed = (
    rapier3d::prelude::ColliderHandle,
    rapier3d::prelude::Pose,
    Part,
);

impl Casters {
    fn of(world: &SimWorld) -> Self {
        let mut parts = Vec::new();
        for (handle, c) in world.physics.colliders.iter() {
            Self::split(handle, c.shared_shape(), *c.position(), &mut parts);
        }
        Self(parts)
    }

    fn split(
        handle: rapier3d::prelude::ColliderHandle,
        shape: &rapier3d::parry::shape::SharedShape,
        world_from_shape: rapier3d::prelude::Pose,
        parts: &mut Vec<Placed>,
    ) {
        if let Some(compound) = shape.as_compound() {
            for (pose, part) in compound.shapes() {
                Self::split(handle, part, world_from_shape * *pose, parts);
            }
        } else if let Some(c) = shape.as_cylinder() {
            parts.push((handle, world_from_shape, Part::Cylinder(*c)));
        } else if let Some(p) = shape.as_convex_polyhedron() {
            let (v, t) = p.to_trimesh();
            let mesh = rapier3d::parry::shape::TriMesh::new(v, t).expect("a convex part's faces");
            parts.push((handle, world_from_shape, Part::Faces(Box::new(mesh))));
        } else {
            assert!(
                shape.as_cuboid().is_some() || shape.as_ball().is_some(),
                "a shape this test cannot cast exactly"
            );
            parts.push((handle, world_from_shape, Part::Closed(shape.clone())));
        }
    }

    /// Distance along a world ray to the first part hit, and its collider.
    fn first_hit(&self, ray: &Ray) -> Option<(f64, rapier3d::prelude::ColliderHandle)> {
        use rapier3d::parry::query::RayCast;
        self.0
            .iter()
            .filter_map(|(handle, world_from_part, part)| {
                let local = ray.inverse_transform_by(world_from_part);
                let t = match part {
                    Part::Cylinder(c) => {
                        let v = |p: Vector| {
                            nalgebra::Vector3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z))
                        };
                        cylinder_toi(c, v(local.origin), v(local.dir))
                    }
                    Part::Faces(mesh) => mesh.cast_local_ray(&local, 10.0, true).map(f64::from),
                    Part::Closed(shape) => shape.cast_local_ray(&local, 10.0, true).map(f64::from),
                }?;
                Some((t, *handle))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// Camera-frame Z of the first collider hit through pixel (u, v), and that collider.
fn ray_z(
    scene: &LoadedScene,
    casters: &Casters,
    u: f64,
    v: f64,
) -> Option<(f64, rapier3d::prelude::ColliderHandle)> {
    let k = &scene.camera.intrinsics;
    let dir_camera = nalgebra::Vector3::new((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).normalize();
    let dir = scene.camera.world_from_camera.rotation * dir_camera;
    let origin = scene.camera.world_from_camera.translation.vector;
    let ray = Ray::new(
        Vector::new(origin.x as f32, origin.y as f32, origin.z as f32),
        Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
    );
    casters
        .first_hit(&ray)
        .map(|(t, handle)| (t * dir_camera.z, handle))
}

fn check_depth_against_ray_casts(name: &str, view: View) {
    let (mut scene, world) = settled_in(name, view);
    // The room is drawn, not simulated: the casts see the physics alone (the room's own depth is
    // checked against its planes below).
    scene.scene.room.shown = false;
    let rgbd = render(&scene, &world);
    let compared = compare_with_ray_casts(name, &scene, &world, &rgbd);
    assert!(
        compared.pixels > 2000 && compared.object_colours.len() > 20,
        "{name}: {} pixels compared, {} on objects",
        compared.pixels,
        compared.object_colours.len()
    );
}

/// What [`compare_with_ray_casts`] compared.
struct Compared {
    pixels: usize,
    /// The pixels compared whose ray hit an object, with their colour.
    object_colours: Vec<[u8; 3]>,
}

/// Every 5th pixel's depth, away from silhouette edges, against an exact ray cast through it
/// (within 1 mm, else a panic naming the pixel).
fn compare_with_ray_casts(
    name: &str,
    scene: &LoadedScene,
    world: &SimWorld,
    rgbd: &Rgbd,
) -> Compared {
    let (w, h) = (rgbd.width(), rgbd.height());
    let (mut pixels, mut object_colours, mut worst) = (0, Vec::new(), 0.0f64);
    let objects: Vec<_> = world
        .objects
        .iter()
        .flat_map(|o| o.colliders.iter().copied())
        .collect();
    let casters = Casters::of(world);
    for v in (2..h - 2).step_by(5) {
        for u in (2..w - 2).step_by(5) {
            let d = f64::from(rgbd.depth.get(u, v));
            // Away from silhouette edges: the 5x5 neighbourhood is all hit and smooth.
            let neighbourhood: Vec<f64> = (v - 2..=v + 2)
                .flat_map(|y| (u - 2..=u + 2).map(move |x| (x, y)))
                .map(|(x, y)| f64::from(rgbd.depth.get(x, y)))
                .collect();
            if !d.is_finite()
                || neighbourhood
                    .iter()
                    .any(|n| !n.is_finite() || (n - d).abs() > 0.01)
            {
                continue;
            }
            let (z, collider) =
                ray_z(scene, &casters, f64::from(u), f64::from(v)).unwrap_or_else(|| {
                    panic!("{name}: pixel ({u}, {v}) renders {d} but the ray hits nothing")
                });
            worst = worst.max((z - d).abs());
            assert!(
                (z - d).abs() < 1e-3,
                "{name}: pixel ({u}, {v}) renders {d} m, ray cast {z} m"
            );
            pixels += 1;
            if objects.contains(&collider) {
                object_colours.push(rgbd.rgb.get_pixel(u, v).0);
            }
        }
    }
    eprintln!(
        "{name}: {pixels} pixels ({} on objects), worst difference {:.4} mm",
        object_colours.len(),
        worst * 1000.0
    );
    Compared {
        pixels,
        object_colours,
    }
}

#[test]
fn depth_agrees_with_ray_casts_for_primitives() {
    check_depth_against_ray_casts("clutter.ron", View::Tilted);
}

#[test]
fn depth_agrees_with_ray_casts_for_the_mesh_mug() {
    check_depth_against_ray_casts("mug.ron", View::Tilted);
}

#[test]
fn depth_agrees_with_ray_casts_for_the_top_view_into_the_bowl() {
    check_depth_against_ray_casts("bowl.ron", View::Top);
}

#[test]
fn pixels_back_project_to_the_physics_points() {
    let (scene, world) = settled("box.ron");
    let rgbd = render(&scene, &world);
    // The box's top face centre, as the physics has it.
    let top = world.object_pose(0) * nalgebra::Point3::new(0.0, 0.0, 0.05);
    let (u, v) = scene.camera.project_world(&top).unwrap();
    let (pu, pv) = (u.round() as u32, v.round() as u32);
    let d = f64::from(rgbd.depth.get(pu, pv));
    let back = scene
        .camera
        .back_project_world(f64::from(pu), f64::from(pv), d);
    // The pixel centre is within half a pixel of the projection: about 0.7 mm at this range.
    assert!((back.z - top.z).abs() < 1e-3, "{back:?} vs {top:?}");
    assert!((back - top).norm() < 2e-3, "{back:?} vs {top:?}");
    // And a back-projected point projects to its pixel.
    let (u2, v2) = scene.camera.project_world(&back).unwrap();
    assert!((u2 - f64::from(pu)).abs() < 1e-6 && (v2 - f64::from(pv)).abs() < 1e-6);
}

#[test]
fn frames_are_deterministic_and_not_blank() {
    let (scene, world) = settled("clutter.ron");
    let a = render(&scene, &world);
    let b = render(&scene, &world);
    assert_eq!(a.rgb.as_raw(), b.rgb.as_raw());
    let bits = |r: &Rgbd| {
        r.depth
            .as_slice()
            .iter()
            .map(|d| d.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    // The box's pixels differ from the table's.
    let top = world.object_pose(0) * nalgebra::Point3::new(0.0, 0.0, 0.05);
    let (u, v) = scene.camera.project_world(&top).unwrap();
    let object = *a.rgb.get_pixel(u.round() as u32, v.round() as u32);
    let table_point = nalgebra::Point3::new(0.0, -0.25, 0.72);
    let (tu, tv) = scene.camera.project_world(&table_point).unwrap();
    let table = *a.rgb.get_pixel(tu.round() as u32, tv.round() as u32);
    let diff: i32 = (0..3)
        .map(|c| (i32::from(object[c]) - i32::from(table[c])).abs())
        .sum();
    assert!(diff > 60, "object {object:?} vs table {table:?}");
    // Shading: the box's top and its front face differ.
    let front = world.object_pose(0) * nalgebra::Point3::new(0.0, -0.025, 0.0);
    let (fu, fv) = scene.camera.project_world(&front).unwrap();
    assert_ne!(
        *a.rgb.get_pixel(fu.round() as u32, fv.round() as u32),
        object
    );
    // Beyond the table: the room's floor, some 2.4 m along the ray (the room's own test checks
    // its depth exactly).
    assert!(a.depth.get(5, 5) > 2.0, "{}", a.depth.get(5, 5));
}

#[test]
fn renders_other_sizes_with_the_same_device() {
    // 224 px rows (896 bytes) are padded to 1024 in the readback, 640 px ones (2560) are not: the
    // depth must still agree with ray casts pixel by pixel, and the ball's pixels have its colour.
    let (mut scene, world) = settled("ball.ron");
    scene.scene.room.shown = false;
    // The 640 x 480 camera's focal length: the 224 px image is its centre, the ball about 60 px.
    let k = &mut scene.camera.intrinsics;
    *k = simgrasp::Intrinsics {
        cx: 111.5,
        cy: 111.5,
        width: 224,
        height: 224,
        ..*k
    };
    let rgbd = render(&scene, &world);
    assert_eq!((rgbd.width(), rgbd.height()), (224, 224));
    let compared = compare_with_ray_casts("ball at 224 x 224", &scene, &world, &rgbd);
    assert!(
        compared.pixels > 1000 && compared.object_colours.len() > 20,
        "{} pixels compared, {} on the ball",
        compared.pixels,
        compared.object_colours.len()
    );
    // The ball is yellow-green (blue far below red and green), the table grey (all three equal).
    let colour = scene.scene.objects[0].colour;
    assert!(colour.2 < colour.0 && colour.2 < colour.1);
    for [r, g, b] in compared.object_colours {
        assert!(b < r && b < g, "a ball pixel reads ({r}, {g}, {b})");
    }
}

/// The convex hull of `points` (x, y), counter-clockwise (Andrew's monotone chain).
fn convex_hull(mut points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    points.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Vec<(f64, f64)> = if pass == 0 {
            points.clone()
        } else {
            points.iter().rev().copied().collect()
        };
        for p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Signed distance from `p` to a counter-clockwise convex polygon: negative inside.
fn signed_distance(hull: &[(f64, f64)], p: (f64, f64)) -> f64 {
    let mut inside = f64::NEG_INFINITY;
    let mut outside: f64 = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = (ex * ex + ey * ey).sqrt();
        // Outward normal of a counter-clockwise edge: (ey, -ex).
        inside = inside.max(((p.0 - a.0) * ey - (p.1 - a.1) * ex) / len);
        let t = (((p.0 - a.0) * ex + (p.1 - a.1) * ey) / (len * len)).clamp(0.0, 1.0);
        outside = outside.min(((p.0 - a.0 - t * ex).powi(2) + (p.1 - a.1 - t * ey).powi(2)).sqrt());
    }
    if inside <= 0.0 { inside } else { outside }
}

#[test]
fn the_key_light_shadows_the_table_where_the_geometry_says_and_nowhere_else() {
    use simgrasp::perception::render::Lighting;
    let (scene, world) = settled_in("box.ron", View::Tilted);
    let snapshot = world.snapshot(&scene, &[]);
    let clip = scene.clip();
    let renderer = Renderer::shared().unwrap();
    let lighting = Lighting::default();
    let lit = renderer
        .render_lit(&snapshot, &scene.camera, clip, [0.0; 3], &lighting)
        .unwrap();
    let unshadowed = Lighting {
        shadows: false,
        ..lighting
    };
    let plain = renderer
        .render_lit(&snapshot, &scene.camera, clip, [0.0; 3], &unshadowed)
        .unwrap();
    // The table is the widest instance; the box, the other. Its shadow on the table top is the
    // hull of its vertices carried along the light to the table's plane.
    let table_top = scene.scene.table.height_m;
    let world_points =
        |i: &simgrasp::perception::snapshot::Instance| -> Vec<nalgebra::Point3<f64>> {
            i.geometry
                .vertices
                .iter()
                .map(|v| {
                    i.world_from_geometry
                        * nalgebra::Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
                })
                .collect()
        };
    let top_of = |i: &simgrasp::perception::snapshot::Instance| {
        world_points(i)
            .iter()
            .map(|p| p.z)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let table = snapshot
        .instances
        .iter()
        .find(|i| (top_of(i) - table_top).abs() < 1e-6)
        .expect("the table");
    let boxed = snapshot
        .instances
        .iter()
        .find(|i| top_of(i) > table_top + 0.05)
        .expect("the box");
    let d = lighting.key_unit();
    let shadow = convex_hull(
        world_points(boxed)
            .iter()
            .map(|v| {
                let t = (table_top - v.z) / d.z;
                (v.x + t * d.x, v.y + t * d.y)
            })
            .collect(),
    );
    // In shadow the table gets the ambient and the fill light only: its colour times that.
    let fill = lighting.fill_unit();
    let shade = lighting.ambient + lighting.fill_intensity * (-fill.z).max(0.0);
    let expected: Vec<u8> = table
        .colour
        .iter()
        .map(|c| ((f64::from(*c) * shade).clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect();
    let (mut shadowed, mut open) = (0, 0);
    let w = lit.width();
    for v in 0..lit.height() {
        for u in 0..w {
            let z = lit.depth.get(u, v);
            if !z.is_finite() {
                continue;
            }
            let p = scene
                .camera
                .back_project_world(f64::from(u), f64::from(v), f64::from(z));
            if (p.z - table_top).abs() > 1e-3 {
                continue;
            }
            let distance = signed_distance(&shadow, (p.x, p.y));
            let (a, b) = (lit.rgb.get_pixel(u, v).0, plain.rgb.get_pixel(u, v).0);
            if distance < -0.003 {
                shadowed += 1;
                for c in 0..3 {
                    assert!(
                        (i32::from(a[c]) - i32::from(expected[c])).abs() <= 1,
                        "({u}, {v}) in the shadow: {a:?}, expected {expected:?}"
                    );
                    assert!(a[c] + 40 < b[c], "({u}, {v}): {a:?} not darker than {b:?}");
                }
            } else if distance > 0.003 {
                open += 1;
                assert_eq!(a, b, "({u}, {v}) is {distance} m outside the shadow");
            }
        }
    }
    // The box is 5 cm square and 10 cm tall, so its shadow covers some cm² of visible table.
    assert!(
        shadowed > 500 && open > 100_000,
        "{shadowed} shadowed, {open} open pixels"
    );
}

#[test]
fn textures_are_seeded_change_the_colour_only_and_stay_plain_by_default() {
    use simgrasp::perception::texture::{Pattern, Texture};
    let (plain, world) = settled_in("box.ron", View::Top);
    let draw = |table: Texture| {
        let mut scene = plain.clone();
        scene.scene.table.texture = table;
        render(&scene, &world)
    };
    let base = render(&plain, &world);
    let wood = |seed| Texture {
        pattern: Pattern::Wood,
        seed,
        ..Texture::default()
    };
    let (a, b, c) = (draw(wood(1)), draw(wood(1)), draw(wood(2)));
    assert_eq!(a.rgb, b.rgb, "same seed, same bytes");
    assert_ne!(a.rgb, c.rgb, "another seed, another piece of wood");
    assert_eq!(
        draw(Texture::default()).rgb,
        base.rgb,
        "plain is the default"
    );
    let bits =
        |d: &simgrasp::DepthImage| d.as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&a.depth),
        bits(&base.depth),
        "a texture leaves depth alone"
    );
    // The table's pixels (the image's top-left quarter, away from the box): a few values
    // untextured (the highlight moves across it), several times as many textured, every pattern.
    let distinct = |im: &image::RgbImage| {
        let mut seen = std::collections::BTreeSet::new();
        for v in 0..120 {
            for u in 0..160 {
                seen.insert(im.get_pixel(u, v).0);
            }
        }
        seen.len()
    };
    let untextured = distinct(&base.rgb);
    for pattern in [
        Pattern::Noise,
        Pattern::Paper,
        Pattern::Wood,
        Pattern::Cloth,
    ] {
        let im = draw(Texture {
            pattern,
            ..Texture::default()
        });
        assert!(
            distinct(&im.rgb) >= 4 * untextured,
            "{pattern:?}: {} values against {untextured}",
            distinct(&im.rgb)
        );
    }
}

#[test]
fn the_room_floor_reads_where_the_ray_meets_it_and_hiding_the_room_brings_back_the_void() {
    let (scene, world) = settled("box.ron");
    let rgbd = render(&scene, &world);
    let mut hidden = scene.clone();
    hidden.scene.room.shown = false;
    let void = render(&hidden, &world);
    let camera = &scene.camera;
    let k = &camera.intrinsics;
    let eye = camera.world_from_camera.translation.vector;
    let table = &scene.scene.table;
    let room = &scene.scene.room;
    // Outside the table's footprint by `margin`.
    let clear_of_table = |x: f64, y: f64, margin: f64| {
        x.abs() > table.size_m.0 / 2.0 + margin || y.abs() > table.size_m.1 / 2.0 + margin
    };
    let mut floor_pixels = 0;
    for v in (0..k.height).step_by(8) {
        for u in (0..k.width).step_by(8) {
            let ray_camera = nalgebra::Vector3::new(
                (f64::from(u) - k.cx) / k.fx,
                (f64::from(v) - k.cy) / k.fy,
                1.0,
            );
            let ray = camera.world_from_camera.rotation * ray_camera;
            if ray.z >= 0.0 {
                continue;
            }
            // Where it meets the floor (z = 0); camera Z is the ray's parameter (its camera z is 1).
            let t_floor = -eye.z / ray.z;
            let at = |t: f64| eye + ray * t;
            let floor = at(t_floor);
            let inside_room = floor.x.abs() < room.size_m.0 / 2.0 - 0.05
                && floor.y.abs() < room.size_m.1 / 2.0 - 0.05;
            // Clear of the table, its legs and the box all the way down from the table top.
            let t_top = (table.height_m + 0.01 - eye.z) / ray.z;
            let clear = (0..=20).all(|i| {
                let p = at(t_top + (t_floor - t_top) * f64::from(i) / 20.0);
                clear_of_table(p.x, p.y, 0.03)
            });
            if !(inside_room && clear) {
                continue;
            }
            floor_pixels += 1;
            let read = f64::from(rgbd.depth.get(u, v));
            assert!(
                (read - t_floor).abs() < 1e-3 * t_floor,
                "({u}, {v}): {read} m against the floor's {t_floor} m"
            );
            assert!(void.depth.get(u, v).is_nan(), "({u}, {v}) without the room");
            assert_eq!(void.rgb.get_pixel(u, v).0, [0, 0, 0]);
            assert_ne!(rgbd.rgb.get_pixel(u, v).0, [0, 0, 0], "({u}, {v})");
        }
    }
    assert!(
        floor_pixels > 100,
        "{floor_pixels} floor pixels in the tilted view"
    );
}
