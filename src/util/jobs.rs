//! `--jobs`: the worker threads of a command that runs in parallel, and the most it may ask for.

use crate::util::error::{Error, Result};

/// How many worker threads per core `--jobs` may ask for: more only adds threads that wait (the
/// work is CPU-bound), and a mistyped count (100000) would start thousands of them.
pub const MAX_JOBS_PER_CORE: usize = 4;

/// `--jobs`, a flag group every parallel command flattens.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct Jobs {
    /// Worker threads (default: all cores; at most 4 per core).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
}

impl Jobs {
    /// The most threads `--jobs` may ask for on a machine of `cores` cores.
    pub fn limit(cores: usize) -> usize {
        MAX_JOBS_PER_CORE * cores.max(1)
    }

    /// Runs `work` on the worker threads asked for (rayon's global pool, all cores, when none).
    /// More than [`Jobs::limit`] of this machine's cores is refused before any work.
    pub fn run<T: Send>(self, work: impl FnOnce() -> Result<T> + Send) -> Result<T> {
        let Some(jobs) = self.jobs else {
            return work();
        };
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let limit = Self::limit(cores);
        if jobs as usize > limit {
            return Err(Error::invalid(
                "--jobs",
                format!(
                    "{jobs} worker threads asked for; this machine has {cores} cores, so at most {limit} ({MAX_JOBS_PER_CORE} per core)"
                ),
            ));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs as usize)
            .build()
            .map_err(|e| Error::Resources {
                message: format!("starting {jobs} worker threads: {e}"),
            })?
            .install(work)
    }
}
