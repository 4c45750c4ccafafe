//! Domain randomisation: what `synth` varies per image besides the scene's objects (those are
//! [`super::randomise`]'s), so that a network trained on its images has seen many lights, surfaces,
//! viewpoints and sensors rather than one. Every draw is uniform within its range and comes from
//! the draw's seed (two sub-streams: the scene's settings, then the sensor's), and what was drawn
//! is written with the image's line in `synth.jsonl` ([`DrawnDomain`]).
//!
//! In the order drawn (defaults in [`Randomisation::default`]):
//! - the key light: azimuth any, elevation above the horizon in `key_elevation_deg`, strength in
//!   `key_intensity`; the fill light from the opposite side (azimuth + 180 ± 30 degrees, 50
//!   degrees up), strength in `fill_intensity`; `ambient`, `specular` and `roughness` each in
//!   their range; shadows always on;
//! - the table's colour (each channel in `table_colour`) and texture (any pattern, scale in
//!   `table_texture_scale_m`, contrast in `texture_contrast`, a fresh seed); each object's
//!   texture likewise (scale in `object_texture_scale_m`; its colour is the scene variation's);
//!   the floor's and walls' colours (`floor_colour`, `wall_colour`) and texture seeds;
//! - the camera: one of `cameras` (the intrinsics of a common RGB-D sensor at 640 x 480), its
//!   height above the table top in `camera_height_m`, its tilt from straight down in
//!   `camera_tilt_deg`, from any side, looking at a point on the table top `aim_offset_m` (length;
//!   direction any) from the first object's foot, so the object is not always in the middle of
//!   the image, image up pointing away from the camera (straight down: the same, so the image's
//!   turn is random too);
//! - the sensor, where the set models one: the depth noise's scale in `depth_noise_scale`; the
//!   colour camera's exposure in `exposure_ev`, each white-balance gain in `white_balance`, both
//!   noise terms' standard deviations scaled by one factor in `rgb_noise_scale`, blur in `blur_sigma_px`.

use crate::perception::render::Lighting;
use crate::perception::sensor::SensorModel;
use crate::perception::texture::{Pattern, Texture};
use crate::scene::{CameraPose, LoadedScene};
use crate::util::error::Result;
use crate::util::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_6;

/// A camera model to draw: intrinsics at 640 x 480.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraModel {
    /// Its name (recorded per image).
    pub name: String,
    /// Focal lengths, px.
    pub fx: f64,
    /// Focal lengths, px.
    pub fy: f64,
    /// Principal point, px.
    pub cx: f64,
    /// Principal point, px.
    pub cy: f64,
}

/// The ranges (see the module docs); each `(lo, hi)` pair is drawn uniformly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Randomisation {
    /// The key light's elevation above the horizon, degrees.
    pub key_elevation_deg: (f64, f64),
    /// The key light's strength.
    pub key_intensity: (f64, f64),
    /// The fill light's strength.
    pub fill_intensity: (f64, f64),
    /// The ambient term.
    pub ambient: (f64, f64),
    /// The highlight's strength.
    pub specular: (f64, f64),
    /// The surfaces' roughness.
    pub roughness: (f64, f64),
    /// Each channel of the table's colour (linear).
    pub table_colour: (f64, f64),
    /// The table texture's scale, m.
    pub table_texture_scale_m: (f64, f64),
    /// The objects' textures' scale, m.
    pub object_texture_scale_m: (f64, f64),
    /// Every texture's contrast.
    pub texture_contrast: (f64, f64),
    /// Each channel of the floor's colour.
    pub floor_colour: (f64, f64),
    /// Each channel of the walls' colour.
    pub wall_colour: (f64, f64),
    /// The cameras, equally likely.
    pub cameras: Vec<CameraModel>,
    /// The camera's height above the table top, m.
    pub camera_height_m: (f64, f64),
    /// Its tilt from straight down, degrees (default up to [`tilted_view_deg`]).
    pub camera_tilt_deg: (f64, f64),
    /// How far from the first object's foot the camera's axis meets the table top, m (absent from
    /// a file: none, as sets were made before it existed).
    #[serde(default)]
    pub aim_offset_m: (f64, f64),
    /// The depth noise's scale.
    pub depth_noise_scale: (f64, f64),
    /// The colour camera's exposure change, stops.
    pub exposure_ev: (f64, f64),
    /// Each white-balance gain.
    pub white_balance: (f64, f64),
    /// The factor on both colour noise terms' standard deviations.
    pub rgb_noise_scale: (f64, f64),
    /// The colour camera's blur, px.
    pub blur_sigma_px: (f64, f64),
}

