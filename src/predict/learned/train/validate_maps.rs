//! The map networks' validation: their loss on the validation images' fixed centre crop, and
//! the rectangle metric on the decoded maps.

use super::*;

impl Run<'_> {
    /// The map networks' validation: the loss on the fixed centre crop's targets and the top-1
    /// decoded rectangle's rectangle metric.
    pub(super) fn validate_maps(&self) -> Result<(Option<f64>, Option<f64>)> {
        let model = *self.model();
        let samples = &self.data.samples;
        let mut loss_sum = 0.0;
        let mut correct = 0usize;
        for chunk in self.data.val.chunks(self.data.config.batch.max(1)) {
            let items: Vec<(CropFrame, Vec<f32>, Vec<f32>)> = chunk
                .par_iter()
                .map(|&i| {
                    let s = &samples[i];
                    let (w, h) = s.rgb.dimensions();
                    let frame = CropFrame::centred(w, h, &model);
                    let planes = reference_planes(
                        &s.rgb,
                        &s.depth,
                        &frame,
                        model.modality,
                        model.depth_reference,
                    );
                    (frame, planes, map_targets(s, &frame, model.quality_loss))
                })
                .collect();
            let mut frames = Vec::with_capacity(items.len());
            let mut planes = Vec::with_capacity(items.len());
            let mut targets = Vec::with_capacity(items.len());
            for (frame, p, t) in items {
                frames.push(frame);
                planes.push(p);
                targets.push(t);
            }
            let x = stack_planes(&planes, model.input_px, self.device);
            let output = tch::no_grad(|| self.net.forward_t(&x, false));
            loss_sum += self.loss(&output, &targets).double_value(&[]) * chunk.len() as f64;
            for ((&i, frame), maps) in chunk.iter().zip(&frames).zip(map_rows(&output)?) {
                // Read as the predictor reads simgrasp's own map networks.
                let reading = model.width_loss.reading();
                let hit = decode_maps(&maps, &DecodeConfig::reading(reading), 1)
                    .first()
                    .map(|m| frame.grasp_to_image(&m.grasp))
                    .and_then(|g| best_match(&g, &samples[i].positives))
                    .is_some_and(|m| m.is_hit());
                correct += usize::from(hit);
            }
        }
        let n = self.data.val.len().max(1) as f64;
        Ok((Some(loss_sum / n), Some(correct as f64 / n)))
    }
}
