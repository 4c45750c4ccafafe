//! The episode stepper behind `simgrasp.GraspEnv`: a benchmark round taken one attempt at a
//! time, each action a rectangle. It calls the same functions a `bench` round does (the same
//! placements from the same seeds, the same attempt, removal and settling), so an episode whose
//! actions are the rectangles a predictor would return gives that round's records.

use crate::convert;
use crate::errors::{bad, to_py};
use crate::scene::Origin;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use simgrasp::gripper::GripperModel;
use simgrasp::perception::rgbd::Rgbd;
use simgrasp::runs::bench::{AttemptRecord, ObjectLibrary, RoundEnd, Scenario, ScenarioConfig};
use simgrasp::scene::LoadedScene;
use simgrasp::util::rng::substream;
use simgrasp::{Grasp5, Predictor};

/// A predictor that proposes the action and nothing else.
struct Action(Grasp5);

impl Predictor for Action {
    fn name(&self) -> &str {
        "action"
    }
    fn predict(&self, _: &Rgbd) -> simgrasp::Result<Vec<Grasp5>> {
        Ok(vec![self.0])
    }
}

/// Where a round stands.
struct Round {
    seed: u64,
    members: Vec<usize>,
    template: LoadedScene,
    /// The table as the next attempt finds it (None: the round is over).
    table: Option<LoadedScene>,
    /// The table as the last attempt left it (what the round's last observation shows).
    after: Option<LoadedScene>,
    /// Isolated: the next try's index.
    next_try: usize,
    attempts: usize,
    failures_in_a_row: usize,
    ended: Option<RoundEnd>,
}

/// A scenario's rounds, one attempt per step.
#[pyclass(module = "simgrasp")]
pub struct Episode {
    library: ObjectLibrary,
    gripper: GripperModel,
    config: ScenarioConfig,
    round: Option<Round>,
}

impl Episode {
    /// The next table state of an isolated round (a fresh placement per try), or None when its
    /// tries are spent.
    fn next_isolated(&self, r: &mut Round) -> simgrasp::Result<Option<LoadedScene>> {
        while r.next_try < self.config.attempts {
            let k = r.next_try;
            r.next_try += 1;
            let mut rng = substream(r.seed, &[3, k as u64 + 1]);
            let (state, _) = simgrasp::runs::bench::table_state(
                &self.library,
                &r.template,
                self.config.scenario,
                &r.members,
                &mut rng,
            )?;
            if !state.scene.objects.is_empty() {
                return Ok(Some(state));
            }
        }
        Ok(None)
    }

    fn observe(&self, py: Python<'_>) -> PyResult<Option<crate::scene::Observation>> {
        let Some(table) = (self.round.as_ref()).and_then(|r| r.table.as_ref().or(r.after.as_ref()))
        else {
            return Ok(None);
        };
        let image = py
            .detach(|| simgrasp::sim::capture::render_settled(table))
            .map_err(to_py)?;
        let origin = Origin::of_view(self.config.view, self.config.seed);
        Ok(Some(crate::scene::Observation::new(py, image, origin)?))
    }
}

