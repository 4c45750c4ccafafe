//! The chance row: one fixed rectangle at the image centre, whatever the image shows.

use super::Predictor;
use crate::grasp::Grasp5;
use crate::perception::rgbd::Rgbd;
use crate::util::error::Result;

/// A fixed, horizontal rectangle at the image centre. Its size is a typical Cornell positive
/// rectangle scaled with the image width (at 640 px: opening 50 px, plate 25 px).
#[derive(Debug, Clone, Copy)]
pub struct CenterPredictor {
    /// Opening as a fraction of the image width (default 50/640).
    pub opening_fraction: f64,
    /// Plate size as a fraction of the image width (default 25/640).
    pub plate_fraction: f64,
}

impl Default for CenterPredictor {
    fn default() -> Self {
        Self {
            opening_fraction: 50.0 / 640.0,
            plate_fraction: 25.0 / 640.0,
        }
    }
}

impl Predictor for CenterPredictor {
    fn name(&self) -> &str {
        "center"
    }

    fn predict(&self, rgbd: &Rgbd) -> Result<Vec<Grasp5>> {
        let (w, h) = (f64::from(rgbd.width()), f64::from(rgbd.height()));
        Ok(vec![Grasp5::new(
            (w - 1.0) / 2.0,
            (h - 1.0) / 2.0,
            0.0,
            self.opening_fraction * w,
            self.plate_fraction * w,
        )])
    }
}
