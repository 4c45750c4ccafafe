//! `simgrasp bench`: the isolated, packed and pile scenarios on a generated object library, and
//! `merge` of their results files, which joins a run's shards into one report.

use super::progress_bar;
use anyhow::Result;
use simgrasp::predict::PredictorKind;
use simgrasp::runs::bench::{
    Baseline, BenchReportFiles, ObjectLibrary, RoundRecord, RuleOverrides, Scenario,
    ScenarioConfig, plan, run_scenario,
};
use simgrasp::runs::flags::BenchFlags;
use std::path::PathBuf;

/// `simgrasp bench`; true when the run regressed against the baseline.
pub fn run(args: BenchFlags) -> Result<bool> {
    args.paths().check()?;
    (args.predictor).refuse_with("--ceiling", args.ceiling.is_some())?;
    let baseline = args.report.read_baseline()?;
    let (scenario, protocol) = (args.scenario, args.protocol);
    BenchReportFiles::check_scenario(baseline.as_ref(), scenario)?;
    let rules = protocol.rules(scenario);
    let gripper_urdf = match &args.gripper {
        Some(urdf) => urdf.clone(),
        None => simgrasp::gripper::resolve(rules.gripper)?,
    };
    let library = ObjectLibrary::open(&args.objects, &gripper_urdf)?;
    let gripper = simgrasp::gripper::GripperModel::load(&library.gripper_urdf)?;
    let count = |n: Option<u32>| n.map(|n| n as usize);
    let overrides = RuleOverrides {
        rounds: count(args.rounds),
        objects_per_round: count(args.objects_per_round),
        attempts: count(args.attempts),
        max_consecutive_failures: count(args.max_consecutive_failures),
    };
    let config = ScenarioConfig {
        seed: args.seed,
        view: args.view,
        projection: args.projection.config(),
        screen: args.screen as usize,
        ceiling: args.ceiling.map(|n| n as usize),
        ..ScenarioConfig::from_rules(scenario, protocol, overrides)
    };
    library.check_table_size(scenario, config.objects_per_round, "objects-per-round")?;
    if protocol != simgrasp::runs::bench::Protocol::Simgrasp {
        let (source, name) = (rules.source, &gripper.name);
        eprintln!("protocol {}: {source}; gripper {name}", protocol.as_str());
    }
    let shard = super::resolve_shard(args.shard)?;
    let predictor: Box<dyn simgrasp::Predictor> = match config.ceiling {
        Some(n) => Box::new(simgrasp::runs::bench::CeilingSearch(n)),
        None => args.predictor.load(PredictorKind::Analytic)?,
    };
    let predictor = predictor.as_ref();
    let bar = progress_bar(plan(&library, &config, shard)?.len(), scenario.as_str());
    let outputs = simgrasp::runs::bench::Outputs {
        results: args.results.as_deref(),
        pictures: args.pictures.as_deref(),
    };
    let records = args.jobs.run(|| {
        let done = || bar.inc(1);
        run_scenario(
            &library, &gripper, predictor, &config, shard, outputs, &done,
        )
    })?;
    bar.finish_and_clear();
    // The pool's threads, as the rounds ran.
    let machine = args
        .jobs
        .run(|| Ok(simgrasp::runs::machine::Machine::this()))?;
    report(
        scenario,
        &records,
        &args.report,
        baseline.as_ref(),
        Some(&machine),
        None,
    )
}

/// `simgrasp merge FILE...` of bench results; true when the merged run regressed against the baseline.
/// Rounds the run planned that no file holds are exit 2 naming them, or with `partial` a report
/// over what was found that says so first.
pub fn merge(paths: &[PathBuf], files: &BenchReportFiles, partial: bool) -> Result<bool> {
    let baseline = files.read_baseline()?;
    let merged = simgrasp::runs::bench::merge_results(paths)?;
    let Some(first) = merged.records.first() else {
        return Err(simgrasp::Error::dataset(&paths[0], "holds no round records").into());
    };
    if merged.planned.is_none() {
        eprintln!(
            "note: some records were written before round records carried their run's plan (2026-12-24): what is missing cannot be told"
        );
    }
    let missing = (!merged.missing.is_empty()).then(|| merged.missing_line());
    let note = super::missing_note(missing, "run", partial)?;
    let scenario = first.settings.scenario;
    report(
        scenario,
        &merged.records,
        files,
        baseline.as_ref(),
        None,
        note.as_deref(),
    )
}

/// Prints the report, writes the files asked for; true when it regressed.
fn report(
    scenario: Scenario,
    records: &[RoundRecord],
    files: &BenchReportFiles,
    baseline: Option<&Baseline>,
    machine: Option<&simgrasp::runs::machine::Machine>,
    note: Option<&str>,
) -> Result<bool> {
    let (report, verdict) = files.write(scenario, records, baseline, machine, note)?;
    if let Some(note) = note {
        println!("{note}");
    }
    print!("{}", report.text());
    if let Some(g) = &verdict {
        print!("{}", g.text());
    }
    Ok(verdict.is_some_and(|g| g.regressed()))
}
