//! `simgrasp model init` and `simgrasp model probe`: the pieces `scripts/gpu-check` runs (a
//! randomly initialised checkpoint from a seed; one checkpoint's outputs and speed on one device).

use anyhow::Result;
use simgrasp::runs::flags::{ModelCommand, ModelCommandFlags};

/// `simgrasp model ...`.
pub fn run(args: ModelCommandFlags) -> Result<()> {
    match args.command {
        ModelCommand::Init(a) => {
            a.paths().check()?;
            let model = simgrasp::predict::learned::ModelConfig::new(a.arch, a.backbone);
            simgrasp::predict::learned::init_checkpoint(&a.out, model, a.seed)?;
            println!(
                "wrote {} ({}, seed {})",
                a.out.display(),
                model.label(),
                a.seed
            );
            Ok(())
        }
        ModelCommand::Import(a) => {
            a.paths().check()?;
            let mut model = simgrasp::predict::learned::ModelConfig::new(
                a.arch,
                simgrasp::predict::learned::Backbone::Tiny,
            );
            if let Some(m) = a.modality {
                model.modality = m;
            }
            model.channel_width = a.channel_width;
            simgrasp::predict::learned::import_state_dict(&a.out, model, &a.state_dict)?;
            println!(
                "wrote {} ({}, from {})",
                a.out.display(),
                model.label(),
                a.state_dict.display()
            );
            Ok(())
        }
        ModelCommand::Probe(a) => {
            a.paths().check()?;
            if a.batch == 0 || a.repeats == 0 {
                return Err(simgrasp::Error::invalid(
                    "batch",
                    "--batch and --repeats must be at least 1",
                )
                .into());
            }
            let report = simgrasp::predict::learned::probe(
                &a.model,
                a.device,
                a.half,
                a.batch,
                a.seed,
                a.repeats,
                a.train_step,
            )?;
            match &a.json {
                Some(path) => simgrasp::util::fsutil::write_json(path, &report)?,
                None => println!(
                    "{}",
                    serde_json::to_string_pretty(&report)
                        .map_err(|e| simgrasp::Error::serialise("the probe report", e))?
                ),
            }
            eprintln!("{}", report.summary());
            Ok(())
        }
    }
}