impl Default for Randomisation {
    fn default() -> Self {
        let camera = |name: &str, f: f64, cx: f64, cy: f64| CameraModel {
            name: name.to_string(),
            fx: f,
            fy: f,
            cx,
            cy,
        };
        Self {
            key_elevation_deg: (35.0, 80.0),
            key_intensity: (0.4, 0.9),
            fill_intensity: (0.05, 0.25),
            ambient: (0.15, 0.35),
            specular: (0.0, 0.3),
            roughness: (0.3, 0.8),
            table_colour: (0.25, 0.95),
            table_texture_scale_m: (0.01, 0.06),
            object_texture_scale_m: (0.005, 0.04),
            texture_contrast: (0.0, 0.5),
            floor_colour: (0.1, 0.6),
            wall_colour: (0.4, 0.95),
            // Kinect v1 (the Cornell set's camera family); Asus Xtion Pro Live; Intel RealSense
            // D435's colour stream at 640 x 480 (nominal factory values).
            cameras: vec![
                camera("kinect_v1", 525.0, 319.5, 239.5),
                camera("xtion_pro_live", 570.3, 319.5, 239.5),
                camera("realsense_d435", 615.0, 320.0, 240.0),
            ],
            camera_height_m: (0.5, 0.9),
            // From straight down to the tilted view's angle, so a network trained on the set
            // has seen both benchmark views (30 degrees before 2026-12-24; a set records its
            // ranges in synth.json and rebuilds with them).
            camera_tilt_deg: (0.0, tilted_view_deg()),
            // Up to 8 cm: about 60-80 px at 0.6-0.7 m, the spread of real Cornell grasps about
            // their images' centre.
            aim_offset_m: (0.0, 0.08),
            depth_noise_scale: (0.5, 2.0),
            exposure_ev: (-0.7, 0.7),
            white_balance: (0.85, 1.15),
            rgb_noise_scale: (0.5, 2.0),
            blur_sigma_px: (0.3, 1.2),
        }
    }
}

/// What one image's randomisation drew (a field of its `synth.jsonl` line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrawnDomain {
    /// The lights.
    pub lighting: Lighting,
    /// The table's colour.
    pub table_colour: (f64, f64, f64),
    /// The table's texture.
    pub table_texture: Texture,
    /// Each object's texture, in the scene's order.
    pub object_textures: Vec<Texture>,
    /// The floor's colour.
    pub floor_colour: (f64, f64, f64),
    /// The walls' colour.
    pub wall_colour: (f64, f64, f64),
    /// The camera model's name.
    pub camera: String,
    /// The camera's height above the table top, m.
    pub camera_height_m: f64,
    /// Its tilt from straight down, degrees.
    pub camera_tilt_deg: f64,
    /// The camera's eye, world, m.
    pub eye_m: (f64, f64, f64),
    /// Where its axis meets the table top, world x and y, m (absent: the first object's foot).
    #[serde(default)]
    pub aim_m: Option<(f64, f64)>,
    /// Cameras drawn and refused by the scene's check before this one (absent: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub camera_redraws: u64,
    /// The sensor model the image passed through.
    pub sensor: SensorModel,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

const PATTERNS: [Pattern; 5] = [
    Pattern::Plain,
    Pattern::Noise,
    Pattern::Paper,
    Pattern::Wood,
    Pattern::Cloth,
];

/// Uniform draws from one stream.
struct Draws(SplitMix64);

impl Draws {
    fn range(&mut self, (lo, hi): (f64, f64)) -> f64 {
        lo + (hi - lo) * self.0.unit_f64()
    }

    fn colour(&mut self, range: (f64, f64)) -> (f64, f64, f64) {
        (self.range(range), self.range(range), self.range(range))
    }

    fn texture(&mut self, scale_m: (f64, f64), contrast: (f64, f64)) -> Texture {
        let pattern = PATTERNS[self.0.below(PATTERNS.len() as u64) as usize];
        Texture {
            pattern,
            scale_m: self.range(scale_m),
            contrast: self.range(contrast),
            seed: self.0.next_u64(),
        }
    }

