//! Any of simgrasp's networks behind one type: the rectangle regressors and the classifier
//! ([`GraspNet`]) or a map network ([`Ggcnn`], [`GrConvNet`]), built from a [`ModelConfig`].

use super::config::{Arch, ModelConfig};
use super::ggcnn::Ggcnn;
use super::grasp_net::GraspNet;
use super::grconvnet::GrConvNet;
use tch::Tensor;
use tch::nn::{self, ModuleT};

/// A network of any architecture.
#[derive(Debug)]
pub enum Network {
    /// A regressor or the graspability classifier: [B, K] out.
    Rect(GraspNet),
    /// GG-CNN: [B, 4, S, S] maps out.
    Ggcnn(Box<Ggcnn>),
    /// GR-ConvNet: [B, 4, S, S] maps out.
    Grconvnet(Box<GrConvNet>),
}

impl Network {
    /// Builds the network for `config` under `root`.
    pub fn new(root: &nn::Path, config: ModelConfig) -> Self {
        let channels = config.modality.channels() as i64;
        match config.arch {
            Arch::Ggcnn => Network::Ggcnn(Box::new(Ggcnn::new(root, channels))),
            Arch::Grconvnet => Network::Grconvnet(Box::new(GrConvNet::new(
                root,
                channels,
                config.channel_width,
                config.dropout,
            ))),
            _ => Network::Rect(GraspNet::new(root, config)),
        }
    }

    /// The regressor inside, for the stage-1 split into frozen features and a trained head.
    pub fn as_rect(&self) -> Option<&GraspNet> {
        match self {
            Network::Rect(net) => Some(net),
            _ => None,
        }
    }
}

impl ModuleT for Network {
    fn forward_t(&self, xs: &Tensor, train: bool) -> Tensor {
        match self {
            Network::Rect(net) => net.forward_t(xs, train),
            Network::Ggcnn(net) => net.forward(xs),
            Network::Grconvnet(net) => net.forward_t(xs, train),
        }
    }
}
