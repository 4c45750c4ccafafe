//! A user's own objects: `scene new` from a mesh, single-link object URDFs, scenes without
//! reference grasps, and `scene ceiling-refs`.

use crate::common::{path, scenes_dir, simgrasp};
use simgrasp::scene::{Shape, load_scene};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(rel)
}

fn gripper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/parallel_gripper.urdf")
}

/// Pixels of `rgbd` more than 5 mm above the table, and how many lie in the image's central
/// half (the middle 50% of rows and of columns).
fn object_pixels(scene: &simgrasp::scene::LoadedScene) -> (usize, usize) {
    let rgbd = simgrasp::sim::capture::render_settled(scene).unwrap();
    let heights = simgrasp::grasp::candidates::heights_above(&rgbd, scene.scene.table.height_m);
    let (w, h) = (rgbd.depth.width() as usize, rgbd.depth.height() as usize);
    let mut all = 0;
    let mut central = 0;
    for (i, height) in heights.iter().enumerate() {
        if *height > 0.005 {
            all += 1;
            let (x, y) = (i % w, i / w);
            if (w / 4..3 * w / 4).contains(&x) && (h / 4..3 * h / 4).contains(&y) {
                central += 1;
            }
        }
    }
    (all, central)
}

#[test]
fn scene_new_lays_a_mesh_on_its_most_stable_face_framed_in_both_views() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scenes/driver.ron");
    let run = simgrasp(&[
        "scene",
        "new",
        "--mesh",
        path(&scenes_dir().join("meshes/screwdriver.obj")),
        "--mass-kg",
        "0.1",
        "--gripper",
        path(&gripper()),
        "--out",
        path(&out),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let scene = load_scene(&out).unwrap();
    let object = &scene.scene.objects[0];
    assert_eq!(object.mass_kg, 0.1);
    assert!(
        matches!(&object.shape, Shape::Mesh { path, .. } if path.ends_with("scenes/meshes/screwdriver.obj") && path.starts_with("..")),
        "{:?}",
        object.shape
    );
    // The file stands the screwdriver on end (200 mm along Z); lying down is far more stable:
    // its height is then the hexagonal handle's, 24.2 mm across flats to 28 mm across corners.
    let world = simgrasp::sim::SimWorld::build(&scene).unwrap();
    let start = world.object_pose(0);
    let mesh =
        simgrasp::objects::mesh::load_mesh(&scenes_dir().join("meshes/screwdriver.obj"), [1.0; 3])
            .unwrap();
    let zs: Vec<f64> = mesh
        .vertices
        .iter()
        .map(|v| (start * nalgebra::Point3::from(*v)).z)
        .collect();
    let height =
        zs.iter().cloned().fold(f64::MIN, f64::max) - zs.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        (0.0242..=0.0281).contains(&height),
        "lying down: {height} m tall"
    );
    // It rests on the table: its lowest point within a millimetre of the top (contacts sink a
    // little), and settling moves it less than 5 mm.
    let lowest = zs.iter().cloned().fold(f64::MAX, f64::min);
    assert!((lowest - 0.72).abs() < 0.001, "lowest point at {lowest}");
    let mut world = world;
    world.run_for(2.0);
    let moved = (world.object_pose(0).translation.vector - start.translation.vector).norm();
    assert!(moved < 0.005, "moved {moved} m while settling");
    // Both views see it in the middle of the image.
    for view in scene.scene.views() {
        let (all, central) = object_pixels(&scene.with_view(view).unwrap());
        assert!(all > 200, "{view}: {all} object pixels");
        assert!(
            central as f64 >= 0.9 * all as f64,
            "{view}: {central} of {all} central"
        );
    }
    // What it wrote passes `check` without warnings, and has no reference grasps.
    assert!(
        simgrasp::runs::check::check_scene_file(&out)
            .unwrap()
            .warnings
            .is_empty()
    );
    assert!(scene.scene.reference_grasps.is_empty());
    assert!(
        stdout.contains("wrote") && stdout.contains("0 warning(s)"),
        "{stdout}"
    );
}

