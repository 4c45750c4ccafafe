//! Shards from the command line: `--shard auto` takes the shard from a job engine's variables
//! (Slurm here, with an array that starts at 1), `--shard I/N` is given by hand, the shards' records
//! are the whole batch's and the merged shards give its report byte for byte; bad engine settings and misplaced flags exit 2 naming what was expected. (The
//! real Slurm run is scripts/slurm/local-test; the synth merge, tests/it/synth.rs.)

use crate::common::{path, scenes_dir};
use std::path::Path;
use std::process::{Command, Output};

/// The engines' variables, all cleared, so the machine running the tests cannot leak its own.
const ENGINE_VARS: [&str; 7] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "JOB_COMPLETION_INDEX",
    "SIMGRASP_SHARD_COUNT",
    "SIMGRASP_SHARD",
];

fn simgrasp_with(env: &[(&str, String)], args: &[&str]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_simgrasp"));
    command.args(args).env("RUST_LOG", "warn");
    for name in ENGINE_VARS {
        command.env_remove(name);
    }
    for (name, value) in env {
        command.env(name, value);
    }
    command.output().expect("the simgrasp binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// One trial per library scene, seed 4, one thread, into `results`.
fn batch_args<'a>(scenes: &'a Path, results: &'a Path) -> Vec<&'a str> {
    vec![
        "batch",
        "--scenes",
        path(scenes),
        "--trials-per-scene",
        "1",
        "--seed",
        "4",
        "--jobs",
        "1",
        "--results",
        path(results),
    ]
}

/// `batch_args` with `--shard shard` under the variables `env`; it must succeed.
fn sharded_batch(env: &[(&str, String)], scenes: &Path, results: &Path, shard: &str) -> Output {
    let mut args = batch_args(scenes, results);
    args.extend(["--shard", shard]);
    let out = simgrasp_with(env, &args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    out
}

#[test]
fn slurm_array_shards_merge_to_the_whole_batch() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = scenes_dir();
    let whole = dir.path().join("whole.jsonl");
    let whole_json = dir.path().join("whole.json");
    let mut args = batch_args(&scenes, &whole);
    args.extend(["--json", path(&whole_json)]);
    let out = simgrasp_with(&[], &args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let trials = std::fs::read_to_string(&whole).unwrap().lines().count();
    // `sbatch --array=1-2`: task 1 runs shard 0/2 (`--shard auto`); shard 1/2 is given by hand.
    let mut shard_files = Vec::new();
    for task in 1..=2 {
        let results = dir.path().join(format!("batch_{task}.jsonl"));
        if task == 1 {
            let slurm = [
                ("SLURM_ARRAY_TASK_ID", task.to_string()),
                ("SLURM_ARRAY_TASK_MIN", "1".to_string()),
                ("SLURM_ARRAY_TASK_MAX", "2".to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "2".to_string()),
            ];
            let out = sharded_batch(&slurm, &scenes, &results, "auto");
            let said = "shard 0/2 (from the Slurm array job)";
            assert!(text(&out.stderr).contains(said), "{}", text(&out.stderr));
        } else {
            sharded_batch(&[], &scenes, &results, "1/2");
        }
        // Positions task - 1, task + 1, ...: half the trials, the first shard the odd one out.
        let lines = std::fs::read_to_string(&results).unwrap().lines().count();
        assert_eq!(lines, (trials + 2 - task) / 2);
        shard_files.push(results);
    }
    // Together the shards' records are the whole batch's, record for record.
    let sorted_lines = |paths: &[&Path]| {
        let mut all: Vec<String> = (paths.iter())
            .flat_map(|p| {
                std::fs::read_to_string(p)
                    .unwrap()
                    .lines()
                    .map(str::to_string)
                    .collect::<Vec<_>>()
            })
            .collect();
        all.sort();
        all
    };
    assert_eq!(
        sorted_lines(&[&shard_files[0], &shard_files[1]]),
        sorted_lines(&[&whole]),
        "the shards' records are not the whole batch's"
    );
    // A shard index past the count: exit 2.
    let past_results = dir.path().join("past.jsonl");
    let mut past = batch_args(&scenes, &past_results);
    past.extend(["--shard", "2/2"]);
    let out = simgrasp_with(&[], &past);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("`2/2` is not I/N with 0 <= I < N"),
        "{}",
        text(&out.stderr)
    );
    assert!(
        !past_results.exists(),
        "a refused shard wrote its results file"
    );
    let merged = dir.path().join("merged.json");
    let mut args = vec!["merge"];
    args.extend(shard_files.iter().map(|p| path(p)));
    args.extend(["--json", path(&merged)]);
    let out = simgrasp_with(&[], &args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        std::fs::read(&merged).unwrap() == std::fs::read(&whole_json).unwrap(),
        "the merged shards' report is not the whole batch's"
    );
    merges_that_lack_or_contradict_part_of_the_batch_are_refused(dir.path(), &shard_files, trials);
}

/// Issue 49, case 6: a merge knows its whole plan from the records.
fn merges_that_lack_or_contradict_part_of_the_batch_are_refused(
    dir: &Path,
    shards: &[std::path::PathBuf],
    trials: usize,
) {
    let refused = |args: &[&str]| {
        let out = simgrasp_with(&[], args);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        text(&out.stderr)
    };
    // Shard 1/2 left out: shard 0 holds positions 0, 2, 4, ...: one trial of every other scene.
    let found = trials.div_ceil(2);
    let err = refused(&["merge", path(&shards[0])]);
    let expected = format!(
        "{found} of {trials} planned trials found ({} missing): {} scene(s) without any record",
        trials - found,
        trials - found
    );
    assert!(err.contains(&expected), "{err}");
    // With --partial, a report over what was found that says so in its first line.
    let markdown = dir.join("partial.md");
    let out = simgrasp_with(
        &[],
        &[
            "merge",
            path(&shards[0]),
            "--partial",
            "--markdown",
            path(&markdown),
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let first = std::fs::read_to_string(&markdown)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert!(
        first.starts_with(&format!(
            "**Partial merge**: {found} of {trials} planned trials"
        )),
        "{first}"
    );
    // Two records of one trial that disagree: both lines named.
    let text0 = std::fs::read_to_string(&shards[0]).unwrap();
    let line = text0.lines().next().unwrap();
    let mut record: serde_json::Value = serde_json::from_str(line).unwrap();
    record["reason"] = serde_json::json!("edited");
    let conflict = dir.join("conflict.jsonl");
    std::fs::write(&conflict, format!("{record}\n")).unwrap();
    let err = refused(&["merge", path(&shards[0]), path(&shards[1]), path(&conflict)]);
    assert!(
        err.contains("conflict.jsonl:1: records trial #0") && err.contains("batch_1.jsonl:1"),
        "{err}"
    );
    // The same record twice is one trial: the merge is whole.
    std::fs::write(&conflict, format!("{line}\n")).unwrap();
    let out = simgrasp_with(
        &[],
        &["merge", path(&shards[0]), path(&shards[1]), path(&conflict)],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    // A file a running batch still writes (it holds the lock) is refused and left as it was.
    let bytes = std::fs::read(&shards[1]).unwrap();
    let writer = simgrasp::util::jsonl::Appender::open(&shards[1]).unwrap();
    let err = refused(&["merge", path(&shards[0]), path(&shards[1])]);
    assert!(
        err.contains("batch_2.jsonl: is still being written"),
        "{err}"
    );
    drop(writer);
    assert_eq!(std::fs::read(&shards[1]).unwrap(), bytes);
}

#[test]
fn engines_without_their_shard_and_misplaced_flags_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = scenes_dir();
    let results = dir.path().join("r.jsonl");
    let cases: [(&[(&str, &str)], &str); 4] = [
        (
            &[],
            "none of SLURM_ARRAY_TASK_ID (Slurm), JOB_COMPLETION_INDEX (Kubernetes)",
        ),
        (
            &[("JOB_COMPLETION_INDEX", "1")],
            "SIMGRASP_SHARD_COUNT is not",
        ),
        (
            &[("JOB_COMPLETION_INDEX", "4"), ("SIMGRASP_SHARD_COUNT", "4")],
            "Kubernetes gave shard 4/4",
        ),
        (
            &[("SIMGRASP_SHARD", "2/2")],
            "SIMGRASP_SHARD: `2/2` is not I/N",
        ),
    ];
    for (env, expected) in cases {
        let env: Vec<(&str, String)> = env.iter().map(|(k, v)| (*k, v.to_string())).collect();
        let mut args = batch_args(&scenes, &results);
        args.extend(["--shard", "auto"]);
        let out = simgrasp_with(&env, &args);
        assert_eq!(out.status.code(), Some(2), "{env:?}: {}", text(&out.stderr));
        assert!(
            text(&out.stderr).contains(expected),
            "{env:?}: {}",
            text(&out.stderr)
        );
        // Refused before any trial ran.
        assert!(!results.exists(), "{env:?}");
    }
    // `--shard` on the command line wins over the engine's.
    let k8s = [
        ("JOB_COMPLETION_INDEX", "0".to_string()),
        ("SIMGRASP_SHARD_COUNT", "1".to_string()),
    ];
    sharded_batch(&k8s, &scenes, &results, "1/9");
    let lines = std::fs::read_to_string(&results).unwrap().lines().count();
    // One trial per scene; shard 1 of 9 holds positions 1, 10, 19, ... of the library's scenes.
    assert_eq!(lines, (crate::common::scene_file_count() + 7) / 9);
    // merge --synth takes folders, not the report flags; and a folder must be a synth shard.
    let set = dir.path().join("set");
    let cases: [(&[&str], &str); 2] = [
        (&["--json", "x.json"], "the report flags"),
        (&[], "is not a synth set"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["merge", "--synth", path(&set), path(dir.path())];
        args.extend_from_slice(extra);
        let out = simgrasp_with(&[], &args);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        assert!(
            text(&out.stderr).contains(expected),
            "{}",
            text(&out.stderr)
        );
    }
}
