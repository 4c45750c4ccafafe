//! Jaccard index throughput: rotated-rectangle pairs per second on one core (target: over
//! 2 million per second). Pairs overlap, as they do when scoring (disjoint pairs are cheaper).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use simgrasp::grasp::{Grasp5, best_match, jaccard};
use simgrasp::util::rng::SplitMix64;
use std::hint::black_box;

fn overlapping_pairs(n: usize, seed: u64) -> Vec<(Grasp5, Grasp5)> {
    let mut rng = SplitMix64::new(seed);
    let mut u = move |lo: f64, hi: f64| lo + (hi - lo) * rng.unit_f64();
    (0..n)
        .map(|_| {
            let a = Grasp5::new(
                u(200.0, 400.0),
                u(150.0, 300.0),
                u(-1.6, 1.6),
                u(20.0, 80.0),
                u(10.0, 40.0),
            );
            let b = Grasp5::new(
                a.x_px + u(-15.0, 15.0),
                a.y_px + u(-15.0, 15.0),
                a.angle_rad + u(-0.8, 0.8),
                u(20.0, 80.0),
                u(10.0, 40.0),
            );
            (a, b)
        })
        .collect()
}

fn bench_jaccard(c: &mut Criterion) {
    let pairs = overlapping_pairs(4096, 1);
    let mut group = c.benchmark_group("jaccard");
    group.throughput(Throughput::Elements(pairs.len() as u64));
    group.bench_function("overlapping_pairs", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for (a, p) in &pairs {
                sum += jaccard(black_box(a), black_box(p));
            }
            sum
        })
    });
    // One prediction against a typical image's 5 positive rectangles.
    let truths: Vec<Grasp5> = pairs.iter().take(5).map(|(a, _)| *a).collect();
    group.throughput(Throughput::Elements(pairs.len() as u64));
    group.bench_function("best_match_against_5", |b| {
        b.iter(|| {
            let mut hits = 0;
            for (_, p) in &pairs {
                hits += usize::from(best_match(black_box(p), &truths).is_some_and(|m| m.is_hit()));
            }
            hits
        })
    });
    group.finish();
}

criterion_group!(benches, bench_jaccard);
criterion_main!(benches);
