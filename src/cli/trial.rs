//! `simgrasp trial`: one physics trial of a given grasp (or a reference grasp), or the whole closed
//! loop (render, predict, project, try) when no grasp is given.

use super::ProjectionArgs;
use anyhow::Result;
use simgrasp::gripper::GripperModel;
use simgrasp::predict::{PredictorFlags, PredictorKind};
use simgrasp::replay::{ReplayFiles, ReplayedTrial};
use simgrasp::runs::batch::PerturbPolicy;
use simgrasp::scene::{LoadedScene, View};
use simgrasp::sim::{GraspTrialReport, Trial};
use simgrasp::util::fsutil::write_json;
use std::path::PathBuf;

/// The flags of `trial`.
#[derive(clap::Args)]
#[command(group(
    clap::ArgGroup::new("which")
        .args(["grasp", "grasp_quat", "reference"])
        .conflicts_with_all(["approach", "opening"])
))]
pub struct TrialArgs {
    /// The scene file (RON), e.g. scenes/mug.ron.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// The tool-frame pose and opening: "x,y,z,roll,pitch,yaw,opening_m" (world frame, metres,
    /// radians; rpy as in URDF, fixed axes X then Y then Z: roll = pi points the approach straight
    /// down). The tool frame: midway between the fingertips, +Z approach, +X closing.
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    pub grasp: Option<String>,
    /// The same with a quaternion: "x,y,z,qx,qy,qz,qw,opening_m".
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    pub grasp_quat: Option<String>,
    /// Run the scene's reference grasp of this name (and report whether it did what it expects).
    #[arg(long, value_name = "NAME")]
    pub reference: Option<String>,
    /// Without --grasp, --grasp-quat or --reference: the predictor that looks at the rendered
    /// scene.
    #[command(flatten)]
    pub predictor: PredictorFlags,
    /// Without a given grasp: try the K best rectangles in turn, each in a fresh copy of the scene.
    #[arg(long = "top", value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "which")]
    pub top_k: u32,
    /// Without a given grasp: before each try, screen up to K rectangles with the projection
    /// (which reads only the rendered depth) and try the first it accepts; the refused ones are
    /// listed, never executed (docs/batch.md#screening). Default 5; 1: no screening.
    #[arg(long, value_name = "K", default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "which")]
    pub screen: u32,
    /// Without a given grasp: how rectangles become gripper poses.
    #[command(flatten)]
    pub projection: ProjectionArgs,
    /// The gripper instead of the scene file's: a URDF, or a name in robots/ (parallel_gripper,
    /// robotiq_2f_85, robotiq_2f_140, franka_hand).
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
    pub gripper: Option<PathBuf>,
    /// Without a given grasp: the scene's view the predictor looks from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: View,
    /// Without a given grasp: write the RGB-D input, the predicted rectangles drawn on it, a chart of
    /// the object's height over each trial, each trial's replay (`replay_K.gif`) and the JSON here.
    #[arg(long, value_name = "DIR", conflicts_with = "which")]
    pub out: Option<PathBuf>,
    /// Write the outcome and figures as JSON (inputs and results only: two runs write the same bytes).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// With a given grasp: write one JSON line per 1/60 s of simulated time (time, phase, tool
    /// pose and opening, object and gripper-link poses, grip force).
    #[arg(long, value_name = "FILE", requires = "which")]
    pub record: Option<PathBuf>,
    #[command(flatten)]
    pub replay: ReplayFiles,
    /// Vary the scene first as a batch does (see `batch --help`); none when not given.
    #[arg(long, value_enum)]
    pub perturb: Option<PerturbPolicy>,
    /// The perturbation's seed (a batch trial's recorded seed reruns it alone, bit for bit).
    #[arg(long, default_value_t = 0, requires = "perturb")]
    pub seed: u64,
    /// Pass the rendered depth through the structured-light camera model before the predictor
    /// sees it (docs/render.md#sensor-models); off by default.
    #[arg(long)]
    pub depth_sensor: bool,
    /// Pass the rendered colour through the camera model; off by default.
    #[arg(long)]
    pub rgb_sensor: bool,
    /// The sensor models' seed.
    #[arg(long, default_value_t = 0)]
    pub sensor_seed: u64,
}

/// `simgrasp trial`.
pub fn run(args: TrialArgs) -> Result<()> {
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
    check_outputs(&args)?;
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

fn closed_loop(args: &TrialArgs, scene: &LoadedScene, gripper: &GripperModel) -> Result<()> {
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
    check_outputs(args)?;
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

/// Checks, before the trial, that every output can be written and none is the scene file or
/// another output.
fn check_outputs(args: &TrialArgs) -> Result<()> {
    let mut outputs = vec![
        ("--json", args.json.as_deref()),
        ("--record", args.record.as_deref()),
    ];
    outputs.extend(args.replay.paths().into_iter().map(|(f, p)| (f, Some(p))));
    let scene = [("--scene", Some(args.scene.as_path()))];
    Ok(simgrasp::util::distinct::check_outputs(&scene, &outputs)?)
}
