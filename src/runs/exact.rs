//! Deterministic reruns compared exactly, what `batch` and `bench` share. A trial (a batch trial,
//! a bench attempt) is the same bits on the same machine whatever the thread count of the
//! physics, so a rerun of a baseline's trials with the same settings is not a sample: any changed
//! outcome, any lift or slip that moved more than [`EXACT_TOLERANCE_M`], and any grasp pose that
//! moved more than that (or turned by more than [`EXACT_TOLERANCE_RAD`]) is a change the gate fails
//! on, each listed with its key.
//!
//! A rerun is exact when the machine's fingerprint ([`Machine`]: CPU model and features, the
//! libtorch build and its threads, the physics threads) is the one recorded with the baseline
//! (`--write-baseline`), and every trial's key and settings hash are the baseline's (each
//! command's own comparison checks those: `runs::batch`'s and `runs::bench`'s `exact`). Settings
//! that differ only in the predictor's weights hash ([`SameSettings::ButWeights`]) are exact too:
//! the weights are committed with the code (`models/`), and what they change is the code's change,
//! the gate's to catch (other weights of a predictor are not another experiment, as another scene,
//! gripper, library or seed is). Otherwise the comparison says why it is not exact, and the
//! statistical tests decide alone.

use super::machine::Machine;
use crate::grasp::Pose7;
use serde::Serialize;

/// How far a rerun's lift, slip or grasp position may move before it counts as a change, m (a
/// micrometre: far below anything a grasp shows, far above nothing, which is what a rerun on the
/// same machine moves).
pub const EXACT_TOLERANCE_M: f64 = 1e-6;

/// How far a rerun's grasp may turn before it counts as a change, rad (a microradian).
pub const EXACT_TOLERANCE_RAD: f64 = 1e-6;

/// One trial that changed in an exact rerun.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// The trial, in words (`` `mug` #3 (seed 12) ``, `round 2, attempt 1 (seed 9)`).
    pub trial: String,
    /// What changed, in words (`outcome success -> missed`, `lift 0.200000 -> 0.198100 m`).
    pub what: String,
}

/// The exact comparison, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exact {
    /// Whether this run is an exact rerun of the baseline.
    pub applies: bool,
    /// Why, or why not.
    pub why: String,
    /// Every trial that changed (empty unless it applies).
    pub changes: Vec<Change>,
}

impl Exact {
    /// Not an exact rerun, for `why`.
    pub fn not(why: impl Into<String>) -> Self {
        Self {
            applies: false,
            why: why.into(),
            changes: Vec::new(),
        }
    }

    /// An exact rerun on `machine`, with its `changes`.
    pub fn of(machine: &Machine, changes: Vec<Change>) -> Self {
        Self {
            applies: true,
            why: format!(
                "the baseline's trials and settings, on the machine it was recorded on ({})",
                machine.describe()
            ),
            changes,
        }
    }

    /// The same, made with other weights of the same predictor: `why` says so, naming both
    /// fingerprints (the weights are committed with the code, so their changes are compared as
    /// the code's are).
    pub fn with_other_weights(mut self, was: &str, now: &str) -> Self {
        if self.applies {
            self.why = format!(
                "{}, the predictor's weights other than the baseline's (`{now}`, the baseline's `{was}`): committed with the code, they are compared as it is",
                self.why
            );
        }
        self
    }

    /// `Exact rerun: yes (...; 0 trial(s) changed: ...).`, or `no` and why not; `trials` names
    /// what was compared (`trial(s)`, `attempt(s)`), `compared` what of them (`an outcome, or a
    /// lift, slip or grasp`), the tolerances following it.
    pub fn line(&self, trials: &str, compared: &str) -> String {
        let changed = if self.applies {
            format!(
                "; {} {trials} changed: {compared} by more than {} m or {} rad",
                self.changes.len(),
                EXACT_TOLERANCE_M,
                EXACT_TOLERANCE_RAD
            )
        } else {
            String::new()
        };
        let yes = if self.applies { "yes" } else { "no" };
        format!("Exact rerun: {yes} ({}{changed}).", self.why)
    }

    /// One failure line per change (`exact rerun: `mug` #3 (seed 12) changed: ...`).
    pub fn failures(&self) -> impl Iterator<Item = String> + '_ {
        self.changes
            .iter()
            .map(|c| format!("exact rerun: {} changed: {}", c.trial, c.what))
    }
}

/// The machine both sides ran on, or why an exact comparison cannot be made: the baseline records
/// none (recorded before 2026-12-24, or not with `--write-baseline`), this run's is unknown (a
/// merge), or they differ.
pub fn same_machine<'a>(
    recorded: Option<&Machine>,
    here: Option<&'a Machine>,
) -> std::result::Result<&'a Machine, Exact> {
    match (recorded, here) {
        (None, _) => Err(Exact::not(
            "the baseline records no machine (recorded before 2026-12-24, or not with --write-baseline)",
        )),
        (Some(_), None) => Err(Exact::not("this run's machine is unknown (a merge)")),
        (Some(then), Some(here)) if then != here => Err(Exact::not(format!(
            "the baseline was recorded on another machine ({}); this one is {}",
            then.describe(),
            here.describe()
        ))),
        (Some(_), Some(here)) => Ok(here),
    }
}

/// How one trial's settings stand to the baseline's trial of the same key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SameSettings {
    /// The same settings hash.
    Yes,
    /// Other settings hashes, but the same with the predictor's weights hash masked
    /// ([`crate::predict::without_weights`]): the same trial with the code's other weights.
    ButWeights,
    /// Other settings (a scene, gripper, library, predictor, view, projection or rule), or a
    /// side without a hash.
    No,
}

