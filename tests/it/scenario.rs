//! The benchmark scenarios: a pile settles without interpenetration and on the table; removing
//! a lifted object leaves the others where they settled; two objects lifted at once is a double
//! pick; resumed and sharded runs give what one unbroken run gives; and the command line's
//! report adds up from its results file.

use crate::common::{gripper_urdf, path, simgrasp};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use simgrasp::grasp::outcome::OutcomeKind;
use simgrasp::objects::{Kind, LibraryConfig, generate_library};
use simgrasp::predict::AnalyticPredictor;
use simgrasp::runs::bench::{
    ObjectLibrary, Outputs, Scenario, ScenarioConfig, attempt, merge_results, pile_poses,
    run_scenario, with_objects,
};
use simgrasp::runs::shard::Shard;
use simgrasp::scene::View;
use simgrasp::sim::convert::to_pose;
use std::path::Path;

fn library(dir: &Path, count: usize, seed: u64, kinds: &[Kind]) -> ObjectLibrary {
    sized_library(dir, count, seed, kinds, 0.10)
}

/// A library sized against a gripper opening `max_opening_m` wide (every kind when `kinds` is
/// empty).
fn sized_library(
    dir: &Path,
    count: usize,
    seed: u64,
    kinds: &[Kind],
    max_opening_m: f64,
) -> ObjectLibrary {
    let kinds = if kinds.is_empty() {
        Kind::ALL.to_vec()
    } else {
        kinds.to_vec()
    };
    generate_library(
        dir,
        &LibraryConfig {
            count,
            seed,
            kinds,
            max_opening_m,
        },
    )
    .unwrap();
    ObjectLibrary::open(dir, &gripper_urdf()).unwrap()
}

/// The deepest overlap between the decomposed shapes of two objects at their poses, m (0 when
/// apart), by parry's exact contact query on every pair of convex parts.
fn overlap_m(a: &Path, pose_a: &Isometry3<f64>, b: &Path, pose_b: &Isometry3<f64>) -> f64 {
    let (sa, sb) = (
        simgrasp::sim::decomposed_mesh(a, [1.0; 3]).unwrap(),
        simgrasp::sim::decomposed_mesh(b, [1.0; 3]).unwrap(),
    );
    let mut deepest = 0.0f64;
    for (pa, ga) in &sa.parts {
        for (pb, gb) in &sb.parts {
            let (wa, wb) = (to_pose(pose_a) * *pa, to_pose(pose_b) * *pb);
            if let Ok(Some(c)) =
                rapier3d::parry::query::contact(&wa, ga.as_ref(), &wb, gb.as_ref(), 0.0)
            {
                deepest = deepest.max(-f64::from(c.dist));
            }
        }
    }
    deepest
}

#[test]
fn a_pile_settles_without_interpenetration_on_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let lib = library(dir.path(), 10, 41, &[]);
    for round in 0..2 {
        let members: Vec<usize> = (0..5).map(|k| (k * 2 + round) % 10).collect();
        let template = lib
            .scene(
                "pile_test",
                &members,
                &vec![Isometry3::identity(); 5],
                View::Top,
            )
            .unwrap();
        let mut rng = simgrasp::util::rng::SplitMix64::new(round as u64);
        let poses = pile_poses(&lib, &template, &members, &mut rng).unwrap();
        let table = &template.scene.table;
        for (k, pose) in poses.iter().enumerate() {
            let (lo, hi) = lib.objects[members[k]].bounds(pose);
            assert!(lo.z > table.height_m - 0.002, "{k} sank to {}", lo.z);
            assert!(
                lo.x > -table.size_m.0 / 2.0
                    && hi.x < table.size_m.0 / 2.0
                    && lo.y > -table.size_m.1 / 2.0
                    && hi.y < table.size_m.1 / 2.0,
                "object {k} is off the table: {lo:?} .. {hi:?}"
            );
            // Dropped from at least 10 cm: it came down.
            assert!(
                lo.z < table.height_m + 0.10,
                "object {k} hovers at {}",
                lo.z
            );
            for j in 0..k {
                let d = overlap_m(
                    &lib.objects[members[k]].mesh_path,
                    pose,
                    &lib.objects[members[j]].mesh_path,
                    &poses[j],
                );
                assert!(
                    d <= 0.002,
                    "objects {j} and {k} overlap by {:.2} mm",
                    d * 1000.0
                );
            }
        }
    }
}

