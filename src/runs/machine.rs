//! The machine a batch or bench ran on, as far as a trial's bits depend on it: the CPU's model and
//! features, the libtorch build and its threads, and the physics threads; and how a baseline came
//! to be ([`Recorded`]: the version, the reason and that machine). An exact rerun
//! ([`super::exact`]) needs the machine a baseline was recorded on.

use serde::{Deserialize, Serialize};

/// What a trial's bits depend on besides its settings.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Machine {
    /// The CPU's model name (`/proc/cpuinfo`).
    pub cpu: String,
    /// FNV-1a of the CPU's feature flags, as hex.
    pub cpu_features: String,
    /// The libtorch build and its intra-op threads (`none` in a build without libtorch).
    pub libtorch: String,
    /// The physics threads (rayon's pool).
    pub threads: usize,
}

impl Machine {
    /// This process's machine.
    pub fn this() -> Self {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let field = |name: &str| {
            info.lines()
                .find(|l| l.split(':').next().is_some_and(|k| k.trim() == name))
                .and_then(|l| l.split_once(':'))
                .map_or_else(|| "unknown".to_string(), |(_, v)| v.trim().to_string())
        };
        let flags = field("flags");
        #[cfg(feature = "torch")]
        let libtorch = format!(
            "tch {} ({} threads)",
            crate::util::torch::TCH_VERSION,
            tch::get_num_threads()
        );
        #[cfg(not(feature = "torch"))]
        let libtorch = "none".to_string();
        Self {
            cpu: field("model name"),
            cpu_features: format!("{:016x}", crate::util::rng::fnv1a(flags.bytes())),
            libtorch,
            threads: rayon::current_num_threads(),
        }
    }

    /// A made-up machine with `threads` physics threads, for tests.
    #[cfg(test)]
    pub(crate) fn fixture(threads: usize) -> Self {
        Self {
            cpu: "a cpu".into(),
            cpu_features: "0123".into(),
            libtorch: "none".into(),
            threads,
        }
    }

    /// One line: `Intel(R) Xeon(R) ..., features 1a2b..., tch 0.24.0 (2 threads), 2 physics threads`.
    pub fn describe(&self) -> String {
        format!(
            "{}, features {}, {}, {} physics threads",
            self.cpu, self.cpu_features, self.libtorch, self.threads
        )
    }
}

/// How a baseline came to be (`--write-baseline`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recorded {
    /// The simgrasp version that ran it.
    pub simgrasp_version: String,
    /// The reason given (`--reason`).
    pub reason: String,
    /// The machine it was recorded on, when the run itself (not a merge) recorded it: a rerun
    /// there is compared exactly ([`super::exact`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine: Option<Machine>,
}

impl Recorded {
    /// Recorded by this simgrasp, for `reason`, on `machine`.
    pub fn now(reason: Option<&str>, machine: Option<&Machine>) -> Self {
        Self {
            simgrasp_version: env!("CARGO_PKG_VERSION").to_string(),
            reason: reason.unwrap_or_default().to_string(),
            machine: machine.cloned(),
        }
    }
}
