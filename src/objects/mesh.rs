//! Triangle meshes from OBJ and STL files (object shapes in scenes, collision meshes in URDFs).

use super::obj_lines;
use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

/// An indexed triangle mesh, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// For each vertex, an id shared by every vertex at the same position (to 0.1 micrometre), so
    /// that duplicated seam vertices count as one; and the number of ids.
    pub fn position_ids(&self) -> (Vec<usize>, usize) {
        let mut merged: std::collections::HashMap<[i64; 3], usize> = Default::default();
        let ids = (self.vertices.iter())
            .map(|v| {
                let key = v.map(|c| (c * 1e7).round() as i64);
                let next = merged.len();
                *merged.entry(key).or_insert(next)
            })
            .collect();
        (ids, merged.len())
    }
}

/// Resolves a URDF mesh file name (`package://NAME/...`, `file://...` or relative) against the
/// URDF's folder: the first candidate that is a file.
pub fn resolve_mesh_path(urdf_dir: &Path, filename: &str) -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        let parent = urdf_dir.parent().unwrap_or(urdf_dir);
        vec![
            urdf_dir.join(inner),
            parent.join(inner),
            parent.join(package).join(inner),
        ]
    } else if let Some(rest) = filename.strip_prefix("file://") {
        vec![PathBuf::from(rest)]
    } else {
        vec![urdf_dir.join(filename)]
    };
    candidates.into_iter().find(|c| c.is_file())
}

fn mesh_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Mesh {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Loads an OBJ (`.obj`) or STL (`.stl`, ASCII or binary) file, scaling every coordinate by
/// `scale` (per axis). All objects of an OBJ file are merged into one mesh.
pub fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<TriangleMesh> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let mut mesh = match ext.as_str() {
        "obj" => read_obj(path)?,
        "stl" => read_stl(path)?,
        _ => {
            return Err(mesh_error(
                path,
                format!("unsupported mesh format `.{ext}`: expected .obj or .stl"),
            ));
        }
    };
    if mesh.triangles.is_empty() {
        return Err(mesh_error(path, "the mesh has no triangles"));
    }
    let n = mesh.vertices.len() as u32;
    if mesh.triangles.iter().flatten().any(|&i| i >= n) {
        return Err(mesh_error(
            path,
            "a triangle refers to a vertex that does not exist",
        ));
    }
    for v in &mut mesh.vertices {
        for k in 0..3 {
            v[k] *= scale[k];
        }
        if !v.iter().all(|c| c.is_finite()) {
            return Err(mesh_error(path, "a vertex is not finite"));
        }
    }
    check_solid(&mesh).map_err(|message| mesh_error(path, message))?;
    Ok(mesh)
}

/// The triangles of an OBJ file, every object of it.
fn read_obj(path: &Path) -> Result<TriangleMesh> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // The file's own error (missing, unreadable) rather than tobj's "open file failed".
    std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| {
        let at = std::fs::read(path)
            .ok()
            .and_then(|bytes| obj_lines::first_bad_line(&String::from_utf8_lossy(&bytes), &e));
        match at {
            Some((line, text)) => mesh_error(
                path,
                format!("line {line}: not a readable OBJ file: {e} in `{text}`"),
            ),
            None => mesh_error(path, format!("not a readable OBJ file: {e}")),
        }
    })?;
    let mut mesh = TriangleMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    for model in models {
        let base = mesh.vertices.len() as u32;
        let p = &model.mesh.positions;
        mesh.vertices.extend(
            p.chunks_exact(3)
                .map(|c| [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])]),
        );
        mesh.triangles.extend(
            model
                .mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok(mesh)
}

/// The triangles of an STL file (binary or ASCII).
fn read_stl(path: &Path) -> Result<TriangleMesh> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let stl = stl_io::read_stl(&mut file)
        .map_err(|e| mesh_error(path, format!("not a readable STL file: {e}")))?;
    Ok(TriangleMesh {
        vertices: stl
            .vertices
            .iter()
            .map(|v| [f64::from(v.0[0]), f64::from(v.0[1]), f64::from(v.0[2])])
            .collect(),
        triangles: stl
            .faces
            .iter()
            .map(|f| {
                [
                    f.vertices[0] as u32,
                    f.vertices[1] as u32,
                    f.vertices[2] as u32,
                ]
            })
            .collect(),
    })
}