#[test]
fn removing_a_lifted_object_leaves_the_others_where_they_settled() {
    let dir = tempfile::tempdir().unwrap();
    let lib = library(dir.path(), 3, 5, &[Kind::Cup]);
    let members = [0, 1, 2];
    // Far apart in a row (7 to 10 cm gaps): the analytic baseline's best grasp takes one.
    let poses: Vec<Isometry3<f64>> = [-0.15, 0.0, 0.15]
        .iter()
        .map(|&x| {
            Isometry3::from_parts(Translation3::new(x, 0.0, 0.721), UnitQuaternion::identity())
        })
        .collect();
    let template = lib.scene("row", &members, &poses, View::Top).unwrap();
    let settled = simgrasp::runs::bench::settle(&template).unwrap();
    let state = with_objects(&template, &[0, 1, 2], &settled);
    let gripper = simgrasp::gripper::GripperModel::load(&lib.gripper_urdf).unwrap();
    let config = ScenarioConfig {
        scenario: Scenario::Packed,
        ..ScenarioConfig::default()
    };
    let predictor = AnalyticPredictor::default();
    let (record, next) = attempt(&state, &gripper, &predictor, &config, None).unwrap();
    assert_eq!(record.outcome, OutcomeKind::Success, "{}", record.reason);
    let next = next.unwrap();
    let lifted = record.target.clone().unwrap();
    assert_eq!(record.lifted, vec![lifted.clone()]);
    let left: Vec<&str> = next.scene.objects.iter().map(|o| o.name.as_str()).collect();
    let expected: Vec<&str> = state
        .scene
        .objects
        .iter()
        .map(|o| o.name.as_str())
        .filter(|n| *n != lifted)
        .collect();
    assert_eq!(left, expected);
    for object in &next.scene.objects {
        let before = state
            .scene
            .objects
            .iter()
            .find(|o| o.name == object.name)
            .unwrap();
        let (a, b) = (before.pose.position_m, object.pose.position_m);
        let moved = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2) + (a.2 - b.2).powi(2)).sqrt();
        assert!(
            moved < 0.001,
            "`{}` moved {:.2} mm",
            object.name,
            moved * 1000.0
        );
    }
}

