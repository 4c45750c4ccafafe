//! Generated objects: every kind closed and outward-facing, its volume what its construction
//! gives, the same bytes for a seed, about one in ten wide, and each a scene object that settles
//! on the table without sinking or hovering; the command line writes the library and its
//! decompositions' cache.

use crate::common::{path, simgrasp};
use simgrasp::objects::{
    Kind, LibraryConfig, check_closed, generate_library, generate_object, volume_m3,
};
use std::path::Path;

fn config(count: usize, seed: u64, kinds: &[Kind]) -> LibraryConfig {
    LibraryConfig {
        count,
        seed,
        kinds: kinds.to_vec(),
        max_opening_m: 0.10,
    }
}

#[test]
fn every_kind_is_closed_outward_and_as_big_as_drawn() {
    for kind in Kind::ALL {
        let config = config(4, 7, &[kind]);
        for index in 0..config.count {
            let object = generate_object(&config, index).unwrap();
            let meta = &object.meta;
            assert_eq!(meta.kind, kind);
            assert_eq!(check_closed(&object.mesh), None, "{}", meta.name);
            let volume = volume_m3(&object.mesh);
            assert!(volume > 0.0, "{} faces inward", meta.name);
            assert_eq!(meta.volume_m3, volume);
            assert!(
                (meta.mass_kg - meta.density_kg_m3 * volume).abs() < 1e-6,
                "{meta:?}"
            );
            // Resting on z = 0.
            let lowest = object
                .mesh
                .vertices
                .iter()
                .map(|v| v[2])
                .fold(f64::INFINITY, f64::min);
            assert!(lowest.abs() < 1e-9, "{}: lowest point {lowest}", meta.name);
            match kind {
                // Boxes: the volume is the bounding box's (its sides kept to a micrometre, so to
                // 2 parts in 10^4 on a 6 mm plate), and the width across is the short side.
                Kind::Block | Kind::Bar | Kind::Plate => {
                    let [x, y, z] = meta.size_m;
                    assert!((volume / (x * y * z) - 1.0).abs() < 2e-4, "{meta:?}");
                    assert!((y - meta.across_m).abs() < 2e-6, "{meta:?}");
                }
                // Turned solids: as wide as drawn across (the profile's largest radius, twice).
                Kind::Bottle | Kind::Cup | Kind::SprayBottle => {
                    let width = meta.size_m[1];
                    assert!((width - meta.across_m).abs() < 1e-5, "{meta:?}");
                }
                _ => {}
            }
            if meta.wide {
                assert!(meta.across_m > 0.10 && kind.can_be_wide(), "{meta:?}");
            }
        }
    }
}

