//! `--jobs`: the worker threads of a command that runs in parallel.

use crate::util::error::{Error, Result};

/// `--jobs`, a flag group every parallel command flattens.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct Jobs {
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
}

impl Jobs {
    /// Runs `work` on the worker threads asked for (rayon's global pool, all cores, when none).
    pub fn run<T: Send>(self, work: impl FnOnce() -> Result<T> + Send) -> Result<T> {
        let Some(jobs) = self.jobs else {
            return work();
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
            .map_err(|e| Error::Resources {
                message: format!("starting {jobs} worker threads: {e}"),
            })?
            .install(work)
    }
}
