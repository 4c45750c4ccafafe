//! Training epochs and their validation: the loss of each kind of network, one epoch of SGD or
//! Adam over shuffled batches, the run's epochs with checkpoints, and the rectangle metric on the
//! validation images.

use super::*;

/// A map network's loss over `[N, 4, H, W]` outputs (quality, cos, sin, width) and their targets:
/// the sum over the four maps of each one's mean error per pixel, squared (GG-CNN) or smooth L1
/// (GR-ConvNet). With [`WidthLoss::Grasps`] the width's error is zeroed where the quality target
/// is not 1 and still divided by every pixel. With [`QualityLoss::Tried`] the targets carry a
/// fifth plane, the tried mask ([`super::super::maps::targets::tried_mask`]): the quality's error
/// counts only there, the angle's and the width's only where the quality target is 1, each still
/// divided by every pixel.
pub(super) fn map_loss(output: &Tensor, y: &Tensor, model: &ModelConfig) -> Tensor {
    let maps = y.narrow(1, 0, 4);
    let error = if model.arch == Arch::Grconvnet {
        output.smooth_l1_loss(&maps, Reduction::None, 1.0)
    } else {
        (output - &maps).square()
    };
    let grasp = || maps.narrow(1, 0, 1).ge(0.5).to_kind(error.kind());
    let error = match (model.quality_loss, model.width_loss) {
        (QualityLoss::Everywhere, WidthLoss::Everywhere) => error,
        (QualityLoss::Everywhere, WidthLoss::Grasps) => {
            // Weights per map: 1 for quality, cos and sin; the grasp mask for the width.
            let grasp = grasp();
            let ones = grasp.ones_like().expand([-1, 3, -1, -1], false);
            error * Tensor::cat(&[ones, grasp], 1)
        }
        (QualityLoss::Tried, _) => {
            // Weights per map: the tried mask for quality, the grasp mask for the other three.
            let tried = y.narrow(1, 4, 1).to_kind(error.kind());
            let grasp = grasp().expand([-1, 3, -1, -1], false);
            error * Tensor::cat(&[tried, grasp], 1)
        }
    };
    // Four equal-sized maps: the sum of their means is four times the overall mean.
    error.mean(error.kind()) * 4.0
}

