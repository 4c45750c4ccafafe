//! `simgrasp model init` and `simgrasp model probe`: the pieces `scripts/gpu-check` runs (a
//! randomly initialised checkpoint from a seed; one checkpoint's outputs and speed on one device).

use anyhow::Result;
use simgrasp::predict::learned::{Arch, Backbone, Modality};
use simgrasp::util::torch::DeviceRequest;
use std::path::PathBuf;

/// The flags of `model`.
#[derive(clap::Args)]
pub struct ModelArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: ModelCommand,
}

/// The `model` subcommands.
#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Write a randomly initialised checkpoint (for speed and device checks: nothing large has to
    /// travel with them).
    Init(InitArgs),
    /// Run a checkpoint on seeded inputs on one device: its raw outputs, images per second, and
    /// optionally one training step's time, as JSON.
    Probe(ProbeArgs),
    /// Make a checkpoint of a map network (ggcnn, grconvnet) from a state dict saved as
    /// safetensors by Python (`safetensors.torch.save_file(net.state_dict(), FILE)`): the
    /// variables carry the reference code's names.
    Import(ImportArgs),
}

/// The flags of `model import`.
#[derive(clap::Args)]
pub struct ImportArgs {
    /// The network: ggcnn or grconvnet.
    #[arg(long, value_enum)]
    pub arch: Arch,
    /// Its input channels. Default: depth for ggcnn, rgbd for grconvnet.
    #[arg(long, value_enum)]
    pub modality: Option<Modality>,
    /// GR-ConvNet's channel width.
    #[arg(long, default_value_t = 32, value_name = "N")]
    pub channel_width: i64,
    /// The state dict (safetensors).
    #[arg(long, value_name = "FILE")]
    pub state_dict: PathBuf,
    /// The checkpoint folder to write.
    #[arg(long, value_name = "CKPT_DIR")]
    pub out: PathBuf,
}

/// The flags of `model init`.
#[derive(clap::Args)]
pub struct InitArgs {
    /// The kind of network.
    #[arg(long, value_enum, default_value = "multimodal")]
    pub arch: Arch,
    /// The backbone of each stream.
    #[arg(long, value_enum, default_value = "resnet50")]
    pub backbone: Backbone,
    /// Seed of the initialisation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The checkpoint folder to write.
    #[arg(long, value_name = "CKPT_DIR")]
    pub out: PathBuf,
}

/// The flags of `model probe`.
#[derive(clap::Args)]
pub struct ProbeArgs {
    /// The checkpoint folder.
    #[arg(long, value_name = "CKPT_DIR")]
    pub model: PathBuf,
    /// Where to run.
    #[arg(long, value_enum, default_value = "auto")]
    pub device: DeviceRequest,
    /// Half precision: float16 on CUDA, bfloat16 on the CPU.
    #[arg(long)]
    pub half: bool,
    /// Images per forward pass.
    #[arg(long, default_value_t = 1)]
    pub batch: usize,
    /// Seed of the inputs.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Timed forward passes (after one untimed).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Also time one training step at this batch.
    #[arg(long)]
    pub train_step: bool,
    /// Write the report here (else to standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// `simgrasp model ...`.
pub fn run(args: ModelArgs) -> Result<()> {
    match args.command {
        ModelCommand::Init(a) => {
            let model = simgrasp::predict::learned::ModelConfig::new(a.arch, a.backbone);
            simgrasp::predict::learned::init_checkpoint(&a.out, model, a.seed)?;
            println!(
                "wrote {} ({}, seed {})",
                a.out.display(),
                model.label(),
                a.seed
            );
            Ok(())
        }
        ModelCommand::Import(a) => {
            let mut model = simgrasp::predict::learned::ModelConfig::new(
                a.arch,
                simgrasp::predict::learned::Backbone::Tiny,
            );
            if let Some(m) = a.modality {
                model.modality = m;
            }
            model.channel_width = a.channel_width;
            simgrasp::predict::learned::import_state_dict(&a.out, model, &a.state_dict)?;
            println!(
                "wrote {} ({}, from {})",
                a.out.display(),
                model.label(),
                a.state_dict.display()
            );
            Ok(())
        }
        ModelCommand::Probe(a) => {
            if a.batch == 0 || a.repeats == 0 {
                return Err(simgrasp::Error::invalid(
                    "batch",
                    "--batch and --repeats must be at least 1",
                )
                .into());
            }
            let report = simgrasp::predict::learned::probe(
                &a.model,
                a.device,
                a.half,
                a.batch,
                a.seed,
                a.repeats,
                a.train_step,
            )?;
            match &a.json {
                Some(path) => simgrasp::util::fsutil::write_json(path, &report)?,
                None => println!(
                    "{}",
                    serde_json::to_string_pretty(&report)
                        .map_err(|e| simgrasp::Error::serialise("the probe report", e))?
                ),
            }
            eprintln!("{}", report.summary());
            Ok(())
        }
    }
}
