//! `simgrasp trial`: one physics trial of a given grasp (or a reference grasp), or the whole closed
//! loop (render, predict, project, try) when no grasp is given.

use anyhow::Result;
use simgrasp::gripper::GripperModel;
use simgrasp::predict::PredictorKind;
use simgrasp::replay::ReplayedTrial;
use simgrasp::runs::batch::PerturbPolicy;
use simgrasp::runs::flags::TrialFlags;
use simgrasp::scene::LoadedScene;
use simgrasp::sim::{GraspTrialReport, Trial};
use simgrasp::util::fsutil::write_json;

/// `simgrasp trial`.
pub fn run(args: TrialFlags) -> Result<()> {
    args.paths().check()?;
    let given = args.grasp.is_some() || args.grasp_quat.is_some() || args.reference.is_some();
    (args.predictor).refuse_with("--grasp, --grasp-quat or --reference", given)?;
    let policy = args.perturb.unwrap_or(PerturbPolicy::None);
    let mut loaded = simgrasp::scene::load_scene(&args.scene)?.with_view(args.view)?;
    if let Some(urdf) = &args.gripper {
        loaded = loaded.with_gripper(urdf);
    }
    let scene = simgrasp::runs::batch::perturb(&loaded, policy, args.seed)?;
    let gripper = GripperModel::load(&scene.gripper_urdf)?;
    let (grasp, reference) = if let Some(text) = &args.grasp {
        (simgrasp::Pose7::parse_rpy(text, "--grasp")?, None)
    } else if let Some(text) = &args.grasp_quat {
        (simgrasp::Pose7::parse_quat(text, "--grasp-quat")?, None)
    } else if let Some(name) = &args.reference {
        let r = scene.reference(name)?;
        (r.pose.pose7(), Some(r))
    } else {
        return closed_loop(&args, &scene, &gripper);
    };
    let trial = Trial::new(&scene, &gripper);
    let keep = !args.replay.is_empty();
    let (result, samples) =
        simgrasp::sim::run_recorded(&trial, &grasp, args.record.as_deref(), keep)?;
    let (name, file) = (&scene.scene.name, args.scene.display());
    println!("scene: {name} ({file}), gripper: {}", gripper.name);
    let report = GraspTrialReport::new(&scene.scene.name, reference, grasp, &result);
    print!("{}", report.text(scene.scene.trial.dt_s));
    if let Some(path) = &args.json {
        write_json(path, &report)?;
    }
    let replayed = ReplayedTrial {
        scene: &scene,
        gripper: &gripper,
        grasp: &grasp,
        samples: &samples,
        input: None,
        drawn: None,
    };
    for line in args.replay.write(&replayed)? {
        println!("{line}");
    }
    Ok(())
}

fn closed_loop(args: &TrialFlags, scene: &LoadedScene, gripper: &GripperModel) -> Result<()> {
    let predictor = args.predictor.load(PredictorKind::LOOP_DEFAULT)?;
    let config = simgrasp::runs::closed_loop::ClosedLoopConfig {
        sensor: simgrasp::perception::sensor::SensorModel::of_streams(
            args.rgb_sensor,
            args.depth_sensor,
        ),
        sensor_seed: args.sensor_seed,
        screen: args.screen as usize,
        top_k: args.top_k as usize,
        projection: args.projection.config(),
    };
    let result =
        simgrasp::runs::closed_loop::run_closed_loop(scene, gripper, predictor.as_ref(), &config)?;
    let (name, file) = (&scene.scene.name, args.scene.display());
    let predictor_name = predictor.name();
    println!(
        "scene: {name} ({file}), gripper: {}, predictor: {predictor_name}",
        gripper.name
    );
    print!("{}", result.text());
    let report = result.report(&scene.scene.name, predictor.name());
    if let Some(path) = &args.json {
        write_json(path, &report)?;
    }
    if let Some(dir) = &args.out {
        result.write_files(dir, scene, gripper, &report)?;
        println!(
            "RGB-D input, overlay.png, height_K.png, replay_K.gif and trial.json written to {}",
            dir.display()
        );
    }
    let ran = (result.attempts.iter()).find(|a| a.trial.is_some() && a.projection.is_some());
    let ran = ran.and_then(|a| Some((a, a.projection.as_ref()?)));
    let Some((a, projection)) = ran else {
        if !args.replay.is_empty() {
            eprintln!("no trial ran (every rectangle was refused): no replay or recording written");
        }
        return Ok(());
    };
    let drawn = (args.out.as_ref()).map(|dir| dir.join(format!("replay_{}.gif", a.rank)));
    let replayed = ReplayedTrial {
        scene,
        gripper,
        grasp: &projection.pose,
        samples: &a.samples,
        input: Some((&result.rgbd, &a.rectangle)),
        drawn: drawn.as_deref(),
    };
    for line in args.replay.write(&replayed)? {
        println!("{line}");
    }
    Ok(())
}
