//! How a model file's input is made and its grasp maps are read, as the command line gives it
//! ([`ModelFlags`], a `clap::Args` group every command that loads a `--model` flattens).

use super::config::Modality;
use super::load::{MapReading, ModelSpec};
use super::maps::decode::WidthReading;
use super::maps::input::InputPreset;
use super::torchscript::ScriptInput;
use crate::util::torch::DeviceRequest;
use std::path::Path;

/// How a `--model`'s input is made (TorchScript files) and its grasp maps are read.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct ModelFlags {
    /// For a TorchScript --model: the input its network expects: crop, channel order and
    /// normalisation, each as the reference code makes it (docs/file-formats.md). Default: simgrasp.
    #[arg(long, value_enum, value_name = "PRESET")]
    pub input_preset: Option<InputPreset>,
    /// For a TorchScript --model with the ggcnn or grconvnet preset: its channels. Default: depth
    /// for ggcnn, rgbd for grconvnet.
    #[arg(long, value_enum, value_name = "MODALITY")]
    pub input_modality: Option<Modality>,
    /// For a map network (GG-CNN, GR-ConvNet, a TorchScript module returning maps): how the
    /// opening is read from its width map. Default: conditional for checkpoint folders (simgrasp
    /// trained them on its own targets), reference for TorchScript files (their own
    /// post-processing).
    #[arg(long, value_enum, value_name = "READING")]
    pub map_width: Option<WidthReading>,
    /// For a map network: the least distance between two quality peaks, in the maps' pixels
    /// (Chebyshev; scikit-image's `min_distance`). Default 20, the reference post-processing's,
    /// and 5 for `--predictor learned`; a smaller one proposes more rectangles per object, for
    /// `--screen` to choose among.
    #[arg(long, value_name = "PX", value_parser = clap::value_parser!(u32).range(1..=100))]
    pub peak_distance: Option<u32>,
    /// For a map network: the filtered quality a peak must exceed to be proposed, 0 to 1.
    /// Default 0.2, the reference post-processing's `threshold_abs`; a lower one proposes the
    /// network's best places on objects it rates low instead of no grasp.
    #[arg(long, value_name = "Q", value_parser = parse_peak_threshold)]
    pub peak_threshold: Option<f32>,
    /// For a --model: each rectangle followed by itself opened to the widest the gripper
    /// executes (src/predict/widest.rs), as `--predictor learned` does with its own checkpoint;
    /// so another checkpoint is judged as the default would be with it.
    #[arg(long)]
    pub widest_too: bool,
}

impl ModelFlags {
    /// A TorchScript file's input as the flags give it; `None` when neither is given.
    pub fn script_input(&self) -> Option<ScriptInput> {
        (self.input_preset.is_some() || self.input_modality.is_some()).then(|| ScriptInput {
            preset: self.input_preset.unwrap_or_default(),
            modality: self.input_modality,
        })
    }

    /// How a map network's maps are read, as the flags say.
    pub fn reading(&self) -> MapReading {
        MapReading {
            width: self.map_width,
            peak_distance_px: self.peak_distance,
            peak_threshold: self.peak_threshold,
        }
    }

    /// What `--model PATH` loads with these flags.
    pub fn spec(&self, path: &Path, device: DeviceRequest, half: bool) -> ModelSpec {
        ModelSpec {
            path: path.to_path_buf(),
            device,
            half,
            script_input: self.script_input(),
            reading: self.reading(),
        }
    }

    /// The first flag given that only a model file uses (`None` when none is), for a run that
    /// loads none: (the flag, what it applies to).
    pub fn model_only_flag(&self) -> Option<(&'static str, &'static str)> {
        if self.input_preset.is_some() || self.input_modality.is_some() {
            Some(("--input-preset", "a TorchScript --model"))
        } else if self.widest_too {
            Some((
                "--widest-too",
                "a --model (--predictor learned widens its own already)",
            ))
        } else {
            None
        }
    }

    /// The first map-reading flag given, for a run whose predictor reads no maps.
    pub fn map_flag(&self) -> Option<&'static str> {
        if self.peak_distance.is_some() {
            Some("--peak-distance")
        } else if self.peak_threshold.is_some() {
            Some("--peak-threshold")
        } else if self.map_width.is_some() {
            Some("--map-width")
        } else {
            None
        }
    }
}

/// `--peak-threshold`: a quality in [0, 1).
fn parse_peak_threshold(text: &str) -> std::result::Result<f32, String> {
    let q: f32 = text
        .parse()
        .map_err(|_| format!("expected a number from 0 to 1, got `{text}`"))?;
    super::maps::decode::checked_threshold(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peak_threshold_is_a_quality_below_one() {
        assert_eq!(parse_peak_threshold("0.05"), Ok(0.05));
        assert_eq!(parse_peak_threshold("0"), Ok(0.0));
        for bad in ["1", "1.5", "-0.1", "NaN", "high"] {
            let error = parse_peak_threshold(bad).unwrap_err();
            assert!(
                error.contains(bad) || error.contains("NaN"),
                "{bad}: {error}"
            );
        }
    }
}
