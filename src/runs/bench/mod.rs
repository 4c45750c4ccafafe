//! The field's benchmark scenarios (`simgrasp bench`), after the PyBullet UR5 benchmark for planar
//! grasp detectors (see docs/bench.md): **isolated** (each object alone, `attempts` tries from
//! fresh random poses), **packed** (objects stood on a tight grid) and **pile** (objects dropped
//! into a heap), the last two cleared attempt by attempt until the table is clear or too many
//! attempts in a row failed. An attempt succeeds when exactly one object is lifted and held; two
//! at once is its own outcome (`double_pick`), a failure.
//!
//! Objects come from a generated library (`simgrasp objects`). Every random choice derives from
//! the bench seed, the scenario and the round's index, so a round is the same bits in any run,
//! shard or thread count.

mod exact;
mod files;
pub mod oracle;
mod place;
mod protocol;
mod report;
mod results;
mod round;

pub use exact::BenchAttempt;
pub use files::{Baseline, BenchReportFiles, is_bench_results};
pub use oracle::CeilingSearch;
pub use place::{
    ISOLATED_RADIUS_M, LibraryObject, ObjectLibrary, PACKED_GAP_M, PILE_DROP_M, PILE_REGION_M,
    STATE_SETTLE_S, isolated_poses, packed_poses, pile_poses, pose_spec, random_rotation, settle,
    with_objects,
};
pub use protocol::{BenchTrial, Protocol, ProtocolRules, RuleOverrides, SCALE_STEP, scale_from};
pub use report::{GateCheck, GroupRow, Rate, ScenarioGate, ScenarioReport, gate};
pub use results::{
    MergedRounds, Outputs, RoundRecord, ScenarioSettings, merge_results, plan, run_scenario,
    settings,
};
pub use round::{
    AttemptRecord, Pictures, RoundEnd, RoundOutcome, attempt, bench_scene, ceiling_attempt,
    clear_table, round_members, round_seed, run_round, table_state,
};

use crate::grasp::ProjectionConfig;
use crate::scene::View;
use serde::{Deserialize, Serialize};

/// Packed and pile rounds when `--rounds` is not given.
pub const DEFAULT_ROUNDS: usize = 10;

/// A benchmark scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    /// Each object alone on the table, --attempts tries from fresh random poses.
    Isolated,
    /// --objects-per-round objects stood upright on a tight grid, cleared attempt by attempt.
    Packed,
    /// --objects-per-round objects dropped into a heap, cleared attempt by attempt.
    Pile,
}

impl Scenario {
    /// The lowercase name.
    pub fn as_str(self) -> &'static str {
        match self {
            Scenario::Isolated => "isolated",
            Scenario::Packed => "packed",
            Scenario::Pile => "pile",
        }
    }
}

/// Settings of a scenario run.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioConfig {
    /// The scenario.
    pub scenario: Scenario,
    /// Rounds (isolated: objects, default all of the library; else default [`DEFAULT_ROUNDS`]).
    pub rounds: Option<usize>,
    /// Objects per packed or pile round (default 5).
    pub objects_per_round: usize,
    /// Tries per object, isolated (default 3).
    pub attempts: usize,
    /// Failed attempts in a row that end a packed or pile round (default 3).
    pub max_consecutive_failures: usize,
    /// The bench seed (default 0).
    pub seed: u64,
    /// The view the table is rendered from (default `top`).
    pub view: View,
    /// How rectangles become gripper poses.
    pub projection: ProjectionConfig,
    /// The benchmark rules the settings below (and the ones above) were taken from (recorded
    /// with the results; default `simgrasp`).
    pub protocol: Protocol,
    /// The success rule, approach-contact rule and lift of every attempt (default: a scene's
    /// defaults).
    pub trial: BenchTrial,
    /// The camera of the view the tables are seen from, instead of the library's (default none).
    pub camera: Option<crate::scene::CameraSpec>,
    /// The range each placed object's scale is drawn from per round, on the [`SCALE_STEP`] grid
    /// (default (1, 1): the library's sizes; the mass scales with the volume).
    pub object_scale: (f64, f64),
    /// Every object's friction coefficient instead of the library's (default none).
    pub friction: Option<f64>,
    /// How many of the predictor's rectangles an attempt may look at, best first: the first of
    /// them the projection accepts is tried (default [`DEFAULT_SCREEN`], the same for every
    /// predictor, so none can hand the projection hundreds to choose among).
    pub screen: usize,
    /// Instead of the predictor, each attempt searches up to this many candidate rectangles in
    /// physics for one that lifts (`--ceiling N`, [`oracle`]; default none).
    pub ceiling: Option<usize>,
}

/// How many rectangles a bench attempt screens by default: the closed loop's `--screen` default.
pub const DEFAULT_SCREEN: usize = 5;

impl Default for ScenarioConfig {
    fn default() -> Self {
        Self {
            scenario: Scenario::Isolated,
            rounds: None,
            objects_per_round: 5,
            attempts: 3,
            max_consecutive_failures: 3,
            seed: 0,
            view: View::Top,
            projection: ProjectionConfig::default(),
            protocol: Protocol::Simgrasp,
            trial: BenchTrial::default(),
            camera: None,
            object_scale: (1.0, 1.0),
            friction: None,
            screen: DEFAULT_SCREEN,
            ceiling: None,
        }
    }
}
