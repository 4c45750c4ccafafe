//! `simgrasp synth`: physics-labelled images in the Cornell layout.

use super::{ViewArg, load_library, progress_bar, with_jobs};
use anyhow::Result;
use simgrasp::synth::{SynthConfig, run_synth};
use std::path::PathBuf;

/// The flags of `synth`.
#[derive(clap::Args)]
pub struct SynthArgs {
    /// The scene library: a folder of *.ron scene files.
    #[arg(long, value_name = "DIR")]
    pub scenes: PathBuf,
    /// Images to write (exactly; ids pcd0100 onwards).
    #[arg(long, value_name = "N")]
    pub images: usize,
    /// Candidate rectangles tried per image (half antipodal pairs, a quarter wall and rim pinches,
    /// a quarter random).
    #[arg(long, default_value_t = 20)]
    pub candidates: usize,
    /// The scenes' view the images are rendered from.
    #[arg(long, value_enum, default_value = "top")]
    pub view: ViewArg,
    /// The output folder (Cornell layout); an existing one resumes.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Make only shard I of N (0-based) of the set into --out: the images whose position
    /// (id - 100) is I modulo N; `auto` takes it from the job engine. Join the shards' folders
    /// with `simgrasp merge --synth OUT DIR...` (see docs/scale-out.md).
    #[arg(long, value_name = "I/N|auto", value_parser = super::parse_shard)]
    pub shard: Option<super::ShardArg>,
}

/// `simgrasp synth`.
pub fn run(args: SynthArgs) -> Result<()> {
    let shard = Some(super::resolve_shard(args.shard)?).filter(|s| s.count > 1);
    let (library, grippers) = load_library(&args.scenes)?;
    let config = SynthConfig {
        images: args.images,
        candidates: args.candidates,
        seed: args.seed,
        library: library.iter().map(|s| s.scene.name.clone()).collect(),
        view: args.view.into(),
        content_hash: None,
        shard,
    };
    let bar = progress_bar(config.ids().len(), "synth");
    let summary = with_jobs(args.jobs, || {
        run_synth(
            &library,
            &grippers,
            &args.out,
            &config,
            &simgrasp::grasp::ProjectionConfig::default(),
            &|| bar.inc(1),
        )
    })?;
    bar.finish_and_clear();
    print!("{}", summary.text(&args.out));
    Ok(())
}

/// `simgrasp merge --synth OUT DIR...`.
pub fn merge(out: &std::path::Path, dirs: &[PathBuf]) -> Result<()> {
    let merged = simgrasp::synth::merge_synth(out, dirs)?;
    println!(
        "{} images from {} shards in {} ({} files copied)",
        merged.images,
        merged.shards,
        out.display(),
        merged.files
    );
    Ok(())
}
