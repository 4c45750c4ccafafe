//! Reading a scene file and checking it: a syntax error names the line and column; a value that
//! parses but cannot be right names the field and the reason (mass <= 0, a mesh file missing, the
//! camera looking away from the table, two reference grasps with one name...).

use super::schema::{CameraSpec, Scene, View};
use crate::perception::camera::Camera;
use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

use super::checks::*;

/// A scene read from a file and checked, with its paths resolved.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The scene file.
    pub path: PathBuf,
    /// What the file says.
    pub scene: Scene,
    /// The view it is rendered from.
    pub view: View,
    /// The camera of that view, built from its pose and intrinsics.
    pub camera: Camera,
    /// The gripper URDF, resolved against the scene file's folder.
    pub gripper_urdf: PathBuf,
    /// Each object's mesh file, resolved, and its scale (None for primitives), parallel to
    /// `scene.objects`; a `Urdf` object's is its collision mesh.
    pub meshes: Vec<Option<MeshFile>>,
}

/// Checks a parsed scene and selects its `top` view; `path` names errors and anchors relative
/// paths.
pub fn check_scene(path: &Path, scene: Scene) -> Result<LoadedScene> {
    check_scene_in_view(path, scene, View::Top)
}

/// Checks a parsed scene and selects `view`; `path` names errors and anchors relative paths.
pub fn check_scene_in_view(path: &Path, mut scene: Scene, view: View) -> Result<LoadedScene> {
    let dir = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let c = Checks { path };
    check_table(&c, &scene.table)?;
    check_room(&c, &scene.room, &scene.table)?;
    check_lighting(&c, &scene.lighting)?;
    let meshes = check_objects(&c, &dir, &mut scene)?;
    let views = check_views(&c, &scene)?;
    let gripper_urdf = dir.join(&scene.gripper.urdf);
    c.file(&gripper_urdf, "gripper.urdf", "URDF")?;
    check_trial(&c, &scene.trial, scene.objects.len())?;
    check_references(&c, &scene)?;
    let Some(spec) = scene.view_spec(view) else {
        return Err(Error::invalid(
            "view",
            format!(
                "{} has no `{view}` view; its views: {} (add `cameras: {{top: (...), tilted: (...)}}` for both)",
                path.display(),
                views
                    .iter()
                    .map(|v| v.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    };
    let camera = build_camera(path, &scene.table, view.field(scene.camera.is_some()), spec)?;
    Ok(LoadedScene {
        path: path.to_path_buf(),
        scene,
        view,
        camera,
        gripper_urdf,
        meshes,
    })
}

/// Parses scene text; `path` names errors and anchors relative paths.
pub fn parse_scene(text: &str, path: &Path) -> Result<LoadedScene> {
    // `implicit_some`: `camera: (...)` and `closing_effort_n: 2.5` need no `Some(...)` around them
    // (an explicit `Some(...)` still reads).
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let scene: Scene = options.from_str(text).map_err(|e| Error::Syntax {
        path: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })?;
    check_scene(path, scene)
}

/// Reads and checks a scene file.
pub fn load_scene(path: &Path) -> Result<LoadedScene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_scene(&text, path)
}

impl Scene {
    /// The views the scene has, `top` first.
    pub fn views(&self) -> Vec<View> {
        if self.camera.is_some() {
            vec![View::Top]
        } else {
            self.cameras.keys().copied().collect()
        }
    }

    /// The camera of a view, if the scene has it.
    pub fn view_spec(&self, view: View) -> Option<&CameraSpec> {
        match (&self.camera, view) {
            (Some(c), View::Top) => Some(c),
            (Some(_), _) => None,
            (None, v) => self.cameras.get(&v),
        }
    }

    /// The camera of a view, mutable (for perturbations).
    pub fn view_spec_mut(&mut self, view: View) -> Option<&mut CameraSpec> {
        match (&mut self.camera, view) {
            (Some(c), View::Top) => Some(c),
            (Some(_), _) => None,
            (None, v) => self.cameras.get_mut(&v),
        }
    }
}

impl LoadedScene {
    /// A fingerprint of what a trial in this scene depends on: FNV-1a over the scene as loaded
    /// (table, objects, cameras, gripper path, trial settings; the reference grasps left out) and
    /// the bytes of its object meshes, as hex. Editing any of them changes it; the gripper has its
    /// own ([`crate::gripper::content_hash`]).
    pub fn content_hash(&self) -> Result<String> {
        let scene = Scene {
            reference_grasps: Vec::new(),
            ..self.scene.clone()
        };
        let mut bytes = serde_json::to_vec(&scene)
            .map_err(|e| Error::serialise(self.path.display().to_string(), e))?;
        for mesh in self.meshes.iter().flatten() {
            let path = &mesh.path;
            bytes.extend(std::fs::read(path).map_err(|e| Error::io(path, e))?);
        }
        Ok(format!("{:016x}", crate::util::rng::fnv1a(bytes)))
    }

    /// The same scene seen from another of its views (an error naming the views it has when it
    /// lacks that one).
    pub fn with_view(&self, view: View) -> Result<LoadedScene> {
        if view == self.view {
            return Ok(self.clone());
        }
        let mut viewed = check_scene_in_view(&self.path, self.scene.clone(), view)?;
        viewed.gripper_urdf = self.gripper_urdf.clone();
        Ok(viewed)
    }

    /// The same scene with another gripper (`--gripper`): its trials, and the settings hash of
    /// their records ([`crate::gripper::content_hash`]), use `urdf` instead of the scene
    /// file's. The scene's own content hash is the file's, unchanged.
    pub fn with_gripper(&self, urdf: &Path) -> LoadedScene {
        LoadedScene {
            gripper_urdf: urdf.to_path_buf(),
            ..self.clone()
        }
    }

    /// This scene with `scene`'s lights, surfaces, room and selected view's camera (what a
    /// picture of it depends on and physics does not), checked as a scene file's are; its objects'
    /// poses are taken as they are, not checked again (a settled table state may rest a hair below
    /// the table top).
    pub fn restyled(&self, scene: Scene) -> Result<LoadedScene> {
        let c = Checks { path: &self.path };
        check_table(&c, &scene.table)?;
        check_room(&c, &scene.room, &scene.table)?;
        check_lighting(&c, &scene.lighting)?;
        for (index, object) in scene.objects.iter().enumerate() {
            let (r, g, b) = object.colour;
            let field = format!("objects[{index}]");
            c.limited_all(&[r, g, b], "objects[].colour", &format!("{field}.colour"))?;
            c.texture(
                &object.texture,
                "objects[].texture",
                &format!("{field}.texture"),
            )?;
        }
        let spec = scene.view_spec(self.view).ok_or_else(|| {
            Error::invalid("view", format!("the scene has no `{}` view", self.view))
        })?;
        let camera = build_camera(
            &self.path,
            &scene.table,
            self.view.field(scene.camera.is_some()),
            spec,
        )?;
        Ok(LoadedScene {
            scene,
            camera,
            ..self.clone()
        })
    }

    /// The camera settings of the selected view.
    pub fn camera_spec(&self) -> &CameraSpec {
        self.scene
            .view_spec(self.view)
            .expect("a loaded scene has its selected view")
    }

    /// The selected view's clip range.
    pub fn clip(&self) -> crate::perception::render::ClipRange {
        let c = self.camera_spec();
        crate::perception::render::ClipRange {
            near_m: c.near_m,
            far_m: c.far_m,
        }
    }

    /// A reference grasp by name, or an error listing the names there are.
    pub fn reference(&self, name: &str) -> Result<&super::schema::ReferenceGrasp> {
        self.scene
            .reference_grasps
            .iter()
            .find(|g| g.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self
                    .scene
                    .reference_grasps
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect();
                Error::invalid(
                    "reference",
                    format!(
                        "{} has no reference grasp `{name}`; it has: {}",
                        self.path.display(),
                        names.join(", ")
                    ),
                )
            })
    }
}

/// Every scene file (`*.ron`) of a folder, sorted by file name, loaded and checked; a scene file
/// given instead of a folder is the library of that one scene.
pub fn load_scene_dir(dir: &Path) -> Result<Vec<LoadedScene>> {
    let scenes: Vec<LoadedScene> = scene_files(dir)?
        .iter()
        .map(|p| load_scene(p))
        .collect::<Result<_>>()?;
    let named: Vec<(&str, &Path)> = scenes
        .iter()
        .map(|s| (s.scene.name.as_str(), s.path.as_path()))
        .collect();
    check_unique_names(&named)?;
    Ok(scenes)
}

/// Refuses two scenes of one library with one `name:` (results, reports and merges key trials
/// by it), naming both files.
pub fn check_unique_names(scenes: &[(&str, &Path)]) -> Result<()> {
    for (i, (name, path)) in scenes.iter().enumerate() {
        if let Some((_, first)) = scenes[..i].iter().find(|(other, _)| other == name) {
            return Err(Error::field(
                *path,
                "name",
                format!(
                    "`{name}` is also the name of {}: the scenes of one library need distinct names (results are keyed by them)",
                    first.display()
                ),
            ));
        }
    }
    Ok(())
}

/// The scene files a path names: itself when it is a file, else the folder's `*.ron` files,
/// sorted (a folder without any is an error).
pub fn scene_files(path: &Path) -> Result<Vec<PathBuf>> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut paths: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| Error::io(path, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(Error::dataset(
            path,
            "no scene files (*.ron) in this folder",
        ));
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snake_case_names() {
        assert!(is_snake_case("top_down_2"));
        assert!(!is_snake_case("TopDown"));
        assert!(!is_snake_case("2_fingers"));
        assert!(!is_snake_case(""));
        assert!(!is_snake_case("with-dash"));
    }
}
