//! The closed loop: settle a scene, render what its camera sees, ask a predictor for grasp
//! rectangles, project each of the best K to a gripper pose, and try each in a fresh copy of the
//! settled scene (the physics is deterministic, so a fresh settle is the same state bit for bit).
//! A rectangle the projection rejects counts as a failed attempt, with its reason; the loop goes
//! on to the next while K allows.
//!
//! **Screening** (`screen` S > 1): before an attempt, the projection checks up to S rectangles in
//! turn, from the next untried one, and the first it accepts is the one tried. The projection reads
//! only the rendered (sensor) depth and the gripper's geometry, never the simulator's state, so
//! this is the check a real planner makes against its point cloud before it moves the arm: the
//! rectangles it refuses are never executed and cost no attempt. They are kept in the attempt's
//! `screened`, best first. When none of the S projects, the attempt is the best of them, rejected,
//! and the others are its `screened`. S = 1 (the default) tries exactly the next rectangle.

use crate::grasp::outcome::OutcomeKind;
use crate::grasp::{
    Grasp5, GraspLimits, ProjectedGrasp, Projection, ProjectionConfig, Rejection, project,
};
use crate::gripper::GripperModel;
use crate::perception::rgbd::Rgbd;
use crate::perception::sensor::SensorModel;
use crate::predict::Predictor;
use crate::scene::LoadedScene;
use crate::sim::{Trial, TrialResult, TrialSample};
use crate::util::error::Result;
use crate::util::measured::show;
use serde::Serialize;
use std::fmt::Write as _;

/// Settings of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopConfig {
    /// How the rectangles become poses (defaults documented there).
    pub projection: ProjectionConfig,
    /// How many of the best rectangles to try, each in a fresh copy of the scene (default 1).
    pub top_k: usize,
    /// How many rectangles the projection may screen for each attempt (see the module docs;
    /// default 1: no screening).
    pub screen: usize,
    /// The sensor models the rendering passes through before the predictor sees it and the
    /// projection reads its depth (default none).
    pub sensor: SensorModel,
    /// Their seed.
    pub sensor_seed: u64,
}

impl Default for ClosedLoopConfig {
    fn default() -> Self {
        Self {
            projection: ProjectionConfig::default(),
            top_k: 1,
            screen: 1,
            sensor: SensorModel::default(),
            sensor_seed: 0,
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
    /// The gripper pose it projected to and the heights behind it; `None` when rejected.
    pub projection: Option<ProjectedGrasp>,
    /// Why the projection rejected it.
    pub rejection: Option<Rejection>,
    /// What the trial measured (not run for a rejected rectangle).
    pub trial: Option<TrialResult>,
    /// The recorded trial (1/60 s samples), for plots; not serialised.
    #[serde(skip)]
    pub samples: Vec<TrialSample>,
    /// The rectangles the projection refused while screening for this attempt, best first
    /// (empty without screening).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub screened: Vec<Screened>,
}

/// A rectangle the projection refused while screening, never executed.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Screened {
    /// Its rank among the predictor's rectangles (1 = best).
    pub rank: usize,
    /// The rectangle in the rendered image.
    pub rectangle: Grasp5,
    /// Why the projection refused it.
    pub rejection: Rejection,
}

impl Attempt {
    /// The replay of the attempt's trial (`None` when no trial ran); the trial is about the
    /// scene's first object.
    pub fn replay(
        &self,
        meshes: &crate::sim::TrialMeshes,
        scene: &LoadedScene,
    ) -> Result<Option<crate::replay::Replay>> {
        match (&self.projection, &self.trial) {
            (Some(p), Some(_)) if !self.samples.is_empty() => Ok(Some(
                crate::replay::render_replay(meshes, scene, &self.samples, &p.pose, 0)?,
            )),
            _ => Ok(None),
        }
    }

    /// What the attempt came to: the trial's outcome, or what its rejection counts as.
    pub fn outcome(&self) -> OutcomeKind {
        match (&self.trial, &self.rejection) {
            (Some(t), _) => t.outcome,
            (None, Some(r)) => r.kind.into(),
            (None, None) => OutcomeKind::NoGrasp,
        }
    }

    /// The widths behind it (predicted, commanded, the object's), when the rectangle reached the
    /// grasp plane.
    pub fn opening(&self) -> Option<&crate::grasp::OpeningFigures> {
        match (&self.projection, &self.rejection) {
            (Some(p), _) => Some(&p.opening),
            (None, Some(r)) => r.opening.as_ref(),
            (None, None) => None,
        }
    }

    /// The reason in words: the trial's, or the rejection's.
    pub fn reason(&self) -> String {
        match (&self.trial, &self.rejection) {
            (Some(t), _) => t.reason.clone(),
            (None, Some(r)) => r.reason.clone(),
            (None, None) => "not tried".into(),
        }
    }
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