#[test]
fn a_library_is_the_same_bytes_for_its_seed_and_about_a_tenth_wide() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let settings = config(120, 5, &Kind::ALL);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let first = one
        .install(|| generate_library(a.path(), &settings))
        .unwrap();
    generate_library(b.path(), &settings).unwrap();
    let files = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        let mut all: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| {
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        all.sort();
        all
    };
    let (fa, fb) = (files(a.path()), files(b.path()));
    // An OBJ and a JSON per object, and the index.
    assert_eq!(fa.len(), 2 * 120 + 1);
    assert!(fa == fb, "one seed, two libraries");
    // Wide with probability 0.1 among the kinds that come wide: within 3 standard deviations.
    let eligible = first
        .objects
        .iter()
        .filter(|o| o.kind.can_be_wide())
        .count() as f64;
    let wide = first.objects.iter().filter(|o| o.wide).count() as f64;
    let sd = (eligible * 0.1 * 0.9).sqrt();
    assert!(
        (wide - 0.1 * eligible).abs() <= 3.0 * sd,
        "{wide} wide of {eligible}"
    );
    // A wide cup or bowl cannot be closed on from any direction; a wide box not along either of
    // its sides (only diagonally, across a corner); a narrow block across its short side.
    let mut arms = [0usize; 4];
    let mut decided = 0;
    for o in &first.objects {
        let mesh = simgrasp::objects::mesh::load_mesh(&a.path().join(&o.mesh), [1.0; 3]).unwrap();
        let directions = simgrasp::objects::graspable_directions(&mesh, 0.10);
        // The figure written is its mesh file's (the same measure, on the OBJ read back).
        let fraction = directions.iter().filter(|&&d| d).count() as f64 / 36.0;
        assert_eq!(fraction, o.graspable_fraction);
        assert_eq!(o.difficulty, 1.0 - o.graspable_fraction, "{o:?}");
        // A box's directions from its exact cross-section (the mesh's X x Y bounds) instead of
        // sampled surface points: see `box_extent_m`. The samples lie on the box, so where the
        // exact rectangle fits the 9 cm the samples do; they fall short of a strip's ends by at
        // most one 2 mm spacing each, so beyond 9.4 cm they cannot fit. Between the two the
        // sampled answer is left to the sampling.
        if matches!(o.kind, Kind::Block | Kind::Bar | Kind::Plate) {
            let extent = |axis: usize| {
                let (lo, hi) = mesh
                    .vertices
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(lo, hi), v| {
                        (lo.min(v[axis]), hi.max(v[axis]))
                    });
                hi - lo
            };
            for (k, &sampled) in directions.iter().enumerate() {
                let exact = box_extent_m(extent(0), extent(1), k);
                if exact <= 0.09 {
                    assert!(sampled, "{}: direction {k}, {exact} m", o.name);
                    decided += 1;
                } else if exact > 0.094 {
                    assert!(!sampled, "{}: direction {k}, {exact} m", o.name);
                    decided += 1;
                }
            }
        }
        match o.kind {
            Kind::Cup | Kind::Bowl if o.wide => {
                arms[0] += 1;
                assert_eq!(o.difficulty, 1.0, "{o:?}")
            }
            // Direction 0 closes along X (the box's long side), 18 along Y (across).
            Kind::Block | Kind::Plate if o.wide => {
                arms[1] += 1;
                assert!(!directions[0] && !directions[18], "{o:?}")
            }
            Kind::Block | Kind::Plate => {
                arms[2] += 1;
                assert!(directions[18], "{o:?}")
            }
            _ => arms[3] += 1,
        }
    }
    // Every arm ran: seed 5's 120 objects (counted from their JSON files by a script) hold 1 wide
    // cup and no wide bowl, 1 wide block and 6 wide plates, 10 narrow blocks and 5 narrow plates,
    // and 97 others. Of the 29 boxes' 36 x 29 = 1044 directions, all but those whose exact
    // extent lies between 9 and 9.4 cm are decided that way (988, by the same script).
    assert_eq!(arms, [1, 7, 15, 97]);
    assert_eq!(decided, 988);
    // Another seed is another library; a folder holding one is refused for other settings.
    let other = generate_object(&config(120, 6, &Kind::ALL), 0).unwrap();
    assert_ne!(
        other.mesh.vertices,
        generate_object(&settings, 0).unwrap().mesh.vertices
    );
    let err = generate_library(a.path(), &config(120, 6, &Kind::ALL))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("library.json") && err.contains("other settings"),
        "{err}"
    );
    assert_eq!(
        simgrasp::objects::read_library(a.path()).unwrap(),
        first.objects
    );
}

#[test]
fn generated_objects_are_scene_objects_that_rest_on_the_table() {
    use simgrasp::runs::authoring::{MassSpec, MeshSize, NewObject, NewSceneConfig, new_scene};
    let dir = tempfile::tempdir().unwrap();
    let kinds = [
        Kind::Cup,
        Kind::Bottle,
        Kind::Block,
        Kind::Mug,
        Kind::Hammer,
        Kind::Egg,
    ];
    let library = generate_library(dir.path(), &config(kinds.len() * 2, 11, &kinds)).unwrap();
    let gripper = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/parallel_gripper.urdf");
    for (meta, mesh) in library.objects.iter().zip(&library.meshes).step_by(2) {
        let out = dir.path().join(format!("{}.ron", meta.name));
        let made = new_scene(&NewSceneConfig {
            name: format!(
                "gen_{}",
                meta.name.replace(|c: char| !c.is_ascii_alphanumeric(), "_")
            ),
            objects: vec![NewObject {
                mesh: mesh.clone(),
                size: MeshSize::Scale(1.0),
                mass: MassSpec::Kg(meta.mass_kg),
                friction: meta.friction,
            }],
            gripper_urdf: gripper.clone(),
            out: out.clone(),
        })
        .unwrap();
        std::fs::write(&out, &made.text).unwrap();
        let scene = simgrasp::scene::load_scene(&out).unwrap();
        let mut world = simgrasp::sim::SimWorld::build(&scene).unwrap();
        world.run_for(scene.scene.trial.settle_s);
        // Settled: its lowest point on the table top (within the contacts' 2 mm), at rest.
        let pose = world.object_pose(0);
        let mesh = simgrasp::objects::mesh::load_mesh(mesh, [1.0; 3]).unwrap();
        let lowest = mesh
            .vertices
            .iter()
            .map(|v| (pose * nalgebra::Point3::from(*v)).z)
            .fold(f64::INFINITY, f64::min);
        let top = scene.scene.table.height_m;
        assert!(
            (lowest - top).abs() < 0.002,
            "{}: lowest point {lowest} on a table at {top}",
            meta.name
        );
        assert!(
            world.max_object_speed() < 0.01,
            "{} still moving",
            meta.name
        );
    }
}

