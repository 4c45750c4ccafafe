//! `objects --scenes`: a scene per object of a generated library (`DIR/scenes/gen_NAME.ron`), each
//! made as `scene new --mesh` makes one, in parallel; and the library's decompositions, made
//! ahead so the first run does not pay for them.

use super::mass::MassSpec;
use super::new::{MeshSize, NewObject, NewSceneConfig, new_scene};
use crate::objects::Library;
use crate::util::error::Result;
use rayon::prelude::*;
use std::path::Path;

/// Writes `out/scenes/gen_NAME.ron` for each object of `library` naming `gripper` (an existing
/// one is kept: its object may have been edited); returns how many warnings the new scenes got.
/// `on_done` per object.
pub fn write_library_scenes(
    out: &Path,
    library: &Library,
    gripper: &Path,
    on_done: &(dyn Fn() + Sync),
) -> Result<usize> {
    let dir = out.join("scenes");
    crate::util::fsutil::create_dir_all(&dir)?;
    let warnings = library
        .objects
        .par_iter()
        .zip(&library.meshes)
        .map(|(meta, mesh)| {
            let name = format!("gen_{}", meta.name.replace('-', "_"));
            let path = dir.join(format!("{name}.ron"));
            if path.is_file() {
                on_done();
                return Ok(0);
            }
            let made = new_scene(&NewSceneConfig {
                name,
                objects: vec![NewObject {
                    mesh: mesh.clone(),
                    size: MeshSize::Scale(1.0),
                    mass: MassSpec::Kg(meta.mass_kg),
                    friction: meta.friction,
                }],
                gripper_urdf: gripper.to_path_buf(),
                out: path.clone(),
            })?;
            crate::util::fsutil::write_atomic(&path, made.text.as_bytes())?;
            on_done();
            Ok(made.warnings.len())
        })
        .collect::<Result<Vec<usize>>>()?;
    Ok(warnings.iter().sum())
}

/// Decomposes (and caches) every mesh of `library` at its own scale, in parallel; `on_done` per
/// mesh.
pub fn decompose_library(library: &Library, on_done: &(dyn Fn() + Sync)) -> Result<()> {
    library.meshes.par_iter().try_for_each(|mesh| {
        crate::sim::decomposed_mesh(mesh, [1.0; 3])?;
        on_done();
        Ok(())
    })
}
