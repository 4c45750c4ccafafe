//! Speed of generated object libraries: 20 objects of every kind generated and decomposed on
//! every core (the target: 200 in under 2 minutes on 2 cores, so 20 in under 12 s), and the same
//! 20 loaded from their cached decompositions (200 in under 10 s: 20 in under 1 s). A fresh folder
//! each iteration, so this process's own cache never answers.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use simgrasp::objects::{Kind, LibraryConfig, generate_library};
use std::path::{Path, PathBuf};
use std::time::Duration;

const COUNT: usize = 20;

fn decompose_all(meshes: &[PathBuf]) {
    meshes
        .par_iter()
        .for_each(|m| drop(simgrasp::sim::decomposed_mesh(m, [1.0; 3]).unwrap()));
}

fn copy_dir(from: &Path, to: &Path) -> Vec<PathBuf> {
    std::fs::create_dir_all(to).unwrap();
    let mut meshes = Vec::new();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        std::fs::copy(&path, &target).unwrap();
        if target.extension().is_some_and(|e| e == "obj") {
            meshes.push(target);
        }
    }
    meshes.sort();
    meshes
}

fn objects(c: &mut Criterion) {
    let mut group = c.benchmark_group("objects");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(COUNT as u64));
    let mut seed = 0u64;
    group.bench_function("generate_and_decompose_20", |b| {
        b.iter(|| {
            seed += 1;
            let dir = tempfile::tempdir().unwrap();
            let config = LibraryConfig {
                count: COUNT,
                seed,
                kinds: Kind::ALL.to_vec(),
                max_opening_m: 0.10,
            };
            let library = generate_library(dir.path(), &config).unwrap();
            decompose_all(&library.meshes);
        })
    });
    let made = tempfile::tempdir().unwrap();
    let config = LibraryConfig {
        count: COUNT,
        seed: 0,
        kinds: Kind::ALL.to_vec(),
        max_opening_m: 0.10,
    };
    let library = generate_library(made.path(), &config).unwrap();
    decompose_all(&library.meshes);
    let mut copy = 0usize;
    group.bench_function("load_20_from_the_cache", |b| {
        b.iter_batched(
            || {
                copy += 1;
                let dir = tempfile::tempdir().unwrap();
                let meshes = copy_dir(made.path(), &dir.path().join(copy.to_string()));
                (dir, meshes)
            },
            |(_dir, meshes)| decompose_all(&meshes),
            criterion::BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, objects);
criterion_main!(benches);
