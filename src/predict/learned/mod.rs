//! The learned grasp predictors in tch (feature `torch`). After Kumra & Kanan (2017): a
//! multi-modal network (ResNet on RGB beside ResNet on depth, L2-normalised features concatenated,
//! three fully connected layers), uni-modal RGB and RGD variants, and a graspability classifier.
//! The fully convolutional grasp-map networks GG-CNN and GR-ConvNet ([`maps`] for their maps'
//! decoding, targets and inputs). Their input pipelines, the training recipe, checkpoints,
//! torchvision weight loading and the [`Predictor`](crate::predict::Predictor) they implement;
//! and networks exported from Python as TorchScript files ([`TorchScriptPredictor`]).

mod adam;
mod checkpoint;
mod config;
mod crop;
mod flags;
mod ggcnn;
mod grasp_net;
mod grconvnet;
mod init_from;
mod load;
pub mod maps;
mod network;
mod optimizer;
mod predictor;
mod probe;
mod recipe;
mod resnet;
mod sgd;
mod subpixel;
pub mod support;
mod tensors;
mod torchscript;
mod train;
mod weights;

pub use adam::Adam;
pub use checkpoint::{
    Checkpoint, CheckpointMeta, EpochRecord, InitRecord, META_FILE, TrainState, TrainingRecord,
    ValidationRecord, WEIGHTS_FILE, dataset_hash, load_checkpoint, parse_meta,
};
pub use config::{
    Arch, Augment, Backbone, DepthReference, Encoding, Modality, ModelConfig, PositiveRule,
    QualityLoss, WidthLoss,
};
pub use crop::{CropFrame, choose_positive, decode, encode, input_planes, input_planes_from};
pub use flags::ModelFlags;
pub use ggcnn::Ggcnn;
pub use grasp_net::{GraspNet, IMAGENET_MEAN, IMAGENET_STD};
pub use grconvnet::GrConvNet;
pub use init_from::init_from_checkpoint;
pub use load::{
    ImageMaps, LEARNED_MODEL, LEARNED_PEAK_DISTANCE_PX, LoadedModel, MapReading, ModelSpec,
    learned_default, with_reading,
};
pub use network::Network;
pub use optimizer::{Optimizer, OptimizerKind};
pub use predictor::{MAP_GRASPS, NetPredictor, cast_to_half, half_kind, precision_name};
pub use probe::{ProbeReport, import_state_dict, init_checkpoint, probe, seeded_inputs};
pub use recipe::Recipe;
pub use resnet::ResNet;
pub use sgd::Sgd;
pub use torchscript::{
    ScriptInput, TorchScriptPredictor, input_tensor, map_rectangles, script_input,
};
pub use train::{TrainConfig, TrainEvent, train, train_validated};
pub use weights::{LoadedWeights, load_backbone_weights};
