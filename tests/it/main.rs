//! The integration tests, one binary with a module per topic (so libtorch, wgpu and rapier link
//! once): pipelines, the command line, physics, rendering, and the golden values.

mod common;

mod batch;
mod bounds;
mod check;
mod claims;
mod cli;
#[cfg(feature = "torch")]
mod cli_model;
mod cornell_loader;
mod docs;
mod early_stop;
mod exit_codes;
mod fuzz;
mod golden;
mod grippers;
mod hostile_inputs;
mod layout;
#[cfg(feature = "torch")]
mod maps;
mod metric;
#[cfg(feature = "torch")]
mod model;
mod objects;
mod outputs;
mod own_objects;
mod physics;
mod projection;
mod render;
mod replay;
mod results_files;
mod scale_out;
mod scenario;
mod scenes;
mod scoring;
mod sensitive;
mod synth;
#[cfg(feature = "torch")]
mod torchscript;
#[cfg(feature = "torch")]
mod validation;