impl Run<'_> {
    pub(super) fn model(&self) -> &ModelConfig {
        &self.data.config.model
    }

    /// The loss of a batch: cross-entropy (graspability); for the map networks the sum over the
    /// four maps of each map's mean error, squared (GG-CNN) or smooth L1 (GR-ConvNet), as their
    /// references' `compute_loss`, the width's counted where [`WidthLoss`] says; else the mean
    /// squared error.
    pub(super) fn loss(&self, output: &Tensor, targets: &[Vec<f32>]) -> Tensor {
        let model = self.model();
        if model.arch.is_map() {
            let flat: Vec<f32> = targets.iter().flatten().copied().collect();
            let size = output.size();
            let planes = model.quality_loss.target_planes() as i64;
            let y = Tensor::from_slice(&flat)
                .view([size[0], planes, size[2], size[3]])
                .to_device(self.device);
            return map_loss(output, &y, model);
        }
        let arch = model.arch;
        if arch == Arch::Graspability {
            let labels: Vec<i64> = targets.iter().map(|t| i64::from(t[0] > 0.5)).collect();
            output.cross_entropy_for_logits(&Tensor::from_slice(&labels).to_device(self.device))
        } else {
            let flat: Vec<f32> = targets.iter().flatten().copied().collect();
            let y = Tensor::from_slice(&flat)
                .view([targets.len() as i64, -1])
                .to_device(self.device);
            output.mse_loss(&y, Reduction::Mean)
        }
    }

    /// One epoch of optimiser steps; returns the mean loss.
    pub(super) fn train_epoch(
        &mut self,
        epoch: usize,
        optimizer: &mut Optimizer,
        frozen: bool,
        on_event: &mut dyn FnMut(TrainEvent<'_>),
    ) -> Result<f64> {
        let mut order: Vec<usize> = (0..self.data.train.len()).collect();
        SplitMix64::new(derive(self.data.config.seed, epoch as u64, u64::MAX)).shuffle(&mut order);
        tch::manual_seed(derive(self.data.config.seed, epoch as u64, u64::MAX - 1) as i64);
        let mut total = 0.0;
        let mut steps = 0usize;
        for chunk in order.chunks(self.data.config.batch) {
            if chunk.len() < 2 {
                continue;
            }
            let data = &self.data;
            let items: Vec<(Vec<f32>, Vec<Vec<f32>>)> = chunk
                .par_iter()
                .map(|&position| data.training_item(epoch, position, data.train[position]))
                .collect();
            let (planes, candidates): (Vec<Vec<f32>>, Vec<Vec<Vec<f32>>>) =
                items.into_iter().unzip();
            let x = stack_planes(&planes, self.model().input_px, self.device);
            let output = match (frozen, self.net.as_rect()) {
                (true, Some(net)) => {
                    let features = tch::no_grad(|| net.features_t(&x, false));
                    net.head_t(&features, true)
                }
                _ => self.net.forward_t(&x, true),
            };
            // Each image's target: its one candidate, or the one nearest this step's output.
            let targets: Vec<Vec<f32>> = if candidates.iter().all(|c| c.len() == 1) {
                candidates.into_iter().flatten().collect()
            } else {
                let now = rows(&output.detach())?;
                candidates
                    .into_iter()
                    .zip(&now)
                    .map(|(c, row)| {
                        let distance = |t: &Vec<f32>| -> f32 {
                            t.iter().zip(row).map(|(a, b)| (a - b) * (a - b)).sum()
                        };
                        c.into_iter()
                            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
                            .expect("at least one candidate")
                    })
                    .collect()
            };
            let loss = self.loss(&output, &targets);
            optimizer.zero_grad();
            loss.f_backward()?;
            optimizer.step();
            let value = loss.double_value(&[]);
            if !value.is_finite() {
                return Err(Error::invalid(
                    "lr",
                    format!(
                        "the training loss became {value} at epoch {epoch}: lower the learning rate"
                    ),
                ));
            }
            total += value;
            steps += 1;
            on_event(TrainEvent::Step { loss: value });
        }
        Ok(if steps > 0 {
            total / steps as f64
        } else {
            f64::NAN
        })
    }

    /// Runs the epochs `meta` has not done yet (stage 1, then stage 2 at the fine-tuning rate),
    /// saving a checkpoint after each; returns the final record.
    pub(super) fn epochs(
        &mut self,
        mut meta: CheckpointMeta,
        optimizer: &mut Optimizer,
        on_event: &mut dyn FnMut(TrainEvent<'_>),
    ) -> Result<CheckpointMeta> {
        let config = self.data.config;
        let total = config.epochs + config.finetune_epochs;
        let steps_per_epoch = self
            .data
            .train
            .chunks(config.batch)
            .filter(|c| c.len() >= 2)
            .count();
        on_event(TrainEvent::Started {
            first_epoch: meta.state.epochs_done,
            epochs_total: total,
            steps_per_epoch,
            device: format!("{:?}", self.device),
        });
        for epoch in meta.state.epochs_done..total {
            let start = Instant::now();
            let stage: u8 = if epoch < config.epochs { 1 } else { 2 };
            if stage == 2 && epoch == config.epochs {
                meta.state.lr = config.finetune_lr;
            }
            optimizer.set_lr(meta.state.lr);
            let frozen = stage == 1 && meta.training.frozen_stage1;
            let train_loss = self.train_epoch(epoch, optimizer, frozen, on_event)?;
            let (val_loss, val_accuracy) = self.validate()?;
            let used_lr = meta.state.lr;
            if stage == 2 {
                plateau_step(&mut meta.state, val_loss.unwrap_or(train_loss));
            }
            meta.state.history.push(EpochRecord {
                epoch,
                stage,
                lr: used_lr,
                train_loss,
                val_loss,
                val_accuracy,
                wall_s: start.elapsed().as_secs_f64(),
            });
            meta.state.epochs_done = epoch + 1;
            save_checkpoint(&config.out_dir, &meta, &self.vs, &optimizer.state())?;
            on_event(TrainEvent::Epoch(
                meta.state.history.last().expect("just pushed"),
            ));
        }
        if config.slim && meta.state.epochs_done == total {
            // Also slims a checkpoint that had already finished.
            save_checkpoint(&config.out_dir, &meta, &self.vs, &[])?;
        }
        Ok(meta)
    }

    /// Validation loss and accuracy on the held-out fold.
    pub(super) fn validate(&self) -> Result<(Option<f64>, Option<f64>)> {
        if self.data.val.is_empty() {
            return Ok((None, None));
        }
        let model = *self.model();
        if model.arch.is_map() {
            return self.validate_maps();
        }
        let mut cases: Vec<(usize, CropFrame, Option<bool>)> = Vec::new();
        for &i in &self.data.val {
            let sample = &self.data.samples[i];
            if model.arch == Arch::Graspability {
                for (rects, good) in [(&sample.positives, true), (&sample.negatives, false)] {
                    for r in rects {
                        cases.push((i, CropFrame::around(r, &model), Some(good)));
                    }
                }
            } else {
                let (w, h) = sample.rgb.dimensions();
                cases.push((i, CropFrame::centred(w, h, &model), None));
            }
        }
        let mut loss_sum = 0.0;
        let mut correct = 0usize;
        for chunk in cases.chunks(self.data.config.batch.max(1)) {
            let samples = &self.data.samples;
            let planes: Vec<Vec<f32>> = chunk
                .par_iter()
                .map(|(i, frame, _)| {
                    let s = &samples[*i];
                    input_planes_from(&s.rgb, &s.depth, frame, model.depth_reference)
                })
                .collect();
            let x = stack_planes(&planes, model.input_px, self.device);
            let output = tch::no_grad(|| self.net.forward_t(&x, false));
            for ((i, frame, good), row) in chunk.iter().zip(rows(&output)?) {
                let sample = &self.data.samples[*i];
                if let Some(good) = good {
                    let target = usize::from(*good);
                    let (a, b) = (f64::from(row[0]), f64::from(row[1]));
                    let m = a.max(b);
                    let log_sum = m + ((a - m).exp() + (b - m).exp()).ln();
                    loss_sum += log_sum - if target == 1 { b } else { a };
                    correct += usize::from((b > a) == *good);
                    continue;
                }
                let hit = decode(&row, model.encoding, model.input_px)
                    .map(|g| frame.grasp_to_image(&g))
                    .and_then(|g| best_match(&g, &sample.positives))
                    .is_some_and(|m| m.is_hit());
                correct += usize::from(hit);
                let best = sample
                    .positives
                    .iter()
                    .map(|p| {
                        let t = encode(&frame.grasp_to_input(p), model.encoding, model.input_px);
                        t.iter()
                            .zip(&row)
                            .map(|(a, b)| f64::from(a - b).powi(2))
                            .sum::<f64>()
                            / t.len() as f64
                    })
                    .fold(f64::INFINITY, f64::min);
                if best.is_finite() {
                    loss_sum += best;
                }
            }
        }
        let n = cases.len().max(1) as f64;
        Ok((Some(loss_sum / n), Some(correct as f64 / n)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::{Device, Kind};

    /// One 2 x 2 sample whose only grasp pixel is (0, 0): quality 1, cos 1, sin 0, width 0.4.
    /// The output is 0.5 in every map at every pixel.
    fn one_grasp_pixel() -> (Tensor, Tensor) {
        let y = Tensor::from_slice(&[
            1.0f32, 0.0, 0.0, 0.0, // quality
            1.0, 0.0, 0.0, 0.0, // cos
            0.0, 0.0, 0.0, 0.0, // sin
            0.4, 0.0, 0.0, 0.0, // width
        ])
        .view([1, 4, 2, 2]);
        (
            Tensor::full([1, 4, 2, 2], 0.5, (Kind::Float, Device::Cpu)),
            y,
        )
    }

    #[test]
    fn the_width_error_counts_where_the_width_loss_says() {
        let (output, y) = one_grasp_pixel();
        // Squared errors by hand. Quality: 0.25 at the grasp, 0.25 at the three others; cos the
        // same; sin 0.25 at all four; width 0.01 at the grasp, 0.25 at the three others.
        let (q, cos, sin) = (4.0 * 0.25, 4.0 * 0.25, 4.0 * 0.25);
        let everywhere = (q + cos + sin + 0.01 + 3.0 * 0.25) / 16.0 * 4.0;
        let grasps = (q + cos + sin + 0.01) / 16.0 * 4.0;
        let model = |arch, width_loss| ModelConfig {
            width_loss,
            ..ModelConfig::new(arch, crate::predict::learned::Backbone::Tiny)
        };
        let loss = |w| map_loss(&output, &y, &model(Arch::Ggcnn, w)).double_value(&[]);
        assert!((loss(WidthLoss::Everywhere) - everywhere).abs() < 1e-6);
        assert!((loss(WidthLoss::Grasps) - grasps).abs() < 1e-6);
        // Smooth L1 (beta 1): 0.5 x^2 for |x| < 1, so every term is half the squared one.
        let smooth =
            map_loss(&output, &y, &model(Arch::Grconvnet, WidthLoss::Grasps)).double_value(&[]);
        assert!((smooth - grasps / 2.0).abs() < 1e-6);
        // Everywhere is the reference's own mean loss, summed over the four maps.
        let reference = output.mse_loss(&y, Reduction::Mean).double_value(&[]) * 4.0;
        assert!((loss(WidthLoss::Everywhere) - reference).abs() < 1e-6);
    }

    #[test]
    fn the_tried_quality_counts_only_where_a_candidate_was_tried() {
        let (output, maps) = one_grasp_pixel();
        // Candidates tried at (0, 0), the positive, and (1, 1), a negative.
        let tried = Tensor::from_slice(&[1.0f32, 0.0, 0.0, 1.0]).view([1, 1, 2, 2]);
        let y = Tensor::cat(&[maps, tried], 1);
        let model = ModelConfig {
            quality_loss: QualityLoss::Tried,
            width_loss: WidthLoss::Grasps,
            ..ModelConfig::new(Arch::Ggcnn, crate::predict::learned::Backbone::Tiny)
        };
        // Quality: 0.25 at the two tried pixels; cos, sin 0.25 and width 0.01 at the grasp only.
        let by_hand = (2.0 * 0.25 + 0.25 + 0.25 + 0.01) / 16.0 * 4.0;
        let loss = map_loss(&output, &y, &model).double_value(&[]);
        assert!((loss - by_hand).abs() < 1e-6, "{loss} against {by_hand}");
    }
}
