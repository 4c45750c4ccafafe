//! The Cornell Grasp Dataset: its on-disk layout and files, point clouds, object ids and
//! cross-validation splits.

mod dataset;
mod first;
mod image_files;
mod joined;
mod labels;
mod objects;
mod pcd;
mod split;

pub use dataset::{Dataset, DepthSource, Entry, LabelCounts};
pub use image_files::{read_depth_file, read_rgbd};
pub use labels::{
    RectangleFile, format_rectangles, parse_rectangles, read_rectangles, write_rectangles,
};
pub use objects::{ObjectIds, parse_object_map};
pub use pcd::{fill_holes, parse_pcd_depth, read_pcd_depth};
pub use split::{Folds, ObjectGrouping, SplitKind, assign_folds};
