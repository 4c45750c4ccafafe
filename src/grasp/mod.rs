//! Grasp geometry: the 5-D image rectangle (`Grasp5`), the Cornell rectangle metric, and the 7-D
//! gripper pose (`Pose7`), and the projection from one to the other.

pub mod candidates;
mod footprint;
mod geometry;
mod metric;
mod object_width;
pub mod outcome;
pub mod overlay;
mod pose;
mod project;
mod projection;
mod rect;
mod width_error;

pub use geometry::{FingerGeometry, GraspLimits, GripperGeometry, ToolBox};
pub use metric::{
    ANGLE_TOLERANCE_DEG, JACCARD_THRESHOLD, Match, angle_difference_rad, best_match, is_hit,
    jaccard,
};
pub use pose::{MAX_POSITION_M, Pose7};
pub use project::project;
pub use projection::{
    Approach, OpeningFigures, OpeningRule, ProjectedGrasp, Projection, ProjectionConfig,
    ProjectionFlags, Rejection, RejectionKind, SUPPORT_QUANTILE, SURFACE_QUANTILE,
};
pub use rect::{Grasp5, PointPx, wrap_half_turn};
pub use width_error::WidthError;
