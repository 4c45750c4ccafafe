//! Predictors from TorchScript files (feature `torch`): any network exported with
//! `torch.jit.trace`/`script` runs in the closed loop and batches, the field's grasp-map models
//! unchanged among them.
//!
//! The input, chosen by [`ScriptInput`] (`--input-preset`, `--input-modality`):
//! - `simgrasp` (the default): one float32 tensor [1, 4, H, W] of the whole image: channels R, G, B
//!   in [0, 1] and depth in metres (camera-frame Z for rendered scenes; no reading = 0);
//! - `ggcnn` / `grconvnet`: the reference code's input, [1, C, S, S] of the 300 / 224 px centre
//!   crop, depth then RGB, each normalised as the reference does (see
//!   [`super::maps::input`], which cites the files and functions); depth alone by default
//!   for `ggcnn`, depth and RGB for `grconvnet`.
//!
//! The output, recognised by its shape:
//! - rectangles: a float tensor [N, 5] (x_px, y_px, angle_rad, opening_px, plate_px) in the
//!   input's pixel frame, best first; or [N, 6] with a score last, sorted here by score, highest
//!   first. Rows with a non-finite number or a non-positive side are dropped; N may be 0;
//! - grasp maps: a tuple of four [1, 1, H, W] tensors (quality, cos 2θ, sin 2θ, width / 150 px),
//!   as GR-ConvNet's and GG-CNN's `forward` return them, or one [1, 4, H, W] tensor; decoded by
//!   [`super::maps::decode`] into its best [`super::MAP_GRASPS`] rectangles.
//!
//! Anything else is refused, naming the file and the shape found. Rectangles from a crop are mapped
//! back to the image. It runs on CUDA when there is a GPU (see `crate::util::torch`), else on the CPU.

use super::config::{DepthReference, Modality};
use super::crop::CropFrame;
use super::maps::GraspMaps;
use super::maps::decode::{DecodeConfig, WidthReading, decode_maps};
use super::maps::input::{InputPreset, centre_crop, reference_planes};
use super::predictor::MAP_GRASPS;
use crate::grasp::Grasp5;
use crate::perception::rgbd::Rgbd;
use crate::predict::Predictor;
use crate::util::error::{Error, Result};
use crate::util::torch::{DeviceRequest, device};
use std::path::{Path, PathBuf};
use tch::{CModule, Device, IValue, Kind, Tensor};

/// How a TorchScript file's input is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScriptInput {
    /// Crop, channel order and normalisation.
    pub preset: InputPreset,
    /// The channels, for the `ggcnn` and `grconvnet` presets (`None`: the preset's default).
    pub modality: Option<Modality>,
}

/// A TorchScript grasp network (see the module docs).
pub struct TorchScriptPredictor {
    module: CModule,
    path: PathBuf,
    device: Device,
    input: ScriptInput,
    /// How a map module's maps are decoded (the width reading and the peaks' spacing).
    decoding: DecodeConfig,
    name: String,
    fingerprint: String,
}

impl TorchScriptPredictor {
    /// Loads `path` onto the requested device, fed by simgrasp's own input contract.
    pub fn load(path: &Path, request: DeviceRequest) -> Result<Self> {
        Self::load_with(path, request, ScriptInput::default())
    }

    /// Loads `path` onto the requested device, fed as `input` says.
    pub fn load_with(path: &Path, request: DeviceRequest, input: ScriptInput) -> Result<Self> {
        if !path.is_file() {
            return Err(Error::dataset(path, "no such TorchScript file"));
        }
        if input.preset == InputPreset::Simgrasp && input.modality.is_some() {
            return Err(Error::invalid(
                "input-modality",
                "applies to the ggcnn and grconvnet presets; the simgrasp preset always passes RGB and depth",
            ));
        }
        let device = device(request)?;
        let module = CModule::load_on_device(path, device)
            .map_err(|e| Error::dataset(path, format!("not a loadable TorchScript module: {e}")))?;
        let stem = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let name = match input.preset {
            InputPreset::Simgrasp => format!("torchscript:{stem}"),
            preset => format!("torchscript[{}]:{stem}", preset.as_str()),
        };
        Ok(Self {
            module,
            path: path.to_path_buf(),
            device,
            input,
            decoding: DecodeConfig::default(),
            fingerprint: format!(
                "{name}@{}:{device:?}",
                crate::util::fsutil::file_hash(path)?
            ),
            name,
        })
    }