#[pymethods]
impl Episode {
    /// Rounds of `scenario` ("isolated", "packed", "pile") on the object library `objects`, as
    /// `bench` plays them with bench seed `seed`.
    #[new]
    #[pyo3(signature = (scenario, objects, seed=0, view="top", gripper=None))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        objects: std::path::PathBuf,
        seed: u64,
        view: &str,
        gripper: Option<&str>,
    ) -> PyResult<Self> {
        let (config, library, gripper) =
            crate::runs::scenario_setup(py, scenario, seed, view, None, &objects, gripper)?;
        Ok(Self {
            library,
            gripper,
            config,
            round: None,
        })
    }

    /// Starts round `round` with bench seed `seed` (None: the episode's): its objects placed
    /// and settled, and what the camera sees.
    #[pyo3(signature = (round, seed=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        round: usize,
        seed: Option<u64>,
    ) -> PyResult<crate::scene::Observation> {
        if let Some(s) = seed {
            self.config.seed = s;
        }
        let config = &self.config;
        let library = &self.library;
        let members = simgrasp::runs::bench::round_members(library, config, round);
        let round_seed = simgrasp::runs::bench::round_seed(config.seed, config.scenario, round);
        let name = format!("{}_round_{round}", config.scenario.as_str());
        let mut state = py
            .detach(|| -> simgrasp::Result<Round> {
                let template =
                    simgrasp::runs::bench::bench_scene(library, config, &name, &members)?;
                let mut r = Round {
                    seed: round_seed,
                    members,
                    template,
                    table: None,
                    after: None,
                    next_try: 0,
                    attempts: 0,
                    failures_in_a_row: 0,
                    ended: None,
                };
                if config.scenario != Scenario::Isolated {
                    let mut rng = substream(round_seed, &[2]);
                    let (table, _) = simgrasp::runs::bench::table_state(
                        library,
                        &r.template,
                        config.scenario,
                        &r.members,
                        &mut rng,
                    )?;
                    r.table = Some(table);
                }
                Ok(r)
            })
            .map_err(to_py)?;
        if self.config.scenario == Scenario::Isolated {
            state.table = py
                .detach(|| self.next_isolated(&mut state))
                .map_err(to_py)?;
        }
        if state
            .table
            .as_ref()
            .is_none_or(|t| t.scene.objects.is_empty())
        {
            state.ended = Some(match self.config.scenario {
                Scenario::Isolated => RoundEnd::AttemptsDone,
                _ => RoundEnd::Cleared,
            });
            state.table = None;
        }
        self.round = Some(state);
        self.observe(py)?
            .ok_or_else(|| crate::errors::Error::new_err("the round placed no object on the table"))
    }

    /// One attempt with the rectangle `action` (x_px, y_px, angle_rad, opening_px, plate_px):
    /// (success, the attempt's record, whether the round is over, the next observation: at the
    /// end, the table as the attempt left it).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        bool,
        Bound<'py, PyAny>,
        bool,
        Option<crate::scene::Observation>,
    )> {
        let rect = convert::rectangles(
            &pyo3::types::PyList::new(py, [action])?.into_any(),
            "action",
        )?[0];
        let mut round = self
            .round
            .take()
            .ok_or_else(|| bad("step", "call reset() first"))?;
        let Some(table) = round.table.take() else {
            self.round = Some(round);
            return Err(bad("step", "the round is over: call reset()"));
        };
        type Stepped = (AttemptRecord, Option<LoadedScene>, LoadedScene);
        let result = py.detach(|| -> simgrasp::Result<Stepped> {
            let (record, next) = simgrasp::runs::bench::attempt(
                &table,
                &self.gripper,
                &Action(rect),
                &self.config,
                None,
            )?;
            let after = next.clone().unwrap_or_else(|| table.clone());
            round.attempts += 1;
            round.failures_in_a_row = if record.success {
                0
            } else {
                round.failures_in_a_row + 1
            };
            let next = match self.config.scenario {
                Scenario::Isolated => {
                    let next = self.next_isolated(&mut round)?;
                    if next.is_none() {
                        round.ended = Some(RoundEnd::AttemptsDone);
                    }
                    next
                }
                _ => {
                    let next = next.unwrap_or(table);
                    if next.scene.objects.is_empty() {
                        round.ended = Some(RoundEnd::Cleared);
                        None
                    } else if round.failures_in_a_row >= self.config.max_consecutive_failures {
                        round.ended = Some(RoundEnd::FailureLimit);
                        None
                    } else {
                        Some(next)
                    }
                }
            };
            Ok((record, next, after))
        });
        let (record, next, after) = match result {
            Ok(r) => r,
            Err(e) => {
                self.round = None;
                return Err(to_py(e));
            }
        };
        round.table = next;
        round.after = Some(after);
        let done = round.ended.is_some();
        self.round = Some(round);
        let info = convert::to_python(py, &record)?;
        Ok((record.success, info, done, self.observe(py)?))
    }

    /// How the round ended ("cleared", "failure_limit", "attempts_done"), or None while it goes on.
    #[getter]
    fn ended<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.round.as_ref().and_then(|r| r.ended) {
            Some(e) => Ok(Some(convert::to_python(py, &e)?)),
            None => Ok(None),
        }
    }

    /// Objects on the table now.
    #[getter]
    fn objects_on_table(&self) -> usize {
        (self.round.as_ref())
            .and_then(|r| r.table.as_ref())
            .map_or(0, |t| t.scene.objects.len())
    }

    /// The gripper dict (as `Scene.gripper`).
    #[getter]
    fn gripper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let geometry = self.gripper.geometry();
        let limits =
            simgrasp::grasp::GraspLimits::new(&geometry, self.config.projection.opening_margin_m);
        convert::gripper_dict(
            py,
            &self.gripper.name,
            &self.library.gripper_urdf,
            &geometry,
            &limits,
        )
    }

    /// The camera image size (width, height) of the scenario's view.
    #[getter]
    fn image_size(&self) -> PyResult<(u32, u32)> {
        let scene = simgrasp::runs::bench::bench_scene(&self.library, &self.config, "size", &[0])
            .map_err(to_py)?;
        let k = scene.camera.intrinsics;
        Ok((k.width, k.height))
    }
}
