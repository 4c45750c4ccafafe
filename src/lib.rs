//! simgrasp: learned robotic grasp detection in the loop with physics.
//!
//! The crate answers two questions about a grasp predictor: does it score on the standard Cornell
//! benchmark (the rectangle metric), and do its grasps lift things (physics)?
//!
//! - [`grasp`]: the 5-D image rectangle [`Grasp5`], the exact rectangle metric, the 7-D gripper
//!   pose [`Pose7`] and the collision-aware projection from one to the other;
//! - [`camera`] and [`rgbd`]: pinhole cameras and the RGB-D image every stage passes on;
//! - [`cornell`]: the dataset's real on-disk layout, point clouds, object ids and splits;
//! - [`predictor`]: the [`Predictor`] trait and the non-learned baselines;
//! - [`eval`]: `cornell-eval`, scoring predictions with the rectangle metric per fold;
//! - [`scene`]: the scene files (`scenes/*.ron`) and their checks;
//! - [`sim`]: the URDF parallel gripper in rapier3d and the lift trial, with its [`outcome`];
//! - [`render`]: headless wgpu RGB-D images of a scene state ([`snapshot`]);
//! - [`closed_loop`]: render, predict, project and try: the two scores on the same grasps;
//! - [`batch`]: perturbed closed-loop trials over a scene library, resumable, sharded, reported;
//! - [`candidates`] and [`ceiling`]: candidate rectangles from a known scene (antipodal pairs, wall
//!   and rim pinches, random), and each scene's ceiling: whether some rectangle lifts it at all;
//! - [`synth`]: physics-labelled data in the Cornell layout;
//! - [`objects`]: generated object libraries (solids of revolution, extrusions, superquadrics,
//!   compounds) as watertight meshes with their metadata;
//! - [`shard`]: which part of a batch or synth run one process does, from the command line or
//!   the job engine (Slurm, Kubernetes, a CI matrix);
//! - [`mesh`], [`frames`], [`depth_tiff`], [`fsutil`], [`rng`]: file formats, frame conventions,
//!   atomic writes and the seeded generator;
//! - [`torch`] (feature `torch`, on by default): libtorch start-up and device selection.
//!
//! Conventions: image x = column, y = row, y down; world Z up, metres; every random choice takes a
//! seed.

pub mod authoring;
pub mod batch;
pub mod camera;
pub mod candidates;
pub mod capture;
pub mod ceiling;
pub mod closed_loop;
pub mod cornell;
pub mod depth_noise;
pub mod depth_tiff;
pub mod draw;
pub mod error;
pub mod eval;
pub mod frames;
pub mod fsutil;
pub mod grasp;
pub mod gripper_model;
pub mod jsonl;
pub mod mesh;
#[cfg(feature = "torch")]
pub mod model;
pub mod objects;
pub mod outcome;
pub mod overlay;
pub mod predictor;
pub mod render;
pub mod replay;
pub mod rgbd;
pub mod rng;
pub mod scenario;
pub mod scene;
pub mod scene_check;
pub mod sensor;
pub mod shard;
pub mod sim;
pub mod snapshot;
pub mod stats;
pub mod synth;
pub mod texture;
#[cfg(feature = "torch")]
pub mod torch;

pub use camera::{Camera, Intrinsics};
pub use error::{Error, Result};
pub use grasp::{Grasp5, Pose7};
pub use predictor::Predictor;
pub use rgbd::{DepthImage, DepthKind, Rgbd};
