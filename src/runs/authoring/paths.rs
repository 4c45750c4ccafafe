//! Paths as a scene file writes them: relative to the scene file's folder, with `/` separators, so
//! a scene and the files it names can move together.

use crate::util::error::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// `target` relative to the folder `base` (both must exist): `../robots/parallel_gripper.urdf`.
pub fn relative_to(target: &Path, base: &Path) -> Result<PathBuf> {
    let target = std::fs::canonicalize(target).map_err(|e| Error::io(target, e))?;
    let base = std::fs::canonicalize(base).map_err(|e| Error::io(base, e))?;
    let t: Vec<Component> = target.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c.as_os_str());
    }
    Ok(out)
}

/// A path as the scene file's text spells it (`/` between components), or an error for a name
/// that is not UTF-8.
pub fn scene_text(path: &Path) -> Result<String> {
    let parts: Option<Vec<&str>> = path.components().map(|c| c.as_os_str().to_str()).collect();
    parts.map(|p| p.join("/")).ok_or_else(|| {
        Error::invalid(
            "path",
            format!(
                "{} is not UTF-8: a scene file cannot name it",
                path.display()
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_to_the_common_folder() {
        let dir = tempfile::tempdir().unwrap();
        let scenes = dir.path().join("scenes");
        let robots = dir.path().join("robots");
        std::fs::create_dir_all(&scenes).unwrap();
        std::fs::create_dir_all(robots.join("meshes")).unwrap();
        let urdf = robots.join("g.urdf");
        std::fs::write(&urdf, "").unwrap();
        let rel = relative_to(&urdf, &scenes).unwrap();
        assert_eq!(scene_text(&rel).unwrap(), "../robots/g.urdf");
        let here = scenes.join("m.obj");
        std::fs::write(&here, "").unwrap();
        assert_eq!(
            scene_text(&relative_to(&here, &scenes).unwrap()).unwrap(),
            "m.obj"
        );
    }
}
