//! Any learned predictor from a path, as every command loads one: a checkpoint folder (made by
//! `simgrasp train`, its network rebuilt from its own config) or a TorchScript file (fed as its
//! [`ScriptInput`] says), with how a map network's grasp maps are read ([`MapReading`]); and the
//! committed default, `--predictor learned` ([`learned_default`]).

use super::crop::CropFrame;
use super::maps::GraspMaps;
use super::maps::decode::WidthReading;
use super::predictor::NetPredictor;
use super::torchscript::{ScriptInput, TorchScriptPredictor};
use crate::grasp::Grasp5;
use crate::perception::rgbd::Rgbd;
use crate::predict::{Predictor, WidestToo};
use crate::util::error::{Error, Result};
use crate::util::torch::DeviceRequest;
use std::path::{Path, PathBuf};

/// The committed learned predictor's checkpoint folder, inside a simgrasp tree.
pub const LEARNED_MODEL: &str = "models/ggcnn-rgbd-synth";

/// The least distance between the learned predictor's peaks, px, unless the reading says
/// otherwise: with screening, more rectangles per object to choose among (models/README.md).
pub const LEARNED_PEAK_DISTANCE_PX: u32 = 5;

/// How a map network's grasp maps are read; `None` keeps the network's own default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MapReading {
    /// How the opening is read from the width map (`--map-width`).
    pub width: Option<WidthReading>,
    /// The least distance between two quality peaks, map pixels (`--peak-distance`).
    pub peak_distance_px: Option<u32>,
    /// The quality a peak must exceed (`--peak-threshold`).
    pub peak_threshold: Option<f32>,
}

/// What to load (`--model` and the flags that go with it).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    /// A checkpoint folder or a TorchScript file.
    pub path: PathBuf,
    /// Where it runs.
    pub device: DeviceRequest,
    /// Half precision (checkpoint folders only).
    pub half: bool,
    /// A TorchScript file's input (`None`: simgrasp's whole-image preset); refused for a
    /// checkpoint folder, which records its own.
    pub script_input: Option<ScriptInput>,
    /// How its maps are read, for a map network.
    pub reading: MapReading,
}

impl ModelSpec {
    /// `path` on the device `auto` picks, in full precision, read as the network says.
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            device: DeviceRequest::Auto,
            half: false,
            script_input: None,
            reading: MapReading::default(),
        }
    }
}

/// A loaded model, kept as what it is so that its maps can be drawn.
pub enum LoadedModel {
    /// A checkpoint folder's network.
    Network(Box<NetPredictor>),
    /// A TorchScript file.
    Script(TorchScriptPredictor),
}

/// A map network's maps of one image, with where each map pixel's centre falls in the image
/// and the image-to-map map of a rectangle.
pub type ImageMaps = (
    GraspMaps,
    Box<dyn Fn(f64, f64) -> (f64, f64)>,
    Box<dyn Fn(&Grasp5) -> Grasp5>,
);

/// `network` read as `reading` says, each setting when given.
pub fn with_reading(network: NetPredictor, reading: MapReading) -> NetPredictor {
    let network = match reading.width {
        Some(width) => network.with_width_reading(width),
        None => network,
    };
    let network = match reading.peak_distance_px {
        Some(px) => network.with_peak_distance(px as usize),
        None => network,
    };
    match reading.peak_threshold {
        Some(q) => network.with_peak_threshold(q),
        None => network,
    }
}

impl LoadedModel {
    /// Loads what `spec` names, refusing the settings that do not apply to it.
    pub fn load(spec: &ModelSpec) -> Result<Self> {
        if spec.path.is_dir() {
            if spec.script_input.is_some() {
                return Err(Error::invalid(
                    "--input-preset",
                    "applies to TorchScript files; a checkpoint folder records its own input",
                ));
            }
            let network = NetPredictor::load(&spec.path, spec.device, spec.half)?;
            return Ok(LoadedModel::Network(Box::new(with_reading(
                network,
                spec.reading,
            ))));
        }
        if spec.half {
            return Err(Error::invalid(
                "--half",
                "applies to checkpoint folders; a TorchScript file runs in the precision it was saved in",
            ));
        }
        let input = spec.script_input.unwrap_or_default();
        let module = TorchScriptPredictor::load_with(&spec.path, spec.device, input)?;
        let module = match spec.reading.width {
            Some(width) => module.with_width_reading(width),
            None => module,
        };
        let module = match spec.reading.peak_distance_px {
            Some(px) => module.with_peak_distance(px as usize),
            None => module,
        };
        Ok(LoadedModel::Script(match spec.reading.peak_threshold {
            Some(q) => module.with_peak_threshold(q),
            None => module,
        }))
    }