    /// The loop's JSON report (`trial --json`, `trial --out DIR/trial.json`).
    pub fn report<'a>(&'a self, scene: &'a str, predictor: &'a str) -> ClosedLoopReport<'a> {
        ClosedLoopReport {
            scene,
            predictor,
            lifted: self.lifted(),
            rectangles_proposed: self.rectangles.len(),
            attempts: &self.attempts,
        }
    }

    /// The console text: each attempt's rectangle, pose, heights and outcome (or rejection), and
    /// whether the object was lifted.
    pub fn text(&self) -> String {
        let mut t = String::new();
        if self.rectangles.is_empty() {
            t.push_str("the predictor proposed no grasp: nothing was tried\n");
        }
        for a in &self.attempts {
            t.push_str(&a.text());
        }
        let _ = writeln!(t, "lifted: {}", if self.lifted() { "yes" } else { "no" });
        t
    }
}

impl ClosedLoopResult {
    /// How many of the best rectangles the loop looked at: tried, or refused by the projection
    /// (as an attempt or while screening).
    pub fn rectangles_looked_at(&self) -> usize {
        self.attempts
            .iter()
            .flat_map(|a| std::iter::once(a.rank).chain(a.screened.iter().map(|s| s.rank)))
            .max()
            .unwrap_or(0)
    }

    /// Writes `trial --out DIR`'s files: the RGB-D input (`rgb.png`, `depth.tiff`, `depth.png`,
    /// `camera.json`), `overlay.png` (the rectangles the loop looked at drawn on the input),
    /// `height_K.png` and `replay_K.gif` per attempt that ran, K its rectangle's rank, and
    /// `trial.json` (`report`).
    pub fn write_files(
        &self,
        dir: &std::path::Path,
        scene: &LoadedScene,
        gripper: &GripperModel,
        report: &ClosedLoopReport,
    ) -> Result<()> {
        crate::perception::render::write_render_files(dir, &self.rgbd, scene.clip())?;
        let drawn = crate::grasp::overlay::overlay(
            &self.rgbd.rgb,
            &[],
            &[],
            &self.rectangles,
            self.rectangles_looked_at(),
        );
        crate::util::fsutil::write_png(&dir.join("overlay.png"), &drawn)?;
        for a in &self.attempts {
            if let Some(picture) = crate::sim::height_chart(&a.samples, &scene.scene.trial)? {
                crate::util::fsutil::write_png(
                    &dir.join(format!("height_{}.png", a.rank)),
                    &picture,
                )?;
            }
        }
        let meshes = crate::sim::TrialMeshes::new(scene, gripper)?;
        for a in &self.attempts {
            if let Some(replay) = a.replay(&meshes, scene)? {
                crate::util::fsutil::write_atomic(
                    &dir.join(format!("replay_{}.gif", a.rank)),
                    &replay.gif()?,
                )?;
            }
        }
        crate::util::fsutil::write_json(&dir.join("trial.json"), report)
    }
}

/// What `trial` without a grasp reports: the inputs' names and every attempt.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedLoopReport<'a> {
    /// The scene's name.
    pub scene: &'a str,
    /// The predictor's name.
    pub predictor: &'a str,
    /// Whether some attempt lifted the object.
    pub lifted: bool,
    /// How many rectangles the predictor proposed.
    pub rectangles_proposed: usize,
    /// The attempts.
    pub attempts: &'a [Attempt],
}

