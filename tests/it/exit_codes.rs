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

/// Case 14: a broken mesh or URDF is named with its line. The mug's OBJ with a vertex of a word
/// on line 21 (a line inserted there), and the gripper's URDF with its first `</collision>`
/// misspelt, and with its first box given two numbers: each error names the line the edit made.
#[test]
fn mesh_and_urdf_errors_name_their_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("meshes")).unwrap();
    let obj = std::fs::read_to_string(scenes_dir().join("meshes/mug.obj")).unwrap();
    let mut lines: Vec<&str> = obj.lines().collect();
    lines.insert(20, "v 1.0 abc 2.0");
    std::fs::write(dir.path().join("meshes/mug.obj"), lines.join("\n") + "\n").unwrap();
    let urdf = scenes_dir().join("../robots/parallel_gripper.urdf");
    let scene = std::fs::read_to_string(scenes_dir().join("mug.ron"))
        .unwrap()
        .replace(
            "../robots/parallel_gripper.urdf",
            path(&dir.path().join("g.urdf")),
        );
    std::fs::write(dir.path().join("mug.ron"), &scene).unwrap();
    let check = || simgrasp(&["check", path(&dir.path().join("mug.ron"))]);
    let out = check();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("mug.obj: line 21: not a readable OBJ file")
            && stderr(&out).contains("`v 1.0 abc 2.0`"),
        "{}",
        stderr(&out)
    );
    std::fs::write(dir.path().join("meshes/mug.obj"), &obj).unwrap();
    let gripper = std::fs::read_to_string(&urdf).unwrap();
    // The line of an edit: one more than the newlines before it.
    let line_of =
        |text: &str, what: &str| text[..text.find(what).unwrap()].matches('\n').count() + 1;
    for (from, to, says) in [
        (
            "</collision>",
            "</colision>",
            "not a readable URDF: not well-formed XML",
        ),
        (
            "size=\"0.14 0.05 0.03\"",
            "size=\"0.14 0.05 abc\"",
            "not a readable URDF",
        ),
    ] {
        let broken = gripper.replacen(from, to, 1);
        let line = line_of(&broken, to);
        std::fs::write(dir.path().join("g.urdf"), &broken).unwrap();
        let out = check();
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(
            stderr(&out).contains(&format!("g.urdf: line {line}: {says}")),
            "{line}: {}",
            stderr(&out)
        );
    }
}
