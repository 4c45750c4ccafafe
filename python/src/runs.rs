//! `simgrasp.batch` and `simgrasp.bench`: the command line's runs with a predictor from Python.
//! They write the same results files (resumable, mergeable, gated by `--baseline` from the
//! command line) and return the report `--json` writes. The trials run in Rust's worker threads
//! with the GIL released; each takes it only to call the predictor.

use crate::convert;
use crate::errors::{Raised, bad, to_py};
use crate::predictor::{Builtin, KnownGripper, PyPredictor};
use pyo3::prelude::*;
use simgrasp::Predictor;
use simgrasp::grasp::{GraspLimits, ProjectionConfig};
use simgrasp::gripper::GripperModel;
use simgrasp::runs::bench::{ObjectLibrary, Protocol, RuleOverrides, Scenario, ScenarioConfig};
use std::path::PathBuf;
use std::sync::Arc;

/// The predictor a run calls: a built-in one as it is, else the Python callable (named by its
/// qualified name, fingerprinted with `fingerprint` beside it).
enum Chosen<'a> {
    Builtin(&'a dyn Predictor),
    Python(PyPredictor),
    Maps(crate::maps::MapRun<'a>),
}

impl Chosen<'_> {
    fn get(&self) -> &dyn Predictor {
        match self {
            Chosen::Builtin(p) => *p,
            Chosen::Python(p) => p,
            Chosen::Maps(p) => p,
        }
    }
}

/// `module.qualname` of a callable (its type's for a callable object).
pub fn qualified_name(call: &Bound<'_, PyAny>) -> PyResult<String> {
    let named = if call.hasattr("__qualname__")? {
        call.clone()
    } else {
        call.get_type().into_any()
    };
    let qualname: String = named.getattr("__qualname__")?.extract()?;
    let module: Option<String> = named
        .getattr("__module__")
        .ok()
        .and_then(|m| m.extract().ok());
    Ok(match module {
        Some(m) => format!("{m}.{qualname}"),
        None => qualname,
    })
}

fn choose<'a>(
    py: Python<'_>,
    predict: &'a Bound<'_, PyAny>,
    predict_batch: Option<usize>,
    fingerprint: &str,
    grippers: &[(GripperModel, PathBuf)],
    margin_m: f64,
    raised: &Arc<Raised>,
) -> PyResult<Chosen<'a>> {
    if let Ok(builtin) = predict.cast::<Builtin>() {
        if !fingerprint.is_empty() {
            return Err(bad(
                "fingerprint",
                "is for Python predictors; a built-in one has its own",
            ));
        }
        let builtin: &'a Builtin = builtin.get();
        return Ok(Chosen::Builtin(builtin.predictor()));
    }
    if let Ok(net) = predict.cast::<crate::maps::MapNetwork>() {
        if !fingerprint.is_empty() {
            return Err(bad(
                "fingerprint",
                "is not for a MapNetwork: give its fingerprint when making it",
            ));
        }
        if predict_batch.is_some() {
            return Err(bad(
                "predict_batch",
                "is not for a MapNetwork: it runs one image a call",
            ));
        }
        return Ok(Chosen::Maps(crate::maps::MapRun {
            net: net.get(),
            raised: raised.clone(),
        }));
    }
    if !predict.is_callable() {
        return Err(bad(
            "predict",
            "must be a callable: predict(rgb, depth, camera, gripper)",
        ));
    }
    let name = format!("python:{}", qualified_name(predict)?);
    let fingerprint = if fingerprint.is_empty() {
        name.clone()
    } else {
        format!("{name}:{fingerprint}")
    };
    let mut known = Vec::new();
    for (g, urdf) in grippers {
        let geometry = g.geometry();
        let limits = GraspLimits::new(&geometry, margin_m);
        if known.iter().any(|k: &KnownGripper| k.limits == limits) {
            continue;
        }
        let dict = convert::gripper_dict(py, &g.name, urdf, &geometry, &limits)?.unbind();
        known.push(KnownGripper { limits, dict });
    }
    Ok(Chosen::Python(PyPredictor::new(
        predict.clone().unbind(),
        predict_batch,
        name,
        fingerprint,
        known,
        raised.clone(),
    )))
}

