//! Batch runs: resume after an interruption, a regression check that fails on a real drop and not
//! on the same numbers, and trials that rerun alone to the bits (shards and their merge:
//! tests/it/scale_out.rs).

use crate::common::scenes_dir;
use crate::common::simgrasp;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A folder with two of the library's scenes (copied with their mesh and gripper paths intact).
fn two_scenes(dir: &Path) -> PathBuf {
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    for name in ["box.ron", "ball.ron"] {
        let text = std::fs::read_to_string(scenes_dir().join(name)).unwrap();
        let urdf = scenes_dir().join("../robots/parallel_gripper.urdf");
        std::fs::write(
            scenes.join(name),
            text.replace("../robots/parallel_gripper.urdf", urdf.to_str().unwrap()),
        )
        .unwrap();
    }
    scenes
}

fn batch(scenes: &Path, results: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "batch",
        "--scenes",
        scenes.to_str().unwrap(),
        "--trials-per-scene",
        "4",
        "--seed",
        "11",
        "--results",
        results.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    simgrasp(&args)
}

fn lines(path: &Path) -> Vec<String> {
    let mut l: Vec<String> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    l.sort();
    l
}

#[test]
fn an_interrupted_batch_resumes_to_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = two_scenes(dir.path());
    let full = dir.path().join("full.jsonl");
    let out = batch(&scenes, &full, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let complete = lines(&full);
    assert_eq!(complete.len(), 8);
    // Killed after three trials, in the middle of writing the fourth.
    let text = std::fs::read_to_string(&full).unwrap();
    let kept: Vec<&str> = text.lines().take(3).collect();
    let partial = dir.path().join("partial.jsonl");
    std::fs::write(
        &partial,
        format!(
            "{}\n{}",
            kept.join("\n"),
            &text.lines().nth(3).unwrap()[..40]
        ),
    )
    .unwrap();
    let out = batch(&scenes, &partial, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(lines(&partial), complete);
    // A finished batch adds nothing.
    let out = batch(&scenes, &partial, &["--jobs", "1"]);
    assert!(out.status.success());
    assert_eq!(lines(&partial), complete);
}

#[test]
fn a_regression_against_the_baseline_exits_1_and_the_same_numbers_exit_0() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = two_scenes(dir.path());
    let results = dir.path().join("r.jsonl");
    let (report, junit, markdown) = (
        dir.path().join("report.json"),
        dir.path().join("j.xml"),
        dir.path().join("m.md"),
    );
    let out = batch(
        &scenes,
        &results,
        &["--json", report.to_str().unwrap(), "--predictor", "center"],
    );
    assert!(out.status.success());
    // The same numbers as the baseline: no regression.
    let out = batch(
        &scenes,
        &results,
        &[
            "--baseline",
            report.to_str().unwrap(),
            "--predictor",
            "center",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A baseline where every scene succeeded 100 of 100 times.
    let mut base: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    for s in base["scenes"].as_array_mut().unwrap() {
        s["trials"] = 100.into();
        s["successes"] = 100.into();
        s["success_rate"] = 1.0.into();
    }
    let high = dir.path().join("high.json");
    std::fs::write(&high, serde_json::to_string(&base).unwrap()).unwrap();
    let out = batch(
        &scenes,
        &results,
        &[
            "--baseline",
            high.to_str().unwrap(),
            "--predictor",
            "center",
            "--junit",
            junit.to_str().unwrap(),
            "--markdown",
            markdown.to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("regression: `ball`") && message.contains("regression: `box`"),
        "{message}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("<testsuite name=\"simgrasp batch\" tests=\"3\" failures=\"2\">")
            && xml.contains("<failure"),
        "{xml}"
    );
    assert!(
        std::fs::read_to_string(&markdown)
            .unwrap()
            .contains("**Regression** `box`")
    );
}

#[test]
fn a_batch_trial_reruns_alone_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = two_scenes(dir.path());
    let results = dir.path().join("r.jsonl");
    assert!(batch(&scenes, &results, &[]).status.success());
    let text = std::fs::read_to_string(&results).unwrap();
    let record: serde_json::Value =
        serde_json::from_str(text.lines().find(|l| l.contains("\"box\"")).unwrap()).unwrap();
    let seed = record["seed"].as_u64().unwrap().to_string();
    let json = dir.path().join("alone.json");
    let out = simgrasp(&[
        "trial",
        "--scene",
        scenes.join("box.ron").to_str().unwrap(),
        "--perturb",
        "standard",
        "--seed",
        &seed,
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let alone: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let attempt = &alone["attempts"][0];
    assert_eq!(attempt["projection"]["pose"], record["grasp"]);
    assert_eq!(attempt["rectangle"], record["rectangle"]);
    for key in ["outcome", "lift_height_m", "slip_m"] {
        assert_eq!(attempt["trial"][key], record[key], "{key}");
    }
}

#[test]
fn ceiling_reports_each_scene_and_batch_shows_it_beside_the_rate() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = two_scenes(dir.path());
    let ceiling = dir.path().join("ceiling.json");
    let out = simgrasp(&[
        "ceiling",
        "--scenes",
        scenes.to_str().unwrap(),
        "--trials-per-scene",
        "2",
        "--candidates",
        "20",
        "--json",
        ceiling.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ceiling).unwrap()).unwrap();
    let scenes_json = report["scenes"].as_array().unwrap();
    assert_eq!(scenes_json.len(), 2);
    for s in scenes_json {
        // The ceiling is the share of the trials whose search lifted.
        let trials = s["trial_results"].as_array().unwrap();
        let lifted = trials.iter().filter(|t| !t["lifted"].is_null()).count();
        assert_eq!(s["trials"], 2);
        assert_eq!(s["ceiling"].as_f64().unwrap(), lifted as f64 / 2.0);
        assert_eq!(s["best"].is_null(), lifted == 0);
    }
    // The ceiling's trials are the batch's: the same seeds for the same --seed.
    let results = dir.path().join("r.jsonl");
    let json = dir.path().join("b.json");
    let out = simgrasp(&[
        "batch",
        "--scenes",
        scenes.to_str().unwrap(),
        "--trials-per-scene",
        "2",
        "--results",
        results.to_str().unwrap(),
        "--ceiling",
        ceiling.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seeds: Vec<u64> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["seed"]
                .as_u64()
                .unwrap()
        })
        .collect();
    let mut ceiling_seeds: Vec<u64> = scenes_json
        .iter()
        .flat_map(|s| {
            s["trial_results"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| t["seed"].as_u64().unwrap())
        })
        .collect();
    let mut sorted = seeds.clone();
    sorted.sort();
    ceiling_seeds.sort();
    assert_eq!(sorted, ceiling_seeds);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("| ceiling |"), "{text}");
    let batch_report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for (b, c) in batch_report["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .zip(scenes_json)
    {
        assert_eq!(b["scene"], c["scene"]);
        assert_eq!(b["ceiling"], c["ceiling"]);
    }
    // A ceiling file that is not one: exit 2 naming it.
    std::fs::write(dir.path().join("bad.json"), "{}").unwrap();
    let out = simgrasp(&[
        "batch",
        "--scenes",
        scenes.to_str().unwrap(),
        "--trials-per-scene",
        "2",
        "--results",
        results.to_str().unwrap(),
        "--ceiling",
        dir.path().join("bad.json").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.json"));
}

/// `results` with the first `k` successful box trials turned into drops (as if a physics change
/// had made them fail), in a new file.
fn with_drops(results: &Path, k: usize, out: &Path) -> Vec<(u64, u64)> {
    let mut changed = Vec::new();
    let text: Vec<String> = std::fs::read_to_string(results)
        .unwrap()
        .lines()
        .map(|line| {
            let mut r: serde_json::Value = serde_json::from_str(line).unwrap();
            if changed.len() < k && r["scene"] == "box" && r["success"] == true {
                r["success"] = false.into();
                r["outcome"] = "dropped".into();
                changed.push((r["index"].as_u64().unwrap(), r["seed"].as_u64().unwrap()));
            }
            r.to_string()
        })
        .collect();
    std::fs::write(out, text.join("\n") + "\n").unwrap();
    changed
}

#[test]
fn the_paired_gate_names_each_flip_and_fails_on_enough_of_them() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = two_scenes(dir.path());
    let results = dir.path().join("r.jsonl");
    let base = dir.path().join("base.json");
    // Eight trials of each scene with `seed` into `results`, and the report flags `extra`.
    let batch = |seed: &str, results: &Path, extra: &[&str]| {
        let mut args = vec![
            "batch",
            "--scenes",
            scenes.to_str().unwrap(),
            "--trials-per-scene",
            "8",
            "--seed",
            seed,
            "--results",
            results.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        simgrasp(&args)
    };
    let out = batch("11", &results, &["--json", base.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&base).unwrap()).unwrap();
    let box_row = report["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["scene"] == "box")
        .unwrap();
    assert_eq!(
        box_row["successes"], 8,
        "the box lifts in every trial: {box_row}"
    );
    assert_eq!(report["trials"].as_array().unwrap().len(), 16);
    let merge = |results: &Path, md: &Path| {
        simgrasp(&[
            "merge",
            results.to_str().unwrap(),
            "--baseline",
            base.to_str().unwrap(),
            "--markdown",
            md.to_str().unwrap(),
        ])
    };
    // One trial flips: listed by key, not significant (p = 1/2).
    let one = dir.path().join("one.jsonl");
    let flipped = with_drops(&results, 1, &one);
    let md = dir.path().join("one.md");
    let out = merge(&one, &md);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&md).unwrap();
    let (index, seed) = flipped[0];
    assert!(
        text.contains(&format!("| box | {index} | {seed} | success | dropped |")),
        "{text}"
    );
    assert!(
        text.contains("| box | paired | 7/8 | 8/8 | 1 / 0 | 0.5000 |"),
        "{text}"
    );
    // Seven flip: p = 1/128 < 0.01, the paired gate fails and says why.
    let seven = dir.path().join("seven.jsonl");
    with_drops(&results, 7, &seven);
    let out = merge(&seven, &dir.path().join("seven.md"));
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("regression: `box`: 1 of 8 now vs 8 of 8")
            && stderr.contains("paired McNemar test, one-sided p = 0.0078"),
        "{stderr}"
    );
    // Another seed: other trials, so the unpaired test; the same scenes pass.
    let other = dir.path().join("other.jsonl");
    let md = dir.path().join("other.md");
    let out = batch(
        "12",
        &other,
        &[
            "--baseline",
            base.to_str().unwrap(),
            "--markdown",
            md.to_str().unwrap(),
        ],
    );
    let text = std::fs::read_to_string(&md).unwrap();
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("| box | unpaired |")
            && text.contains("the trials differ from the baseline's"),
        "{text}"
    );
    // A scene missing from this run fails by name.
    let only_ball = dir.path().join("ball.jsonl");
    let ball: Vec<String> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .filter(|l| l.contains("\"scene\":\"ball\""))
        .map(str::to_string)
        .collect();
    std::fs::write(&only_ball, ball.join("\n") + "\n").unwrap();
    // Half the batch's plan: refused as incomplete, unless --partial says to report on it.
    let out = merge(&only_ball, &dir.path().join("ball.md"));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("8 of 16 planned trials found (8 missing): 1 scene(s) without any record"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = simgrasp(&[
        "merge",
        only_ball.to_str().unwrap(),
        "--partial",
        "--baseline",
        base.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("scene `box` is in the baseline but not in this run")
    );
}

/// `--screen`: each batch record's rank and refused rectangles are what the unscreened loop finds
/// when it tries the best five in turn (`trial --top 5`, no screening): the first that projects is
/// the one the screened batch tried, with the same trial; the ones before it were refused for the
/// same reasons. A results file holds one screen: resuming it with another is refused, and records
/// without screening carry no screening fields, so their settings hash is what it was.
#[test]
fn a_screened_batch_tries_the_first_rectangle_the_unscreened_loop_finds_projecting() {
    let dir = tempfile::tempdir().unwrap();
    let mug = scenes_dir().join("mug.ron");
    let results = dir.path().join("screened.jsonl");
    let run = |screen: &str| {
        simgrasp(&[
            "batch",
            "--scenes",
            mug.to_str().unwrap(),
            "--trials-per-scene",
            "4",
            "--seed",
            "11",
            "--predictor",
            "learned",
            "--screen",
            screen,
            "--results",
            results.to_str().unwrap(),
        ])
    };
    let out = run("5");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let records: Vec<serde_json::Value> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(records.len(), 4);
    let mut screened_somewhere = false;
    for record in &records {
        assert_eq!(record["settings"]["screen"], 5);
        // The learned predictor's peaks are 5 px apart, and its fingerprint says so.
        let fingerprint = record["settings"]["predictor"].as_str().unwrap();
        assert!(fingerprint.contains(":peaks-5px"), "{fingerprint}");
        let seed = record["seed"].as_u64().unwrap().to_string();
        let json = dir.path().join(format!("alone_{seed}.json"));
        let alone = simgrasp(&[
            "trial",
            "--scene",
            mug.to_str().unwrap(),
            "--perturb",
            "standard",
            "--seed",
            &seed,
            "--predictor",
            "learned",
            "--top",
            "5",
            "--screen",
            "1",
            "--json",
            json.to_str().unwrap(),
        ]);
        assert!(
            alone.status.success(),
            "{}",
            String::from_utf8_lossy(&alone.stderr)
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let attempts = report["attempts"].as_array().unwrap();
        let screened = record["screened"].as_array().cloned().unwrap_or_default();
        let rank = record["rank"].as_u64().unwrap_or(1) as usize;
        match attempts.iter().position(|a| a["rejection"].is_null()) {
            Some(i) => {
                // The first rectangle that projects: the one tried, the ones before it refused.
                let tried = &attempts[i];
                assert_eq!(rank, i + 1, "seed {seed}");
                assert_eq!(record["rectangle"], tried["rectangle"], "seed {seed}");
                assert_eq!(record["outcome"], tried["trial"]["outcome"], "seed {seed}");
                assert_eq!(record["lift_height_m"], tried["trial"]["lift_height_m"]);
                assert_eq!(screened.len(), i, "seed {seed}");
            }
            None => {
                // None of the five projects: the best stands for the trial, the rest follow.
                assert_eq!(rank, 1, "seed {seed}");
                assert_eq!(record["rejection"], attempts[0]["rejection"], "seed {seed}");
                assert_eq!(screened.len(), attempts.len() - 1, "seed {seed}");
            }
        }
        for s in &screened {
            let r = s["rank"].as_u64().unwrap() as usize;
            assert_eq!(
                s["rectangle"],
                attempts[r - 1]["rectangle"],
                "seed {seed} rank {r}"
            );
            assert_eq!(
                s["rejection"],
                attempts[r - 1]["rejection"],
                "seed {seed} rank {r}"
            );
        }
        screened_somewhere |= !screened.is_empty();
    }
    assert!(screened_somewhere, "no trial of these needed the screen");
    // Another screen is another batch.
    let other = run("1");
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("screen"), "{stderr}");
    // A peak distance needs a map network.
    let lone = simgrasp(&[
        "batch",
        "--scenes",
        mug.to_str().unwrap(),
        "--predictor",
        "analytic",
        "--results",
        plain_path(&dir).as_str(),
        "--peak-distance",
        "5",
    ]);
    let stderr = String::from_utf8_lossy(&lone.stderr);
    assert_eq!(lone.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--peak-distance"), "{stderr}");
    // Without screening, nothing of it is written.
    let plain = PathBuf::from(plain_path(&dir));
    let out = simgrasp(&[
        "batch",
        "--scenes",
        mug.to_str().unwrap(),
        "--trials-per-scene",
        "1",
        "--screen",
        "1",
        "--results",
        plain.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = std::fs::read_to_string(&plain).unwrap();
    let record: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
    for key in ["rank", "screened"] {
        assert!(record.get(key).is_none(), "{key}: {line}");
    }
    assert!(record["settings"].get("screen").is_none(), "{line}");
}

fn plain_path(dir: &tempfile::TempDir) -> String {
    dir.path().join("plain.jsonl").to_str().unwrap().to_string()
}

/// Issue 49, case 7: a trial the projection refused measured no lift and no slip. Its record holds
/// `null` for both (it held 0.0), and the report's mean lift is over the trials that measured
/// one, saying over how many (it averaged the 0.0 in). The learned predictor's best rectangle on
/// the third perturbed mug of the default seed is too narrow for the body (`jaws_blocked`,
/// unscreened).
#[cfg(feature = "torch")]
#[test]
fn an_unmeasured_lift_is_null_and_the_mean_is_over_the_measured() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let text = std::fs::read_to_string(scenes_dir().join("mug.ron")).unwrap();
    let text = text
        .replace(
            "\"meshes/",
            &format!("\"{}/meshes/", scenes_dir().display()),
        )
        .replace(
            "\"../robots/",
            &format!("\"{}/../robots/", scenes_dir().display()),
        );
    std::fs::write(scenes.join("mug.ron"), text).unwrap();
    let (results, json) = (dir.path().join("r.jsonl"), dir.path().join("r.json"));
    let out = simgrasp(&[
        "batch",
        "--scenes",
        scenes.to_str().unwrap(),
        "--trials-per-scene",
        "3",
        "--screen",
        "1",
        "--results",
        results.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let records: Vec<serde_json::Value> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let outcomes: Vec<&str> = {
        let mut by_index: Vec<(u64, &str)> = records
            .iter()
            .map(|r| (r["index"].as_u64().unwrap(), r["outcome"].as_str().unwrap()))
            .collect();
        by_index.sort();
        by_index.into_iter().map(|(_, o)| o).collect()
    };
    assert_eq!(outcomes, ["success", "success", "jaws_blocked"]);
    let mut lifts = Vec::new();
    for r in &records {
        if r["outcome"] == "jaws_blocked" {
            assert!(r["lift_height_m"].is_null() && r["slip_m"].is_null(), "{r}");
        } else {
            lifts.push(r["lift_height_m"].as_f64().unwrap());
        }
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let overall = &report["overall"];
    assert_eq!(overall["lift_measured"], 2);
    let mean = overall["mean_lift_m"].as_f64().unwrap();
    assert!(
        ((lifts[0] + lifts[1]) / 2.0 - mean).abs() < 1e-12,
        "{mean} {lifts:?}"
    );
    assert_eq!(overall["slip_measured"], 2);
    let markdown = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        markdown.contains(&format!("{mean:.3} m (over 2 of 3)")),
        "{markdown}"
    );
}

/// Issue 48: a rerun of the baseline's trials on the machine it was recorded on is compared
/// exactly. The analytic batch recorded with --write-baseline, rerun: exact, nothing changed, exit
/// 0. The same baseline with one trial's outcome and lift edited (one flip: the paired test needs
/// seven): exit 1 naming that trial and what changed, in the Markdown and the JUnit XML.
#[test]
fn an_exact_rerun_fails_on_one_changed_trial() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = two_scenes(dir.path());
    let results = dir.path().join("r.jsonl");
    let (base, junit) = (dir.path().join("base.json"), dir.path().join("j.xml"));
    let b = base.to_str().unwrap();
    let out = batch(
        &scenes,
        &results,
        &[
            "--predictor",
            "analytic",
            "--write-baseline",
            b,
            "--reason",
            "test",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let again = batch(
        &scenes,
        &results,
        &["--predictor", "analytic", "--baseline", b],
    );
    let text = String::from_utf8_lossy(&again.stdout).into_owned();
    assert_eq!(again.status.code(), Some(0), "{text}");
    assert!(
        text.contains("Exact rerun: yes") && text.contains("; 0 trial(s) changed"),
        "{text}"
    );
    let mut edited: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&base).unwrap()).unwrap();
    let trial = &mut edited["trials"][3];
    let (scene, index) = (
        trial["scene"].as_str().unwrap().to_string(),
        trial["index"].as_u64().unwrap(),
    );
    assert_eq!(trial["outcome"], "success", "{trial}");
    trial["outcome"] = "dropped".into();
    trial["success"] = false.into();
    let lift = trial["lift_height_m"].as_f64().unwrap();
    trial["lift_height_m"] = (lift - 0.01).into();
    let edited_path = dir.path().join("edited.json");
    std::fs::write(&edited_path, edited.to_string()).unwrap();
    let changed = batch(
        &scenes,
        &results,
        &[
            "--predictor",
            "analytic",
            "--baseline",
            edited_path.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
        ],
    );
    let err = String::from_utf8_lossy(&changed.stderr).into_owned();
    assert_eq!(changed.status.code(), Some(1), "{err}");
    let expected = format!(
        "exact rerun: `{scene}` #{index} (seed {}) changed: outcome dropped -> success, lift {:.6} -> {lift:.6} m",
        edited["trials"][3]["seed"],
        lift - 0.01
    );
    assert!(err.contains(&expected), "{expected}\n{err}");
    assert!(
        std::fs::read_to_string(&junit)
            .unwrap()
            .contains("exact rerun:")
    );
}
