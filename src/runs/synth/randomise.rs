//! The randomised scenes behind a synthetic image: a scene of the library, varied within these
//! ranges (all uniform, all from the image's seed):
//!
//! - which scene: any of the library's, equally likely;
//! - every object: moved by up to ±3 cm in X and Y, turned by any angle about the vertical,
//!   friction scaled by [0.7, 1.3], mass by [0.8, 1.2], colour each channel in [0.05, 0.95];
//! - the camera: its eye (look-at cameras) or position (transform cameras) moved by up to ±3 cm
//!   on each axis.

use crate::scene::{LoadedScene, Variation, vary};
use crate::util::error::Result;
use crate::util::rng::SplitMix64;

/// The scene of the library an image seed picks, and that scene randomised ([`Variation::SYNTH`]).
pub fn randomised_scene(library: &[LoadedScene], seed: u64) -> Result<(usize, LoadedScene)> {
    let mut rng = SplitMix64::new(seed);
    let which = rng.below(library.len() as u64) as usize;
    Ok((which, vary(&library[which], &Variation::SYNTH, &mut rng)?))
}
