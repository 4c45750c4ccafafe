//! cornell-eval wall time: open and check the dataset, run a predictor on every image, score.
//! Uses the 50 shared Cornell samples (../shared/cornell-sample) when present, else the 4 bundled
//! in tests/data/cornell.

use criterion::{Criterion, criterion_group, criterion_main};
use simgrasp::cornell::Dataset;
use simgrasp::predict::{AnalyticPredictor, CenterPredictor, Predictor};
use simgrasp::runs::eval::{CornellEvalConfig, PredictionSource, cornell_eval};
use std::path::PathBuf;

fn dataset_dir() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = root.join("../shared/cornell-sample");
    if shared.is_dir() {
        shared
    } else {
        root.join("tests/data/cornell")
    }
}

fn bench_eval(c: &mut Criterion) {
    let dir = dataset_dir();
    let images = Dataset::open(&dir)
        .expect("the benchmark dataset opens")
        .entries()
        .len();
    let mut group = c.benchmark_group(format!("cornell_eval_{images}_images"));
    group.sample_size(10);
    let analytic = AnalyticPredictor::default();
    let center = CenterPredictor::default();
    for predictor in [&analytic as &dyn Predictor, &center] {
        group.bench_function(predictor.name(), |b| {
            b.iter(|| {
                let dataset = Dataset::open(&dir).unwrap();
                cornell_eval(
                    &dataset,
                    &PredictionSource::Predictor(predictor),
                    &CornellEvalConfig::default(),
                    &|| {},
                )
                .unwrap()
                .hits
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_eval);
criterion_main!(benches);