    /// The same module with its maps' width read as `reading` says (the reference's by default,
    /// as the field's own post-processing reads it; no effect on a rectangle module).
    pub fn with_width_reading(mut self, reading: WidthReading) -> Self {
        self.decoding.width_reading = reading;
        self
    }

    /// The same module with a map module's peaks at least `px` apart (the reference's 20 by
    /// default). No effect on a rectangle module.
    pub fn with_peak_distance(mut self, px: usize) -> Self {
        self.decoding.min_distance_px = px;
        self
    }

    /// The same module with a map module's peaks proposed only where the filtered quality exceeds
    /// `q` (the reference's 0.2 by default; see [`DecodeConfig::threshold`]).
    pub fn with_peak_threshold(mut self, q: f32) -> Self {
        self.decoding.threshold = q;
        self
    }

    fn error(&self, message: impl Into<String>) -> Error {
        Error::Predictor {
            predictor: self.name.clone(),
            image: String::new(),
            message: message.into(),
        }
    }

    /// The input tensor for an image and the crop it shows (`None`: the whole image).
    fn input_for(&self, rgbd: &Rgbd) -> (Tensor, Option<CropFrame>) {
        let (planes, shape, frame) = script_input(rgbd, &self.input);
        (Tensor::from_slice(&planes).view(shape), frame)
    }

    /// Rectangles from an [N, 5] or [N, 6] output, best first.
    fn rectangles(&self, output: &Tensor) -> Result<Vec<Grasp5>> {
        let size = output.size();
        let width = size[1] as usize;
        let values = floats(output).map_err(|e| self.error(format!("reading the output: {e}")))?;
        let mut scored: Vec<(f64, Grasp5)> = (0..size[0] as usize)
            .map(|r| {
                let v = &values[r * width..(r + 1) * width];
                let v: Vec<f64> = v.iter().map(|&x| f64::from(x)).collect();
                let score = if width == 6 { v[5] } else { -(r as f64) };
                (score, Grasp5::new(v[0], v[1], v[2], v[3], v[4]))
            })
            .filter(|(s, g)| s.is_finite() && g.is_valid())
            .collect();
        // Stable: equal scores keep the network's order.
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        Ok(scored.into_iter().map(|(_, g)| g).collect())
    }
}

/// What a module returned.
enum Output {
    Rectangles(Tensor),
    Maps(GraspMaps),
}

/// The contract's error: the file at `path` returned something else (`found`).
fn contract(path: &Path, found: &str) -> Error {
    Error::dataset(
        path,
        format!(
            "its output must be rectangles [N, 5] or [N, 6], or grasp maps (a tuple of four [1, 1, H, W] tensors or one [1, 4, H, W]); it returned {found}"
        ),
    )
}

/// Reads a module's output by its shape (see the module docs); `path` names the file in errors.
fn parse_output(output: IValue, path: &Path) -> Result<Output> {
    match output {
        IValue::Tensor(t) => {
            let size = t.size();
            match size[..] {
                [_, 5] | [_, 6] => Ok(Output::Rectangles(t)),
                [1, 4, h, w] => GraspMaps::from_planes(&floats(&t)?, w as usize, h as usize)
                    .map(Output::Maps)
                    .ok_or_else(|| contract(path, &format!("a tensor {size:?}"))),
                _ => Err(contract(path, &format!("a tensor {size:?}"))),
            }
        }
        IValue::Tuple(items) | IValue::GenericList(items) => {
            let sizes: Vec<Vec<i64>> = items
                .iter()
                .map(|i| match i {
                    IValue::Tensor(t) => t.size(),
                    _ => Vec::new(),
                })
                .collect();
            let found = format!("a tuple of {} with shapes {sizes:?}", items.len());
            let (h, w) = match sizes.first().map(Vec::as_slice) {
                Some(&[1, 1, h, w]) if items.len() == 4 && sizes.iter().all(|s| *s == sizes[0]) => {
                    (h, w)
                }
                _ => return Err(contract(path, &found)),
            };
            let mut planes = Vec::with_capacity(4 * (h * w) as usize);
            for item in &items {
                if let IValue::Tensor(t) = item {
                    planes.extend(floats(t)?);
                }
            }
            GraspMaps::from_planes(&planes, w as usize, h as usize)
                .map(Output::Maps)
                .ok_or_else(|| contract(path, &found))
        }
        other => {
            let found: String = format!("{other:?}").chars().take(80).collect();
            Err(contract(path, &found))
        }
    }
}

