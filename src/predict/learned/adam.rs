//! Adam (Kingma and Ba 2015) with PyTorch's update and defaults (β 0.9 and 0.999, ε 1e-8, no
//! weight decay): what the map networks' reference code trains with (`optim.Adam(net.parameters())`
//! in dougsm/ggcnn and skumra/robotic-grasping `train_network.py`). Its moment estimates and step
//! count are saved in the checkpoint, so a resumed run continues exactly where it stopped.

use std::collections::HashMap;
use tch::{Kind, Tensor};

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPSILON: f64 = 1e-8;
/// The name the step count is saved under.
const STEP_KEY: &str = "adam.step";

/// The optimiser over a set of named parameters.
pub struct Adam {
    params: Vec<(String, Tensor)>,
    moments: Vec<Option<(Tensor, Tensor)>>,
    steps: i64,
    /// Learning rate.
    pub lr: f64,
}

impl Adam {
    /// An optimiser over `params` (sorted by name here, so the order never depends on a hash).
    pub fn new(mut params: Vec<(String, Tensor)>, lr: f64) -> Self {
        params.sort_by(|a, b| a.0.cmp(&b.0));
        let moments = params.iter().map(|_| None).collect();
        Self {
            params,
            moments,
            steps: 0,
            lr,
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
        self.steps += 1;
        let t = self.steps as i32;
        let (c1, c2) = (1.0 - BETA1.powi(t), 1.0 - BETA2.powi(t));
        tch::no_grad(|| {
            for ((_, p), moments) in self.params.iter_mut().zip(&mut self.moments) {
                let g = p.grad();
                if !g.defined() {
                    continue;
                }
                let (m, v) = moments
                    .take()
                    .unwrap_or_else(|| (g.zeros_like(), g.zeros_like()));
                let m = m * BETA1 + &g * (1.0 - BETA1);
                let v = v * BETA2 + g.square() * (1.0 - BETA2);
                let denominator = (&v / c2).sqrt() + EPSILON;
                let _ = p.g_sub_(&(&m / denominator * (self.lr / c1)));
                *moments = Some((m, v));
            }
        });
    }

    /// The moment estimates by parameter name (`NAME.exp_avg`, `NAME.exp_avg_sq`, PyTorch's
    /// names) and the step count.
    pub fn state(&self) -> Vec<(String, Tensor)> {
        let mut state: Vec<(String, Tensor)> = self
            .params
            .iter()
            .zip(&self.moments)
            .filter_map(|((n, _), m)| m.as_ref().map(|m| (n, m)))
            .flat_map(|(n, (m, v))| {
                [
                    (format!("{n}.exp_avg"), m.shallow_clone()),
                    (format!("{n}.exp_avg_sq"), v.shallow_clone()),
                ]
            })
            .collect();
        if self.steps > 0 {
            state.push((STEP_KEY.into(), Tensor::from_slice(&[self.steps])));
        }
        state
    }

    /// Restores what [`Adam::state`] saved.
    pub fn load_state(&mut self, state: &HashMap<String, Tensor>) {
        for ((name, p), moments) in self.params.iter().zip(&mut self.moments) {
            let get = |suffix: &str| {
                state
                    .get(&format!("{name}.{suffix}"))
                    .map(|t| t.to_kind(p.kind()).to_device(p.device()))
            };
            *moments = get("exp_avg").zip(get("exp_avg_sq"));
        }
        self.steps = state
            .get(STEP_KEY)
            .map_or(0, |t| t.to_kind(Kind::Int64).int64_value(&[0]));
    }
}
