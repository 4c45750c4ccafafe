//! What a trial of a given grasp reports (`trial --grasp/--grasp-quat/--reference`): its JSON, its
//! console text, and the recording of its samples (`--record`: one JSON line per 1/60 s,
//! [`run_recorded`]).

use super::trial::{Trial, TrialResult, TrialSample};
use crate::grasp::Pose7;
use crate::grasp::outcome::OutcomeKind;
use crate::scene::ReferenceGrasp;
use crate::util::error::{Error, Result};
use crate::util::jsonl::Appender;
use crate::util::measured::show;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The inputs and results of one trial, and nothing else (no paths, times or hosts), so two runs
/// write the same bytes.
#[derive(Debug, Clone, Serialize)]
pub struct GraspTrialReport<'a> {
    /// The scene's name.
    pub scene: &'a str,
    /// The reference grasp's name, when one was run.
    pub reference: Option<&'a str>,
    /// What the reference grasp expects.
    pub expected: Option<OutcomeKind>,
    /// The grasp tried.
    pub grasp: Pose7,
    /// What it did.
    #[serde(flatten)]
    pub result: &'a TrialResult,
}

impl<'a> GraspTrialReport<'a> {
    /// The report of `result` for `grasp` in the scene `scene` (a reference grasp's, or not).
    pub fn new(
        scene: &'a str,
        reference: Option<&'a ReferenceGrasp>,
        grasp: Pose7,
        result: &'a TrialResult,
    ) -> Self {
        Self {
            scene,
            reference: reference.map(|r| r.name.as_str()),
            expected: reference.map(|r| r.expected),
            grasp,
            result,
        }
    }

    /// The console text: the grasp, the outcome and its reason, the figures (`dt_s` turns steps
    /// into seconds) and, for a reference grasp, whether it did what it expects.
    pub fn text(&self, dt_s: f64) -> String {
        let (g, r) = (&self.grasp, self.result);
        let (roll, pitch, yaw) = g.orientation.euler_angles();
        let mut t = String::new();
        let _ = write!(
            t,
            "grasp: position ({:.4}, {:.4}, {:.4}) m, rpy ({roll:.4}, {pitch:.4}, {yaw:.4}) rad, opening {:.4} m",
            g.position_m.x, g.position_m.y, g.position_m.z, g.opening_m
        );
        if let (Some(name), Some(expected)) = (self.reference, self.expected) {
            let _ = write!(t, " (reference `{name}`, expected {expected})");
        }
        let _ = writeln!(t);
        let _ = writeln!(t, "outcome: {}: {}", r.outcome, r.reason);
        let _ = writeln!(
            t,
            "  object rose {}, slipped {} in the hand; grip force peak {}, final {}; {} finger(s) in contact; closed at {}; {} steps ({:.2} s simulated)",
            show(r.lift_height_m, 1.0, 4, " m"),
            show(r.slip_m, 1.0, 4, " m"),
            show(r.peak_grip_force_n, 1.0, 2, " N"),
            show(r.final_grip_force_n, 1.0, 2, " N"),
            r.fingers_in_contact,
            show(r.closed_opening_m, 1.0, 4, " m"),
            r.steps,
            r.steps as f64 * dt_s
        );
        if let (Some(name), Some(expected)) = (self.reference, self.expected) {
            let verdict = if expected == r.outcome {
                "as expected"
            } else {
                "NOT as expected"
            };
            let _ = writeln!(
                t,
                "reference `{name}`: expected {expected}, got {}: {verdict}",
                r.outcome
            );
        }
        t
    }
}

/// Records a trial's samples to a JSON Lines file as they come (a trial's sample sink cannot
/// fail, so the first error is kept and returned by [`Recorder::finish`]).
pub struct Recorder {
    out: Appender,
    error: Option<Error>,
    written: usize,
}

impl Recorder {
    /// Creates (or empties) the recording at `path`.
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self {
            out: Appender::create(path)?,
            error: None,
            written: 0,
        })
    }

    /// Writes one sample as one line.
    pub fn push(&mut self, sample: TrialSample) {
        if self.error.is_none() {
            match self.out.append(&sample) {
                Ok(()) => self.written += 1,
                Err(e) => self.error = Some(e),
            }
        }
    }

    /// The number of samples written, or the first error.
    pub fn finish(self) -> Result<usize> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.written),
        }
    }
}

/// Runs `trial` for `grasp`, writing its samples to `record` (a JSON Lines file, when given) and
/// keeping them in memory when `keep` (for a replay); returns the result and the kept samples.
pub fn run_recorded(
    trial: &Trial,
    grasp: &Pose7,
    record: Option<&Path>,
    keep: bool,
) -> Result<(TrialResult, Vec<TrialSample>)> {
    let mut recorder = record.map(Recorder::create).transpose()?;
    if recorder.is_none() && !keep {
        return Ok((trial.run(grasp, None)?, Vec::new()));
    }
    let mut samples = Vec::new();
    let mut sink = |sample: TrialSample| {
        if keep {
            samples.push(sample.clone());
        }
        if let Some(r) = recorder.as_mut() {
            r.push(sample);
        }
    };
    let result = trial.run(grasp, Some(&mut sink))?;
    if let Some(r) = recorder {
        r.finish()?;
    }
    Ok((result, samples))
}
