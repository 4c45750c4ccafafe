//! Stochastic gradient descent with momentum and weight decay, PyTorch's update
//! (`b = μ b + (g + λ p)`, `p -= lr b`), with its momentum buffers saved in the checkpoint so a
//! resumed run continues exactly where it stopped. Parameters with no gradient this step (a
//! frozen backbone) are left alone.

use std::collections::HashMap;
use tch::Tensor;

/// The optimiser over a set of named parameters.
pub struct Sgd {
    params: Vec<(String, Tensor)>,
    buffers: Vec<Option<Tensor>>,
    /// Learning rate.
    pub lr: f64,
    momentum: f64,
    weight_decay: f64,
}

impl Sgd {
    /// An optimiser over `params` (sorted by name here, so the order never depends on a hash).
    pub fn new(
        mut params: Vec<(String, Tensor)>,
        lr: f64,
        momentum: f64,
        weight_decay: f64,
    ) -> Self {
        params.sort_by(|a, b| a.0.cmp(&b.0));
        let buffers = params.iter().map(|_| None).collect();
        Self {
            params,
            buffers,
            lr,
            momentum,
            weight_decay,
        }
    }

    /// Clears every gradient.
    pub fn zero_grad(&mut self) {
        for (_, p) in &mut self.params {
            p.zero_grad();
        }
    }

    /// One update of every parameter that has a gradient.
    pub fn step(&mut self) {
        tch::no_grad(|| {
            for ((_, p), buffer) in self.params.iter_mut().zip(&mut self.buffers) {
                let grad = p.grad();
                if !grad.defined() {
                    continue;
                }
                let g = &grad + &*p * self.weight_decay;
                let b = match buffer.take() {
                    Some(b) => b * self.momentum + g,
                    None => g,
                };
                let _ = p.g_sub_(&(&b * self.lr));
                *buffer = Some(b);
            }
        });
    }

    /// The momentum buffers by parameter name (only those that exist).
    pub fn state(&self) -> Vec<(String, Tensor)> {
        self.params
            .iter()
            .zip(&self.buffers)
            .filter_map(|((n, _), b)| b.as_ref().map(|b| (n.clone(), b.shallow_clone())))
            .collect()
    }

    /// Restores momentum buffers saved by [`Sgd::state`].
    pub fn load_state(&mut self, state: &HashMap<String, Tensor>) {
        for ((name, p), buffer) in self.params.iter().zip(&mut self.buffers) {
            *buffer = state
                .get(name)
                .map(|b| b.to_kind(p.kind()).to_device(p.device()));
        }
    }
}
