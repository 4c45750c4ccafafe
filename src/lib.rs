//! simgrasp: learned robotic grasp detection in the loop with physics.
//!
//! The crate answers two questions about a grasp predictor: does it score on the standard Cornell
//! benchmark (the rectangle metric), and do its grasps lift things (physics)? Its folders follow
//! the data, each stage taking only from the stages above it:
//!
//! 1. [`util`]: the error type, atomic writes, JSON Lines files, the seeded generator, frame
//!    conventions, statistics, drawing, libtorch's start-up;
//! 2. [`perception`]: cameras, the RGB-D image [`Rgbd`], the wgpu renderer, textures, sensor
//!    models, depth files;
//! 3. [`grasp`]: the 5-D image rectangle [`Grasp5`], the rectangle metric, the 7-D gripper pose
//!    [`Pose7`] and the projection from one to the other; candidate rectangles, outcomes, overlays;
//! 4. [`objects`]: triangle meshes and generated object libraries;
//! 5. [`scene`]: the scene files (`scenes/*.ron`) and their checks;
//! 6. [`gripper`]: the parallel-plate gripper read from URDF;
//! 7. [`sim`]: the scene and the gripper in rapier3d, the lift trial, and what the camera sees of
//!    a settled scene;
//! 8. [`cornell`]: the Cornell dataset's on-disk layout, point clouds, object ids and splits;
//! 9. [`predict`]: the [`Predictor`] trait, the rule-based baselines and (feature `torch`) the
//!    learned networks;
//! 10. [`replay`]: pictures of recorded trials (GIF strips, Rerun files);
//! 11. [`runs`]: what users start: `cornell-eval`, the closed loop, batches, the benchmark
//!     scenarios, synth, ceilings, checks, scenes for their own objects.
//!
//! The binary's command line (`src/cli`) only parses flags and calls these.
//!
//! Conventions: image x = column, y = row, y down; world Z up, metres; every random choice takes a
//! seed.

pub mod cornell;
pub mod grasp;
pub mod gripper;
pub mod objects;
pub mod perception;
pub mod predict;
pub mod replay;
pub mod runs;
pub mod scene;
pub mod sim;
pub mod util;

pub use grasp::{Grasp5, Pose7};
pub use perception::camera::{Camera, Intrinsics};
pub use perception::rgbd::{DepthImage, DepthKind, Rgbd};
pub use predict::Predictor;
pub use util::error::{Error, Result};
