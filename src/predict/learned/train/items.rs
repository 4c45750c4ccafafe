//! One training step's inputs: a sample's crop, augmented from the step's seed, with its target
//! (a rectangle's encoding, the four grasp maps, or a graspability label).

use super::*;

impl Data<'_> {
    pub(super) fn model(&self) -> &ModelConfig {
        &self.config.model
    }

    /// The input of one training item in `epoch` and its candidate targets (one, except with
    /// the `nearest` positive rule: every positive the rule may pick).
    pub(super) fn training_item(
        &self,
        epoch: usize,
        position: usize,
        item: Item,
    ) -> (Vec<f32>, Vec<Vec<f32>>) {
        let sample = &self.samples[item.image];
        let mut rng = SplitMix64::new(derive(self.config.seed, epoch as u64, position as u64));
        let model = self.model();
        let (w, h) = sample.rgb.dimensions();
        if model.arch == Arch::Graspability {
            return graspability_item(sample, item.good, model, &mut rng);
        }
        let frame = CropFrame::augmented(w, h, model, &self.config.augment, &mut rng);
        if model.arch.is_map() {
            return (
                reference_planes(
                    &sample.rgb,
                    &sample.depth,
                    &frame,
                    model.modality,
                    model.depth_reference,
                ),
                vec![map_targets(sample, &frame, model.quality_loss)],
            );
        }
        let encode_local =
            |g: &Grasp5| encode(&frame.grasp_to_input(g), model.encoding, model.input_px);
        let targets = match self.config.positive {
            PositiveRule::Random => {
                let target = choose_positive(&sample.positives, &frame, &mut rng)
                    .expect("training images have positives");
                vec![encode_local(target)]
            }
            PositiveRule::Nearest => {
                let inside: Vec<&Grasp5> = sample
                    .positives
                    .iter()
                    .filter(|g| {
                        let (u, v) = frame.to_input(g.x_px, g.y_px);
                        frame.contains_input(u, v)
                    })
                    .collect();
                if inside.is_empty() {
                    sample.positives.iter().map(encode_local).collect()
                } else {
                    inside.into_iter().map(encode_local).collect()
                }
            }
        };
        let planes = input_planes_from(&sample.rgb, &sample.depth, &frame, model.depth_reference);
        (planes, targets)
    }
}

/// The training target of `sample` in `frame`'s input, as one [P, S, S] block: the four maps of
/// its positives, then with [`QualityLoss::Tried`] the mask of every candidate tried (positives
/// and negatives).
pub(super) fn map_targets(sample: &Sample, frame: &CropFrame, quality: QualityLoss) -> Vec<f32> {
    let local = |rects: &[Grasp5]| -> Vec<Grasp5> {
        rects.iter().map(|g| frame.grasp_to_input(g)).collect()
    };
    let s = frame.input_px as usize;
    let positives = local(&sample.positives);
    let mut planes = target_maps(&positives, s, s).to_planes();
    if quality == QualityLoss::Tried {
        let tried = [positives, local(&sample.negatives)].concat();
        planes.extend(tried_mask(&tried, s, s));
    }
    planes
}

/// A graspability item: a crop around one positive (`good`) or negative rectangle of `sample`,
/// turned half the time, rotated by up to 5 degrees and shifted by up to 5% of its side, with its
/// label.
pub(super) fn graspability_item(
    sample: &Sample,
    good: bool,
    model: &ModelConfig,
    rng: &mut SplitMix64,
) -> (Vec<f32>, Vec<Vec<f32>>) {
    let pool = if good {
        &sample.positives
    } else {
        &sample.negatives
    };
    let rect = pool[rng.below(pool.len() as u64) as usize];
    let mut frame = CropFrame::around(&rect, model);
    let flip = if rng.below(2) == 1 {
        std::f64::consts::PI
    } else {
        0.0
    };
    frame.angle_rad += flip + (rng.unit_f64() * 2.0 - 1.0) * 5f64.to_radians();
    let shift = 0.05 * frame.side_px;
    frame.centre_px.0 += (rng.unit_f64() * 2.0 - 1.0) * shift;
    frame.centre_px.1 += (rng.unit_f64() * 2.0 - 1.0) * shift;
    let planes = input_planes_from(&sample.rgb, &sample.depth, &frame, model.depth_reference);
    (planes, vec![vec![f32::from(u8::from(good))]])
}
