//! Running cornell-eval: predict (or read predictions) for every image, score each with the
//! rectangle metric, group by fold, and write predictions and overlay pictures.
//!
//! A non-learned predictor or a folder of predictions scores every image once; the folds then only
//! group the report. Images are processed in parallel (rayon) and scored in id order, so the result
//! does not depend on the thread count. Predictions are written as each image finishes, so work
//! already done survives a failure later in the run.

use super::report::{Report, fold_reports, mean_std};
use super::score::{ImageScore, score_image};
use crate::cornell::{Dataset, Entry, Folds, SplitKind, write_rectangles};
use crate::grasp::Grasp5;
use crate::grasp::overlay::{contact_sheet, overlay};
use crate::predict::{PredictionFiles, Predictor};
use crate::util::error::{Error, Result};
use crate::util::fsutil::{create_dir_all, write_png};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the predictions come from.
pub enum PredictionSource<'a> {
    /// Run this predictor on every image.
    Predictor(&'a dyn Predictor),
    /// Fold k's images predicted by the k-th predictor (trained without fold k); a fold with
    /// `None` is not scored. `label` names them in the report.
    PerFold {
        /// One entry per fold.
        predictors: Vec<Option<&'a dyn Predictor>>,
        /// How the report names them.
        label: String,
    },
    /// Rectangles read from `pcdNNNNpred.txt` files; `label` names them in the report.
    Files {
        /// The files, read.
        files: PredictionFiles,
        /// How the report names them (e.g. `predictions:DIR`).
        label: String,
    },
}

/// Settings of a cornell-eval run.
#[derive(Debug, Clone)]
pub struct CornellEvalConfig {
    /// Image-wise or object-wise folds (default image-wise).
    pub split: SplitKind,
    /// Number of folds (default 5).
    pub folds: usize,
    /// Seed of the fold shuffle (default 0).
    pub seed: u64,
    /// Predictions per image that may hit (default 1).
    pub top_k: usize,
    /// Where to write `pcdNNNNpred.txt` files and overlays (default none).
    pub out_dir: Option<PathBuf>,
    /// How many overlay pictures to write: half hits, half misses where there are enough (default 6).
    pub overlays: usize,
}

impl Default for CornellEvalConfig {
    fn default() -> Self {
        Self {
            split: SplitKind::Image,
            folds: 5,
            seed: 0,
            top_k: 1,
            out_dir: None,
            overlays: 6,
        }
    }
}

/// Names the image in a predictor's error.
fn name_image(error: Error, image: &str) -> Error {
    match error {
        Error::Predictor {
            predictor, message, ..
        } => Error::Predictor {
            predictor,
            image: image.to_string(),
            message,
        },
        other => other,
    }
}

/// One image's predictions and the predictor's seconds on it; an image whose depth holds no
/// finite value gets no prediction (a miss), named in a warning and in the report, instead of
/// ending the evaluation.
type Predicted = (Vec<Grasp5>, f64, Option<String>);

/// The image loaded, or `Ok(Err(reason))` for an image without any finite depth.
fn load_usable(
    entry: &Entry,
) -> Result<std::result::Result<crate::perception::rgbd::Rgbd, String>> {
    match Dataset::load_rgbd(entry) {
        Ok(rgbd) => Ok(Ok(rgbd)),
        Err(e @ Error::NoDepth { .. }) => {
            let reason = e.to_string();
            tracing::warn!("{reason}: {} is scored as a miss", entry.name);
            Ok(Err(reason))
        }
        Err(e) => Err(e),
    }
}

fn predict_one(
    predictor: &dyn Predictor,
    entry: &Entry,
    out_dir: Option<&Path>,
) -> Result<Predicted> {
    let rgbd = match load_usable(entry)? {
        Ok(rgbd) => rgbd,
        Err(reason) => return Ok((Vec::new(), 0.0, Some(reason))),
    };
    let start = Instant::now();
    let grasps = predictor
        .predict(&rgbd)
        .map_err(|e| name_image(e, &entry.name))?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(dir) = out_dir {
        write_rectangles(&dir.join(format!("{}pred.txt", entry.name)), &grasps)?;
    }
    Ok((grasps, seconds, None))
}

