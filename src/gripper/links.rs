//! A URDF's links as the model holds them: collision shapes (boxes, cylinders, spheres,
//! capsules, meshes), material colours, and fixed children merged into the link they hang from.

use super::*;

fn shape_of(path: &Path, link: &str, geometry: &urdf_rs::Geometry) -> Result<CollisionShape> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let positive = |v: f64, what: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(urdf_error(
                path,
                format!("link `{link}`: collision {what} must be > 0, found {v}"),
            ))
        }
    };
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => CollisionShape::Box {
            half_m: Vector3::new(
                positive(size.0[0], "box size")? / 2.0,
                positive(size.0[1], "box size")? / 2.0,
                positive(size.0[2], "box size")? / 2.0,
            ),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => CollisionShape::Cylinder {
            radius_m: positive(*radius, "cylinder radius")?,
            length_m: positive(*length, "cylinder length")?,
        },
        urdf_rs::Geometry::Sphere { radius } => CollisionShape::Sphere {
            radius_m: positive(*radius, "sphere radius")?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => CollisionShape::Capsule {
            radius_m: positive(*radius, "capsule radius")?,
            length_m: positive(*length, "capsule length")?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let resolved = resolve_mesh_path(dir, filename).ok_or_else(|| {
                urdf_error(
                    path,
                    format!(
                        "link `{link}`: mesh `{filename}` not found (resolved against {})",
                        dir.display()
                    ),
                )
            })?;
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
            CollisionShape::Mesh(load_mesh(&resolved, scale)?)
        }
    })
}

/// The robot-level materials' colours by name.
fn material_colours(robot: &urdf_rs::Robot) -> HashMap<&str, [f32; 3]> {
    robot
        .materials
        .iter()
        .filter_map(|m| Some((m.name.as_str(), rgb_of(m.color.as_ref()?))))
        .collect()
}

fn rgb_of(c: &urdf_rs::Color) -> [f32; 3] {
    let [r, g, b, _] = c.rgba.0;
    [r, g, b].map(|v| v.clamp(0.0, 1.0) as f32)
}

/// The colour of the link's first visual with a material that has one.
fn link_colour(link: &urdf_rs::Link, materials: &HashMap<&str, [f32; 3]>) -> Option<[f32; 3]> {
    link.visual.iter().find_map(|v| {
        let m = v.material.as_ref()?;
        m.color
            .as_ref()
            .map(rgb_of)
            .or_else(|| materials.get(m.name.as_str()).copied())
    })
}

fn link_model(
    path: &Path,
    link: &urdf_rs::Link,
    materials: &HashMap<&str, [f32; 3]>,
) -> Result<LinkModel> {
    let shapes = link
        .collision
        .iter()
        .map(|c| Ok((pose(&c.origin), shape_of(path, &link.name, &c.geometry)?)))
        .collect::<Result<Vec<_>>>()?;
    let i = &link.inertial;
    let mass_kg = if i.mass.value > 0.0 {
        i.mass.value
    } else {
        0.01
    };
    let diag = Vector3::new(i.inertia.ixx, i.inertia.iyy, i.inertia.izz);
    let inertia_diag = if diag.iter().all(|v| *v > 0.0) {
        diag
    } else {
        Vector3::repeat(1e-6)
    };
    Ok(LinkModel {
        name: link.name.clone(),
        mass_kg,
        centre_of_mass: Point3::from(pose(&i.origin).translation.vector),
        inertia_diag,
        shapes,
        colour_rgb: link_colour(link, materials),
    })
}

impl CollisionShape {
    /// Points whose hull bounds the shape (box corners, or the corners of a bounding box).
    pub(super) fn hull_points(&self) -> Vec<Point3<f64>> {
        let corners = |h: Vector3<f64>| {
            let mut v = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        v.push(Point3::new(sx * h.x, sy * h.y, sz * h.z));
                    }
                }
            }
            v
        };
        match self {
            CollisionShape::Box { half_m } => corners(*half_m),
            CollisionShape::Cylinder { radius_m, length_m } => {
                corners(Vector3::new(*radius_m, *radius_m, length_m / 2.0))
            }
            CollisionShape::Sphere { radius_m } => corners(Vector3::repeat(*radius_m)),
            CollisionShape::Capsule { radius_m, length_m } => corners(Vector3::new(
                *radius_m,
                *radius_m,
                length_m / 2.0 + radius_m,
            )),
            CollisionShape::Mesh(mesh) => mesh
                .vertices
                .iter()
                .map(|v| Point3::new(v[0], v[1], v[2]))
                .collect(),
        }
    }
}

impl LinkModel {
    /// Bounding points of all collision shapes, transformed by `frame_from_link`.
    pub(super) fn points_in(&self, frame_from_link: &Isometry3<f64>) -> Vec<Point3<f64>> {
        self.shapes
            .iter()
            .flat_map(|(link_from_shape, shape)| {
                let t = frame_from_link * link_from_shape;
                shape.hull_points().into_iter().map(move |p| t * p)
            })
            .collect()
    }

    pub(super) fn merge_fixed(&mut self, link_from_child: Isometry3<f64>, child: LinkModel) {
        for (pose, shape) in child.shapes {
            self.shapes.push((link_from_child * pose, shape));
        }
        self.mass_kg += child.mass_kg;
    }
}

/// The palm's and the fingers' link models, each with the fixed links hanging off it merged in,
/// and the palm-from-tool transform of a `tool`-like fixed link when there is one.
#[allow(clippy::type_complexity)]
pub(super) fn link_models(
    robot: &urdf_rs::Robot,
    path: &Path,
    prismatic: &[&urdf_rs::Joint],
) -> Result<(LinkModel, [LinkModel; 2], Option<Isometry3<f64>>)> {
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let find = |name: &str| {
        links.get(name).copied().ok_or_else(|| {
            urdf_error(
                path,
                format!("link `{name}` is named by a joint but not defined"),
            )
        })
    };
    let materials = material_colours(robot);
    let palm_name = &prismatic[0].parent.link;
    let mut palm = link_model(path, find(palm_name)?, &materials)?;
    let mut fingers = [
        link_model(path, find(&prismatic[0].child.link)?, &materials)?,
        link_model(path, find(&prismatic[1].child.link)?, &materials)?,
    ];
    let mut palm_from_tool_link = None;
    for joint in robot
        .joints
        .iter()
        .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Fixed))
    {
        let urdf_child = find(&joint.child.link)?;
        let mut child = link_model(path, urdf_child, &materials)?;
        // A fixed child adds the mass its URDF declares: a frame-only link (the `tool` link) or
        // one without an `<inertial>` weighs nothing (the small default keeps a body of its own
        // dynamic, and a merged link is no body of its own).
        if urdf_child.inertial.mass.value <= 0.0 {
            child.mass_kg = 0.0;
        }
        let parent_from_child = pose(&joint.origin);
        if joint.parent.link == *palm_name {
            if TOOL_LINK_NAMES.contains(&child.name.as_str()) {
                palm_from_tool_link = Some(parent_from_child);
            }
            palm.merge_fixed(parent_from_child, child);
        } else if let Some(i) = (0..2).find(|&i| joint.parent.link == prismatic[i].child.link) {
            fingers[i].merge_fixed(parent_from_child, child);
        } else {
            return Err(urdf_error(
                path,
                format!(
                    "fixed joint `{}` hangs `{}` off `{}`, which is neither the palm nor a finger",
                    joint.name, joint.child.link, joint.parent.link
                ),
            ));
        }
    }
    Ok((palm, fingers, palm_from_tool_link))
}
