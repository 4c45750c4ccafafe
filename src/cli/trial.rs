//! `simgrasp trial`: one physics trial of a given grasp (or a reference grasp), or the whole closed
//! loop (render, predict, project, try) when no grasp is given.

#[cfg(feature = "torch")]
use super::choose_predictor;
use super::{PredictorArg, ProjectionArgs, loop_config};
use anyhow::Result;
use simgrasp::gripper::GripperModel;
use simgrasp::runs::batch::PerturbPolicy;
use simgrasp::scene::LoadedScene;
use simgrasp::scene::View;
use simgrasp::sim::{GraspTrialReport, Recorder, Trial};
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
    /// Without --grasp, --grasp-quat or --reference: the predictor that looks at the rendered scene
    /// (default: learned, in builds with libtorch; analytic without).
    #[arg(long, value_enum, conflicts_with = "which")]
    #[cfg_attr(feature = "torch", arg(default_value = "learned"))]
    #[cfg_attr(not(feature = "torch"), arg(default_value = "analytic"))]
    pub predictor: PredictorArg,
    /// Without a given grasp: a learned predictor instead of --predictor: a checkpoint folder made
    /// by `simgrasp train`, or a TorchScript file (input [1, 4, H, W]: RGB in [0, 1] and depth in
    /// metres; output [N, 5] rectangles, best first; see docs/file-formats.md).
    #[cfg(feature = "torch")]
    #[arg(long, value_name = "CKPT_DIR|FILE", conflicts_with_all = ["which", "predictor"])]
    pub model: Option<PathBuf>,
    #[cfg(feature = "torch")]
    #[command(flatten)]
    pub script: super::learn::ScriptInputArgs,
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
    /// Write the trial's replay here as an animated GIF: the scene's camera and a side view, every
    /// 1/30 s of simulated time, the gripper drawn (without a given grasp: the first attempt that
    /// ran a trial).
    #[arg(long, value_name = "FILE")]
    pub video: Option<PathBuf>,
    /// Record the trial for the Rerun viewer (meshes and poses over time, the camera with its RGB-D
    /// image and the rectangle, the grasp pose, grip force, object height and finger opening; see
    /// docs/replays.md). Needs the `rerun` cargo feature.
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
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
    let policy = args
        .perturb
        .unwrap_or(simgrasp::runs::batch::PerturbPolicy::None);
    let mut loaded = simgrasp::scene::load_scene(&args.scene)?.with_view(args.view)?;
    if let Some(urdf) = &args.gripper {
        loaded = loaded.with_gripper(urdf);
    }
    let scene = simgrasp::runs::batch::perturb(&loaded, policy, args.seed)?;
    let gripper = GripperModel::load(&scene.gripper_urdf)?;
    if args.grasp.is_none() && args.grasp_quat.is_none() && args.reference.is_none() {
        return closed_loop(&args, &scene, &gripper);
    }
    let (grasp, reference) = if let Some(text) = &args.grasp {
        (simgrasp::Pose7::parse_rpy(text, "--grasp")?, None)
    } else if let Some(text) = &args.grasp_quat {
        (simgrasp::Pose7::parse_quat(text, "--grasp-quat")?, None)
    } else {
        let r = scene.reference(args.reference.as_deref().unwrap_or_default())?;
        (r.pose.pose7(), Some(r))
    };
    for path in [&args.json, &args.record, &args.video]
        .into_iter()
        .flatten()
        .chain(rerun_path(&args))
    {
        simgrasp::util::fsutil::check_writable(path)?;
    }
    let trial = Trial::new(&scene, &gripper);
    let mut recorder = args.record.as_deref().map(Recorder::create).transpose()?;
    let mut samples = Vec::new();
    let keep = args.video.is_some() || rerun_path(&args).is_some();
    let record = keep || recorder.is_some();
    let mut sink = |sample: simgrasp::sim::TrialSample| {
        if keep {
            samples.push(sample.clone());
        }
        if let Some(r) = recorder.as_mut() {
            r.push(sample);
        }
    };
    let result = if record {
        trial.run(&grasp, Some(&mut sink))?
    } else {
        trial.run(&grasp, None)?
    };
    if let Some(r) = recorder {
        r.finish()?;
    }
    println!(
        "scene: {} ({}), gripper: {}",
        scene.scene.name,
        args.scene.display(),
        gripper.name
    );
    let report = GraspTrialReport::new(&scene.scene.name, reference, grasp, &result);
    print!("{}", report.text(scene.scene.trial.dt_s));
    if let Some(path) = &args.json {
        write_json(path, &report)?;
    }
    write_recordings(&args, &scene, &gripper, &grasp, &samples, None, None)?;
    Ok(())
}

