//! Draws one success-by-scene chart from the results of several batches (one per predictor, run on
//! the same trials) and a ceiling report: the README's picture. `merge --plot` takes one batch
//! only (its files must share their settings); this draws and checks nothing else.
//! `cargo run --release --example success_chart -- OUT.png CEILING.json RESULTS.jsonl...`

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let args: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let [out, ceiling, results @ ..] = args.as_slice() else {
        anyhow::bail!("usage: success_chart OUT.png CEILING.json RESULTS.jsonl...");
    };
    let mut records = Vec::new();
    for path in results {
        records.extend(simgrasp::runs::batch::read_results(path)?);
    }
    let ceilings = simgrasp::runs::ceiling::CeilingReport::read(ceiling)?.by_scene();
    simgrasp::runs::batch::success_chart(&records, Some(&ceilings))?.save(out)?;
    println!("{} trials drawn to {}", records.len(), out.display());
    Ok(())
}
