//! The figures that choose the mesh decomposition (`simgrasp::sim::DECOMPOSITION`,
//! docs/results.md#decomposition): for every mesh given (OBJ files, or folders of them), each
//! method's parts, volumes, the two one-sided distances, the cavity test and the time it took,
//! a markdown row each, and a summary per method. A generated object's `NAME.json` beside its
//! mesh says whether it is hollow: the cavity test is expected to hold the ball exactly then.
//!
//! ```sh
//! cargo run --release --example decomposition_figures -- scenes/meshes out/objects100
//! ```

use simgrasp::sim::{BallRest, Decomposition, decomposition_quality};
use std::path::{Path, PathBuf};
use std::time::Instant;

const METHODS: [(&str, Decomposition); 4] = [
    ("shell", Decomposition::Shell),
    ("merged shell", Decomposition::MergedShell),
    (
        "vhacd 64/0.01",
        Decomposition::Vhacd {
            resolution: 64,
            concavity: 0.01,
        },
    ),
    (
        "vhacd 128/0.0025",
        Decomposition::Vhacd {
            resolution: 128,
            concavity: 0.0025,
        },
    ),
];

/// Every OBJ file `arg` names: itself, or a folder's, sorted.
fn meshes(arg: &str) -> anyhow::Result<Vec<PathBuf>> {
    let path = Path::new(arg);
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut found: Vec<PathBuf> = std::fs::read_dir(path)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    found.sort();
    Ok(found)
}

/// The generated object's `hollow` flag from its JSON beside the mesh, if there is one.
fn hollow(mesh: &Path) -> Option<bool> {
    let text = std::fs::read_to_string(mesh.with_extension("json")).ok()?;
    serde_json::from_str::<serde_json::Value>(&text).ok()?["hollow"].as_bool()
}

#[derive(Default)]
struct Totals {
    meshes: usize,
    parts: usize,
    seconds: f64,
    worst_reach_m: f64,
    outside_fraction_max: f64,
    cavity_expected: usize,
    cavity_kept: usize,
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(
        !args.is_empty(),
        "usage: decomposition_figures MESH_OR_DIR..."
    );
    let mut all = Vec::new();
    for a in &args {
        all.extend(meshes(a)?);
    }
    let mut totals: Vec<Totals> = METHODS.iter().map(|_| Totals::default()).collect();
    println!(
        "| mesh | hollow | method | parts | unsound | closed | volume (mesh) cm^3 | on the grid cm^3 | parts' union cm^3 | out of the solid cm^3 | reach out mm | uncovered mm | ball | below top mm | s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for path in &all {
        let mesh = simgrasp::objects::mesh::load_mesh(path, [1.0; 3])?;
        let hollow = hollow(path);
        for ((name, method), total) in METHODS.iter().zip(&mut totals) {
            let started = Instant::now();
            let q = decomposition_quality(&mesh, *method);
            let seconds = started.elapsed().as_secs_f64();
            let cm3 = |v: f64| v * 1e6;
            println!(
                "| {} | {} | {name} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:?} | {:.1} | {seconds:.2} |",
                path.file_name().unwrap_or_default().to_string_lossy(),
                hollow.map_or("-".to_string(), |h| h.to_string()),
                q.parts,
                q.unsound_parts,
                q.closed,
                cm3(q.mesh_volume_m3),
                cm3(q.solid_grid_m3),
                cm3(q.parts_volume_m3),
                cm3(q.outside_volume_m3),
                q.reach_out_m * 1e3,
                q.uncovered_m * 1e3,
                q.ball,
                q.ball_below_top_m * 1e3,
            );
            total.meshes += 1;
            total.parts += q.parts;
            total.seconds += seconds;
            total.worst_reach_m = total.worst_reach_m.max(q.reach_out_m);
            if q.mesh_volume_m3 > 0.0 {
                total.outside_fraction_max = total
                    .outside_fraction_max
                    .max(q.outside_volume_m3 / q.mesh_volume_m3);
            }
            if hollow == Some(true) {
                total.cavity_expected += 1;
                total.cavity_kept += usize::from(q.ball == BallRest::Inside);
            }
        }
    }
    println!();
    println!(
        "| method | meshes | parts (mean) | worst reach out mm | most volume out of the solid | hollow ones holding the ball | s (all) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for ((name, _), t) in METHODS.iter().zip(&totals) {
        println!(
            "| {name} | {} | {:.1} | {:.2} | {:.1}% | {} of {} | {:.1} |",
            t.meshes,
            t.parts as f64 / t.meshes.max(1) as f64,
            t.worst_reach_m * 1e3,
            t.outside_fraction_max * 100.0,
            t.cavity_kept,
            t.cavity_expected,
            t.seconds
        );
    }
    Ok(())
}
