//! Results files that cannot go wrong (issue 13's first five cases): unmeasured figures round-trip
//! as `null`, a resumed or merged batch refuses records made with other settings, and a second
//! writer is refused while the first holds the file.

use crate::common::{scenes_dir, simgrasp};
use std::path::{Path, PathBuf};
use std::process::Output;

/// The box scene in `dir` (gripper path made absolute), with `edit` applied to its text.
fn box_scene(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(scenes_dir().join("box.ron")).unwrap();
    let urdf = scenes_dir().join("../robots/parallel_gripper.urdf");
    let text = text.replace("../robots/parallel_gripper.urdf", urdf.to_str().unwrap());
    let path = dir.join("box.ron");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn batch(scene: &Path, results: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "batch",
        "--scenes",
        scene.to_str().unwrap(),
        "--trials-per-scene",
        "2",
        "--results",
        results.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    simgrasp(&args)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn unstable_trials_write_null_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    // Any object speed above 5 cm/s counts as a runaway: every trial ends unstable.
    let scene = box_scene(dir.path(), |t| {
        t.replace(
            "    gripper: (urdf:",
            "    trial: (runaway_speed_m_s: 0.05),\n    gripper: (urdf:",
        )
    });
    let results = dir.path().join("b.jsonl");
    let out = batch(&scene, &results, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&results).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    for l in &lines {
        assert_eq!(l["outcome"], "physics_unstable");
        assert!(l["lift_height_m"].is_null() && l["slip_m"].is_null(), "{l}");
    }
    // Resuming reads them (and adds nothing); merging reads them.
    let again = batch(&scene, &results, &[]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(std::fs::read_to_string(&results).unwrap(), text);
    let json = dir.path().join("m.json");
    let merged = simgrasp(&[
        "merge",
        results.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(merged.status.success(), "{}", stderr(&merged));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["overall"]["outcomes"]["physics_unstable"], 2);
    // No trial measured a rise: the mean is null, over none (it was 0.0).
    assert!(report["overall"]["mean_lift_m"].is_null(), "{report}");
    assert_eq!(report["overall"]["lift_measured"], 0);
}

/// Runs a batch into a fresh file, then again with `extra` (or on an edited scene): the second
/// run must be refused, exit 2, naming `setting`, and leave the file as it was.
fn refused_resume(extra: &[&str], edit: Option<fn(String) -> String>, setting: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scene = box_scene(dir.path(), |t| t);
    let results = dir.path().join("b.jsonl");
    let first = batch(&scene, &results, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    let before = std::fs::read_to_string(&results).unwrap();
    let scene = match edit {
        Some(edit) => box_scene(dir.path(), edit),
        None => scene,
    };
    let second = batch(&scene, &results, extra);
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    let message = stderr(&second);
    assert!(
        message.contains(&format!("was made with {setting} = ")) && message.contains("b.jsonl:1:"),
        "{message}"
    );
    assert_eq!(std::fs::read_to_string(&results).unwrap(), before);
}

#[test]
fn a_resume_with_another_approach_is_refused() {
    refused_resume(&["--approach", "optical-axis"], None, "projection.approach");
}

#[test]
fn a_resume_on_an_edited_scene_is_refused() {
    refused_resume(
        &[],
        Some(|t| t.replace("mass_kg: 0.2,", "mass_kg: 50.0,")),
        "scene_hash",
    );
}

#[test]
fn a_resume_with_another_seed_perturbation_or_predictor_is_refused() {
    refused_resume(&["--seed", "1"], None, "batch_seed");
    refused_resume(&["--perturb", "none"], None, "policy");
    refused_resume(&["--predictor", "center"], None, "predictor");
}

#[test]
fn merging_files_of_different_batches_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = box_scene(dir.path(), |t| t);
    let (a, b) = (dir.path().join("a.jsonl"), dir.path().join("b.jsonl"));
    assert!(batch(&scene, &a, &["--seed", "3"]).status.success());
    assert!(batch(&scene, &b, &["--seed", "4"]).status.success());
    let out = simgrasp(&["merge", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let message = stderr(&out);
    assert!(
        message.contains("b.jsonl:1:") && message.contains("batch_seed = 4"),
        "{message}"
    );
    // A line whose settings were edited without its hash is named too.
    let text = std::fs::read_to_string(&a).unwrap();
    std::fs::write(&b, text.replacen("\"batch_seed\":3", "\"batch_seed\":9", 1)).unwrap();
    let out = simgrasp(&["merge", b.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("the line was edited"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_second_writer_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let scene = box_scene(dir.path(), |t| t);
    let results = dir.path().join("b.jsonl");
    let held = simgrasp::util::jsonl::Appender::open(&results).unwrap();
    let out = batch(&scene, &results, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("is being written by another simgrasp run"));
    assert_eq!(std::fs::read_to_string(&results).unwrap(), "");
    held.finish().unwrap();
    let out = batch(&scene, &results, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read_to_string(&results).unwrap().lines().count(),
        2
    );
}

#[test]
fn records_written_before_settings_resume_refused_and_merge_alone() {
    let dir = tempfile::tempdir().unwrap();
    let scene = box_scene(dir.path(), |t| t);
    let results = dir.path().join("b.jsonl");
    assert!(batch(&scene, &results, &[]).status.success());
    // The same lines as simgrasp wrote them before records carried their settings.
    let old: String = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            let o = v.as_object_mut().unwrap();
            o.remove("settings");
            o.remove("settings_hash");
            format!("{v}\n")
        })
        .collect();
    std::fs::write(&results, &old).unwrap();
    let out = batch(&scene, &results, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("before results carried the settings"),
        "{}",
        stderr(&out)
    );
    let merged = simgrasp(&["merge", results.to_str().unwrap()]);
    assert!(merged.status.success(), "{}", stderr(&merged));
}

/// Issue 49's first case: a report, a recording or a replay written over a file the run reads
/// (or over another output) is refused before any work, exit 2, naming both flags; the file keeps
/// its bytes.
#[test]
fn an_output_over_an_input_is_refused_and_the_input_survives() {
    let dir = tempfile::tempdir().unwrap();
    let scene = box_scene(dir.path(), |t| t);
    let results = dir.path().join("r.jsonl");
    let kept = "{\"not\": \"touched\"}\n";
    std::fs::write(&results, kept).unwrap();
    let other = dir.path().join("other.md");
    let (r, s, o) = (
        results.to_str().unwrap(),
        scene.to_str().unwrap(),
        other.to_str().unwrap(),
    );
    let objects = dir.path().join("no-library");
    let cases: Vec<(Vec<&str>, &str, &str)> = vec![
        (
            vec!["batch", "--scenes", s, "--results", r, "--markdown", r],
            "markdown",
            "--results reads",
        ),
        (
            vec![
                "batch",
                "--scenes",
                s,
                "--results",
                "x.jsonl",
                "--baseline",
                r,
                "--json",
                r,
            ],
            "json",
            "--baseline reads",
        ),
        (
            vec![
                "batch",
                "--scenes",
                s,
                "--results",
                "x.jsonl",
                "--json",
                o,
                "--junit",
                o,
            ],
            "junit",
            "--json writes",
        ),
        (vec!["merge", r, "--json", r], "json", "RESULTS reads"),
        (
            vec![
                "bench",
                "--scenario",
                "pile",
                "--objects",
                objects.to_str().unwrap(),
                "--results",
                r,
                "--json",
                r,
            ],
            "json",
            "--results reads",
        ),
        (
            vec![
                "trial",
                "--scene",
                s,
                "--reference",
                "top_down_centre",
                "--json",
                s,
            ],
            "json",
            "--scene reads",
        ),
    ];
    for (args, flag, clash) in cases {
        let out = simgrasp(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(&format!("{flag}: ")), "{args:?}: {stderr}");
        assert!(stderr.contains(clash), "{args:?}: {stderr}");
    }
    assert_eq!(std::fs::read_to_string(&results).unwrap(), kept);
    assert!(
        std::fs::read_to_string(&scene)
            .unwrap()
            .contains("top_down_centre")
    );
    assert!(!other.exists());
}

/// Issue 49, case 3: two runs that write one library or one scene at once; the second is refused
/// at once (exit 2), and what the first wrote is kept.
#[test]
fn a_second_writer_of_a_library_or_a_scene_is_refused_at_once() {
    use simgrasp::util::lock::WriteLock;
    let dir = tempfile::tempdir().unwrap();
    let refused = |args: &[&str]| {
        let out = simgrasp(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("is being written by another simgrasp run"),
            "{}",
            stderr(&out)
        );
    };
    // `objects` into a folder another `objects` is writing.
    let library = dir.path().join("lib");
    std::fs::create_dir(&library).unwrap();
    let held = WriteLock::take(&library).unwrap();
    refused(&[
        "objects",
        "--out",
        library.to_str().unwrap(),
        "--count",
        "1",
        "--no-decompose",
    ]);
    assert!(!library.join("library.json").exists());
    drop(held);
    // `scene ceiling-refs` on a scene another is changing: the scene is left as it was.
    let scene = box_scene(dir.path(), |t| t);
    let before = std::fs::read(&scene).unwrap();
    let held = WriteLock::take(&scene).unwrap();
    refused(&[
        "scene",
        "ceiling-refs",
        scene.to_str().unwrap(),
        "--candidates",
        "5",
    ]);
    drop(held);
    assert_eq!(std::fs::read(&scene).unwrap(), before);
    // `scene new --out F` where another made F a moment ago: refused, F kept (it was replaced).
    let out = dir.path().join("new.ron");
    simgrasp::util::fsutil::write_new(&out, b"first").unwrap();
    let err = simgrasp::util::fsutil::write_new(&out, b"second").unwrap_err();
    assert!(
        err.is_user_input() && err.to_string().contains("exists"),
        "{err}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"first");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        left.iter().all(|n| !n.to_string_lossy().contains(".new")),
        "{left:?}"
    );
}
