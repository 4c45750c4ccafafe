//! Issue 49's counts and values that were accepted and then hung, aborted or ran wrong: each is
//! refused, exit 2, naming the flag and its limit, before anything is allocated or written.

use crate::common::{path, scenes_dir, simgrasp};

/// Runs the binary, which must refuse (exit 2); its message.
fn refused(args: &[&str]) -> String {
    let out = simgrasp(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    err
}

#[test]
fn counts_beyond_their_limits_are_refused_before_anything_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = scenes_dir();
    // 4294967295 trials per scene materialised a 3 GB plan, then ran for ever.
    let results = dir.path().join("r.jsonl");
    let err = refused(&[
        "batch",
        "--scenes",
        path(&scenes),
        "--trials-per-scene",
        "4294967295",
        "--results",
        path(&results),
    ]);
    assert!(
        err.contains("--trials-per-scene: 4294967295") && err.contains("100000 per scene"),
        "{err}"
    );
    assert!(!results.exists(), "no results file for a refused batch");
    // 100,000 per scene is allowed, but not for eleven scenes at once (1,100,000 trials).
    let scene = simgrasp::scene::load_scene(&scenes.join("box.ron")).unwrap();
    let library = vec![scene; 11];
    let config = simgrasp::runs::batch::BatchConfig {
        trials_per_scene: 100_000,
        ..Default::default()
    };
    let err = simgrasp::runs::batch::plan(&library, &config)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("100000 trials for each of 11 scenes") && err.contains("1000000 in all"),
        "{err}"
    );
    let ten = simgrasp::runs::batch::plan(&library[..10], &config).unwrap();
    assert_eq!(ten.len(), 1_000_000);
    // A billion images allocated 4 GiB of ids before the limit was checked: 10,000 - 100 ids.
    let set = dir.path().join("set");
    let err = refused(&[
        "synth",
        "--scenes",
        path(&scenes),
        "--images",
        "1000000000",
        "--out",
        path(&set),
    ]);
    assert!(
        err.contains("--images: 1000000000 images") && err.contains("1 to 9900"),
        "{err}"
    );
    assert!(!set.exists());
}

#[test]
fn jobs_beyond_four_threads_per_core_are_refused() {
    let cores = std::thread::available_parallelism().unwrap().get();
    let too_many = (4 * cores + 1).to_string();
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("c.json");
    let err = refused(&[
        "ceiling",
        "--scenes",
        path(&scenes_dir()),
        "--trials-per-scene",
        "1",
        "--jobs",
        &too_many,
        "--json",
        path(&json),
    ]);
    let expected = format!(
        "{too_many} worker threads asked for; this machine has {cores} cores, so at most {}",
        4 * cores
    );
    assert!(err.contains(&expected), "{err}");
    assert!(
        refused(&[
            "objects",
            "--out",
            path(dir.path()),
            "--count",
            "1",
            "--jobs",
            "0"
        ])
        .contains("--jobs")
    );
}

#[test]
fn a_nan_or_out_of_range_accuracy_floor_is_refused() {
    let dataset = crate::common::bundled_samples();
    for floor in ["NaN", "2", "-0.1"] {
        let flag = format!("--min-accuracy={floor}");
        let err = refused(&["cornell-eval", "--dataset", path(&dataset), &flag]);
        assert!(
            err.contains("--min-accuracy") && err.contains("from 0 to 1"),
            "{floor}: {err}"
        );
    }
}

#[test]
fn a_grasp_beyond_the_table_world_is_refused() {
    let scene = scenes_dir().join("box.ron");
    for grasp in ["1e30,0,0.1,3.14159,0,0,0.05", "0,0,-100.5,3.14159,0,0,0.05"] {
        let err = refused(&["trial", "--scene", path(&scene), "--grasp", grasp]);
        assert!(
            err.contains("--grasp: the position") && err.contains("within 100 m"),
            "{err}"
        );
    }
    let limit = simgrasp::scene::LIMITS
        .iter()
        .find(|l| l.field == "objects[].pose.position_m");
    assert_eq!(limit.map(|l| l.hi), Some(simgrasp::grasp::MAX_POSITION_M));
}

#[test]
fn a_library_for_a_ten_metre_gripper_is_refused_before_any_object_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("lib");
    let config = simgrasp::objects::LibraryConfig {
        count: 2,
        seed: 0,
        kinds: simgrasp::objects::Kind::ALL.to_vec(),
        max_opening_m: 10.0,
    };
    let Err(err) = simgrasp::objects::generate_library(&out, &config) else {
        panic!("a 10 m gripper's library was made");
    };
    assert!(err.is_user_input());
    assert!(
        err.to_string().contains("the gripper opens 10 m")
            && err.to_string().contains("up to 0.5 m"),
        "{err}"
    );
    assert!(!out.exists());
}