/// The least triangle area that counts, m^2 (a 1.4 micrometre square).
const MIN_AREA_M2: f64 = 1e-12;
/// How far off the plane of its largest triangle some vertex must be, m.
const MIN_THICKNESS_M: f64 = 1e-6;

/// Refuses a mesh that cannot be a solid: every triangle of zero area (coincident or collinear
/// vertices, a zero scale), or every vertex in one plane (no volume).
fn check_solid(mesh: &TriangleMesh) -> std::result::Result<(), String> {
    let point = |i: u32| nalgebra::Vector3::from(mesh.vertices[i as usize]);
    let (largest, normal) = mesh
        .triangles
        .iter()
        .map(|t| {
            let cross = (point(t[1]) - point(t[0])).cross(&(point(t[2]) - point(t[0])));
            (cross.norm() / 2.0, cross, t[0])
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(area, cross, corner)| (area, (cross, corner)))
        .expect("at least one triangle");
    if largest < MIN_AREA_M2 {
        return Err(format!(
            "every triangle has zero area (coincident or collinear vertices; the largest is {largest:.1e} m^2): a mesh must bound a solid"
        ));
    }
    let (cross, corner) = normal;
    let n = cross.normalize();
    let off_plane = mesh
        .vertices
        .iter()
        .map(|v| n.dot(&(nalgebra::Vector3::from(*v) - point(corner))).abs())
        .fold(0.0, f64::max);
    if off_plane < MIN_THICKNESS_M {
        return Err(
            "all its vertices lie in one plane: the mesh bounds no volume (a flat object needs a thickness)"
                .into(),
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_that_bound_no_solid_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, text: &str| {
            let path = dir.path().join(name);
            std::fs::write(&path, text).unwrap();
            path
        };
        // Collinear vertices: two triangles of zero area.
        let line = write(
            "line.obj",
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n",
        );
        let err = load_mesh(&line, [1.0; 3]).unwrap_err().to_string();
        assert!(
            err.contains("line.obj") && err.contains("zero area"),
            "{err}"
        );
        // A square: area, but no volume.
        let square = write(
            "square.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
        );
        let err = load_mesh(&square, [1.0; 3]).unwrap_err().to_string();
        assert!(err.contains("one plane"), "{err}");
        // A tetrahedron is a solid; scaled to nothing it is not.
        let tet = write(
            "tet.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        );
        assert!(load_mesh(&tet, [1.0; 3]).is_ok());
        assert!(
            load_mesh(&tet, [0.0; 3])
                .unwrap_err()
                .to_string()
                .contains("zero area")
        );
    }

    #[test]
    fn reads_obj_and_stl_and_refuses_others() {
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("t.obj");
        std::fs::write(
            &obj,
            "v 0 0 0\nv 1 0 0\nv 0 2 0\nv 0 0 3\nf 1 2 3\nf 1 2 4\n",
        )
        .unwrap();
        let mesh = load_mesh(&obj, [0.5, 0.5, 0.5]).unwrap();
        assert_eq!(mesh.triangles.len(), 2);
        assert_eq!(
            mesh.vertices,
            [[0.0; 3], [0.5, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]]
        );
        let stl = dir.path().join("t.stl");
        std::fs::write(
            &stl,
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n",
        )
        .unwrap();
        assert_eq!(load_mesh(&stl, [1.0; 3]).unwrap().triangles.len(), 2);
        let ply = dir.path().join("t.ply");
        std::fs::write(&ply, "ply\n").unwrap();
        assert!(
            load_mesh(&ply, [1.0; 3])
                .unwrap_err()
                .to_string()
                .contains(".ply")
        );
        let empty = dir.path().join("e.obj");
        std::fs::write(&empty, "# nothing\n").unwrap();
        assert!(load_mesh(&empty, [1.0; 3]).is_err());
    }
}
