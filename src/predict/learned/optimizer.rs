//! Which optimiser a run trains with, recorded in its checkpoint: SGD with momentum (the paper's,
//! for the regressors and the classifier) or Adam (the map networks' references').

use super::adam::Adam;
use super::sgd::Sgd;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use tch::Tensor;

/// The optimiser's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum OptimizerKind {
    /// SGD, momentum 0.9, weight decay 1e-6.
    #[default]
    Sgd,
    /// Adam, β 0.9 and 0.999, ε 1e-8, no weight decay.
    Adam,
}

/// An optimiser of either kind.
pub enum Optimizer {
    /// SGD with momentum.
    Sgd(Sgd),
    /// Adam.
    Adam(Adam),
}

impl Optimizer {
    /// An optimiser of `kind` over `params` (SGD with `momentum` and `weight_decay`).
    pub fn new(
        kind: OptimizerKind,
        params: Vec<(String, Tensor)>,
        lr: f64,
        momentum: f64,
        weight_decay: f64,
    ) -> Self {
        match kind {
            OptimizerKind::Sgd => Optimizer::Sgd(Sgd::new(params, lr, momentum, weight_decay)),
            OptimizerKind::Adam => Optimizer::Adam(Adam::new(params, lr)),
        }
    }

    /// Sets the learning rate.
    pub fn set_lr(&mut self, lr: f64) {
        match self {
            Optimizer::Sgd(o) => o.lr = lr,
            Optimizer::Adam(o) => o.lr = lr,
        }
    }

    /// Clears every gradient.
    pub fn zero_grad(&mut self) {
        match self {
            Optimizer::Sgd(o) => o.zero_grad(),
            Optimizer::Adam(o) => o.zero_grad(),
        }
    }

    /// One update.
    pub fn step(&mut self) {
        match self {
            Optimizer::Sgd(o) => o.step(),
            Optimizer::Adam(o) => o.step(),
        }
    }

    /// What a checkpoint saves of it.
    pub fn state(&self) -> Vec<(String, Tensor)> {
        match self {
            Optimizer::Sgd(o) => o.state(),
            Optimizer::Adam(o) => o.state(),
        }
    }

    /// Restores a saved state.
    pub fn load_state(&mut self, state: &HashMap<String, Tensor>) {
        match self {
            Optimizer::Sgd(o) => o.load_state(state),
            Optimizer::Adam(o) => o.load_state(state),
        }
    }
}
