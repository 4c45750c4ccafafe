//! Every parser fuzzed with proptest: each generator mutates a committed valid file (a scene, the
//! gripper URDF, an OBJ and an STL, a Cornell label file, a point cloud, a batch results file, a
//! checkpoint's metadata) with a few edits (a number swapped for a hostile one such as `NaN`,
//! `1e40` or u64::MAX, a token inserted, a span deleted or repeated, the file cut short) and
//! asserts the parser neither panics nor gives an unclear error: it either accepts the file or
//! refuses it as bad input (exit 2) naming the file.
//!
//! `FUZZ_CASES` cases per parser (CI runs exactly these, from a fixed seed, so a failure repeats);
//! `SIMGRASP_FUZZ_CASES` overrides the count for a longer local run.

use crate::common::{bundled_samples, gripper_urdf, scenes_dir, small_gripper_urdf};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::path::Path;

/// Cases per parser in CI.
const FUZZ_CASES: u32 = 2000;

fn config() -> Config {
    let cases = std::env::var("SIMGRASP_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(FUZZ_CASES);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_f022),
        failure_persistence: None,
        ..Config::default()
    }
}

/// What an edit may insert: hostile numbers and the syntax of the formats fuzzed.
const TOKENS: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e40",
    "1e-300",
    "1e300",
    "18446744073709551615",
    "-0.0",
    "100000000000",
    "",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    "\"",
    ":",
    "\n",
    " ",
    "<",
    "/>",
    "=",
    "null",
    "f 1 1 1",
    "v 0 0 0",
];

/// One edit: (kind, where, how long, which token), positions taken modulo the text's length.
type Edit = (u8, usize, usize, usize);

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec((0u8..5, any::<usize>(), 0usize..24, 0..TOKENS.len()), 1..5)
}

/// The spans of numbers in `text` (runs of digits with their sign, point and exponent).
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if text[i].is_ascii_digit() {
            let start = if i > 0 && text[i - 1] == b'-' {
                i - 1
            } else {
                i
            };
            let mut end = i;
            while end < text.len()
                && (text[end].is_ascii_digit() || matches!(text[end], b'.' | b'e' | b'E' | b'+'))
            {
                end += 1;
            }
            spans.push((start, end));
            i = end;
        } else {
            i += 1;
        }
    }
    spans
}

/// `text` with `edits` applied in order.
fn mutate(text: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut out = text.to_vec();
    for &(kind, at, len, token) in edits {
        let token = TOKENS[token].as_bytes();
        let at = at % (out.len() + 1);
        let end = (at + len).min(out.len());
        match kind {
            // A number swapped for the token (the commonest hostile edit: a value out of range).
            0 | 1 => {
                let spans = numbers(&out);
                if let Some(&(s, e)) = spans.get(at % spans.len().max(1)) {
                    out.splice(s..e, token.iter().copied());
                }
            }
            2 => {
                out.splice(at..end, token.iter().copied());
            }
            3 => {
                let span = out[at..end].to_vec();
                out.splice(at..at, span);
            }
            _ => out.truncate(at),
        }
    }
    out
}

/// An accepted file, or a bad-input error that names `file`.
fn clear<T>(result: simgrasp::Result<T>, file: &str) -> Result<Option<T>, TestCaseError> {
    match result {
        Ok(value) => Ok(Some(value)),
        Err(e) => {
            let message = e.to_string();
            prop_assert!(e.is_user_input(), "not exit 2: {message}");
            prop_assert!(message.contains(file), "does not name {file}: {message}");
            Ok(None)
        }
    }
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn scene_files(e in edits()) {
        let path = scenes_dir().join("mug.ron");
        let text = String::from_utf8_lossy(&mutate(&read(&path), &e)).into_owned();
        if let Some(scene) = clear(simgrasp::scene::parse_scene(&text, &path), "mug.ron")? {
            // What loads can be built and measured without a panic.
            let _ = simgrasp::runs::check::warnings(&scene);
        }
    }

    #[test]
    fn urdf_files(e in edits()) {
        let path = gripper_urdf();
        let text = String::from_utf8_lossy(&mutate(&read(&path), &e)).into_owned();
        if let Some(model) = clear(simgrasp::gripper::GripperModel::parse(&text, &path), "parallel_gripper.urdf")? {
            prop_assert!(model.max_opening_m() > model.min_opening_m());
        }
    }

    #[test]
    fn mesh_files(e in edits(), stl in any::<bool>()) {
        let meshes = small_gripper_urdf().parent().unwrap().join("meshes");
        let name = if stl { "finger.stl" } else { "finger.obj" };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, mutate(&read(&meshes.join(name)), &e)).unwrap();
        if let Some(mesh) = clear(simgrasp::objects::mesh::load_mesh(&path, [1.0; 3]), name)? {
            prop_assert!(!mesh.triangles.is_empty());
        }
    }

    #[test]
    fn cornell_label_files(e in edits()) {
        let path = bundled_samples().join("01/pcd0100cpos.txt");
        let text = String::from_utf8_lossy(&mutate(&read(&path), &e)).into_owned();
        if let Some(file) = clear(simgrasp::cornell::parse_rectangles(&text, &path), "pcd0100cpos.txt")? {
            for r in &file.rectangles {
                prop_assert!(r.opening_px.is_finite() && r.plate_px.is_finite() && r.x_px.is_finite());
            }
        }
    }

    #[test]
    fn point_clouds(e in edits()) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/cloud.txt");
        let text = String::from_utf8_lossy(&mutate(&read(&path), &e)).into_owned();
        if let Some(depth) = clear(simgrasp::cornell::parse_pcd_depth(&text, &path, 4, 3), "cloud.txt")? {
            prop_assert_eq!((depth.width(), depth.height()), (4, 3));
        }
    }

    #[test]
    fn batch_results_files(e in edits()) {
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/results.jsonl");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.jsonl");
        std::fs::write(&path, mutate(&read(&source), &e)).unwrap();
        clear(
            simgrasp::util::jsonl::read::<simgrasp::runs::batch::TrialRecord>(&path, "a trial record"),
            "results.jsonl",
        )?;
    }
}

#[cfg(feature = "torch")]
proptest! {
    #![proptest_config(config())]

    #[test]
    fn checkpoint_metadata(e in edits()) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/synth-tiny/checkpoint.json");
        let bytes = mutate(&read(&path), &e);
        if let Some(meta) = clear(simgrasp::predict::learned::parse_meta(&bytes, &path), "checkpoint.json")? {
            prop_assert!(meta.model.out_of_range().is_none());
        }
    }
}

/// The generators start from files that parse: every edit is what makes a case fail.
#[test]
fn the_fuzzed_files_are_valid_as_committed() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    assert!(simgrasp::scene::load_scene(&scenes_dir().join("mug.ron")).is_ok());
    let cloud = data.join("cloud.txt");
    let depth =
        simgrasp::cornell::parse_pcd_depth(&String::from_utf8(read(&cloud)).unwrap(), &cloud, 4, 3)
            .unwrap();
    assert_eq!(depth.valid_count(), 12);
    let records: Vec<simgrasp::runs::batch::TrialRecord> =
        simgrasp::util::jsonl::read(&data.join("results.jsonl"), "a trial record").unwrap();
    assert_eq!(records.len(), 2);
    // A number swapped, by hand: edit (0, 2, ..) picks the third number of the text.
    let edited = mutate(b"a 12 b 3.5 c -7e2", &[(0, 2, 0, 0)]);
    assert_eq!(String::from_utf8(edited).unwrap(), "a 12 b 3.5 c NaN");
}
