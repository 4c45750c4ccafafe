//! The flags of `model init`, `model import` and `model probe` (checkpoints for device checks).

use crate::predict::learned::Arch;
use crate::predict::learned::Backbone;
use crate::predict::learned::Modality;
use crate::util::distinct::PathPlan;
use crate::util::torch::DeviceRequest;
use std::path::PathBuf;

/// The flags of `model`.
#[derive(clap::Args)]
pub struct ModelCommandFlags {
    /// What to do.
    #[command(subcommand)]
    pub command: ModelCommand,
}

/// The `model` subcommands.
#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Write a randomly initialised checkpoint (for speed and device checks: nothing large has to
    /// travel with them).
    Init(InitFlags),
    /// Run a checkpoint on seeded inputs on one device: its raw outputs, images per second, and
    /// optionally one training step's time, as JSON.
    Probe(ProbeFlags),
    /// Make a checkpoint of a map network (ggcnn, grconvnet) from a state dict saved as
    /// safetensors by Python (`safetensors.torch.save_file(net.state_dict(), FILE)`): the
    /// variables carry the reference code's names.
    Import(ImportFlags),
}

/// The flags of `model import`.
#[derive(clap::Args)]
pub struct ImportFlags {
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
pub struct InitFlags {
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
pub struct ProbeFlags {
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

impl ImportFlags {
    /// What the import reads and writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--state-dict", Some(&self.state_dict))
            .fills("--out", Some(&self.out));
        plan
    }
}

impl InitFlags {
    /// What `model init` writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.fills("--out", Some(&self.out));
        plan
    }
}

impl ProbeFlags {
    /// What the probe reads and writes ([`PathPlan`]).
    pub fn paths(&self) -> PathPlan {
        let mut plan = PathPlan::default();
        plan.reads("--model", Some(&self.model))
            .writes("--json", self.json.as_deref());
        plan
    }
}