#[test]
fn two_objects_lifted_at_once_is_a_double_pick() {
    use simgrasp::sim::{TargetRule, Trial};
    let dir = tempfile::tempdir().unwrap();
    let lib = sized_library(dir.path(), 8, 9, &[Kind::Block], 0.06);
    // Two blocks touching side by side along X, squeezed together across both 2 cm below the
    // taller top: the narrowest pair along X whose lower top is at least 1 cm above the fingertips.
    let bounds = |k: usize| lib.objects[k].bounds(&Isometry3::identity());
    let width = |k: usize| bounds(k).1.x - bounds(k).0.x;
    let top = |k: usize| bounds(k).1.z - bounds(k).0.z;
    let gripper = simgrasp::gripper::GripperModel::load(&lib.gripper_urdf).unwrap();
    let mut pairs: Vec<[usize; 2]> = (0..8)
        .flat_map(|a| (a + 1..8).map(move |b| [a, b]))
        .filter(|&[a, b]| {
            width(a) + width(b) < gripper.max_opening_m() - 0.02
                && top(a).min(top(b)) > top(a).max(top(b)) - 0.01
                && top(a).min(top(b)) > 0.03
        })
        .collect();
    pairs.sort_by(|p, q| (width(p[0]) + width(p[1])).total_cmp(&(width(q[0]) + width(q[1]))));
    let pair = *pairs
        .first()
        .expect("a pair of blocks that fits the gripper");
    let (w0, w1) = (width(pair[0]), width(pair[1]));
    let gap = 0.0005;
    let xs = [-(w0 + gap) / 2.0, (w1 + gap) / 2.0];
    let poses: Vec<Isometry3<f64>> = (0..2)
        .map(|k| {
            let (lo, hi) = lib.objects[pair[k]].bounds(&Isometry3::identity());
            let c = (lo + hi) / 2.0;
            Isometry3::from_parts(
                Translation3::new(xs[k] - c.x, -c.y, 0.7205),
                UnitQuaternion::identity(),
            )
        })
        .collect();
    let scene = lib.scene("pair", &pair, &poses, View::Top).unwrap();
    let taller = (0..2)
        .map(|k| lib.objects[pair[k]].bounds(&poses[k]).1.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let across = w0 + w1 + gap;
    let grasp = crate::common::top_down(0.0, 0.0, taller - 0.02, across + 0.015);
    let trial = Trial::new(&scene, &gripper)
        .with_target(TargetRule::Grasped)
        .run_in_clutter(&grasp, None)
        .unwrap();
    assert_eq!(trial.lifted, vec![0, 1], "{}", trial.result.reason);
    assert_eq!(trial.result.outcome, OutcomeKind::DoublePick);
    assert!(!trial.result.success);
    // The same grasp about the first object only (single-target scenes): one finger on each
    // block, so the first is not held by two, whatever rose.
    let single = Trial::new(&scene, &gripper).run(&grasp, None).unwrap();
    assert_eq!(single.outcome, OutcomeKind::Dropped, "{}", single.reason);
    assert!(
        single.reason.contains("only one finger"),
        "{}",
        single.reason
    );
}

#[test]
fn resumed_and_sharded_runs_give_the_unbroken_run() {
    let dir = tempfile::tempdir().unwrap();
    let lib = library(
        &dir.path().join("lib"),
        6,
        12,
        &[Kind::Block, Kind::Cup, Kind::Egg],
    );
    let gripper = simgrasp::gripper::GripperModel::load(&lib.gripper_urdf).unwrap();
    let predictor = AnalyticPredictor::default();
    let config = ScenarioConfig {
        scenario: Scenario::Packed,
        rounds: Some(3),
        objects_per_round: 2,
        ..ScenarioConfig::default()
    };
    let run = |config: &ScenarioConfig, shard: Shard, file: &Path| {
        run_scenario(
            &lib,
            &gripper,
            &predictor,
            config,
            shard,
            Outputs {
                results: Some(file),
                pictures: None,
            },
            &|| {},
        )
        .unwrap()
    };
    let whole_file = dir.path().join("whole.jsonl");
    let whole = run(&config, Shard::WHOLE, &whole_file);
    assert_eq!(
        whole.iter().map(|r| r.round).collect::<Vec<_>>(),
        vec![0, 1, 2]
    );
    // Resumed: two rounds, then three on the same file (only the third runs).
    let resumed_file = dir.path().join("resumed.jsonl");
    run(
        &ScenarioConfig {
            rounds: Some(2),
            ..config.clone()
        },
        Shard::WHOLE,
        &resumed_file,
    );
    let resumed = run(&config, Shard::WHOLE, &resumed_file);
    // Rounds 0 and 1 of `resumed` were read back from the file: compared as written (a
    // quaternion read back is renormalised, a bit off in the last place).
    assert_eq!(
        resumed.iter().map(|r| r.round).collect::<Vec<_>>(),
        vec![0, 1, 2]
    );
    assert_eq!(
        merge_results(std::slice::from_ref(&resumed_file)).unwrap(),
        merge_results(std::slice::from_ref(&whole_file)).unwrap()
    );
    assert_eq!(
        std::fs::read_to_string(&resumed_file)
            .unwrap()
            .lines()
            .count(),
        3
    );
    // Sharded: 0/2 holds rounds 0 and 2, 1/2 round 1; merged, the unbroken run.
    let shards: Vec<_> = (0..2)
        .map(|i| {
            let file = dir.path().join(format!("shard{i}.jsonl"));
            let records = run(&config, Shard { index: i, count: 2 }, &file);
            (file, records)
        })
        .collect();
    assert_eq!(
        shards[0].1.iter().map(|r| r.round).collect::<Vec<_>>(),
        vec![0, 2]
    );
    // Compared as written: a quaternion read back is renormalised, a bit off in the last place.
    let merged = merge_results(&[shards[1].0.clone(), shards[0].0.clone()]).unwrap();
    assert_eq!(
        merged,
        merge_results(std::slice::from_ref(&whole_file)).unwrap()
    );
    assert_eq!((merged.planned, merged.missing.len()), (Some(3), 0));
    // Issue 49, case 6 for bench: a shard left out is named (rounds 0 and 2 of the 3), exit 2,
    // or with --partial a report whose first line says so.
    let alone = merge_results(std::slice::from_ref(&shards[1].0)).unwrap();
    assert_eq!(alone.missing, vec![0, 2]);
    let one = crate::common::path(&shards[1].0);
    let refused = crate::common::simgrasp(&["merge", one]);
    let err = String::from_utf8_lossy(&refused.stderr).into_owned();
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(err.contains("2 of 3 rounds are missing (0, 2)"), "{err}");
    let partial = crate::common::simgrasp(&["merge", one, "--partial"]);
    let text = String::from_utf8_lossy(&partial.stdout).into_owned();
    assert_eq!(partial.status.code(), Some(0), "{text}");
    assert_eq!(
        text.lines().next(),
        Some("**Partial merge**: 2 of 3 rounds are missing (0, 2).")
    );
    // Another seed in the same file is refused, naming the file, the line and the setting.
    let error = run_scenario(
        &lib,
        &gripper,
        &predictor,
        &ScenarioConfig {
            seed: 1,
            ..config.clone()
        },
        Shard::WHOLE,
        Outputs {
            results: Some(&whole_file),
            pictures: None,
        },
        &|| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        error.contains("whole.jsonl:1") && error.contains("seed"),
        "{error}"
    );
}

#[test]
fn the_command_line_report_adds_up_from_the_results_file() {
    let dir = tempfile::tempdir().unwrap();
    let lib_dir = dir.path().join("lib");
    library(&lib_dir, 4, 3, &[]);
    let results = dir.path().join("iso.jsonl");
    let json = dir.path().join("iso.json");
    let out = simgrasp(&[
        "bench",
        "--scenario",
        "isolated",
        "--objects",
        path(&lib_dir),
        "--attempts",
        "2",
        "--results",
        path(&results),
        "--json",
        path(&json),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4, "one line per object");
    let (mut k, mut n) = (0, 0);
    for line in &lines {
        for a in line["attempts"].as_array().unwrap() {
            n += 1;
            k += usize::from(a["success"].as_bool().unwrap());
        }
    }
    assert_eq!(n, 8);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(report["success"]["k"], k);
    assert_eq!(report["success"]["n"], n);
    assert_eq!(report["per_object"].as_array().unwrap().len(), 4);
    // The baseline gate: the same report passes; one with every attempt a success fails it
    // whenever this run missed at least twice in eight (p < 0.01 needs it).
    let again = simgrasp(&["merge", path(&results), "--baseline", path(&json)]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let mut perfect = report.clone();
    perfect["success"] = serde_json::json!({"k": 200, "n": 200, "rate": 1.0, "ci95": [0.98, 1.0]});
    let perfect_path = dir.path().join("perfect.json");
    std::fs::write(&perfect_path, perfect.to_string()).unwrap();
    let gated = simgrasp(&["merge", path(&results), "--baseline", path(&perfect_path)]);
    let p = simgrasp::util::stats::p_value_below(k, n, 200, 200);
    assert_eq!(
        gated.status.code(),
        Some(if p < 0.01 { 1 } else { 0 }),
        "p = {p}"
    );
    // Bad input is exit 2, naming what was wrong, before anything runs: a baseline of another
    // scenario, more objects per round than the library holds.
    let packed_results = dir.path().join("packed.jsonl");
    let mut base = vec![
        "bench",
        "--scenario",
        "packed",
        "--objects",
        path(&lib_dir),
        "--results",
        path(&packed_results),
    ];
    base.extend(["--baseline", path(&json)]);
    let refused = simgrasp(&base);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("iso.json") && stderr.contains("isolated"),
        "{stderr}"
    );
    assert!(!packed_results.exists());
    base.truncate(7);
    base.extend(["--objects-per-round", "5"]);
    let refused = simgrasp(&base);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("holds 4 objects, fewer than the 5"),
        "{stderr}"
    );
    // Issue 49, case 9: isolated rounds beyond the library repeated its objects; a baseline with
    // more successes than tries was read as a rate above 1. Case 12: 4294967295 rounds
    // allocated a 32 GB plan.
    let isolated = |extra: &[&str]| {
        let mut args = vec![
            "bench",
            "--scenario",
            "isolated",
            "--objects",
            path(&lib_dir),
        ];
        args.extend(extra);
        let out = simgrasp(&args);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        stderr
    };
    let stderr = isolated(&["--rounds", "5"]);
    assert!(
        stderr.contains("--rounds: 5 isolated rounds, but the library holds 4 objects"),
        "{stderr}"
    );
    let stderr = isolated(&["--rounds", "4294967295", "--objects-per-round", "1"]);
    assert!(
        stderr.contains("--rounds: 4294967295 is more than a run takes (100000)"),
        "{stderr}"
    );
    let mut impossible = report.clone();
    impossible["success"] = serde_json::json!({"k": 9, "n": 8, "rate": 1.125, "ci95": [0.7, 1.0]});
    let impossible_path = dir.path().join("impossible.json");
    std::fs::write(&impossible_path, impossible.to_string()).unwrap();
    let stderr = isolated(&["--baseline", path(&impossible_path)]);
    assert!(
        stderr.contains("impossible.json: success: 9 successes of 8 tries"),
        "{stderr}"
    );
}

#[test]
fn synth_from_objects_writes_positives_that_lift_one_object_again() {
    use simgrasp::grasp::{Projection, ProjectionConfig, project};
    use simgrasp::sim::{TargetRule, Trial};
    let dir = tempfile::tempdir().unwrap();
    let lib_dir = dir.path().join("lib");
    let lib = library(&lib_dir, 5, 21, &[Kind::Block, Kind::Cup, Kind::Bottle]);
    let out = dir.path().join("set");
    let run = simgrasp(&[
        "synth",
        "--objects",
        path(&lib_dir),
        "--scenario",
        "packed",
        "--objects-per-scene",
        "2",
        "--images",
        "2",
        "--candidates",
        "6",
        "--seed",
        "4",
        "--out",
        path(&out),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let settings = simgrasp::runs::synth::read_settings(&out.join("synth.json")).unwrap();
    let objects = settings.objects.clone().unwrap();
    assert_eq!(objects.scenario, Scenario::Packed);
    assert_eq!(settings.library.len(), 5);
    let records = simgrasp::runs::synth::read_manifest(&out.join("synth.jsonl")).unwrap();
    assert_eq!(records.len(), 2);
    let gripper = simgrasp::gripper::GripperModel::load(&lib.gripper_urdf).unwrap();
    let geometry = gripper.geometry();
    for record in &records {
        // The record's draw rebuilt: its first object is the image's object id, and the first
        // positive written lifts exactly one object again.
        let (object_id, name, scene) =
            simgrasp::runs::synth::objects_scene(&lib, &objects, settings.view, record.seed)
                .unwrap();
        assert_eq!(
            (object_id, name.as_str()),
            (record.object_id, record.scene.as_str())
        );
        assert_eq!(scene.scene.objects.len(), 2);
        // In the lights, surfaces and camera the set's randomisation drew, through its sensor.
        let simgrasp::runs::synth::DomainScene { scene, sensor, .. } =
            simgrasp::runs::synth::randomised_domain(
                scene,
                &settings.sensor,
                settings.randomisation.as_ref(),
                record.seed,
            )
            .unwrap();
        let (folder, stem) = simgrasp::runs::synth::image_location(&out, record.id);
        let cpos = std::fs::read_to_string(folder.join(format!("{stem}cpos.txt"))).unwrap();
        let rect = simgrasp::cornell::parse_rectangles(&cpos, Path::new("cpos"))
            .unwrap()
            .rectangles[0];
        let rgbd = sensor
            .apply(
                &simgrasp::sim::capture::render_settled(&scene).unwrap(),
                simgrasp::runs::synth::sensor_seed(record.seed),
            )
            .unwrap();
        let Projection::Grasp(g) =
            project(&rect, &rgbd, &geometry, &ProjectionConfig::default()).unwrap()
        else {
            panic!("a written positive must project");
        };
        let trial = Trial::new(&scene, &gripper)
            .with_target(TargetRule::Grasped)
            .run_in_clutter(&g.pose, None)
            .unwrap();
        assert!(trial.result.success, "{}", trial.result.reason);
        assert_eq!(trial.lifted.len(), 1);
    }
}

/// The analytic baseline's rectangles, each preceded by the same rectangle opened five times wider
/// (more than the gripper opens: the projection under the exact opening rule refuses it).
struct WideFirst(AnalyticPredictor);

impl simgrasp::Predictor for WideFirst {
    fn name(&self) -> &str {
        "wide-first"
    }

    fn predict(&self, rgbd: &simgrasp::Rgbd) -> simgrasp::Result<Vec<simgrasp::Grasp5>> {
        self.0.predict(rgbd)
    }

    fn predict_for(
        &self,
        rgbd: &simgrasp::Rgbd,
        limits: &simgrasp::grasp::GraspLimits,
    ) -> simgrasp::Result<Vec<simgrasp::Grasp5>> {
        let best = self.0.predict_for(rgbd, limits)?;
        Ok(best
            .iter()
            .flat_map(|r| {
                let wide = simgrasp::Grasp5 {
                    opening_px: r.opening_px * 5.0,
                    ..*r
                };
                [wide, *r]
            })
            .collect())
    }
}

/// A generated cup upright at the table's centre, settled: its library, the table state and the
/// library's gripper.
fn one_settled_cup(
    dir: &Path,
) -> (
    ObjectLibrary,
    simgrasp::scene::LoadedScene,
    simgrasp::gripper::GripperModel,
) {
    let lib = library(dir, 1, 5, &[Kind::Cup]);
    let poses = [Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.721),
        UnitQuaternion::identity(),
    )];
    let template = lib.scene("one", &[0], &poses, View::Top).unwrap();
    let state = with_objects(
        &template,
        &[0],
        &simgrasp::runs::bench::settle(&template).unwrap(),
    );
    let gripper = simgrasp::gripper::GripperModel::load(&lib.gripper_urdf).unwrap();
    (lib, state, gripper)
}

#[test]
fn an_attempt_tries_the_best_rectangle_the_projection_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let (_, state, gripper) = one_settled_cup(dir.path());
    // The exact opening rule refuses the widened rectangle (the default would clamp it to the
    // widest opening and try it).
    let config = ScenarioConfig {
        projection: simgrasp::grasp::ProjectionConfig {
            opening: simgrasp::grasp::OpeningRule::Exact,
            ..Default::default()
        },
        ..ScenarioConfig::default()
    };
    let plain = attempt(
        &state,
        &gripper,
        &AnalyticPredictor::default(),
        &config,
        None,
    )
    .unwrap()
    .0;
    let wide = attempt(
        &state,
        &gripper,
        &WideFirst(AnalyticPredictor::default()),
        &config,
        None,
    )
    .unwrap()
    .0;
    assert_eq!(plain.refused, 0);
    assert_eq!(wide.refused, 1, "{}", wide.reason);
    assert_eq!(wide.rectangle, plain.rectangle);
    assert_eq!((wide.outcome, wide.success), (plain.outcome, plain.success));
    assert!(wide.rejection.is_none());
}

