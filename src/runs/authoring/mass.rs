//! An object's mass for `scene new`: `--mass-kg`, or `--density` times the volume of a closed,
//! consistently oriented mesh, within a scene's mass range.

use crate::objects::mesh::TriangleMesh;
use crate::util::error::{Error, Result};
use std::path::Path;

/// The density used when no mass is given, kg/m^3 (hollow household objects and solid plastic
/// lie on either side).
pub const DEFAULT_DENSITY_KG_M3: f64 = 500.0;

/// How heavy an object is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MassSpec {
    /// This mass, kg.
    Kg(f64),
    /// This density times the volume the mesh bounds, kg/m^3.
    DensityKgM3(f64),
}

impl MassSpec {
    /// From `--mass-kg` and `--density` (the mass wins; neither: [`DEFAULT_DENSITY_KG_M3`]).
    pub fn from_flags(mass_kg: Option<f64>, density_kg_m3: Option<f64>) -> Self {
        match (mass_kg, density_kg_m3) {
            (Some(m), _) => MassSpec::Kg(m),
            (None, d) => MassSpec::DensityKgM3(d.unwrap_or(DEFAULT_DENSITY_KG_M3)),
        }
    }
}

/// The object's mass: `--mass-kg` as given, or `--density` times the volume, which only a closed,
/// consistently oriented mesh has (an open one, or one with a face twice, would be weighed by a
/// guess); either within the scene's mass range, named by its flag.
pub(super) fn mass_of(
    mass: MassSpec,
    mesh_file: &Path,
    mesh: &TriangleMesh,
    volume_m3: f64,
) -> Result<f64> {
    let range = crate::scene::limit("objects[].mass_kg");
    let (mass_kg, flag) = match mass {
        MassSpec::Kg(m) => (m, "--mass-kg"),
        MassSpec::DensityKgM3(d) => {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::invalid(
                    "--density",
                    format!("must be positive, found {d}"),
                ));
            }
            if let Some(why) = crate::objects::check_closed(&welded(mesh)) {
                return Err(Error::Mesh {
                    path: mesh_file.to_path_buf(),
                    message: format!(
                        "is not a closed, consistently oriented surface ({why}), so it has no volume to weigh: give --mass-kg"
                    ),
                });
            }
            (d * volume_m3, "--density")
        }
    };
    if !range.admits(mass_kg) {
        return Err(Error::invalid(
            flag,
            format!(
                "the mass would be {mass_kg:.4} kg, outside the {} kg a scene object may weigh",
                range.describe()
            ),
        ));
    }
    Ok(mass_kg)
}

/// `mesh` with vertices at identical positions merged into one (an OBJ may repeat them).
fn welded(mesh: &TriangleMesh) -> TriangleMesh {
    let mut index: std::collections::HashMap<[u64; 3], u32> = Default::default();
    let mut vertices = Vec::new();
    let remap: Vec<u32> = (mesh.vertices.iter())
        .map(|v| {
            *index.entry(v.map(f64::to_bits)).or_insert_with(|| {
                vertices.push(*v);
                vertices.len() as u32 - 1
            })
        })
        .collect();
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .collect();
    TriangleMesh {
        vertices,
        triangles,
    }
}
