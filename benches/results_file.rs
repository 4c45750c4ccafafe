//! The cost of appending a batch record (about 1.2 KB, a trial's line) to a results file: with the
//! appender's cadence (the disk flushed at most once a second) and with a flush after every line,
//! in the target folder's file system.

use criterion::{Criterion, criterion_group, criterion_main};
use std::io::Write;

#[derive(serde::Serialize)]
struct Line {
    text: String,
}

fn bench_append(c: &mut Criterion) {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let record = Line {
        text: "x".repeat(1200),
    };
    let mut group = c.benchmark_group("results_file_append");
    let cadence =
        simgrasp::util::jsonl::Appender::create(&dir.path().join("cadence.jsonl")).unwrap();
    group.bench_function("one_line_synced_at_most_once_a_second", |b| {
        b.iter(|| cadence.append(&record).unwrap())
    });
    let mut every = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.path().join("every.jsonl"))
        .unwrap();
    let line = format!("{}\n", serde_json::to_string(&record).unwrap());
    group.bench_function("one_line_synced_every_line", |b| {
        b.iter(|| {
            every.write_all(line.as_bytes()).unwrap();
            every.sync_data().unwrap();
        })
    });
    group.finish();
}

criterion_group!(benches, bench_append);
criterion_main!(benches);
