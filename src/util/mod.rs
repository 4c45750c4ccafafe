//! What every stage uses and no stage owns: the error type, atomic file writes, outputs kept off
//! inputs, fractions from the command line, the worker threads (`--jobs`), the write lock, the
//! append-only JSON Lines files, figures that may be unmeasured, the seeded generator, frame
//! conventions, the statistics of success rates, drawing, escaped markup, and (feature `torch`)
//! libtorch's start-up.

pub mod distinct;
pub mod draw;
pub mod error;
pub mod fraction;
pub mod frames;
pub mod fsutil;
pub mod jobs;
pub mod jsonl;
pub mod lock;
pub mod markup;
pub mod measured;
pub mod rng;
pub mod stats;
#[cfg(feature = "torch")]
pub mod torch;