/// `--rerun`'s file, when the feature is built and the flag given.
fn rerun_path(args: &TrialArgs) -> Option<&PathBuf> {
    #[cfg(feature = "rerun")]
    return args.rerun.as_ref();
    #[cfg(not(feature = "rerun"))]
    {
        let _ = args;
        None
    }
}

/// Writes `--video` and `--rerun` of one trial of `grasp` recorded as `samples`; `input` is what
/// the predictor saw and the rectangle it tried, in the closed loop; `drawn` is that trial's replay
/// when `--out` already wrote it (copied, not drawn again).
fn write_recordings(
    args: &TrialArgs,
    scene: &LoadedScene,
    gripper: &GripperModel,
    grasp: &simgrasp::Pose7,
    samples: &[simgrasp::sim::TrialSample],
    input: Option<(&simgrasp::perception::rgbd::Rgbd, &simgrasp::grasp::Grasp5)>,
    drawn: Option<&std::path::Path>,
) -> Result<()> {
    if args.video.is_none() && rerun_path(args).is_none() {
        return Ok(());
    }
    let meshes = simgrasp::sim::TrialMeshes::new(scene, gripper)?;
    if let Some(path) = &args.video {
        let gif = match drawn {
            Some(written) => std::fs::read(written).map_err(|e| simgrasp::Error::Io {
                path: written.to_path_buf(),
                cause: e,
            })?,
            None => simgrasp::replay::render_replay(&meshes, scene, samples, grasp, 0)?.gif()?,
        };
        simgrasp::util::fsutil::write_atomic(path, &gif)?;
        println!("replay written to {}", path.display());
    }
    #[cfg(feature = "rerun")]
    if let Some(path) = &args.rerun {
        simgrasp::replay::record_rerun(
            path,
            &simgrasp::replay::RerunTrial {
                name: &scene.scene.name,
                meshes: &meshes,
                scene,
                input,
                grasp,
                samples,
                focus: 0,
            },
        )?;
        println!("Rerun recording written to {}", path.display());
    }
    #[cfg(not(feature = "rerun"))]
    let _ = input;
    Ok(())
}

fn closed_loop(args: &TrialArgs, scene: &LoadedScene, gripper: &GripperModel) -> Result<()> {
    #[cfg(feature = "torch")]
    let predictor = choose_predictor(args.model.as_deref(), &args.script, args.predictor)?;
    #[cfg(not(feature = "torch"))]
    let predictor = args.predictor.build()?;
    let config = simgrasp::runs::closed_loop::ClosedLoopConfig {
        sensor: simgrasp::perception::sensor::SensorModel {
            rgb: args
                .rgb_sensor
                .then(simgrasp::perception::sensor::RgbSensor::default),
            depth: args
                .depth_sensor
                .then(simgrasp::perception::sensor::DepthSensor::default),
        },
        sensor_seed: args.sensor_seed,
        screen: args.screen as usize,
        ..loop_config(args.top_k as usize, args.projection)
    };
    for path in args
        .json
        .iter()
        .chain(args.video.iter())
        .chain(rerun_path(args))
    {
        simgrasp::util::fsutil::check_writable(path)?;
    }
    let result =
        simgrasp::runs::closed_loop::run_closed_loop(scene, gripper, predictor.as_ref(), &config)?;
    println!(
        "scene: {} ({}), gripper: {}, predictor: {}",
        scene.scene.name,
        args.scene.display(),
        gripper.name,
        predictor.name()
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
    let ran = result
        .attempts
        .iter()
        .find(|a| a.trial.is_some() && a.projection.is_some());
    match ran {
        Some(a) => write_recordings(
            args,
            scene,
            gripper,
            &a.projection.as_ref().expect("checked above").pose,
            &a.samples,
            Some((&result.rgbd, &a.rectangle)),
            args.out
                .as_ref()
                .map(|dir| dir.join(format!("replay_{}.gif", a.rank)))
                .as_deref(),
        )?,
        None if args.video.is_some() || rerun_path(args).is_some() => {
            eprintln!("no trial ran (every rectangle was refused): no replay or recording written");
        }
        None => {}
    }
    Ok(())
}