impl Attempt {
    /// Console lines: the rectangle, then the pose, the heights and the outcome with its reason,
    /// or why the projection rejected it.
    pub fn text(&self) -> String {
        let mut t = String::new();
        // Screened ranks above this one's (when nothing projected, they all follow it).
        for s in self.screened.iter().filter(|s| s.rank < self.rank) {
            let _ = writeln!(
                t,
                "#{}: screened out, not tried ({}): {}",
                s.rank,
                s.rejection.kind.as_str(),
                s.rejection.reason
            );
        }
        let r = &self.rectangle;
        let _ = writeln!(
            t,
            "#{}: rectangle centre ({:.1}, {:.1}) px, angle {:.1} deg, opening {:.1} px, plate {:.1} px",
            self.rank,
            r.x_px,
            r.y_px,
            r.angle_rad.to_degrees(),
            r.opening_px,
            r.plate_px
        );
        match (&self.projection, &self.trial, &self.rejection) {
            (Some(p), Some(trial), _) => {
                let g = &p.pose;
                let (roll, pitch, yaw) = g.orientation.euler_angles();
                let _ = writeln!(
                    t,
                    "    grasp: position ({:.4}, {:.4}, {:.4}) m, rpy ({roll:.4}, {pitch:.4}, {yaw:.4}) rad, opening {:.4} m",
                    g.position_m.x, g.position_m.y, g.position_m.z, g.opening_m
                );
                let _ = writeln!(
                    t,
                    "    heights: nearest surface between the jaws {:.4} m, support {:.4} m, fingertips {:.4} m ({:.4} m in{})",
                    p.surface_m,
                    p.support_m,
                    p.fingertip_m,
                    p.insertion_m,
                    if p.raised {
                        ", raised by the landing check"
                    } else {
                        ""
                    }
                );
                let _ = writeln!(t, "    {}", opening_text(&p.opening));
                let _ = writeln!(t, "    outcome: {}: {}", trial.outcome, trial.reason);
                let _ = writeln!(
                    t,
                    "    (object rose {}, slipped {}, final grip {})",
                    show(trial.lift_height_m, 1.0, 4, " m"),
                    show(trial.slip_m, 1.0, 4, " m"),
                    show(trial.final_grip_force_n, 1.0, 2, " N")
                );
            }
            (_, _, Some(r)) => {
                let _ = writeln!(
                    t,
                    "    rejected ({}, counted as a failed attempt): {}",
                    r.kind.as_str(),
                    r.reason
                );
            }
            _ => t.push_str("    not tried\n"),
        }
        for s in self.screened.iter().filter(|s| s.rank > self.rank) {
            let _ = writeln!(
                t,
                "#{}: screened too, not tried ({}): {}",
                s.rank,
                s.rejection.kind.as_str(),
                s.rejection.reason
            );
        }
        t
    }
}

/// `width: predicted 0.062 m, commanded opening 0.082 m; the object 0.060 m there`.
fn opening_text(f: &crate::grasp::OpeningFigures) -> String {
    let object = match f.object_width_m {
        Some(w) if f.object_width_at_least => format!("the object at least {w:.3} m there"),
        Some(w) => format!("the object {w:.3} m there"),
        None => "no object between the jaws".into(),
    };
    format!(
        "width: predicted {:.3} m, commanded opening {:.3} m{}; {object}",
        f.predicted_width_m,
        f.commanded_opening_m,
        if f.opening_clamped {
            " (the widest: the rectangle asked for more)"
        } else {
            ""
        }
    )
}

/// Projects `rectangle` and, when it projects, tries it in `trial` (recording the samples).
pub fn attempt(
    trial: &Trial,
    gripper: &crate::grasp::GripperGeometry,
    rgbd: &Rgbd,
    rank: usize,
    rectangle: &Grasp5,
    projection: &ProjectionConfig,
    record: bool,
) -> Result<Attempt> {
    let mut attempt = Attempt {
        rank,
        rectangle: *rectangle,
        projection: None,
        rejection: None,
        trial: None,
        samples: Vec::new(),
        screened: Vec::new(),
    };
    match project(rectangle, rgbd, gripper, projection)? {
        Projection::Grasp(g) => {
            let mut samples = Vec::new();
            let result = if record {
                let mut sink = |s: TrialSample| samples.push(s);
                trial.run(&g.pose, Some(&mut sink))?
            } else {
                trial.run(&g.pose, None)?
            };
            attempt.trial = Some(result);
            attempt.projection = Some(g);
            attempt.samples = samples;
        }
        Projection::Rejected(r) => attempt.rejection = Some(r),
    }
    Ok(attempt)
}