    /// The model as a predictor.
    pub fn predictor(&self) -> &dyn Predictor {
        match self {
            LoadedModel::Network(n) => n.as_ref(),
            LoadedModel::Script(s) => s,
        }
    }

    /// The model as an owned predictor.
    pub fn into_predictor(self) -> Box<dyn Predictor> {
        match self {
            LoadedModel::Network(n) => n,
            LoadedModel::Script(s) => Box::new(s),
        }
    }

    /// The maps of `rgbd`, with the map-to-image point map and the image-to-map grasp map;
    /// `None` for a rectangle regressor.
    pub fn maps(&self, rgbd: &Rgbd) -> Result<Option<ImageMaps>> {
        let cropped = |maps, frame: CropFrame| -> ImageMaps {
            (
                maps,
                Box::new(move |u, v| frame.to_image(u, v)),
                Box::new(move |g| frame.grasp_to_input(g)),
            )
        };
        Ok(match self {
            LoadedModel::Network(n) => n.maps(rgbd)?.map(|(maps, frame)| cropped(maps, frame)),
            LoadedModel::Script(s) => s.maps(rgbd)?.map(|(maps, frame)| match frame {
                Some(frame) => cropped(maps, frame),
                // The `simgrasp` preset: the maps are the image's pixels.
                None => {
                    let whole: ImageMaps = (maps, Box::new(|u, v| (u, v)), Box::new(|g| *g));
                    whole
                }
            }),
        })
    }

    /// The figure of its maps for `rgbd` (the input crop with the five best of `grasps`, the
    /// image's rectangles; quality, angle and opening side by side); `None` for a rectangle
    /// regressor.
    pub fn maps_figure(&self, rgbd: &Rgbd, grasps: &[Grasp5]) -> Result<Option<image::RgbImage>> {
        let Some((maps, to_image, to_maps)) = self.maps(rgbd)? else {
            return Ok(None);
        };
        let best: Vec<Grasp5> = grasps.iter().take(5).map(to_maps).collect();
        super::maps::figure::maps_figure(&rgbd.rgb, to_image, &maps, &best).map(Some)
    }
}

/// `--predictor learned`: the committed map network ([`LEARNED_MODEL`], found beside the running
/// binary's tree or the tree it was built from), read as `reading` says (its peaks
/// [`LEARNED_PEAK_DISTANCE_PX`] apart unless told otherwise), each of its rectangles followed by
/// itself opened to the widest the gripper executes ([`WidestToo`]). `script_input` is refused,
/// as for any checkpoint folder.
pub fn learned_default(
    script_input: Option<ScriptInput>,
    reading: MapReading,
) -> Result<Box<dyn Predictor>> {
    let candidates = crate::util::fsutil::shipped_candidates(LEARNED_MODEL);
    let Some(dir) = candidates.iter().find(|d| d.is_dir()) else {
        let tried: Vec<String> = candidates.iter().map(|d| d.display().to_string()).collect();
        return Err(Error::invalid(
            "--predictor learned",
            format!(
                "needs the committed checkpoint {LEARNED_MODEL}, found in none of {}: pass --model CKPT_DIR, or --predictor analytic",
                tried.join(", ")
            ),
        ));
    };
    let spec = ModelSpec {
        script_input,
        reading: MapReading {
            peak_distance_px: reading.peak_distance_px.or(Some(LEARNED_PEAK_DISTANCE_PX)),
            ..reading
        },
        ..ModelSpec::new(dir)
    };
    let network = LoadedModel::load(&spec)?.into_predictor();
    Ok(Box::new(WidestToo::new(network)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The setting a refusal names, or `None` when `spec` was not refused before loading.
    fn refused_setting(spec: &ModelSpec) -> Option<String> {
        match LoadedModel::load(spec) {
            Err(Error::InvalidArgument { name, .. }) => Some(name),
            _ => None,
        }
    }

    #[test]
    fn settings_that_do_not_apply_are_refused_before_anything_loads() {
        // A folder is a checkpoint, which records its own input: an input preset is refused.
        let dir = tempfile::tempdir().unwrap();
        let folder = ModelSpec {
            script_input: Some(ScriptInput::default()),
            ..ModelSpec::new(dir.path())
        };
        assert_eq!(refused_setting(&folder).as_deref(), Some("--input-preset"));
        // Anything else is a TorchScript file, which runs in the precision it was saved in.
        let file = ModelSpec {
            half: true,
            ..ModelSpec::new(&dir.path().join("model.pt"))
        };
        assert_eq!(refused_setting(&file).as_deref(), Some("--half"));
        // Without either, the missing file itself is the error, and not a refusal of a setting.
        let missing = ModelSpec::new(&dir.path().join("model.pt"));
        assert!(LoadedModel::load(&missing).is_err());
        assert_eq!(refused_setting(&missing), None);
    }
}
