//! What the projection is told and what it answers: the approach, the opening rule, the
//! settings and thresholds, the accepted grasp with its opening figures, and the rejection kinds
//! with their reasons.

use super::pose::Pose7;
use serde::{Deserialize, Serialize};

/// Which way the gripper approaches.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Approach {
    /// Straight down, along the support plane's normal (world -Z); the default.
    #[default]
    SupportNormal,
    /// Along the camera's optical axis, rotated by the rectangle's angle about it.
    OpticalAxis,
}

impl Approach {
    /// The name used on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Approach::SupportNormal => "support-normal",
            Approach::OpticalAxis => "optical-axis",
        }
    }
}

/// What the projection does with a rectangle that needs a wider opening than the gripper has.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum OpeningRule {
    /// Command the widest opening and let the landing check decide (what a robot's controller
    /// does with a command past its stroke; the field's PyBullet benchmark does the same). The
    /// default.
    #[default]
    Clamp,
    /// Reject it as `unreachable` (the rule before 2026-12-23): width accuracy itself counts.
    Exact,
}

impl OpeningRule {
    /// The name used on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            OpeningRule::Clamp => "clamp",
            OpeningRule::Exact => "exact",
        }
    }

    /// What records written before the rule was a setting were made with.
    pub(super) fn before_the_setting() -> Self {
        OpeningRule::Exact
    }

    pub(super) fn is_exact(&self) -> bool {
        *self == OpeningRule::Exact
    }
}

/// Settings of the projection; every default is on its field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProjectionConfig {
    /// The approach direction (default straight down, along the support normal).
    pub approach: Approach,
    /// How far the fingertips go below the object's nearest surface, as a fraction of the finger
    /// length (default 0.7).
    pub insertion_fraction: f64,
    /// The least insertion the landing check may leave when it raises the fingertips, as a fraction
    /// of the finger length (default 0.3).
    pub min_insertion_fraction: f64,
    /// The least gap between the fingertips and the support surface, m (default 0.001); depth
    /// points within this of the support are the support.
    pub clearance_m: f64,
    /// The least gap between any part of the gripper and a surface under it other than the
    /// support (an object's top, a neighbour), m (default 0.005: the physics shapes of meshes are
    /// convex decompositions, whose surfaces can stand a few millimetres proud of the rendered
    /// mesh).
    pub object_clearance_m: f64,
    /// How far each finger's and palm box's footprint is grown sideways for the landing check, m
    /// (default 0.002).
    pub footprint_margin_m: f64,
    /// Added to the rectangle's width, m (default 0.02: 1 cm of clearance per side).
    pub opening_margin_m: f64,
    /// How far beyond the gripper's footprint the depth is read to find the support, m
    /// (default 0.03).
    pub surround_m: f64,
    /// What a rectangle wider than the gripper opens becomes (default [`OpeningRule::Clamp`];
    /// records written before this setting existed were made with `exact`, and say so by its
    /// absence).
    #[serde(
        default = "OpeningRule::before_the_setting",
        skip_serializing_if = "OpeningRule::is_exact"
    )]
    pub opening: OpeningRule,
}

impl Default for ProjectionConfig {
    fn default() -> Self {
        Self {
            approach: Approach::SupportNormal,
            insertion_fraction: 0.7,
            min_insertion_fraction: 0.3,
            clearance_m: 0.001,
            object_clearance_m: 0.005,
            footprint_margin_m: 0.002,
            opening_margin_m: 0.02,
            surround_m: 0.03,
            opening: OpeningRule::Clamp,
        }
    }
}

/// The quantile of the heights between the jaws taken as the object's nearest surface.
pub const SURFACE_QUANTILE: f64 = 0.99;

/// The quantile of the heights around the grasp taken as the support surface.
pub const SUPPORT_QUANTILE: f64 = 0.02;

/// How many noise sigmas [`SUPPORT_QUANTILE`] of a surface's readings lies below the surface
/// (the standard normal's 2nd percentile).
pub const SUPPORT_QUANTILE_SIGMAS: f64 = 2.054;