impl SameSettings {
    /// The comparison of `(settings hash, hash but weights)` of the baseline's trial and this
    /// run's; a hash absent on either side is `No` unless the other hash decides.
    pub fn of(was: (Option<&str>, Option<&str>), now: (Option<&str>, Option<&str>)) -> Self {
        let equal = |a: Option<&str>, b: Option<&str>| a.is_some() && a == b;
        if equal(was.0, now.0) {
            Self::Yes
        } else if equal(was.1, now.1) {
            Self::ButWeights
        } else {
            Self::No
        }
    }
}

/// `lift 0.200000 -> 0.198100 m` when a measured figure moved beyond [`EXACT_TOLERANCE_M`], or
/// was measured on one side only.
pub fn figure_moved(name: &str, was: Option<f64>, now: Option<f64>) -> Option<String> {
    let moved = match (was, now) {
        (Some(a), Some(b)) => (a - b).abs() > EXACT_TOLERANCE_M,
        (None, None) => false,
        _ => true,
    };
    let show = |v: Option<f64>| v.map_or("null".to_string(), |v| format!("{v:.6}"));
    moved.then(|| format!("{name} {} -> {} m", show(was), show(now)))
}

/// How a trial's grasp changed, in words, when it moved or turned beyond the tolerances, or
/// appeared or went.
pub fn grasp_moved(was: Option<&Pose7>, now: Option<&Pose7>) -> Option<String> {
    match (was, now) {
        (None, None) => None,
        (Some(_), None) => Some("grasp -> none".into()),
        (None, Some(_)) => Some("none -> a grasp".into()),
        (Some(a), Some(b)) => {
            let moved_m = (a.position_m - b.position_m).norm();
            let turned_rad = a.orientation.angle_to(&b.orientation);
            let opened_m = (a.opening_m - b.opening_m).abs();
            (moved_m > EXACT_TOLERANCE_M
                || turned_rad > EXACT_TOLERANCE_RAD
                || opened_m > EXACT_TOLERANCE_M)
                .then(|| {
                    format!(
                        "grasp moved {:.3} mm, turned {:.4} degrees, opening {:+.3} mm",
                        moved_m * 1000.0,
                        turned_rad.to_degrees(),
                        (b.opening_m - a.opening_m) * 1000.0
                    )
                })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn machine(threads: usize) -> Machine {
        Machine::fixture(threads)
    }

    fn pose(z: f64, yaw_rad: f64) -> Pose7 {
        Pose7 {
            position_m: nalgebra::Vector3::new(0.0, 0.0, z),
            orientation: nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad),
            opening_m: 0.08,
        }
    }

    #[test]
    fn the_machine_must_be_recorded_known_and_the_same() {
        let (two, four) = (machine(2), machine(4));
        assert_eq!(same_machine(Some(&two), Some(&two)), Ok(&two));
        let why = |r: std::result::Result<&Machine, Exact>| r.unwrap_err().why;
        assert!(why(same_machine(Some(&two), Some(&four))).contains("another machine"));
        assert!(why(same_machine(None, Some(&two))).contains("records no machine"));
        assert!(why(same_machine(Some(&two), None)).contains("a merge"));
    }

    #[test]
    fn figures_and_grasps_move_only_beyond_the_tolerances() {
        let half = 0.5 * EXACT_TOLERANCE_M;
        assert_eq!(figure_moved("lift", Some(0.2), Some(0.2 + half)), None);
        assert_eq!(
            figure_moved("lift", Some(0.2), Some(0.2 + 2.0 * EXACT_TOLERANCE_M)).as_deref(),
            Some("lift 0.200000 -> 0.200002 m")
        );
        assert_eq!(
            figure_moved("slip", Some(0.001), None).as_deref(),
            Some("slip 0.001000 -> null m")
        );
        assert_eq!(figure_moved("slip", None, None), None);
        let at = pose(0.76, 0.0);
        assert_eq!(grasp_moved(Some(&at), Some(&pose(0.76 + half, 0.0))), None);
        assert_eq!(
            grasp_moved(Some(&at), Some(&pose(0.75, 0.0))).as_deref(),
            Some("grasp moved 10.000 mm, turned 0.0000 degrees, opening +0.000 mm")
        );
        // A quarter turn about the approach axis, nothing moved.
        let turned = grasp_moved(Some(&at), Some(&pose(0.76, std::f64::consts::FRAC_PI_2)));
        assert_eq!(
            turned.as_deref(),
            Some("grasp moved 0.000 mm, turned 90.0000 degrees, opening +0.000 mm")
        );
        assert_eq!(
            grasp_moved(Some(&at), None).as_deref(),
            Some("grasp -> none")
        );
        assert_eq!(grasp_moved(None, None), None);
    }

    #[test]
    fn the_line_says_whether_and_how_many() {
        let change = Change {
            trial: "`mug` #3 (seed 12)".into(),
            what: "outcome success -> missed".into(),
        };
        let exact = Exact::of(&machine(2), vec![change]);
        assert!(
            exact
                .line("trial(s)", "an outcome, or a lift, slip or grasp")
                .starts_with("Exact rerun: yes (the baseline's trials and settings, on the machine it was recorded on (a cpu, features 0123, none, 2 physics threads); 1 trial(s) changed"),
            "{}",
            exact.line("trial(s)", "an outcome, or a lift, slip or grasp")
        );
        assert_eq!(
            exact.failures().collect::<Vec<_>>(),
            ["exact rerun: `mug` #3 (seed 12) changed: outcome success -> missed"]
        );
        assert_eq!(
            Exact::not("why").line("attempt(s)", "an outcome"),
            "Exact rerun: no (why)."
        );
    }
}