/// A tensor's values as f32 on the CPU, flattened.
/// The line of a libtorch error that says what went wrong (a TorchScript module's failure comes
/// with its interpreter's traceback: the `RuntimeError: ...` line at its end is the reason).
fn libtorch_reason(error: &tch::TchError) -> String {
    let text = error.to_string();
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let reason = (lines.iter().rev()).find(|l| l.contains("Error: ") && !l.starts_with("File "));
    reason
        .or(lines.first())
        .map_or(text.clone(), |l| l.to_string())
}

fn floats(t: &Tensor) -> std::result::Result<Vec<f32>, tch::TchError> {
    Vec::<f32>::try_from(t.to_kind(Kind::Float).to_device(Device::Cpu).reshape([-1]))
}

/// The `simgrasp` preset's input tensor for an image.
pub fn input_tensor(rgbd: &Rgbd) -> Tensor {
    let (w, h) = (i64::from(rgbd.width()), i64::from(rgbd.height()));
    Tensor::from_slice(&input_planes_whole(rgbd)).reshape([1, 4, h, w])
}

/// The `simgrasp` preset's planes: R, G, B in [0, 1], then depth in metres (no reading = 0).
fn input_planes_whole(rgbd: &Rgbd) -> Vec<f32> {
    let (w, h) = (rgbd.width() as usize, rgbd.height() as usize);
    let mut data = vec![0f32; 4 * w * h];
    for (i, p) in rgbd.rgb.pixels().enumerate() {
        for c in 0..3 {
            data[c * w * h + i] = f32::from(p[c]) / 255.0;
        }
        let d = rgbd.depth.as_slice()[i];
        data[3 * w * h + i] = if d.is_finite() { d } else { 0.0 };
    }
    data
}

impl TorchScriptPredictor {
    /// The module's four maps for `rgbd`, with the crop they cover (`None`: the whole image, the
    /// `simgrasp` preset); `None` for a module that returns rectangles.
    pub fn maps(&self, rgbd: &Rgbd) -> Result<Option<(GraspMaps, Option<CropFrame>)>> {
        let (output, frame) = self.run(rgbd)?;
        Ok(match output {
            Output::Rectangles(_) => None,
            Output::Maps(maps) => Some((maps, frame)),
        })
    }

    /// The module's output for `rgbd`, with the crop its input was (`None`: the whole image).
    fn run(&self, rgbd: &Rgbd) -> Result<(Output, Option<CropFrame>)> {
        let (input, frame) = self.input_for(rgbd);
        let shape = input.size();
        let input = IValue::Tensor(input.to_device(self.device));
        let output = tch::no_grad(|| self.module.forward_is(&[input])).map_err(|e| {
            self.error(format!(
                "the module refused its {shape:?} input (the `{}` input preset; --input-preset chooses another): {}",
                self.input.preset.as_str(),
                libtorch_reason(&e)
            ))
        })?;
        Ok((parse_output(output, &self.path)?, frame))
    }
}

impl Predictor for TorchScriptPredictor {
    fn name(&self) -> &str {
        &self.name
    }

    fn fingerprint(&self) -> String {
        let peaks = super::predictor::peaks_suffix(&self.decoding);
        match self.decoding.width_reading {
            WidthReading::Reference => format!("{}{peaks}", self.fingerprint),
            reading => format!("{}:width-{}{peaks}", self.fingerprint, reading.as_str()),
        }
    }

    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>> {
        let (output, frame) = self.run(rgbd)?;
        let local = match output {
            Output::Rectangles(t) => self.rectangles(&t)?,
            Output::Maps(maps) => return Ok(map_rectangles(&maps, &self.decoding, frame.as_ref())),
        };
        Ok(match frame {
            None => local,
            Some(frame) => local
                .iter()
                .map(|g| frame.grasp_to_image(g))
                .filter(Grasp5::is_valid)
                .collect(),
        })
    }
}