/// The worker threads asked for (None: rayon's pool, all cores).
fn jobs_of(jobs: Option<u32>) -> simgrasp::util::jobs::Jobs {
    simgrasp::util::jobs::Jobs { jobs }
}

/// Runs a batch over the scenes of `scenes` (a folder) with `predict`, appending each trial to
/// `results` (JSON Lines; an existing file resumes), and returns the report (`batch --json`).
#[pyfunction]
#[pyo3(signature = (scenes, predict, trials_per_scene=5, seed=0, results=None, *, fingerprint="", predict_batch=None, screen=5, perturb="standard", view="top", gripper=None, json=None, markdown=None, jobs=None))]
#[allow(clippy::too_many_arguments)]
pub fn batch<'py>(
    py: Python<'py>,
    scenes: PathBuf,
    predict: &Bound<'py, PyAny>,
    trials_per_scene: u32,
    seed: u64,
    results: Option<PathBuf>,
    fingerprint: &str,
    predict_batch: Option<usize>,
    screen: u32,
    perturb: &str,
    view: &str,
    gripper: Option<&str>,
    json: Option<PathBuf>,
    markdown: Option<PathBuf>,
    jobs: Option<u32>,
) -> PyResult<Bound<'py, PyAny>> {
    let Some(results) = results else {
        return Err(bad("results", "a batch needs a results file (JSON Lines)"));
    };
    if trials_per_scene == 0 {
        return Err(bad("trials_per_scene", "must be at least 1"));
    }
    if screen == 0 {
        return Err(bad("screen", "must be at least 1"));
    }
    let config = simgrasp::runs::batch::BatchConfig {
        trials_per_scene: trials_per_scene as usize,
        policy: crate::scene::policy(Some(perturb))?,
        seed,
        shard: (0, 1),
        loop_config: simgrasp::runs::closed_loop::ClosedLoopConfig {
            screen: screen as usize,
            projection: ProjectionConfig::default(),
            ..Default::default()
        },
        view: crate::scene::view(view)?,
    };
    let (library, grippers) = py
        .detach(|| -> simgrasp::Result<_> {
            let urdf = gripper.map(simgrasp::gripper::resolve).transpose()?;
            simgrasp::gripper::load_scene_library(&scenes, urdf.as_deref())
        })
        .map_err(to_py)?;
    let raised = Arc::new(Raised::default());
    let margin = config.loop_config.projection.opening_margin_m;
    let known: Vec<(GripperModel, PathBuf)> = (grippers.iter().cloned())
        .zip(library.iter().map(|s| s.gripper_urdf.clone()))
        .collect();
    let chosen = choose(
        py,
        predict,
        predict_batch,
        fingerprint,
        &known,
        margin,
        &raised,
    )?;
    let predictor = chosen.get();
    let files = simgrasp::runs::batch_reports::ReportFiles {
        json,
        markdown,
        ..Default::default()
    };
    let run = py.detach(|| -> simgrasp::Result<_> {
        let records = jobs_of(jobs).run(|| {
            simgrasp::runs::batch::run_batch(
                &library,
                &grippers,
                predictor,
                &config,
                &results,
                &|| {},
            )
        })?;
        let inputs = simgrasp::runs::batch_reports::ReportInputs {
            machine: Some(jobs_of(jobs).run(|| Ok(simgrasp::runs::machine::Machine::this()))?),
            ..Default::default()
        };
        Ok(files.write(&records, &inputs)?.report)
    });
    let report = raised.result(run)?;
    convert::to_python(py, &report)
}