/// The analytic baseline's best rectangle after `wide` copies of it opened five times wider (the
/// exact opening rule refuses each).
struct WidePrefix(AnalyticPredictor, usize);

impl simgrasp::Predictor for WidePrefix {
    fn name(&self) -> &str {
        "wide-prefix"
    }

    fn predict(&self, rgbd: &simgrasp::Rgbd) -> simgrasp::Result<Vec<simgrasp::Grasp5>> {
        self.0.predict(rgbd)
    }

    fn predict_for(
        &self,
        rgbd: &simgrasp::Rgbd,
        limits: &simgrasp::grasp::GraspLimits,
    ) -> simgrasp::Result<Vec<simgrasp::Grasp5>> {
        let best = self.0.predict_for(rgbd, limits)?[0];
        let wide = simgrasp::Grasp5 {
            opening_px: best.opening_px * 5.0,
            ..best
        };
        Ok(std::iter::repeat_n(wide, self.1)
            .chain(std::iter::once(best))
            .collect())
    }
}

#[test]
fn an_attempt_looks_at_no_more_than_its_screen_of_rectangles() {
    let dir = tempfile::tempdir().unwrap();
    let (lib, state, gripper) = one_settled_cup(dir.path());
    let exact = simgrasp::grasp::ProjectionConfig {
        opening: simgrasp::grasp::OpeningRule::Exact,
        ..Default::default()
    };
    let with_screen = |screen: usize| ScenarioConfig {
        projection: exact,
        screen,
        ..ScenarioConfig::default()
    };
    assert_eq!(ScenarioConfig::default().screen, 5);
    // The screen is recorded with the results.
    let recorded =
        simgrasp::runs::bench::settings(&lib, &AnalyticPredictor::default(), &with_screen(3))
            .unwrap();
    assert_eq!(recorded.screen, Some(3));
    let plain = attempt(
        &state,
        &gripper,
        &AnalyticPredictor::default(),
        &with_screen(1),
        None,
    )
    .unwrap()
    .0;
    // Five refused rectangles, then the plain one sixth: a screen of 5 never reaches it.
    let predictor = WidePrefix(AnalyticPredictor::default(), 5);
    let five = attempt(&state, &gripper, &predictor, &with_screen(5), None)
        .unwrap()
        .0;
    assert_eq!(five.refused, 5, "{}", five.reason);
    assert!(five.grasp.is_none() && five.rejection.is_some());
    assert!(!five.success);
    assert!(
        five.reason
            .starts_with("the projection refused the best 5 of 6 rectangles"),
        "{}",
        five.reason
    );
    // A screen of 6 tries it, as the plain predictor does.
    let six = attempt(&state, &gripper, &predictor, &with_screen(6), None)
        .unwrap()
        .0;
    assert_eq!(six.refused, 5);
    assert_eq!(six.rectangle, plain.rectangle);
    assert_eq!((six.outcome, six.success), (plain.outcome, plain.success));
}

