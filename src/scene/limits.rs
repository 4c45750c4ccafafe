//! The range of every number a scene file holds, in one table: the loader refuses a value outside
//! its range, or not finite, naming the field (exit 2), and `docs/scenes.md` lists the same table
//! (a test compares them). The ranges are wide (they keep out what cannot be meant: a 1e40 m box,
//! a 1e-6 px focal length, a trial of a million seconds), not a judgement of what is sensible.
//!
//! A trial is also capped in simulated steps ([`MAX_TRIAL_STEPS`]) and in work (steps x solver
//! iterations x bodies, [`MAX_TRIAL_WORK`]), so no combination of settings within their ranges can
//! make one run for hours.

use crate::grasp::MAX_POSITION_M;

/// A closed or half-open range of a number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The field, as in the file (`objects[].mass_kg`; `[]` for any index).
    pub field: &'static str,
    /// The lowest value.
    pub lo: f64,
    /// Whether `lo` itself is allowed.
    pub lo_inclusive: bool,
    /// The highest value (always allowed).
    pub hi: f64,
}

impl Limit {
    /// Whether `value` is finite and within the range.
    pub fn admits(&self, value: f64) -> bool {
        value.is_finite()
            && value <= self.hi
            && (value > self.lo || (self.lo_inclusive && value == self.lo))
    }

    /// The range as written in messages and the docs: `[0, 10]` or `(0, 10]`.
    pub fn describe(&self) -> String {
        format!(
            "{}{}, {}]",
            if self.lo_inclusive { "[" } else { "(" },
            self.lo,
            self.hi
        )
    }
}

const fn closed(field: &'static str, lo: f64, hi: f64) -> Limit {
    Limit {
        field,
        lo,
        lo_inclusive: true,
        hi,
    }
}

const fn above(field: &'static str, lo: f64, hi: f64) -> Limit {
    Limit {
        field,
        lo,
        lo_inclusive: false,
        hi,
    }
}

/// Every number of the scene schema and its range.
pub const LIMITS: &[Limit] = &[
    above("table.size_m", 0.0, 20.0),
    closed("table.height_m", 0.0, 10.0),
    above("table.thickness_m", 0.0, 1.0),
    closed("table.friction", 0.0, 10.0),
    closed("table.colour", 0.0, 1.0),
    above("table.texture.scale_m", 0.0, 10.0),
    closed("table.texture.contrast", 0.0, 1.0),
    above("room.size_m", 0.0, 1000.0),
    above("room.wall_height_m", 0.0, 100.0),
    closed("room.floor_colour", 0.0, 1.0),
    above("room.floor_texture.scale_m", 0.0, 10.0),
    closed("room.floor_texture.contrast", 0.0, 1.0),
    closed("room.wall_colour", 0.0, 1.0),
    above("room.wall_texture.scale_m", 0.0, 10.0),
    closed("room.wall_texture.contrast", 0.0, 1.0),
    closed("lighting.key_direction", -1000.0, 1000.0),
    closed("lighting.key_intensity", 0.0, 10.0),
    closed("lighting.fill_direction", -1000.0, 1000.0),
    closed("lighting.fill_intensity", 0.0, 10.0),
    closed("lighting.ambient", 0.0, 10.0),
    closed("lighting.specular", 0.0, 10.0),
    above("lighting.roughness", 0.0, 1.0),
    closed("objects[].pose.position_m", -MAX_POSITION_M, MAX_POSITION_M),
    closed("objects[].pose.rpy_rad", -100.0, 100.0),
    above("objects[].mass_kg", 0.0, 1000.0),
    closed("objects[].friction", 0.0, 10.0),
    closed("objects[].restitution", 0.0, 1.0),
    closed("objects[].colour", 0.0, 1.0),
    above("objects[].texture.scale_m", 0.0, 10.0),
    closed("objects[].texture.contrast", 0.0, 1.0),
    above("objects[].shape.size_m", 0.0, 10.0),
    above("objects[].shape.radius_m", 0.0, 5.0),
    above("objects[].shape.height_m", 0.0, 10.0),
    above("objects[].shape.length_m", 0.0, 10.0),
    above("objects[].shape.scale", 0.0, 1000.0),
    closed("cameras.fx", 1.0, 100_000.0),
    closed("cameras.fy", 1.0, 100_000.0),
    closed("cameras.cx", -100_000.0, 100_000.0),
    closed("cameras.cy", -100_000.0, 100_000.0),
    closed("cameras.width", 1.0, 8192.0),
    closed("cameras.height", 1.0, 8192.0),
    above("cameras.near_m", 0.0, 100.0),
    above("cameras.far_m", 0.0, 1000.0),
    closed("cameras.pose", -100.0, 100.0),
    closed("trial.settle_s", 0.0, 60.0),
    closed("trial.approach_distance_m", 0.0, 2.0),
    closed("trial.approach_speed_m_s", 0.001, 10.0),
    closed("trial.close_speed_m_s", 0.001, 10.0),
    above("trial.close_time_s", 0.0, 60.0),
    above("trial.closing_effort_n", 0.0, 10_000.0),
    above("trial.lift_height_m", 0.0, 5.0),
    closed("trial.lift_speed_m_s", 0.001, 10.0),
    closed("trial.hold_s", 0.0, 60.0),
    closed("trial.dt_s", 0.00001, 0.05),
    closed("trial.solver_iterations", 1.0, 1000.0),
    above("trial.prediction_distance_m", 0.0, 0.1),
    closed("trial.contact_frequency_hz", 1.0, 100_000.0),
    above("trial.contact_damping_ratio", 0.0, 1000.0),
    above("trial.success_lift_fraction", 0.0, 1.0),
    closed("trial.slip_threshold_m", 0.0, 1.0),
    above("trial.runaway_speed_m_s", 0.0, 10_000.0),
    closed(
        "reference_grasps[].pose.position_m",
        -MAX_POSITION_M,
        MAX_POSITION_M,
    ),
    closed("reference_grasps[].pose.rpy_rad", -100.0, 100.0),
    closed("reference_grasps[].pose.opening_m", 0.0, 10.0),
];

