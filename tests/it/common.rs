//! Helpers shared by the integration tests: small Cornell-layout datasets written into temporary
//! folders, and the bundled real samples.

use simgrasp::Grasp5;
use simgrasp::cornell::format_rectangles;
use std::path::{Path, PathBuf};

/// The real Cornell samples copied into tests/data (pcd0100, pcd0132, pcd0154, pcd0165).
pub fn bundled_samples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cornell")
}

/// Writes a plain grey `width` x `height` PNG.
pub fn write_png(path: &Path, width: u32, height: u32) {
    image::RgbImage::from_pixel(width, height, image::Rgb([120, 120, 120]))
        .save(path)
        .unwrap();
}

/// Writes one image of a synthetic dataset: a grey r.png, cpos with `positives`, an empty cneg,
/// and a flat d.tiff at 1 m.
pub fn write_sample(dir: &Path, id: u32, width: u32, height: u32, positives: &[Grasp5]) {
    write_png(&dir.join(format!("pcd{id:04}r.png")), width, height);
    std::fs::write(
        dir.join(format!("pcd{id:04}cpos.txt")),
        format_rectangles(positives),
    )
    .unwrap();
    std::fs::write(dir.join(format!("pcd{id:04}cneg.txt")), "").unwrap();
    let depth = simgrasp::DepthImage::from_vec(width, height, vec![1.0; (width * height) as usize])
        .unwrap();
    simgrasp::perception::depth_tiff::write_depth_tiff(
        &dir.join(format!("pcd{id:04}d.tiff")),
        &depth,
    )
    .unwrap();
}

/// The project's scene folder.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// How many scene files (`*.ron`) the project's scene folder holds.
pub fn scene_file_count() -> usize {
    std::fs::read_dir(scenes_dir())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "ron")
        })
        .count()
}

/// The project's gripper URDF.
pub fn gripper_urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/parallel_gripper.urdf")
}

/// The second, smaller test gripper.
pub fn small_gripper_urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/grippers/small_gripper/small_gripper.urdf")
}

/// Writes a scene with one box of side `size_m` (cube) standing on a table whose top is at
/// 0.72 m, and returns its path. `trial` is RON for the trial field's body (may be empty).
pub fn write_box_scene(
    dir: &Path,
    size_m: f64,
    mass_kg: f64,
    friction: f64,
    urdf: &Path,
    trial: &str,
) -> PathBuf {
    let text = format!(
        r#"Scene(
    name: "test_box",
    table: (size_m: (0.8, 0.8), height_m: 0.72, friction: 0.6),
    objects: [(name: "box", shape: Box(size_m: ({s}, {s}, {s})), pose: (position_m: (0.0, 0.0, {z})),
               mass_kg: {mass_kg}, friction: {friction}, colour: (0.8, 0.4, 0.2))],
    camera: (pose: LookAt(eye_m: (0.0, -0.45, 1.35), target_m: (0.0, 0.0, 0.72)),
             fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5, width: 640, height: 480, near_m: 0.1, far_m: 3.0),
    gripper: (urdf: "{urdf}"),
    trial: ({trial}),
    reference_grasps: [
        (name: "good", expected: Success, pose: (position_m: (0.0, 0.0, 0.75), rpy_rad: (3.141592653589793, 0.0, 0.0), opening_m: 0.08)),
        (name: "bad", expected: Missed, pose: (position_m: (0.2, 0.0, 0.75), rpy_rad: (3.141592653589793, 0.0, 0.0), opening_m: 0.08)),
    ],
)"#,
        s = size_m,
        z = 0.72 + size_m / 2.0,
        urdf = urdf.display(),
    );
    let path = dir.join("scene.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// A top-down grasp (approach straight down, closing along world X) with the fingertips at `z`.
pub fn top_down(x: f64, y: f64, z: f64, opening_m: f64) -> simgrasp::Pose7 {
    simgrasp::Pose7::new(
        nalgebra::Vector3::new(x, y, z),
        simgrasp::util::frames::rotation_from_rpy(std::f64::consts::PI, 0.0, 0.0),
        opening_m,
    )
}

/// Runs the `simgrasp` binary with `args` (warnings only on stderr) and waits for it.
pub fn simgrasp(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_simgrasp"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("the simgrasp binary runs")
}

/// A path as the `&str` an argument list takes (the tests' paths are UTF-8).
pub fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}