/// The width the projection read off a rectangle, the opening it commanded, and the object's
/// width between the jaws, for records and reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OpeningFigures {
    /// The rectangle's width where the fingers act (on the grasp plane), m: the predicted width.
    pub predicted_width_m: f64,
    /// The opening commanded: the predicted width plus the margin, within the gripper's range, m.
    pub commanded_opening_m: f64,
    /// True when the predicted width plus the margin was wider than the gripper's widest opening:
    /// under [`OpeningRule::Clamp`] the command was clamped to it, under [`OpeningRule::Exact`]
    /// the rectangle was refused as unreachable.
    pub opening_clamped: bool,
    /// The object's width between the jaws, across the closing line, at the fingertips' height
    /// (for a rejected rectangle: at the highest the landing check allows), m; `None` when no
    /// object stands between the jaws there (see the module docs).
    pub object_width_m: Option<f64>,
    /// True when the object reaches the edge of the measured band (the widest opening each side
    /// of the centre): `object_width_m` is then a lower bound.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub object_width_at_least: bool,
}

impl OpeningFigures {
    /// The predicted width less the object's, m (positive: wider than the object there); `None`
    /// without an object width.
    pub fn width_error_m(&self) -> Option<f64> {
        self.object_width_m.map(|w| self.predicted_width_m - w)
    }
}

/// Why a rectangle was not turned into a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectionKind {
    /// No opening can take it: with [`OpeningRule::Exact`], the rectangle needs a wider opening
    /// than the gripper has; with [`OpeningRule::Clamp`], the object between the jaws is wider
    /// than the widest opening.
    Unreachable,
    /// A finger or the palm would land on something, even at the least insertion.
    JawsBlocked,
    /// No depth reading where the grasp would be.
    NoDepth,
}

impl RejectionKind {
    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            RejectionKind::Unreachable => "unreachable",
            RejectionKind::JawsBlocked => "jaws_blocked",
            RejectionKind::NoDepth => "no_depth",
        }
    }
}

/// A rectangle the projection refused, and why in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rejection {
    /// The kind of reason.
    pub kind: RejectionKind,
    /// The reason, with the numbers.
    pub reason: String,
    /// The widths behind it, when the rectangle got as far as the grasp plane (absent in records
    /// written before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening: Option<OpeningFigures>,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.kind.as_str(), self.reason)
    }
}

/// A projected grasp and the heights it was made from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProjectedGrasp {
    /// The tool frame's pose and the opening.
    pub pose: Pose7,
    /// The predicted width, the commanded opening (the pose's) and the object's width.
    pub opening: OpeningFigures,
    /// Height of the object's nearest surface between the jaws, m (world Z when approaching
    /// straight down).
    pub surface_m: f64,
    /// Height of the support around the grasp, m.
    pub support_m: f64,
    /// Height of the fingertips' target, m.
    pub fingertip_m: f64,
    /// `surface_m - fingertip_m`, m.
    pub insertion_m: f64,
    /// True when the landing check raised the fingertips above the default insertion.
    pub raised: bool,
}

/// What became of a rectangle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    /// A pose to try.
    Grasp(ProjectedGrasp),
    /// Refused, with the reason.
    Rejected(Rejection),
}

impl Projection {
    /// The pose, when there is one.
    pub fn pose(&self) -> Option<Pose7> {
        match self {
            Projection::Grasp(g) => Some(g.pose),
            Projection::Rejected(_) => None,
        }
    }
}

/// A rejection on its way out of one step of the projection.
pub(super) type Step<T> = std::result::Result<T, Rejection>;

pub(super) fn rejected(kind: RejectionKind, reason: String) -> Rejection {
    Rejection {
        kind,
        reason,
        opening: None,
    }
}

/// `rejection` with the widths behind it.
pub(super) fn with_figures(rejection: Rejection, figures: OpeningFigures) -> Rejection {
    Rejection {
        opening: Some(figures),
        ..rejection
    }
}

/// The flags of every command that projects rectangles to gripper poses.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct ProjectionFlags {
    /// How the gripper approaches the projected grasps.
    #[arg(long, value_enum, default_value = "support-normal")]
    pub approach: Approach,
    /// A rectangle wider than the gripper opens: `clamp` commands the widest opening and lets the
    /// landing check decide; `exact` refuses it as unreachable (docs/trial.md#the-opening-rule).
    #[arg(long, value_enum, default_value = "clamp")]
    pub opening: OpeningRule,
}

impl ProjectionFlags {
    /// The projection's settings from the flags (the rest at their defaults).
    pub fn config(self) -> ProjectionConfig {
        ProjectionConfig {
            approach: self.approach,
            opening: self.opening,
            ..Default::default()
        }
    }
}
