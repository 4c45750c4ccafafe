//! Issue 49's exit codes and messages: one rule for an output in a missing folder, a replay that
//! cannot be drawn skipped with a note, and checks made before the work they would otherwise end.

use crate::common::{path, scenes_dir, simgrasp};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn an_output_in_a_missing_folder_is_exit_2_for_every_flag() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/folder");
    let scenes = scenes_dir();
    // --results was exit 1 (a write error), --json exit 2: both are the user's path.
    for (flag, file) in [("--results", "r.jsonl"), ("--json", "r.json")] {
        let target = missing.join(file);
        let mut args = vec![
            "batch",
            "--scenes",
            path(&scenes),
            "--trials-per-scene",
            "1",
        ];
        let results = dir.path().join("ok.jsonl");
        if flag == "--json" {
            args.extend(["--results", path(&results)]);
        }
        args.extend([flag, path(&target)]);
        let out = simgrasp(&args);
        assert_eq!(out.status.code(), Some(2), "{flag}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("no/such/folder does not exist"),
            "{}",
            stderr(&out)
        );
    }
}

#[test]
fn an_unreachable_reference_with_a_video_runs_and_notes_the_missing_replay() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("v.gif");
    let out = simgrasp(&[
        "trial",
        "--scene",
        path(&scenes_dir().join("box.ron")),
        "--reference",
        "wider_than_the_gripper",
        "--video",
        path(&video),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(text.contains("got unreachable: as expected"), "{text}");
    assert!(
        text.contains("no --video written: the trial ended before the gripper moved"),
        "{text}"
    );
    assert!(!video.exists());
}

#[test]
fn checks_that_can_be_made_first_are_made_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    // cornell-eval --physics with a missing folder scored every image, wrote --out, then failed.
    let out_dir = dir.path().join("eval");
    let out = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&crate::common::bundled_samples()),
        "--physics",
        path(&dir.path().join("missing")),
        "--out",
        path(&out_dir),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("missing"), "{}", stderr(&out));
    assert!(!out_dir.exists(), "nothing scored or written");
    // --out under a file cannot be a folder.
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("eval");
    let out = simgrasp(&[
        "cornell-eval",
        "--dataset",
        path(&crate::common::bundled_samples()),
        "--out",
        path(&under),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("cannot be made: ") && stderr(&out).contains("a_file is a file"),
        "{}",
        stderr(&out)
    );
    assert!(out.stdout.is_empty(), "no table: nothing was scored");
    // check of an empty folder and a scene: the scene is still checked.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = simgrasp(&["check", path(&empty), path(&scenes_dir().join("box.ron"))]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text.contains("ok      ") && text.contains("box.ron"),
        "{text}"
    );
    assert!(
        text.contains(
            "1 scene(s) checked: 0 failed to load, 0 warning(s); 1 folder(s) without a scene"
        ),
        "{text}"
    );
}
