//! Trial replays: a recorded trial ([`TrialSample`]s, 1/60 s apart) drawn by the project's own
//! renderer every [`FRAME_INTERVAL_S`] of simulated time, from the scene's camera and from a side
//! view beside it ([`side_camera`]), the gripper in its URDF material colours, with the phase, the
//! time, the grip force and the object's rise written on each frame; encoded as a looping GIF
//! that plays in real time.

mod files;
mod gif;
#[cfg(feature = "rerun")]
mod rerun_file;
mod views;

pub use files::{ReplayFiles, ReplayedTrial, rerun_path};
pub use gif::encode_gif;
#[cfg(feature = "rerun")]
pub use rerun_file::{RerunTrial, read_rerun, record_rerun};
pub use views::{SIDE_ELEVATION_DEG, SIDE_FOV_DEG, scaled_camera, side_camera};

use crate::grasp::Pose7;
use crate::perception::camera::Camera;
use crate::perception::render::{ClipRange, Renderer};
use crate::perception::rgbd::Rgbd;
use crate::scene::LoadedScene;
use crate::sim::{Shown, TrialMeshes, TrialSample, sample_pose};
use crate::util::error::Result;
use image::{RgbImage, imageops};
use nalgebra::Point3;

/// Simulated time between frames, s.
pub const FRAME_INTERVAL_S: f64 = 1.0 / 30.0;
/// Each view's size, pixels.
pub const VIEW_SIZE: (u32, u32) = (320, 240);
/// The caption strip above the views, pixels.
pub const CAPTION_PX: u32 = 22;
/// Where nothing was hit: a pale grey-blue (the scene's input images keep black).
pub const BACKGROUND: [f32; 3] = [0.80, 0.84, 0.90];

/// Which of the two views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// The scene's camera, scaled.
    Scene,
    /// The side view.
    Side,
}

/// A trial's two replay cameras and the meshes they draw.
pub struct ReplayViews<'a> {
    meshes: &'a TrialMeshes,
    scene_camera: Camera,
    side_camera: Camera,
    clip: ClipRange,
    lighting: crate::perception::render::Lighting,
}

/// The samples a replay shows: the first, then each one at least [`FRAME_INTERVAL_S`] after the
/// last one shown.
pub fn frame_samples(samples: &[TrialSample]) -> Vec<&TrialSample> {
    let mut shown: Vec<&TrialSample> = Vec::new();
    for s in samples {
        if shown
            .last()
            .is_none_or(|last| s.t_s - last.t_s >= FRAME_INTERVAL_S - 1e-9)
        {
            shown.push(s);
        }
    }
    shown
}

impl<'a> ReplayViews<'a> {
    /// The views of a trial of `grasp` in `scene` recorded as `samples`, framing the gripper and
    /// object `focus` (an index into the scene's objects) over the whole recording.
    pub fn new(
        meshes: &'a TrialMeshes,
        scene: &LoadedScene,
        samples: &[TrialSample],
        grasp: &Pose7,
        focus: usize,
    ) -> Self {
        let mut framed: Vec<Point3<f64>> = Vec::new();
        let ends = [samples.first(), samples.last()];
        for s in ends.into_iter().flatten() {
            let bodies = s
                .gripper_links
                .iter()
                .zip(&meshes.gripper_links)
                .chain(s.objects.get(focus).zip(meshes.objects.get(focus)));
            for (pose, mesh) in bodies {
                let world_from_body = sample_pose(pose);
                for (body_from_part, g) in &mesh.parts {
                    let t = world_from_body * body_from_part;
                    framed.extend(g.vertices.iter().map(|v| {
                        t * Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
                    }));
                }
            }
        }
        Self {
            meshes,
            scene_camera: scaled_camera(&scene.camera, VIEW_SIZE),
            side_camera: side_camera(grasp, &framed, VIEW_SIZE),
            clip: ClipRange {
                near_m: 0.01,
                far_m: 20.0,
            },
            lighting: scene.scene.lighting,
        }
    }

    /// The camera of `view`.
    pub fn camera(&self, view: ViewKind) -> &Camera {
        match view {
            ViewKind::Scene => &self.scene_camera,
            ViewKind::Side => &self.side_camera,
        }
    }

    /// `view` of the instant `sample`, with the bodies `shown` (the table always).
    pub fn render(&self, sample: &TrialSample, view: ViewKind, shown: Shown) -> Result<Rgbd> {
        Renderer::shared()?.render_lit(
            &self.meshes.snapshot(sample, shown),
            self.camera(view),
            self.clip,
            BACKGROUND,
            &self.lighting,
        )
    }
}

/// A rendered replay.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The frames: a caption strip over the scene view (left) and the side view (right).
    pub frames: Vec<RgbImage>,
    /// Each frame's simulated time, s.
    pub times_s: Vec<f64>,
}

/// The caption of one frame.
fn caption(sample: &TrialSample, rise_m: f64) -> String {
    format!(
        "{:<8} t = {:.2} s   grip {:.1} N   object {:+.0} mm",
        sample.phase.as_str(),
        sample.t_s,
        sample.grip_force_n,
        rise_m * 1000.0
    )
}

/// Renders the replay of a recorded trial (see the module docs); `focus` is the object whose
/// rise the captions give.
pub fn render_replay(
    meshes: &TrialMeshes,
    scene: &LoadedScene,
    samples: &[TrialSample],
    grasp: &Pose7,
    focus: usize,
) -> Result<Replay> {
    let views = ReplayViews::new(meshes, scene, samples, grasp, focus);
    let start_z = samples
        .first()
        .and_then(|s| s.objects.get(focus))
        .map_or(0.0, |o| o.position_m[2]);
    let (w, h) = VIEW_SIZE;
    let mut frames = Vec::new();
    let mut times_s = Vec::new();
    for sample in frame_samples(samples) {
        let mut frame = RgbImage::new(2 * w, h + CAPTION_PX);
        for (i, view) in [ViewKind::Scene, ViewKind::Side].into_iter().enumerate() {
            let rgbd = views.render(sample, view, Shown::ALL)?;
            imageops::replace(
                &mut frame,
                &rgbd.rgb,
                i64::from(i as u32 * w),
                i64::from(CAPTION_PX),
            );
        }
        let rise_m = sample
            .objects
            .get(focus)
            .map_or(0.0, |o| o.position_m[2] - start_z);
        crate::util::draw::label_strip(&mut frame, &caption(sample, rise_m), CAPTION_PX)?;
        frames.push(frame);
        times_s.push(sample.t_s);
    }
    Ok(Replay { frames, times_s })
}

impl Replay {
    /// The replay as an animated GIF.
    pub fn gif(&self) -> Result<Vec<u8>> {
        encode_gif(&self.frames, &self.times_s)
    }

    /// The frames `count` evenly spaced frames side by side, each scaled to `tile_width` (the
    /// README's frame strip).
    pub fn strip(&self, count: usize, tile_width: u32) -> Option<RgbImage> {
        let n = self.frames.len();
        if n == 0 || count == 0 {
            return None;
        }
        let picked: Vec<RgbImage> = (0..count.min(n))
            .map(|k| self.frames[k * (n - 1) / (count.min(n) - 1).max(1)].clone())
            .collect();
        crate::grasp::overlay::contact_sheet(&picked, picked.len(), tile_width)
    }
}