/// Proposes one given rectangle.
struct Given(simgrasp::Grasp5);

impl simgrasp::Predictor for Given {
    fn name(&self) -> &str {
        "given"
    }

    fn predict(&self, _: &simgrasp::Rgbd) -> simgrasp::Result<Vec<simgrasp::Grasp5>> {
        Ok(vec![self.0])
    }
}

#[test]
fn a_ceiling_attempt_is_the_attempt_of_the_candidate_that_lifted() {
    use simgrasp::runs::bench::ceiling_attempt;
    let dir = tempfile::tempdir().unwrap();
    let lib = library(dir.path(), 2, 5, &[Kind::Cup, Kind::Block]);
    let poses = [
        Isometry3::from_parts(
            Translation3::new(-0.06, 0.0, 0.721),
            UnitQuaternion::identity(),
        ),
        Isometry3::from_parts(
            Translation3::new(0.06, 0.0, 0.721),
            UnitQuaternion::identity(),
        ),
    ];
    let template = lib.scene("two", &[0, 1], &poses, View::Top).unwrap();
    let state = with_objects(
        &template,
        &[0, 1],
        &simgrasp::runs::bench::settle(&template).unwrap(),
    );
    let gripper = simgrasp::gripper::GripperModel::load(&lib.gripper_urdf).unwrap();
    let config = ScenarioConfig::default();
    let (found, next) = ceiling_attempt(&state, &gripper, &config, 40, 3).unwrap();
    assert!(found.success, "{}", found.reason);
    // The lifting candidate, proposed by a predictor, makes the same attempt: the same object
    // lifted, the same table left behind.
    let rect = found.rectangle.unwrap();
    let (again, after) = attempt(&state, &gripper, &Given(rect), &config, None).unwrap();
    assert_eq!(
        (again.outcome, again.success),
        (found.outcome, found.success)
    );
    assert_eq!(
        (&again.target, &again.lifted),
        (&found.target, &found.lifted)
    );
    assert_eq!(again.grasp, found.grasp);
    let (next, after) = (next.unwrap(), after.unwrap());
    assert_eq!(next.scene.objects.len(), 1);
    assert_eq!(
        next.scene.objects[0].pose.position_m,
        after.scene.objects[0].pose.position_m
    );
    // No candidate at all: a failed attempt that leaves the table as it was.
    let (none, unchanged) = ceiling_attempt(&state, &gripper, &config, 0, 3).unwrap();
    assert!(!none.success && unchanged.is_none());
    assert!(
        none.reason.starts_with("none of 0 candidates"),
        "{}",
        none.reason
    );
}