/// Runs a batching predictor on `entries` (images loaded in parallel, batches from this thread);
/// the time of each batch is shared equally by its images.
fn predict_batched(
    predictor: &dyn Predictor,
    entries: &[&Entry],
    out_dir: Option<&Path>,
    on_image: &(dyn Fn() + Sync),
) -> Result<Vec<Predicted>> {
    let mut results = Vec::with_capacity(entries.len());
    for chunk in entries.chunks(predictor.batch_size().max(1)) {
        let loaded: Vec<_> = chunk
            .par_iter()
            .map(|e| load_usable(e))
            .collect::<Result<_>>()?;
        let (usable, images): (Vec<&Entry>, Vec<_>) = chunk
            .iter()
            .zip(&loaded)
            .filter_map(|(e, l)| l.as_ref().ok().map(|rgbd| (*e, rgbd.clone())))
            .unzip();
        let start = Instant::now();
        let mut grasps = if images.is_empty() {
            Vec::new()
        } else {
            predictor
                .predict_batch(&images)
                .map_err(|e| name_image(e, &usable[0].name))?
        }
        .into_iter();
        let seconds = start.elapsed().as_secs_f64() / images.len().max(1) as f64;
        for (entry, load) in chunk.iter().zip(loaded) {
            let result = match load {
                Ok(_) => {
                    let grasps = grasps.next().unwrap_or_default();
                    if let Some(dir) = out_dir {
                        write_rectangles(&dir.join(format!("{}pred.txt", entry.name)), &grasps)?;
                    }
                    (grasps, seconds, None)
                }
                Err(reason) => (Vec::new(), 0.0, Some(reason)),
            };
            on_image();
            results.push(result);
        }
    }
    Ok(results)
}

/// Predictions for the entries `which` (indices), by `predictor`.
fn run_predictor(
    predictor: &dyn Predictor,
    entries: &[Entry],
    which: &[usize],
    out_dir: Option<&Path>,
    on_image: &(dyn Fn() + Sync),
) -> Result<Vec<Predicted>> {
    if predictor.batch_size() > 1 {
        let chosen: Vec<&Entry> = which.iter().map(|&i| &entries[i]).collect();
        return predict_batched(predictor, &chosen, out_dir, on_image);
    }
    which
        .par_iter()
        .map(|&i| {
            let result = predict_one(predictor, &entries[i], out_dir);
            on_image();
            result
        })
        .collect()
}

/// Images to draw: the first hits and the first misses in id order, half and half where possible.
fn pick_overlays(scores: &[ImageScore], count: usize) -> Vec<usize> {
    let hits: Vec<usize> = (0..scores.len()).filter(|&i| scores[i].hit).collect();
    let misses: Vec<usize> = (0..scores.len()).filter(|&i| !scores[i].hit).collect();
    let want_misses = (count / 2)
        .max(count.saturating_sub(hits.len()))
        .min(misses.len());
    let want_hits = count.saturating_sub(want_misses).min(hits.len());
    let mut picked: Vec<usize> = hits[..want_hits]
        .iter()
        .chain(&misses[..want_misses])
        .copied()
        .collect();
    picked.sort_unstable();
    picked
}

/// Evaluates `source` on `dataset`; `on_image` is called once per image as it finishes (for
/// progress display).
pub fn cornell_eval(
    dataset: &Dataset,
    source: &PredictionSource<'_>,
    config: &CornellEvalConfig,
    on_image: &(dyn Fn() + Sync),
) -> Result<Report> {
    if config.top_k == 0 {
        return Err(Error::invalid("top", "must be at least 1"));
    }
    let start = Instant::now();
    let entries = dataset.entries();
    let folds = dataset.folds(config.split, config.folds, config.seed)?;
    if let Some(dir) = &config.out_dir {
        create_dir_all(dir)?;
    }
    let out_dir = match source {
        PredictionSource::Files { .. } => None,
        _ => config.out_dir.as_deref(),
    };
    let scored = predictions(source, entries, &folds, out_dir, on_image)?;
    let scores: Vec<ImageScore> = scored
        .iter()
        .map(|(i, grasps, _, _)| {
            let entry = &entries[*i];
            score_image(
                &entry.name,
                folds.fold_of[*i],
                grasps,
                &entry.positives,
                config.top_k,
            )
        })
        .collect();
    if let Some(dir) = &config.out_dir {
        write_overlays(dir, entries, &scored, &scores, config)?;
    }
    let fold_list = fold_reports(&scores, folds.count);
    let fold_accuracies: Vec<f64> = fold_list.iter().filter_map(|f| f.accuracy).collect();
    let spread = mean_std(&fold_accuracies);
    let hits = scores.iter().filter(|s| s.hit).count();
    let predictor_seconds: f64 = scored.iter().map(|(_, _, s, _)| s).sum();
    let images_without_depth: Vec<String> = scored
        .iter()
        .filter(|s| s.3.is_some())
        .map(|(i, ..)| entries[*i].name.clone())
        .collect();
    let predicted = scored.len() - images_without_depth.len();
    let fps = (predictor_seconds > 0.0).then(|| predicted as f64 / predictor_seconds);
    let (predictor, fps) = match source {
        PredictionSource::Predictor(p) => (p.name().to_string(), fps),
        PredictionSource::PerFold { label, .. } => (label.clone(), fps),
        PredictionSource::Files { label, .. } => (label.clone(), None),
    };
    Ok(Report {
        predictor,
        dataset: dataset.root().display().to_string(),
        split: config.split,
        object_grouping: folds.grouping,
        fold_count: folds.count,
        seed: config.seed,
        top_k: config.top_k,
        labels: dataset.label_counts(),
        accuracy: (!scores.is_empty()).then(|| hits as f64 / scores.len() as f64),
        images_scored: scores.len(),
        hits,
        images_without_prediction: scores.iter().filter(|s| s.predictions == 0).count(),
        images_without_depth,
        folds: fold_list,
        fold_accuracy_mean: spread.map(|(m, _)| m),
        fold_accuracy_std: spread.map(|(_, s)| s),
        fps,
        wall_s: start.elapsed().as_secs_f64(),
        images: scores,
    })
}