#[test]
fn scene_new_warns_about_a_mesh_in_millimetres_and_weighs_by_density() {
    let dir = tempfile::tempdir().unwrap();
    // The box mesh scaled to millimetres: 1000 times too big if read as metres.
    let mm = dir.path().join("cube_mm.obj");
    let text = "v 0 0 0\nv 40 0 0\nv 40 40 0\nv 0 40 0\nv 0 0 40\nv 40 0 40\nv 40 40 40\nv 0 40 40\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
    std::fs::write(&mm, text).unwrap();
    let config = |size, mass| simgrasp::runs::authoring::NewSceneConfig {
        name: "cube".into(),
        objects: vec![simgrasp::runs::authoring::NewObject {
            mesh: mm.clone(),
            size,
            mass,
            friction: 0.6,
        }],
        gripper_urdf: gripper(),
        out: dir.path().join("cube.ron"),
    };
    let made = simgrasp::runs::authoring::new_scene(&config(
        simgrasp::runs::authoring::MeshSize::Scale(0.001),
        simgrasp::runs::authoring::MassSpec::DensityKgM3(1000.0),
    ))
    .unwrap();
    assert!(made.warnings.is_empty(), "{:?}", made.warnings);
    // A 40 mm water cube: 64 cm^3, 64 g.
    let placed = &made.objects[0];
    assert!(
        (placed.volume_m3 - 64e-6).abs() < 1e-9,
        "{}",
        placed.volume_m3
    );
    assert!((placed.mass_kg - 0.064).abs() < 1e-6);
    // Read at a twentieth it is 2 m across: placed, and warned.
    let made = simgrasp::runs::authoring::new_scene(&config(
        simgrasp::runs::authoring::MeshSize::Scale(0.05),
        simgrasp::runs::authoring::MassSpec::Kg(1.0),
    ))
    .unwrap();
    assert!(
        made.warnings
            .iter()
            .any(|w| w.contains("is 2.000 m across") && w.contains("--scale 0.001")),
        "{:?}",
        made.warnings
    );
    // Read as metres it is 40 m across, beyond what a scene may hold: refused, naming the unit
    // mistake (not, later, the camera that could not frame it).
    let err = simgrasp::runs::authoring::new_scene(&config(
        simgrasp::runs::authoring::MeshSize::Scale(1.0),
        simgrasp::runs::authoring::MassSpec::Kg(1.0),
    ))
    .unwrap_err();
    assert!(err.is_user_input());
    let err = err.to_string();
    assert!(
        err.contains("is 40.000 m across, more than the 10 m") && err.contains("--scale 0.001"),
        "{err}"
    );
    // Issue 49, case 8: at a hundred-thousandth it is 0.4 mm across (and was weighed).
    let refused = |size, mass| {
        let err = simgrasp::runs::authoring::new_scene(&config(size, mass)).unwrap_err();
        assert!(err.is_user_input(), "{err}");
        err.to_string()
    };
    use simgrasp::runs::authoring::{MassSpec, MeshSize};
    let err = refused(MeshSize::Scale(0.00001), MassSpec::Kg(1.0));
    assert!(
        err.contains("--scale: ") && err.contains("0.4000 mm across, less than the 1 mm"),
        "{err}"
    );
    // An open box (its top face gone) or one with a face twice has no volume to weigh by density;
    // with --mass-kg it is placed.
    let faces: Vec<&str> = text.lines().filter(|l| l.starts_with('f')).collect();
    let vertices: String = text
        .lines()
        .filter(|l| l.starts_with('v'))
        .map(|l| format!("{l}\n"))
        .collect();
    for (what, kept) in [
        ("open", faces[..faces.len() - 2].to_vec()),
        ("doubled", [faces.clone(), vec![faces[0]]].concat()),
    ] {
        std::fs::write(&mm, format!("{vertices}{}\n", kept.join("\n"))).unwrap();
        let err = refused(MeshSize::Scale(0.001), MassSpec::DensityKgM3(1000.0));
        assert!(
            err.contains("cube_mm.obj: is not a closed, consistently oriented surface")
                && err.contains("give --mass-kg"),
            "{what}: {err}"
        );
    }
    std::fs::write(&mm, text).unwrap();
    // Case 14: a bad mass, density or friction is named by its flag, not by a field of the file
    // the user never wrote.
    let err = refused(MeshSize::Scale(0.001), MassSpec::Kg(0.0));
    assert!(
        err.starts_with("--mass-kg: the mass would be 0.0000 kg, outside the (0, 1000] kg"),
        "{err}"
    );
    let err = refused(MeshSize::Scale(0.001), MassSpec::DensityKgM3(1e9));
    assert!(
        err.starts_with("--density: the mass would be ") && err.contains(" kg, outside"),
        "{err}"
    );
    let mut bad_friction = config(MeshSize::Scale(0.001), MassSpec::Kg(1.0));
    bad_friction.objects[0].friction = -1.0;
    let err = simgrasp::runs::authoring::new_scene(&bad_friction)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("--friction: -1 is not in [0, 10]"), "{err}");
}

