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
}

/// `simgrasp synth`.
pub fn run(args: SynthArgs) -> Result<()> {
    let (library, grippers) = load_library(&args.scenes)?;
    let config = SynthConfig {
        images: args.images,
        candidates: args.candidates,
        seed: args.seed,
        library: library.iter().map(|s| s.scene.name.clone()).collect(),
        view: args.view.into(),
        content_hash: None,
    };
    let bar = progress_bar(args.images, "synth");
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