/// A scenario's settings under simgrasp's rules (`rounds` as `--rounds`), its object library
/// and the gripper its rules name (or `gripper`), checked as `bench` checks them: what
/// `simgrasp.bench` and `simgrasp.GraspEnv` start from.
pub fn scenario_setup(
    py: Python<'_>,
    scenario: &str,
    seed: u64,
    view: &str,
    rounds: Option<usize>,
    objects: &std::path::Path,
    gripper: Option<&str>,
) -> PyResult<(ScenarioConfig, ObjectLibrary, GripperModel)> {
    let scenario: Scenario = crate::scene::choice("scenario", scenario, "isolated, packed, pile")?;
    let protocol = Protocol::Simgrasp;
    let config = ScenarioConfig {
        seed,
        view: crate::scene::view(view)?,
        projection: ProjectionConfig::default(),
        ..ScenarioConfig::from_rules(
            scenario,
            protocol,
            RuleOverrides {
                rounds,
                ..Default::default()
            },
        )
    };
    let (library, gripper) = py
        .detach(|| -> simgrasp::Result<_> {
            let urdf = match gripper {
                Some(g) => simgrasp::gripper::resolve(g)?,
                None => simgrasp::gripper::resolve(protocol.rules(scenario).gripper)?,
            };
            let library = ObjectLibrary::open(objects, &urdf)?;
            let gripper = GripperModel::load(&library.gripper_urdf)?;
            library.check_table_size(scenario, config.objects_per_round, "objects_per_round")?;
            Ok((library, gripper))
        })
        .map_err(to_py)?;
    Ok((config, library, gripper))
}

/// Runs a benchmark scenario ("isolated", "packed", "pile") on the object library `objects` (a
/// folder made by `simgrasp objects`) with `predict`, appending each round to `results` (an
/// existing file resumes), and returns the report (`bench --json`). `screen`: how many of the
/// predictor's rectangles an attempt may look at (`--screen`).
#[pyfunction]
#[pyo3(signature = (scenario, objects, predict, rounds=None, seed=0, results=None, *, fingerprint="", predict_batch=None, screen=simgrasp::runs::bench::DEFAULT_SCREEN, view="top", gripper=None, json=None, jobs=None))]
#[allow(clippy::too_many_arguments)]
pub fn bench<'py>(
    py: Python<'py>,
    scenario: &str,
    objects: PathBuf,
    predict: &Bound<'py, PyAny>,
    rounds: Option<usize>,
    seed: u64,
    results: Option<PathBuf>,
    fingerprint: &str,
    predict_batch: Option<usize>,
    screen: usize,
    view: &str,
    gripper: Option<&str>,
    json: Option<PathBuf>,
    jobs: Option<u32>,
) -> PyResult<Bound<'py, PyAny>> {
    if screen == 0 {
        return Err(bad("screen", "must be at least 1"));
    }
    let (mut config, library, gripper_model) =
        scenario_setup(py, scenario, seed, view, rounds, &objects, gripper)?;
    config.screen = screen;
    let scenario = config.scenario;
    let raised = Arc::new(Raised::default());
    let margin = config.projection.opening_margin_m;
    let known = [(gripper_model.clone(), library.gripper_urdf.clone())];
    let chosen = choose(
        py,
        predict,
        predict_batch,
        fingerprint,
        &known,
        margin,
        &raised,
    )?;
    let predictor = chosen.get();
    let files = simgrasp::runs::bench::BenchReportFiles {
        json,
        junit: None,
        markdown: None,
        baseline: None,
        write_baseline: None,
        reason: None,
    };
    let run = py.detach(|| -> simgrasp::Result<_> {
        let outputs = simgrasp::runs::bench::Outputs {
            results: results.as_deref(),
            pictures: None,
        };
        let shard = simgrasp::runs::shard::Shard::WHOLE;
        let records = jobs_of(jobs).run(|| {
            simgrasp::runs::bench::run_scenario(
                &library,
                &gripper_model,
                predictor,
                &config,
                shard,
                outputs,
                &|| {},
            )
        })?;
        let machine = jobs_of(jobs).run(|| Ok(simgrasp::runs::machine::Machine::this()))?;
        Ok(files
            .write(scenario, &records, None, Some(&machine), None)?
            .0)
    });
    let report = raised.result(run)?;
    convert::to_python(py, &report)
}