/// The input `input` makes of an image: the floats, channel-major, their shape [1, C, H, W], and
/// the crop they show (`None`: the whole image, the `simgrasp` preset). What a TorchScript module
/// is fed, and what the Python bindings feed a network that runs in Python.
pub fn script_input(rgbd: &Rgbd, input: &ScriptInput) -> (Vec<f32>, [i64; 4], Option<CropFrame>) {
    let Some(side) = input.preset.crop_px() else {
        let (w, h) = (i64::from(rgbd.width()), i64::from(rgbd.height()));
        return (input_planes_whole(rgbd), [1, 4, h, w], None);
    };
    let modality = input
        .modality
        .unwrap_or_else(|| input.preset.default_modality());
    let frame = centre_crop(rgbd.width(), rgbd.height(), side);
    let planes = reference_planes(
        &rgbd.rgb,
        &rgbd.depth,
        &frame,
        modality,
        DepthReference::Mean,
    );
    let s = i64::from(side);
    (planes, [1, modality.channels() as i64, s, s], Some(frame))
}

/// A map module's best [`MAP_GRASPS`] rectangles, decoded as `decoding` says and mapped from
/// the crop `frame` (`None`: the maps cover the whole image) to the image.
pub fn map_rectangles(
    maps: &GraspMaps,
    decoding: &DecodeConfig,
    frame: Option<&CropFrame>,
) -> Vec<Grasp5> {
    let local = decode_maps(maps, decoding, MAP_GRASPS)
        .into_iter()
        .map(|m| m.grasp);
    match frame {
        None => local.collect(),
        Some(frame) => local
            .map(|g| frame.grasp_to_image(&g))
            .filter(Grasp5::is_valid)
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four [1, 1, H, W] maps with one peak of quality 0.9 at (x, y), angle `angle_rad` and
    /// opening `opening_px` everywhere.
    fn maps_tuple(w: i64, h: i64, x: i64, y: i64, angle_rad: f64, opening_px: f64) -> IValue {
        let mut quality = vec![0f32; (w * h) as usize];
        quality[(y * w + x) as usize] = 0.9;
        let full = |v: f64| Tensor::full([1, 1, h, w], v, (Kind::Float, Device::Cpu));
        IValue::Tuple(vec![
            IValue::Tensor(Tensor::from_slice(&quality).view([1, 1, h, w])),
            IValue::Tensor(full((2.0 * angle_rad).cos())),
            IValue::Tensor(full((2.0 * angle_rad).sin())),
            IValue::Tensor(full(opening_px / super::super::maps::WIDTH_SCALE_PX)),
        ])
    }

    #[test]
    fn a_tuple_of_four_maps_is_read_and_decoded() {
        let path = Path::new("net.pt");
        let Output::Maps(maps) = parse_output(maps_tuple(80, 60, 50, 30, 0.6, 45.0), path).unwrap()
        else {
            panic!("maps expected");
        };
        assert_eq!((maps.width_px, maps.height_px), (80, 60));
        let grasps = decode_maps(&maps, &DecodeConfig::default(), 5);
        // One peak; after the sigma-2 filter the single 0.9 pixel is 0.9 / (8 pi) ~ 0.036 high,
        // under the 0.2 threshold: nothing. A 5 x 5 block of 0.9 stays above it.
        assert!(grasps.is_empty());
        let block = {
            let mut q = vec![0f32; 80 * 60];
            for y in 28..33 {
                for x in 48..53 {
                    q[y * 80 + x] = 0.9;
                }
            }
            q
        };
        let mut m = maps.clone();
        m.quality = block;
        let grasps = decode_maps(&m, &DecodeConfig::default(), 5);
        assert_eq!(grasps.len(), 1);
        let g = grasps[0].grasp;
        assert_eq!((g.x_px, g.y_px), (50.0, 30.0));
        assert!((g.angle_rad - 0.6).abs() < 1e-5, "{g:?}");
        assert!((g.opening_px - 45.0).abs() < 1e-3 && (g.plate_px - 22.5).abs() < 1e-3);
    }

    #[test]
    fn other_shapes_name_the_file_and_what_came_back() {
        let path = Path::new("net.pt");
        let three = IValue::Tuple(
            (0..3)
                .map(|_| IValue::Tensor(Tensor::zeros([1, 1, 4, 4], (Kind::Float, Device::Cpu))))
                .collect(),
        );
        let err = parse_output(three, path).err().unwrap().to_string();
        assert!(
            err.contains("net.pt") && err.contains("a tuple of 3"),
            "{err}"
        );
        let wrong = IValue::Tensor(Tensor::zeros([1, 3, 4, 4], (Kind::Float, Device::Cpu)));
        let err = parse_output(wrong, path).err().unwrap().to_string();
        assert!(err.contains("[1, 3, 4, 4]"), "{err}");
    }
}