    fn lighting(&mut self, r: &Randomisation) -> Lighting {
        let tau = std::f64::consts::TAU;
        let azimuth = self.range((0.0, tau));
        let elevation = self.range(r.key_elevation_deg).to_radians();
        let towards = |azimuth: f64, elevation: f64| {
            // The way the light travels: down, and away from where it stands.
            [
                -elevation.cos() * azimuth.cos(),
                -elevation.cos() * azimuth.sin(),
                -elevation.sin(),
            ]
        };
        let key_intensity = self.range(r.key_intensity);
        let fill_azimuth = azimuth + std::f64::consts::PI + self.range((-FRAC_PI_6, FRAC_PI_6));
        Lighting {
            key_direction: towards(azimuth, elevation),
            key_intensity,
            fill_direction: towards(fill_azimuth, 50f64.to_radians()),
            fill_intensity: self.range(r.fill_intensity),
            ambient: self.range(r.ambient),
            specular: self.range(r.specular),
            roughness: self.range(r.roughness),
            shadows: true,
        }
    }
}

/// `scene` (already varied) with its lights, surfaces and camera drawn from `r` with `seed`,
/// checked ([`LoadedScene::restyled`]); and what was drawn (its `sensor` is filled in by [`randomise_sensor`]).
pub fn randomise_scene(
    scene: &LoadedScene,
    r: &Randomisation,
    seed: u64,
) -> Result<(LoadedScene, DrawnDomain)> {
    let mut d = Draws(crate::util::rng::substream(seed, &[1]));
    let mut s = scene.scene.clone();
    s.lighting = d.lighting(r);
    s.table.colour = d.colour(r.table_colour);
    s.table.texture = d.texture(r.table_texture_scale_m, r.texture_contrast);
    for object in &mut s.objects {
        object.texture = d.texture(r.object_texture_scale_m, r.texture_contrast);
    }
    s.room.floor_colour = d.colour(r.floor_colour);
    s.room.wall_colour = d.colour(r.wall_colour);
    s.room.floor_texture.seed = d.0.next_u64();
    s.room.wall_texture.seed = d.0.next_u64();
    let model = match r.cameras.len() {
        0 => None,
        n => Some(&r.cameras[d.0.below(n as u64) as usize]),
    };
    // The camera: drawn again (from streams of its own, so the first draw is what it always
    // was) while the scene's check refuses it, e.g. a packed table's corner object aimed at so
    // steeply that the table's centre leaves the image.
    let mut camera = draw_camera(&mut d, r, &s);
    let mut redraws = 0;
    let restyled = loop {
        let mut candidate = s.clone();
        let spec = candidate
            .view_spec_mut(scene.view)
            .expect("a loaded scene has its selected view");
        spec.pose = camera.pose.clone();
        if let Some(m) = model {
            (spec.fx, spec.fy, spec.cx, spec.cy) = (m.fx, m.fy, m.cx, m.cy);
            (spec.width, spec.height) = (640, 480);
        }
        match scene.restyled(candidate) {
            Ok(done) => break done,
            // Only the camera's pose is drawn again; any other refusal stands at once.
            Err(e) if redraws >= MAX_CAMERA_REDRAWS || !refuses_the_pose(&e) => return Err(e),
            Err(_) => {
                redraws += 1;
                let mut again = Draws(crate::util::rng::substream(seed, &[3, redraws]));
                camera = draw_camera(&mut again, r, &s);
            }
        }
    };
    let s = &restyled.scene;
    let drawn = DrawnDomain {
        lighting: s.lighting,
        table_colour: s.table.colour,
        table_texture: s.table.texture,
        object_textures: s.objects.iter().map(|o| o.texture).collect(),
        floor_colour: s.room.floor_colour,
        wall_colour: s.room.wall_colour,
        camera: model.map_or_else(|| "the scene's".to_string(), |m| m.name.clone()),
        camera_height_m: camera.height_m,
        camera_tilt_deg: camera.tilt_deg,
        eye_m: camera.eye_m,
        aim_m: Some(camera.aim),
        camera_redraws: redraws,
        sensor: SensorModel::default(),
    };
    Ok((restyled, drawn))
}

/// Times a camera the scene's check refuses is drawn again before the image fails.
const MAX_CAMERA_REDRAWS: u64 = 20;

/// Whether the scene's check refused a camera's pose (`camera.pose`, `cameras.NAME.pose`).
fn refuses_the_pose(error: &crate::util::error::Error) -> bool {
    matches!(error, crate::util::error::Error::Field { field, .. } if field.ends_with(".pose"))
}

