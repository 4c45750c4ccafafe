//! The learned grasp predictors in tch (feature `torch`), after Kumra & Kanan (2017): a
//! multi-modal network (ResNet on RGB beside ResNet on depth, L2-normalised features concatenated,
//! three fully connected layers), uni-modal RGB and RGD variants, and a graspability classifier;
//! their input pipeline, the two-stage training recipe, checkpoints, torchvision weight loading and
//! the [`Predictor`](crate::predictor::Predictor) they implement.

mod checkpoint;
mod config;
mod input;
mod net;
mod predictor;
mod probe;
mod resnet;
mod sgd;
mod tensors;
mod train;
mod weights;

pub use checkpoint::{
    Checkpoint, CheckpointMeta, EpochRecord, META_FILE, TrainState, TrainingRecord, WEIGHTS_FILE,
    dataset_hash, load_checkpoint, parse_meta,
};
pub use config::{Arch, Augment, Backbone, Encoding, ModelConfig, PositiveRule};
pub use input::{CropFrame, choose_positive, decode, encode, input_planes};
pub use net::{GraspNet, IMAGENET_MEAN, IMAGENET_STD};
pub use predictor::NetPredictor;
pub use probe::{ProbeReport, init_checkpoint, probe, seeded_inputs};
pub use resnet::ResNet;
pub use sgd::Sgd;
pub use train::{TrainConfig, TrainEvent, train};
pub use weights::{LoadedWeights, load_backbone_weights};
