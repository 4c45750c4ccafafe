//! Objects given as single-link URDF files, as PyBullet's object sets ship them (YCB, Google
//! Scanned Objects): the link's collision mesh (`package://` and relative paths resolved as for the
//! gripper), its `<inertial>` mass, its `<contact><lateral_friction>` and its visual material's
//! colour where present. The collision mesh is both simulated and rendered (the camera sees what
//! the fingers touch); the centre of mass and inertia come from the solid the mesh bounds, as for
//! mesh objects, not from `<inertial>`'s origin and tensor.
//!
//! Refused with a message naming the file: more than one link or any joint (an articulated object),
//! no collision element or more than one, a collision that is not a mesh (write a box, cylinder
//! or sphere as a scene primitive instead), a collision origin other than the link frame, a
//! non-uniform mesh scale.

use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

/// What a scene takes from an object URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfObject {
    /// The collision mesh, resolved.
    pub mesh: PathBuf,
    /// Its uniform scale (URDF `scale`, default 1).
    pub scale: f64,
    /// `<inertial><mass value>`, when it is there and > 0, kg.
    pub mass_kg: Option<f64>,
    /// `<contact><lateral_friction value>`, when it is there.
    pub friction: Option<f64>,
    /// The first visual's material colour (rgb), when it has one.
    pub colour: Option<(f64, f64, f64)>,
}

fn refuse(path: &Path, message: impl Into<String>) -> Error {
    Error::Urdf {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// `value="..."` of the first `<lateral_friction .../>` in the text.
fn lateral_friction(text: &str, path: &Path) -> Result<Option<f64>> {
    let Some(start) = text.find("<lateral_friction") else {
        return Ok(None);
    };
    let tag = &text[start..text[start..].find('>').map_or(text.len(), |e| start + e)];
    let value = tag
        .split_once("value")
        .and_then(|(_, rest)| rest.split(['"', '\'']).nth(1))
        .ok_or_else(|| refuse(path, "<lateral_friction> has no value=\"...\""))?;
    value.trim().parse::<f64>().map(Some).map_err(|_| {
        refuse(
            path,
            format!("<lateral_friction value=\"{value}\"> is not a number"),
        )
    })
}

/// The link's one collision element: a mesh in the link frame at a uniform scale; its file name
/// (as written) and scale.
fn collision_mesh(link: &urdf_rs::Link, path: &Path) -> Result<(String, f64)> {
    let [collision] = link.collision.as_slice() else {
        return Err(refuse(
            path,
            format!(
                "link `{}` has {} collision elements: an object needs exactly one, a mesh",
                link.name,
                link.collision.len()
            ),
        ));
    };
    let o = &collision.origin;
    if o.xyz.0.iter().chain(o.rpy.0.iter()).any(|v| v.abs() > 1e-9) {
        return Err(refuse(
            path,
            format!(
                "link `{}`: the collision origin (xyz {:?}, rpy {:?}) must be the link frame (move the mesh instead)",
                link.name, o.xyz.0, o.rpy.0
            ),
        ));
    }
    let urdf_rs::Geometry::Mesh { filename, scale } = &collision.geometry else {
        return Err(refuse(
            path,
            format!(
                "link `{}`: the collision geometry must be a mesh (write a box, cylinder or sphere as a scene primitive)",
                link.name
            ),
        ));
    };
    let scale = match scale {
        None => 1.0,
        Some(s) => {
            let [a, b, c] = s.0;
            if (a - b).abs() > 1e-9 || (a - c).abs() > 1e-9 || !(a.is_finite() && a > 0.0) {
                return Err(refuse(
                    path,
                    format!("mesh scale {:?} must be uniform and > 0", s.0),
                ));
            }
            a
        }
    };
    Ok((filename.clone(), scale))
}

/// Reads and checks an object URDF (see the module docs).
pub fn read_urdf_object(path: &Path) -> Result<UrdfObject> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let robot = crate::objects::urdf_text::read_urdf(&text).map_err(|e| refuse(path, e))?;
    if robot.links.len() != 1 || !robot.joints.is_empty() {
        let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        return Err(refuse(
            path,
            format!(
                "an object URDF must have exactly one link and no joints; this one has {} link(s) ({}) and {} joint(s)",
                robot.links.len(),
                names.join(", "),
                robot.joints.len()
            ),
        ));
    }
    let link = &robot.links[0];
    let (filename, scale) = collision_mesh(link, path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mesh = crate::objects::mesh::resolve_mesh_path(dir, &filename).ok_or_else(|| {
        refuse(
            path,
            format!(
                "mesh `{filename}` not found (resolved against {})",
                dir.display()
            ),
        )
    })?;
    let mass = link.inertial.mass.value;
    let colour = link
        .visual
        .first()
        .and_then(|v| v.material.as_ref())
        .and_then(|m| m.color.as_ref())
        .map(|c| c.rgba.0);
    if let Some(rgba) = colour.filter(|c| !c.iter().all(|v| (0.0..=1.0).contains(v))) {
        return Err(refuse(
            path,
            format!(
                "link `{}`: <color rgba=\"{} {} {} {}\"> must be four numbers from 0 to 1",
                link.name, rgba[0], rgba[1], rgba[2], rgba[3]
            ),
        ));
    }
    let colour = colour.map(|c| (c[0], c[1], c[2]));
    Ok(UrdfObject {
        mesh,
        scale,
        mass_kg: (mass.is_finite() && mass > 0.0).then_some(mass),
        friction: lateral_friction(&text, path)?,
        colour,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lateral_friction_is_read_from_the_contact_element() {
        let p = Path::new("o.urdf");
        let text = "<link><contact><lateral_friction value=\"0.45\"/></contact></link>";
        assert_eq!(lateral_friction(text, p).unwrap(), Some(0.45));
        assert_eq!(lateral_friction("<link/>", p).unwrap(), None);
        let err = lateral_friction("<lateral_friction value='x'/>", p).unwrap_err();
        assert!(err.to_string().contains("is not a number"), "{err}");
    }
}