/// One camera draw (see the module docs).
struct DrawnCamera {
    height_m: f64,
    tilt_deg: f64,
    eye_m: (f64, f64, f64),
    aim: (f64, f64),
    pose: CameraPose,
}

fn draw_camera(d: &mut Draws, r: &Randomisation, s: &crate::scene::Scene) -> DrawnCamera {
    let height_m = d.range(r.camera_height_m);
    let tilt_deg = d.range(r.camera_tilt_deg);
    let side = d.range((0.0, std::f64::consts::TAU));
    let aim_length_m = d.range(r.aim_offset_m);
    let aim_direction = d.range((0.0, std::f64::consts::TAU));
    let table_top = s.table.height_m;
    let foot = s
        .objects
        .first()
        .map_or((0.0, 0.0), |o| (o.pose.position_m.0, o.pose.position_m.1));
    let aim = (
        foot.0 + aim_length_m * aim_direction.cos(),
        foot.1 + aim_length_m * aim_direction.sin(),
    );
    let reach = height_m * tilt_deg.to_radians().tan();
    let eye_m = (
        aim.0 + reach * side.cos(),
        aim.1 + reach * side.sin(),
        table_top + height_m,
    );
    DrawnCamera {
        height_m,
        tilt_deg,
        eye_m,
        aim,
        pose: CameraPose::LookAt {
            eye_m,
            target_m: (aim.0, aim.1, table_top),
            up: (-side.cos(), -side.sin(), 0.0),
        },
    }
}

/// The `tilted` view's angle from straight down, degrees (35.5): every tilted camera simgrasp
/// writes (the library's scenes, `scene new`, `objects --scenes`) stands 0.45 in front of its
/// target for 0.63 above it.
pub fn tilted_view_deg() -> f64 {
    0.45_f64.atan2(0.63).to_degrees()
}

