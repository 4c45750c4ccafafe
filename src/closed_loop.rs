//! The closed loop: settle a scene, render what its camera sees, ask a predictor for grasp
//! rectangles, project each of the best K to a gripper pose, and try each in a fresh copy of the
//! settled scene (the physics is deterministic, so a fresh settle is the same state bit for bit).

use crate::error::Result;
use crate::grasp::{Grasp5, Pose7, ProjectionConfig, project};
use crate::predictor::Predictor;
use crate::render::{ClipRange, Renderer};
use crate::rgbd::Rgbd;
use crate::scene::LoadedScene;
use crate::sim::{GripperModel, SimWorld, Trial, TrialResult, TrialSample};
use serde::Serialize;

/// Settings of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopConfig {
    /// How the rectangles become poses (defaults documented there).
    pub projection: ProjectionConfig,
    /// How many of the best rectangles to try, each in a fresh copy of the scene (default 1).
    pub top_k: usize,
}

impl Default for ClosedLoopConfig {
    fn default() -> Self {
        Self {
            projection: ProjectionConfig::default(),
            top_k: 1,
        }
    }
}

/// One tried rectangle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attempt {
    /// 1 for the predictor's best rectangle, 2 for the next, ...
    pub rank: usize,
    /// The rectangle in the rendered image.
    pub rectangle: Grasp5,
    /// The gripper pose it projected to; `None` when it could not be projected.
    pub grasp: Option<Pose7>,
    /// Why it could not be projected.
    pub projection_error: Option<String>,
    /// What the trial measured.
    pub trial: Option<TrialResult>,
    /// The recorded trial (1/60 s samples), for plots; not serialised.
    #[serde(skip)]
    pub samples: Vec<TrialSample>,
}

/// The loop's result.
#[derive(Debug, Clone)]
pub struct ClosedLoopResult {
    /// What the predictor saw.
    pub rgbd: Rgbd,
    /// Every rectangle the predictor proposed, best first.
    pub rectangles: Vec<Grasp5>,
    /// The tried ones.
    pub attempts: Vec<Attempt>,
}

impl ClosedLoopResult {
    /// True when some attempt lifted the object.
    pub fn lifted(&self) -> bool {
        self.attempts
            .iter()
            .any(|a| a.trial.as_ref().is_some_and(|t| t.success))
    }
}

/// Settles `scene` and renders it from its camera.
pub fn render_settled(scene: &LoadedScene) -> Result<Rgbd> {
    let mut world = SimWorld::build(scene)?;
    world.run_for(scene.scene.trial.settle_s);
    let clip = ClipRange {
        near_m: scene.scene.camera.near_m,
        far_m: scene.scene.camera.far_m,
    };
    Renderer::shared()?.render(&world.snapshot(scene, &[]), &scene.camera, clip)
}

/// Runs the loop (see the module docs).
pub fn run_closed_loop(
    scene: &LoadedScene,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    config: &ClosedLoopConfig,
) -> Result<ClosedLoopResult> {
    let rgbd = render_settled(scene)?;
    let rectangles = predictor.predict(&rgbd)?;
    let trial = Trial::new(scene, gripper);
    let range = (gripper.min_opening_m(), gripper.max_opening_m());
    let mut attempts = Vec::new();
    for (i, rectangle) in rectangles.iter().take(config.top_k.max(1)).enumerate() {
        let mut attempt = Attempt {
            rank: i + 1,
            rectangle: *rectangle,
            grasp: None,
            projection_error: None,
            trial: None,
            samples: Vec::new(),
        };
        match project(rectangle, &rgbd, &config.projection, range) {
            Ok(pose) => {
                let mut samples = Vec::new();
                let mut sink = |s: TrialSample| samples.push(s);
                attempt.trial = Some(trial.run(&pose, Some(&mut sink))?);
                attempt.grasp = Some(pose);
                attempt.samples = samples;
            }
            Err(e) => attempt.projection_error = Some(e.to_string()),
        }
        attempts.push(attempt);
    }
    Ok(ClosedLoopResult {
        rgbd,
        rectangles,
        attempts,
    })
}
