//! The flags of `check` (scene files checked as a run loads them).

use std::path::PathBuf;

/// The flags of `check`.
#[derive(clap::Args)]
pub struct CheckFlags {
    /// Scene files (RON), or folders whose `*.ron` files are all checked.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
}