/// `sensor` with its noise levels drawn from `r` with `seed` (the streams it does not model stay
/// off).
pub fn randomise_sensor(sensor: &SensorModel, r: &Randomisation, seed: u64) -> SensorModel {
    let mut d = Draws(crate::util::rng::substream(seed, &[2]));
    let mut out = *sensor;
    if let Some(depth) = &mut out.depth {
        depth.noise_scale *= d.range(r.depth_noise_scale);
    }
    if let Some(rgb) = &mut out.rgb {
        rgb.exposure_ev += d.range(r.exposure_ev);
        for gain in &mut rgb.white_balance {
            *gain *= d.range(r.white_balance);
        }
        let noise = d.range(r.rgb_noise_scale);
        rgb.shot_noise *= noise * noise;
        rgb.read_noise *= noise;
        rgb.blur_sigma_px = d.range(r.blur_sigma_px);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> LoadedScene {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        crate::scene::load_scene(&root.join("scenes/clutter.ron")).unwrap()
    }

    #[test]
    fn a_seed_fixes_the_draw_and_the_camera_stands_where_its_numbers_say() {
        let base = scene();
        let r = Randomisation::default();
        let (a, da) = randomise_scene(&base, &r, 3).unwrap();
        let (_, db) = randomise_scene(&base, &r, 3).unwrap();
        let (_, dc) = randomise_scene(&base, &r, 4).unwrap();
        assert_eq!(da, db);
        assert_ne!(da, dc);
        for seed in 0..40 {
            let (s, d) = randomise_scene(&base, &r, seed).unwrap();
            // The key light's elevation, from its direction.
            let key = s.scene.lighting.key_unit();
            let elevation = (-key.z).asin().to_degrees();
            assert!(
                (r.key_elevation_deg.0..=r.key_elevation_deg.1).contains(&elevation),
                "{elevation}"
            );
            // The camera: at the drawn height above the table, tilted by the drawn angle, its
            // axis through the drawn aim on the table top, within the offset's range of the
            // first object's foot.
            let t = s.camera.world_from_camera;
            let eye = t.translation.vector;
            let top = s.scene.table.height_m;
            assert!((eye.z - top - d.camera_height_m).abs() < 1e-9);
            let axis = t.rotation * nalgebra::Vector3::z();
            let tilt = (-axis.z).acos().to_degrees();
            assert!((tilt - d.camera_tilt_deg).abs() < 1e-6, "{tilt} vs {d:?}");
            let along = (top - eye.z) / axis.z;
            let hit = eye + axis * along;
            let (ax, ay) = d.aim_m.unwrap();
            assert!((hit.x - ax).abs() < 1e-9 && (hit.y - ay).abs() < 1e-9);
            let (fx, fy, _) = s.scene.objects[0].pose.position_m;
            let offset = (ax - fx).hypot(ay - fy);
            assert!(
                (r.aim_offset_m.0 - 1e-12..=r.aim_offset_m.1 + 1e-12).contains(&offset),
                "{offset}"
            );
            let model = r.cameras.iter().find(|c| c.name == d.camera).unwrap();
            assert_eq!(s.camera.intrinsics.fx, model.fx);
            assert_eq!(s.scene.objects.len(), d.object_textures.len());
            assert_eq!(s.scene.table.texture, d.table_texture);
        }
        // Only the lights, surfaces and camera change: objects stay where they were.
        assert_eq!(
            a.scene.objects[0].pose.position_m,
            base.scene.objects[0].pose.position_m
        );
    }

    #[test]
    fn a_camera_that_loses_the_table_is_drawn_again_and_one_that_never_finds_it_fails() {
        let base = scene();
        // Aimed 25-45 cm from the first object: some draws lose the table's centre.
        let far = Randomisation {
            aim_offset_m: (0.25, 0.45),
            ..Randomisation::default()
        };
        let mut redrawn = 0;
        for seed in 0..40 {
            let (s, d) = randomise_scene(&base, &far, seed).unwrap();
            redrawn += usize::from(d.camera_redraws > 0);
            // The table's centre in the image, by the pinhole model from the camera's pose.
            let t = s.camera.world_from_camera;
            let centre = nalgebra::Point3::new(0.0, 0.0, s.scene.table.height_m);
            let p = t.inverse_transform_point(&centre);
            let k = &s.camera.intrinsics;
            let (u, v) = (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy);
            assert!(p.z > 0.0, "seed {seed}: behind the camera");
            assert!(
                (0.0..f64::from(k.width)).contains(&u) && (0.0..f64::from(k.height)).contains(&v),
                "seed {seed}: the centre at ({u}, {v})"
            );
        }
        assert!(
            redrawn > 0,
            "no draw lost the table: the test shows nothing"
        );
        // Two metres away the table is never in view: the scene's own error, after the redraws.
        let never = Randomisation {
            aim_offset_m: (2.0, 2.0),
            ..Randomisation::default()
        };
        let error = randomise_scene(&base, &never, 1).unwrap_err().to_string();
        assert!(error.contains("does not see the table"), "{error}");
    }

    #[test]
    fn the_tilt_reaches_the_tilted_view_of_the_library() {
        // The mug's tilted camera, measured from the camera built from its scene file.
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mug = crate::scene::load_scene(&root.join("scenes/mug.ron")).unwrap();
        let tilted = mug.with_view(crate::scene::View::Tilted).unwrap();
        let axis = tilted.camera.world_from_camera.rotation * nalgebra::Vector3::z();
        let measured = (-axis.z).acos().to_degrees();
        let r = Randomisation::default();
        assert!((r.camera_tilt_deg.1 - measured).abs() < 1e-9, "{measured}");
        assert_eq!(r.camera_tilt_deg.0, 0.0);
    }

    #[test]
    fn the_sensor_draw_scales_what_is_modelled_and_leaves_the_rest_off() {
        let r = Randomisation::default();
        let nominal = SensorModel::kinect_v1();
        let drawn = randomise_sensor(&nominal, &r, 9);
        assert_eq!(drawn, randomise_sensor(&nominal, &r, 9));
        let (d, n) = (drawn.depth.unwrap(), nominal.depth.unwrap());
        assert!((r.depth_noise_scale.0..=r.depth_noise_scale.1).contains(&d.noise_scale));
        assert_eq!(d.baseline_m, n.baseline_m);
        let (c, n) = (drawn.rgb.unwrap(), nominal.rgb.unwrap());
        // One factor on both standard deviations: shot noise is a variance per unit signal.
        let k = c.read_noise / n.read_noise;
        assert!((c.shot_noise / n.shot_noise - k * k).abs() < 1e-12);
        let depth_only = SensorModel {
            rgb: None,
            ..nominal
        };
        assert_eq!(randomise_sensor(&depth_only, &r, 9).rgb, None);
        assert_eq!(
            randomise_sensor(&SensorModel::default(), &r, 9),
            SensorModel::default()
        );
    }
}