#[test]
fn an_object_urdf_gives_its_mesh_mass_friction_and_colour() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = data("objects/screwdriver/screwdriver.urdf");
    let scene_path = dir.path().join("urdf_object.ron");
    let text = format!(
        r#"Scene(
    name: "urdf_object",
    table: (size_m: (0.8, 0.8), height_m: 0.72, friction: 0.6),
    objects: [(name: "driver", shape: Urdf(path: "{}"),
               pose: (position_m: (0.0, 0.0, 0.734), rpy_rad: (0.0, 1.570796, 0.0)))],
    camera: (pose: LookAt(eye_m: (0.0, 0.0, 1.32), target_m: (0.0, 0.0, 0.72), up: (0.0, 1.0, 0.0)),
             fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5, width: 640, height: 480, near_m: 0.1, far_m: 3.0),
    gripper: (urdf: "{}"),
)"#,
        urdf.display(),
        gripper().display()
    );
    std::fs::write(&scene_path, &text).unwrap();
    let scene = load_scene(&scene_path).unwrap();
    let o = &scene.scene.objects[0];
    assert_eq!((o.mass_kg, o.friction), (0.085, 0.45));
    assert_eq!(o.colour, (0.8, 0.2, 0.1));
    let mesh = scene.meshes[0].as_ref().unwrap();
    assert!(mesh.path.ends_with("screwdriver/meshes/screwdriver.obj") && mesh.scale == 1.0);
    // The scene's own numbers win over the file's.
    std::fs::write(
        &scene_path,
        text.replace(
            "rpy_rad: (0.0, 1.570796, 0.0)))]",
            "rpy_rad: (0.0, 1.570796, 0.0)), mass_kg: 0.2, friction: 0.9)]",
        ),
    )
    .unwrap();
    let o = load_scene(&scene_path).unwrap().scene.objects[0].clone();
    assert_eq!((o.mass_kg, o.friction), (0.2, 0.9));
    // An articulated object URDF is refused by name.
    std::fs::write(
        &scene_path,
        text.replace(
            &urdf.display().to_string(),
            &data("objects/two_links.urdf").display().to_string(),
        ),
    )
    .unwrap();
    let err = load_scene(&scene_path).unwrap_err();
    assert!(err.is_user_input());
    let err = err.to_string();
    assert!(err.contains("two_links.urdf") && err.contains("exactly one link and no joints; this one has 2 link(s) (blade_a, blade_b) and 1 joint(s)"), "{err}");
    // A Box without a mass is told the mass is required.
    let dir2 = tempfile::tempdir().unwrap();
    let boxed = crate::common::write_box_scene(dir2.path(), 0.05, 0.2, 0.6, &gripper(), "");
    let t = std::fs::read_to_string(&boxed)
        .unwrap()
        .replace("mass_kg: 0.2, ", "");
    std::fs::write(&boxed, t).unwrap();
    let err = load_scene(&boxed).unwrap_err().to_string();
    assert!(err.contains("objects[0].mass_kg: is required"), "{err}");
}

#[test]
fn a_scene_without_references_runs_in_trial_and_batch_and_ceiling_refs_adds_a_pair() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("driver.ron");
    let run = simgrasp(&[
        "scene",
        "new",
        "--mesh",
        path(&scenes_dir().join("meshes/screwdriver.obj")),
        "--mass-kg",
        "0.1",
        "--gripper",
        path(&gripper()),
        "--out",
        path(&out),
    ]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let trial = simgrasp(&[
        "trial",
        "--scene",
        path(&out),
        "--out",
        path(&dir.path().join("t")),
    ]);
    assert_eq!(
        trial.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&trial.stderr)
    );
    let results = dir.path().join("b.jsonl");
    let batch = simgrasp(&[
        "batch",
        "--scenes",
        path(&out),
        "--trials-per-scene",
        "2",
        "--results",
        path(&results),
    ]);
    assert_eq!(
        batch.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&batch.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&results).unwrap().lines().count(),
        2
    );
    // Reference grasps found in physics, written, and then doing what they say.
    let refs = simgrasp(&["scene", "ceiling-refs", path(&out)]);
    assert_eq!(
        refs.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&refs.stderr)
    );
    let scene = load_scene(&out).unwrap();
    let names: Vec<&str> = scene
        .scene
        .reference_grasps
        .iter()
        .map(|g| g.name.as_str())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert_eq!(names[0], "ceiling_lift");
    let gripper_model = simgrasp::gripper::GripperModel::load(&scene.gripper_urdf).unwrap();
    let trial = simgrasp::sim::Trial::new(&scene, &gripper_model);
    for r in &scene.scene.reference_grasps {
        let result = trial.run(&r.pose.pose7(), None).unwrap();
        assert_eq!(result.outcome, r.expected, "{}", r.name);
    }
    // A second run refuses: the scene has references now.
    let again = simgrasp(&["scene", "ceiling-refs", path(&out)]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("already has this field"));
}