/// Runs the loop (see the module docs).
pub fn run_closed_loop(
    scene: &LoadedScene,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    config: &ClosedLoopConfig,
) -> Result<ClosedLoopResult> {
    let trial = Trial::new(scene, gripper);
    let mut rgbd = crate::sim::capture::render_world(scene, trial.settled()?)?;
    if config.sensor.is_active() {
        rgbd = config.sensor.apply(&rgbd, config.sensor_seed)?;
    }
    let geometry = gripper.geometry();
    let limits = GraspLimits::new(&geometry, config.projection.opening_margin_m);
    let rectangles = predictor.predict_for(&rgbd, &limits)?;
    let mut attempts = Vec::new();
    let mut next = 0;
    while attempts.len() < config.top_k.max(1) && next < rectangles.len() {
        let end = (next + config.screen.max(1)).min(rectangles.len());
        let mut refused: Vec<Attempt> = Vec::new();
        let mut tried = None;
        while next < end {
            let a = attempt(
                &trial,
                &geometry,
                &rgbd,
                next + 1,
                &rectangles[next],
                &config.projection,
                true,
            )?;
            next += 1;
            if a.rejection.is_none() {
                tried = Some(a);
                break;
            }
            refused.push(a);
        }
        let mut screened: Vec<Screened> = refused
            .into_iter()
            .filter_map(|a| {
                a.rejection.map(|rejection| Screened {
                    rank: a.rank,
                    rectangle: a.rectangle,
                    rejection,
                })
            })
            .collect();
        let chosen = match tried {
            Some(mut a) => {
                a.screened = screened;
                a
            }
            // None projected: the best of them stands for the attempt, the rest are screened.
            None => {
                let best = screened.remove(0);
                Attempt {
                    rank: best.rank,
                    rectangle: best.rectangle,
                    projection: None,
                    rejection: Some(best.rejection),
                    trial: None,
                    samples: Vec::new(),
                    screened,
                }
            }
        };
        attempts.push(chosen);
    }
    Ok(ClosedLoopResult {
        rgbd,
        rectangles,
        attempts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::RejectionKind;
    use crate::predict::{AnalyticPredictor, Fixed};

    /// Screening skips what the projection refuses and tries the first rectangle it accepts, which
    /// then runs exactly as that rectangle alone would; without screening the best is tried
    /// whatever the projection says; a screen that finds nothing reports the best's rejection.
    #[test]
    fn screening_tries_the_first_rectangle_the_projection_accepts() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let scene = crate::scene::load_scene(&root.join("scenes/mug.ron")).unwrap();
        let gripper = GripperModel::load(&scene.gripper_urdf).unwrap();
        let trial = Trial::new(&scene, &gripper);
        let rgbd = crate::sim::capture::render_world(&scene, trial.settled().unwrap()).unwrap();
        let geometry = gripper.geometry();
        let limits = GraspLimits::new(&geometry, ProjectionConfig::default().opening_margin_m);
        let good = AnalyticPredictor::default()
            .predict_for(&rgbd, &limits)
            .unwrap()[0];
        // 300 px is some 0.29 m at the rim: wider than the gripper opens (refused under the exact
        // opening rule; the default would clamp it). 30 px about the same centre puts both jaws on
        // the 80 mm body.
        let too_wide = Grasp5 {
            opening_px: 300.0,
            ..good
        };
        let too_narrow = Grasp5 {
            opening_px: 30.0,
            ..good
        };
        let predictor = Fixed(vec![too_wide, too_narrow, good]);
        let projection = ProjectionConfig {
            opening: crate::grasp::OpeningRule::Exact,
            ..ProjectionConfig::default()
        };
        let refused = |g: &Grasp5| match project(g, &rgbd, &geometry, &projection).unwrap() {
            Projection::Rejected(r) => r,
            Projection::Grasp(_) => panic!("{g:?} projected"),
        };
        let run = |top_k, screen| {
            let config = ClosedLoopConfig {
                top_k,
                screen,
                projection,
                ..ClosedLoopConfig::default()
            };
            run_closed_loop(&scene, &gripper, &predictor, &config).unwrap()
        };

        let plain = run(1, 1);
        assert_eq!(plain.attempts.len(), 1);
        let best = &plain.attempts[0];
        assert_eq!((best.rank, best.trial.is_none()), (1, true));
        assert_eq!(
            best.rejection.as_ref().unwrap().kind,
            RejectionKind::Unreachable
        );
        assert!(best.screened.is_empty());
        assert_eq!(plain.rectangles_looked_at(), 1);

        let screened = run(1, 5);
        assert_eq!(screened.attempts.len(), 1);
        let tried = &screened.attempts[0];
        assert_eq!((tried.rank, tried.rectangle), (3, good));
        let expected: Vec<Screened> = [(1, too_wide), (2, too_narrow)]
            .into_iter()
            .map(|(rank, rectangle)| Screened {
                rank,
                rectangle,
                rejection: refused(&rectangle),
            })
            .collect();
        assert_eq!(tried.screened, expected);
        // The overlay draws the two refused and the tried one.
        assert_eq!(screened.rectangles_looked_at(), 3);
        let alone = attempt(&trial, &geometry, &rgbd, 3, &good, &projection, false).unwrap();
        assert_eq!(tried.trial, alone.trial);
        assert!(tried.trial.as_ref().unwrap().success);

        // A screen of 2 finds nothing: the best stands for the attempt; the next attempt screens
        // on from rank 3.
        let short = run(2, 2);
        assert_eq!(short.attempts.len(), 2);
        assert_eq!(short.attempts[0].rank, 1);
        assert_eq!(short.attempts[0].rejection, Some(refused(&too_wide)));
        assert_eq!(short.attempts[0].screened, expected[1..].to_vec());
        assert_eq!(short.attempts[1].rank, 3);
        assert_eq!(short.attempts[1].trial, alone.trial);
        assert_eq!(short.rectangles_looked_at(), 3);
    }
}