#[test]
fn the_command_line_writes_the_library_and_caches_its_decompositions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lib");
    let run = simgrasp(&[
        "objects",
        "--out",
        path(&out),
        "--count",
        "6",
        "--seed",
        "2",
        "--kinds",
        "revolution,hammer",
        "--scenes",
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.starts_with("6 objects in"), "{stdout}");
    let objects = simgrasp::objects::read_library(&out).unwrap();
    let allowed = [
        Kind::Bottle,
        Kind::Cup,
        Kind::Vase,
        Kind::Bowl,
        Kind::Hammer,
    ];
    assert!(
        objects.iter().all(|o| allowed.contains(&o.kind)),
        "{objects:?}"
    );
    // Each mesh has its decomposition beside it, under the key of its bytes.
    for o in &objects {
        let mesh = out.join(&o.mesh);
        let cached = simgrasp::sim::decomposition_cache_file(&mesh, [1.0; 3]).unwrap();
        assert!(cached.is_file(), "{}", cached.display());
        assert!(
            simgrasp::sim::cached_decomposition(&mesh, [1.0; 3])
                .unwrap()
                .is_some()
        );
    }
    // A scene per object, which `batch` takes as it takes scenes/: one trial each.
    let results = dir.path().join("r.jsonl");
    let json = dir.path().join("r.json");
    let batch = simgrasp(&[
        "batch",
        "--scenes",
        path(&out.join("scenes")),
        "--trials-per-scene",
        "1",
        "--results",
        path(&results),
        "--json",
        path(&json),
    ]);
    assert!(
        batch.status.success(),
        "{}",
        String::from_utf8_lossy(&batch.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let mut scenes: Vec<String> = report["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["scene"].as_str().unwrap().to_string())
        .collect();
    scenes.sort();
    let expected: Vec<String> = objects
        .iter()
        .map(|o| format!("gen_{}", o.name.replace('-', "_")))
        .collect();
    assert_eq!(scenes, expected);
    assert_eq!(report["overall"]["trials"], 6);
    let bad = simgrasp(&[
        "objects",
        "--out",
        path(&out),
        "--count",
        "2",
        "--kinds",
        "teapot",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`teapot` is not a kind or family"));
}

/// The least extent along the closing direction of box `x` x `y`'s cross-section that the pads
/// hold in direction `k` (of 36, every 5 degrees), exactly: the rectangle's corners in the
/// closing frame (u along the closing, v across), clipped to each pad window v in [f, f + pad]
/// that `graspable_directions` tries (from the lowest corner every 5 mm while the pad fits), its
/// u extent the spread of the corners inside and of the edges' crossings of the window's two
/// sides. Written from the documented rule, not the code.
fn box_extent_m(x: f64, y: f64, k: usize) -> f64 {
    // The default gripper's pads: 3 cm across (robots/parallel_gripper.urdf's finger boxes).
    let pad = 0.03;
    let a = std::f64::consts::PI * k as f64 / 36.0;
    let (c, s) = (a.cos(), a.sin());
    let corners = [(-x, -y), (x, -y), (x, y), (-x, y)]
        .map(|(px, py)| (px / 2.0 * c + py / 2.0 * s, -px / 2.0 * s + py / 2.0 * c));
    let (v_lo, v_hi) = corners.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    let span = v_hi - v_lo;
    let steps = ((span - pad).max(0.0) / 0.005).floor() as usize;
    (0..=steps)
        .map(|step| {
            let from = if span <= pad {
                v_lo
            } else {
                v_lo + 0.005 * step as f64
            };
            let mut us: Vec<f64> = corners
                .iter()
                .filter(|p| from <= p.1 && p.1 <= from + pad)
                .map(|p| p.0)
                .collect();
            for i in 0..4 {
                let ((u0, v0), (u1, v1)) = (corners[i], corners[(i + 1) % 4]);
                for line in [from, from + pad] {
                    if (v0 - line) * (v1 - line) < 0.0 {
                        us.push(u0 + (line - v0) / (v1 - v0) * (u1 - u0));
                    }
                }
            }
            let (lo, hi) = us
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), &u| (lo.min(u), hi.max(u)));
            hi - lo
        })
        .fold(f64::INFINITY, f64::min)
}
