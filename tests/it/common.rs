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

/// The four corners of a rectangle, computed here from its centre, closing angle (counter-
/// clockwise on screen, image y down) and sizes, not with `Grasp5::vertices`.
pub fn corners(g: &Grasp5) -> [(f64, f64); 4] {
    let (s, c) = g.angle_rad.sin_cos();
    let (u, v) = ((c, -s), (-s, -c));
    let (a, b) = (g.opening_px / 2.0, g.plate_px / 2.0);
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(i, j)| {
        (
            g.x_px + i * a * u.0 + j * b * v.0,
            g.y_px + i * a * u.1 + j * b * v.1,
        )
    })
}

/// Whether `p` lies in `g` (its sides included), from `p`'s coordinates along `g`'s two axes.
fn inside(g: &Grasp5, p: (f64, f64)) -> bool {
    let (s, c) = g.angle_rad.sin_cos();
    let (dx, dy) = (p.0 - g.x_px, p.1 - g.y_px);
    let along = dx * c - dy * s;
    let across = -dx * s - dy * c;
    along.abs() <= g.opening_px / 2.0 + 1e-9 && across.abs() <= g.plate_px / 2.0 + 1e-9
}

/// The Jaccard index of two rectangles computed independently of `grasp::jaccard` (which clips
/// one polygon against the other, Sutherland-Hodgman): the intersection of two convex polygons is
/// the convex hull of the corners of each inside the other and the crossings of their edges;
/// those points, sorted by angle about their mean, bound it, and the shoelace gives its area.
pub fn independent_jaccard(a: &Grasp5, b: &Grasp5) -> f64 {
    let (ca, cb) = (corners(a), corners(b));
    let mut points: Vec<(f64, f64)> = ca.iter().copied().filter(|&p| inside(b, p)).collect();
    points.extend(cb.iter().copied().filter(|&p| inside(a, p)));
    for i in 0..4 {
        let (p, r) = (
            ca[i],
            (ca[(i + 1) % 4].0 - ca[i].0, ca[(i + 1) % 4].1 - ca[i].1),
        );
        for j in 0..4 {
            let (q, s) = (
                cb[j],
                (cb[(j + 1) % 4].0 - cb[j].0, cb[(j + 1) % 4].1 - cb[j].1),
            );
            let cross = r.0 * s.1 - r.1 * s.0;
            if cross.abs() < 1e-12 {
                continue;
            }
            let (qp0, qp1) = (q.0 - p.0, q.1 - p.1);
            let t = (qp0 * s.1 - qp1 * s.0) / cross;
            let u = (qp0 * r.1 - qp1 * r.0) / cross;
            if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
                points.push((p.0 + t * r.0, p.1 + t * r.1));
            }
        }
    }
    let area = |g: &Grasp5| g.opening_px * g.plate_px;
    if points.len() < 3 {
        return 0.0;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    points.sort_by(|p, q| {
        (p.1 - my)
            .atan2(p.0 - mx)
            .total_cmp(&(q.1 - my).atan2(q.0 - mx))
    });
    let twice: f64 = (0..points.len())
        .map(|i| {
            let (p, q) = (points[i], points[(i + 1) % points.len()]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum();
    let inter = twice.abs() / 2.0;
    inter / (area(a) + area(b) - inter)
}

/// The difference of two closing angles modulo a half turn (a parallel grasp turned by pi is the
/// same grasp), degrees in [0, 90], computed here.
pub fn independent_angle_diff_deg(a_rad: f64, b_rad: f64) -> f64 {
    let d = (a_rad - b_rad).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d).to_degrees()
}

/// The Cornell rectangle metric's hit (Jiang et al. 2011) computed here: some positive with a
/// Jaccard index above 0.25 and a closing angle within 30 degrees.
#[cfg(feature = "torch")] // Used by the learned predictors' tests only.
pub fn independent_hit(prediction: &Grasp5, positives: &[Grasp5]) -> bool {
    positives.iter().any(|p| {
        independent_jaccard(prediction, p) > 0.25
            && independent_angle_diff_deg(prediction.angle_rad, p.angle_rad) < 30.0
    })
}

/// A folder of symbolic links to the bundled images `ids`, with `z.txt` lines if given.
pub fn linked_subset(dir: &std::path::Path, ids: &[u32], z: Option<&str>) {
    std::fs::create_dir_all(dir).unwrap();
    for id in ids {
        for suffix in ["r.png", "cpos.txt", "cneg.txt", "d.tiff"] {
            let name = format!("pcd{id:04}{suffix}");
            std::os::unix::fs::symlink(bundled_samples().join("01").join(&name), dir.join(&name))
                .unwrap();
        }
    }
    if let Some(z) = z {
        std::fs::write(dir.join("z.txt"), z).unwrap();
    }
}