/// (entry index, predictions, predictor seconds, why the image could not be predicted) for every
/// scored image, in id order.
type Scored = Vec<(usize, Vec<Grasp5>, f64, Option<String>)>;

/// Runs the predictor(s) of `source` over the images they are for (every image, or each fold's
/// images with that fold's predictor), or reads the given predictions.
fn predictions(
    source: &PredictionSource<'_>,
    entries: &[Entry],
    folds: &Folds,
    out_dir: Option<&Path>,
    on_image: &(dyn Fn() + Sync),
) -> Result<Scored> {
    let mut scored: Scored = Vec::new();
    match source {
        PredictionSource::Predictor(p) => {
            let all: Vec<usize> = (0..entries.len()).collect();
            for (i, (g, t, why)) in run_predictor(*p, entries, &all, out_dir, on_image)?
                .into_iter()
                .enumerate()
            {
                scored.push((i, g, t, why));
            }
        }
        PredictionSource::PerFold { predictors, .. } => {
            if predictors.len() != folds.count {
                return Err(Error::invalid(
                    "folds",
                    format!("{} predictors for {} folds", predictors.len(), folds.count),
                ));
            }
            for (k, p) in predictors.iter().enumerate() {
                let Some(p) = p else { continue };
                let members = folds.members(k);
                for (&i, (g, t, why)) in members
                    .iter()
                    .zip(run_predictor(*p, entries, &members, out_dir, on_image)?)
                {
                    scored.push((i, g, t, why));
                }
            }
            scored.sort_by_key(|s| s.0);
        }
        PredictionSource::Files { files, .. } => {
            for (i, entry) in entries.iter().enumerate() {
                let g = files
                    .get(entry.id)
                    .map(<[Grasp5]>::to_vec)
                    .unwrap_or_default();
                on_image();
                scored.push((i, g, 0.0, None));
            }
        }
    }
    Ok(scored)
}

/// Writes the overlays `pick_overlays` chooses, one PNG per image, and their contact sheet.
fn write_overlays(
    dir: &Path,
    entries: &[Entry],
    scored: &Scored,
    scores: &[ImageScore],
    config: &CornellEvalConfig,
) -> Result<()> {
    let mut pictures = Vec::new();
    for j in pick_overlays(scores, config.overlays) {
        let (i, grasps, ..) = &scored[j];
        let entry = &entries[*i];
        let rgb = Dataset::load_rgb(entry)?;
        let picture = overlay(
            &rgb,
            &entry.positives,
            &entry.negatives,
            grasps,
            config.top_k,
        );
        write_png(&dir.join(format!("{}overlay.png", entry.name)), &picture)?;
        pictures.push(picture);
    }
    if let Some(sheet) = contact_sheet(&pictures, 3, 320) {
        write_png(&dir.join("overlays.png"), &sheet)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scores(hits: &[bool]) -> Vec<ImageScore> {
        hits.iter()
            .map(|&hit| ImageScore {
                id: String::new(),
                fold: 0,
                hit,
                iou: None,
                angle_diff_deg: None,
                predictions: 1,
                top: None,
            })
            .collect()
    }

    #[test]
    fn overlay_pick_balances_hits_and_misses() {
        let s = scores(&[true, true, true, true, false, false, false, false]);
        assert_eq!(pick_overlays(&s, 4), vec![0, 1, 4, 5]);
        let s = scores(&[false, true, false, false, false]);
        assert_eq!(pick_overlays(&s, 4), vec![0, 1, 2, 3]);
        assert!(pick_overlays(&s, 0).is_empty());
        assert_eq!(pick_overlays(&scores(&[true, true]), 6), vec![0, 1]);
    }
}