/// A number as messages show it: plain for ordinary magnitudes (`-1`, `0.5`), in exponent form
/// for very large or small ones (`1e40`, `1e-7`), `NaN` and `inf` as such.
pub fn show(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e7).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// The most physics steps one trial may take, settling included (the default settings: at most 867).
pub const MAX_TRIAL_STEPS: usize = 1_000_000;

/// The most work one trial may be: steps x solver iterations x bodies (the scene's objects and
/// the gripper's palm and two fingers). The default settings on a one-object scene are 13,872;
/// on one core, rapier takes about 2 microseconds a unit, so the cap is about a minute.
pub const MAX_TRIAL_WORK: f64 = 30_000_000.0;

/// The bodies a trial's work counts besides the objects: the gripper's palm and two fingers.
pub const GRIPPER_BODIES: usize = 3;

/// The limit of `field` (as in [`LIMITS`]).
pub fn limit(field: &str) -> &'static Limit {
    LIMITS
        .iter()
        .find(|l| l.field == field)
        .unwrap_or_else(|| panic!("no limit for `{field}`"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_admit_their_ends_as_written() {
        let mass = limit("objects[].mass_kg");
        assert!(!mass.admits(0.0) && mass.admits(1e-9) && mass.admits(1000.0));
        assert!(!mass.admits(1000.1) && !mass.admits(f64::NAN) && !mass.admits(f64::INFINITY));
        assert_eq!(mass.describe(), "(0, 1000]");
        let friction = limit("table.friction");
        assert!(friction.admits(0.0) && !friction.admits(-1e-12));
        assert_eq!(friction.describe(), "[0, 10]");
        assert_eq!(show(-1.0), "-1");
        assert_eq!(show(1e40), "1e40");
        assert_eq!(show(1e-7), "1e-7");
        assert_eq!(show(16384.0), "16384");
        assert_eq!(show(f64::NAN), "NaN");
        let names: std::collections::HashSet<_> = LIMITS.iter().map(|l| l.field).collect();
        assert_eq!(names.len(), LIMITS.len(), "one limit per field");
    }
}
