//! One round of a scenario: put its objects on the table, then attempt after attempt render the
//! table as it is, take the predictor's best rectangle that the projection accepts (a refused
//! one moves nothing; none accepted is a failed attempt) and try it in the physics
//! ([`TargetRule::Grasped`]: about whichever object the fingers close on). What rose with the
//! gripper goes to the bin, what fell off the table is gone, and the rest stay where the attempt
//! left them (settled again) for the next attempt.
//!
//! Packed and pile rounds go on until the table is clear or `max_consecutive_failures` attempts
//! in a row failed. An isolated round is one object: `attempts` independent tries, each from a
//! fresh placement.

use super::place::{
    ObjectLibrary, isolated_poses, off_table, packed_poses, pile_poses, settle, with_objects,
};
use super::{Scenario, ScenarioConfig};
use crate::grasp::outcome::OutcomeKind;
use crate::grasp::{Grasp5, GraspLimits, OpeningFigures, Pose7, Projection, Rejection, project};
use crate::gripper::GripperModel;
use crate::predict::Predictor;
use crate::scene::LoadedScene;
use crate::sim::{TargetRule, Trial};
use crate::util::error::Result;
use crate::util::rng::{derive_seed, substream, tags};
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

/// One attempt of a round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttemptRecord {
    /// Objects on the table before it.
    pub objects_on_table: usize,
    /// What happened.
    pub outcome: OutcomeKind,
    /// Exactly one object lifted and held.
    pub success: bool,
    /// The object the fingers closed on, if any.
    pub target: Option<String>,
    /// The objects that rose with the gripper (removed to the bin).
    pub lifted: Vec<String>,
    /// The objects that ended off the table (removed, not cleared).
    pub fell_off: Vec<String>,
    /// Why, in words.
    pub reason: String,
    /// The rectangle tried: the best the projection accepted (none accepted: the best one).
    pub rectangle: Option<Grasp5>,
    /// The pose it projected to, if one projected.
    pub grasp: Option<Pose7>,
    /// Rectangles the projection refused before the one tried (all of them when none projected).
    #[serde(default)]
    pub refused: usize,
    /// When none projected: why the best was refused (the outcome says what it counts as).
    pub rejection: Option<Rejection>,
    /// The predicted width, the commanded opening and the object's width of the rectangle tried
    /// (none projected: of the best), when it reached the grasp plane (absent in records written
    /// before 2026-12-23).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening: Option<OpeningFigures>,
}

impl AttemptRecord {
    /// An attempt on a table of `objects_on_table` objects before anything is chosen: no grasp.
    fn before(objects_on_table: usize) -> Self {
        Self {
            objects_on_table,
            outcome: OutcomeKind::NoGrasp,
            success: false,
            target: None,
            lifted: Vec::new(),
            fell_off: Vec::new(),
            reason: "the predictor proposed no grasp".into(),
            rectangle: None,
            grasp: None,
            refused: 0,
            rejection: None,
            opening: None,
        }
    }
}

/// How a round ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoundEnd {
    /// Nothing left on the table.
    Cleared,
    /// `max_consecutive_failures` failed attempts in a row.
    FailureLimit,
    /// Isolated: every attempt made.
    AttemptsDone,
}

/// What a round did: the objects placed and every attempt, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundOutcome {
    /// The library objects placed, by name.
    pub objects: Vec<String>,
    /// Their kinds, in the same order.
    pub kinds: Vec<String>,
    /// Objects that ended off the table while being placed (isolated: once per try), before any
    /// attempt.
    pub fell_off_placing: Vec<String>,
    /// The attempts.
    pub attempts: Vec<AttemptRecord>,
    /// How it ended.
    pub ended: RoundEnd,
}

/// The seed of round `round` of `scenario` under the bench seed.
pub fn round_seed(seed: u64, scenario: Scenario, round: usize) -> u64 {
    derive_seed(
        seed,
        &[tags::SCENARIO_ROUNDS, scenario as u64 + 1, round as u64 + 1],
    )
}

/// The library objects round `round` places: isolated, object `round`; packed and pile,
/// `objects_per_round` distinct objects drawn from the round's seed.
pub fn round_members(library: &ObjectLibrary, config: &ScenarioConfig, round: usize) -> Vec<usize> {
    if config.scenario == Scenario::Isolated {
        return vec![round % library.objects.len()];
    }
    let mut all: Vec<usize> = (0..library.objects.len()).collect();
    substream(round_seed(config.seed, config.scenario, round), &[1]).shuffle(&mut all);
    all.truncate(config.objects_per_round);
    all
}

/// Where a round's pictures go: `DIR/ROUND_NAME_attempt_K.png`, each attempt's input image with
/// the rectangle tried drawn on it.
#[derive(Debug, Clone, Copy)]
pub struct Pictures<'a> {
    /// The folder.
    pub dir: &'a std::path::Path,
}

/// Runs round `round` (see the module docs), drawing each attempt into `pictures` when given.
pub fn run_round(
    library: &ObjectLibrary,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    config: &ScenarioConfig,
    round: usize,
    pictures: Option<Pictures>,
) -> Result<RoundOutcome> {
    let members = round_members(library, config, round);
    let seed = round_seed(config.seed, config.scenario, round);
    let varied;
    let library = if config.object_scale != (1.0, 1.0) || config.friction.is_some() {
        let mut rng = substream(seed, &[4]);
        let scales: Vec<(usize, f64)> = members
            .iter()
            .map(|&m| (m, super::scale_from(config.object_scale, rng.unit_f64())))
            .collect();
        varied = library.varied(&scales, config.friction);
        &varied
    } else {
        library
    };
    let name = format!("{}_round_{round}", config.scenario.as_str());
    let names = members
        .iter()
        .map(|&m| library.objects[m].meta.name.clone())
        .collect();
    let kinds = members
        .iter()
        .map(|&m| library.objects[m].meta.kind.as_str().to_string())
        .collect();
    let template = bench_scene(library, config, &name, &members)?;
    let mut attempts = Vec::new();
    let mut fell_off_placing = Vec::new();
    // Attempt `k` (0-based) on a settled table: the predictor's, or the ceiling's search.
    let try_once = |state: &LoadedScene, k: usize| match config.ceiling {
        Some(n) => ceiling_attempt(
            state,
            gripper,
            config,
            n,
            derive_seed(seed, &[5, k as u64 + 1]),
        ),
        None => {
            let picture = pictures.map(|p| p.dir.join(format!("{name}_attempt_{k}.png")));
            attempt(state, gripper, predictor, config, picture.as_deref())
        }
    };
    let ended = match config.scenario {
        Scenario::Isolated => {
            for k in 0..config.attempts {
                let mut rng = substream(seed, &[3, k as u64 + 1]);
                let (state, fell) =
                    table_state(library, &template, config.scenario, &members, &mut rng)?;
                fell_off_placing.extend(fell);
                if state.scene.objects.is_empty() {
                    continue;
                }
                attempts.push(try_once(&state, k)?.0);
            }
            RoundEnd::AttemptsDone
        }
        Scenario::Packed | Scenario::Pile => {
            let mut rng = substream(seed, &[2]);
            let (state, fell) =
                table_state(library, &template, config.scenario, &members, &mut rng)?;
            fell_off_placing.extend(fell);
            clear_table(
                state,
                |s: &LoadedScene| s.scene.objects.len(),
                config.max_consecutive_failures,
                &mut attempts,
                try_once,
            )?
        }
    };
    Ok(RoundOutcome {
        objects: names,
        kinds,
        fell_off_placing,
        attempts,
        ended,
    })
}

/// The scene a round draws its table states from: `members` in the library's scene, with the
/// configuration's trial settings and, when it names one, its camera for the view.
pub fn bench_scene(
    library: &ObjectLibrary,
    config: &ScenarioConfig,
    name: &str,
    members: &[usize],
) -> Result<LoadedScene> {
    let mut scene = library.scene(
        name,
        members,
        &vec![Isometry3::identity(); members.len()],
        config.view,
    )?;
    config.trial.apply(&mut scene.scene.trial);
    if let Some(camera) = &config.camera {
        let mut spec = scene.scene.clone();
        spec.cameras.insert(config.view, camera.clone());
        scene = scene.restyled(spec)?;
    }
    Ok(scene)
}

/// The clearing loop of packed and pile rounds, from the settled `state`: while objects remain
/// and fewer than `max_consecutive_failures` attempts in a row failed, `try_once(state, k)`
/// makes attempt `k` (0-based) and gives the state after it (none: unchanged).
pub fn clear_table<S>(
    mut state: S,
    objects_on: impl Fn(&S) -> usize,
    max_consecutive_failures: usize,
    attempts: &mut Vec<AttemptRecord>,
    mut try_once: impl FnMut(&S, usize) -> Result<(AttemptRecord, Option<S>)>,
) -> Result<RoundEnd> {
    let mut failures_in_a_row = 0;
    loop {
        if objects_on(&state) == 0 {
            return Ok(RoundEnd::Cleared);
        }
        if failures_in_a_row >= max_consecutive_failures {
            return Ok(RoundEnd::FailureLimit);
        }
        let (record, next) = try_once(&state, attempts.len())?;
        failures_in_a_row = if record.success {
            0
        } else {
            failures_in_a_row + 1
        };
        attempts.push(record);
        if let Some(next) = next {
            state = next;
        }
    }
}

/// The objects of `template` (the library objects `members`, in order) put on the table as
/// `scenario` does it, from `rng`, and settled: the state, and the names of objects that ended off
/// the table (left out of it).
pub fn table_state(
    library: &ObjectLibrary,
    template: &LoadedScene,
    scenario: Scenario,
    members: &[usize],
    rng: &mut crate::util::rng::SplitMix64,
) -> Result<(LoadedScene, Vec<String>)> {
    let poses = match scenario {
        Scenario::Isolated => isolated_poses(library, members[0], rng),
        Scenario::Packed => packed_poses(library, members, rng),
        Scenario::Pile => pile_poses(library, template, members, rng)?,
    };
    let all: Vec<usize> = (0..poses.len()).collect();
    settled(&with_objects(template, &all, &poses))
}

/// `state` settled, without what ended off the table (their names returned).
fn settled(state: &LoadedScene) -> Result<(LoadedScene, Vec<String>)> {
    if state.scene.objects.is_empty() {
        return Ok((state.clone(), Vec::new()));
    }
    let poses = settle(state)?;
    let mut keep = Vec::new();
    let mut kept = Vec::new();
    let mut fell = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        if off_table(state, pose) {
            fell.push(state.scene.objects[i].name.clone());
        } else {
            keep.push(i);
            kept.push(*pose);
        }
    }
    Ok((with_objects(state, &keep, &kept), fell))
}

/// One attempt on the settled `state`: its record, and the next state (the lifted and fallen
/// objects removed, the rest settled where the attempt left them) when the physics ran. With
/// `picture`, the input image with the rectangle tried is written there.
pub fn attempt(
    state: &LoadedScene,
    gripper: &GripperModel,
    predictor: &dyn Predictor,
    config: &ScenarioConfig,
    picture: Option<&std::path::Path>,
) -> Result<(AttemptRecord, Option<LoadedScene>)> {
    let mut record = AttemptRecord::before(state.scene.objects.len());
    let rgbd = crate::sim::capture::render_settled(state)?;
    let geometry = gripper.geometry();
    let limits = GraspLimits::new(&geometry, config.projection.opening_margin_m);
    let rectangles = predictor.predict_for(&rgbd, &limits)?;
    let chosen = first_accepted(&rectangles, &rgbd, &geometry, config, &mut record)?;
    if let Some(path) = picture {
        let drawn: Vec<Grasp5> = chosen.map(|(r, ..)| r).into_iter().collect();
        let drawn = crate::grasp::overlay::overlay(&rgbd.rgb, &[], &[], &drawn, 1);
        crate::util::fsutil::write_png(path, &drawn)?;
    }
    let Some((rectangle, grasp, opening)) = chosen else {
        return Ok((record, None));
    };
    record.rectangle = Some(rectangle);
    record.rejection = None;
    record.opening = Some(opening);
    record.grasp = Some(grasp);
    let trial = Trial::new(state, gripper)
        .with_target(TargetRule::Grasped)
        .run_in_clutter(&grasp, None)?;
    let next = after_trial(state, &trial, &mut record)?;
    Ok((record, Some(next)))
}

/// One attempt of the bench's ceiling on the settled `state` ([`super::oracle`]): the candidate
/// search from `seed`, up to `count`, recorded as an attempt; and the table the lifting candidate
/// left (None: none lifted, nothing executed).
pub fn ceiling_attempt(
    state: &LoadedScene,
    gripper: &GripperModel,
    config: &ScenarioConfig,
    count: usize,
    seed: u64,
) -> Result<(AttemptRecord, Option<LoadedScene>)> {
    let mut record = AttemptRecord::before(state.scene.objects.len());
    let search = super::oracle::search(state, gripper, config, count, seed)?;
    record.refused = search.refused;
    let Some(found) = search.found else {
        record.reason = format!(
            "none of {} candidates lifted exactly one object ({} tried in physics, {} refused by the projection)",
            search.drawn, search.tried, search.refused
        );
        return Ok((record, None));
    };
    record.rectangle = Some(found.rectangle);
    record.grasp = Some(found.projected.pose);
    record.opening = Some(found.projected.opening);
    let next = after_trial(state, &found.trial, &mut record)?;
    record.reason = format!(
        "candidate {} tried ({}) of {}: {}",
        search.tried,
        found.kind.as_str(),
        search.drawn,
        record.reason
    );
    Ok((record, Some(next)))
}

/// What `trial` (of the grasp in `record`) did, written into `record`, and the table it left: the
/// lifted and fallen objects removed, the rest settled where they came to rest.
fn after_trial(
    state: &LoadedScene,
    trial: &crate::sim::ClutterTrial,
    record: &mut AttemptRecord,
) -> Result<LoadedScene> {
    let names: Vec<String> = state.scene.objects.iter().map(|o| o.name.clone()).collect();
    record.outcome = trial.result.outcome;
    record.success = trial.result.success;
    record.reason = trial.result.reason.clone();
    record.target = trial.target.map(|i| names[i].clone());
    record.lifted = trial.lifted.iter().map(|&i| names[i].clone()).collect();
    let (keep, poses) = left_on_table(state, trial, &names, record);
    let (next, fell) = settled(&with_objects(state, &keep, &poses))?;
    record.fell_off.extend(fell);
    Ok(next)
}

/// The best rectangle the projection accepts among the predictor's best `config.screen`, with its
/// pose and opening: a refused one costs no motion (the landing check refuses fingers that would
/// come down on something), so the attempt takes the next. The refusals are counted in `record`,
/// the best of them kept as its reason.
fn first_accepted(
    rectangles: &[Grasp5],
    rgbd: &crate::perception::rgbd::Rgbd,
    geometry: &crate::grasp::GripperGeometry,
    config: &ScenarioConfig,
    record: &mut AttemptRecord,
) -> Result<Option<(Grasp5, crate::grasp::Pose7, crate::grasp::OpeningFigures)>> {
    let screened = &rectangles[..rectangles.len().min(config.screen.max(1))];
    for rectangle in screened {
        match project(rectangle, rgbd, geometry, &config.projection)? {
            Projection::Grasp(g) => return Ok(Some((*rectangle, g.pose, g.opening))),
            Projection::Rejected(r) => {
                record.refused += 1;
                if record.rejection.is_none() {
                    record.rectangle = Some(*rectangle);
                    record.outcome = r.kind.into();
                    record.reason = format!(
                        "the projection refused the best {} of {} rectangles; the best: {}",
                        screened.len(),
                        rectangles.len(),
                        r.reason
                    );
                    record.opening = r.opening;
                    record.rejection = Some(r);
                }
            }
        }
    }
    Ok(None)
}

/// The objects a trial left on the table (not lifted, not fallen off): their indices and final
/// poses; the fallen ones are named in `record`.
fn left_on_table(
    state: &LoadedScene,
    trial: &crate::sim::ClutterTrial,
    names: &[String],
    record: &mut AttemptRecord,
) -> (Vec<usize>, Vec<nalgebra::Isometry3<f64>>) {
    let mut keep = Vec::new();
    let mut poses = Vec::new();
    for (i, pose) in trial.final_poses.iter().enumerate() {
        if trial.lifted.contains(&i) {
            continue;
        }
        if off_table(state, pose) {
            record.fell_off.push(names[i].clone());
            continue;
        }
        keep.push(i);
        poses.push(*pose);
    }
    (keep, poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scripted attempt on a table of `n` objects: success removes one, anything else none.
    fn scripted(
        success: bool,
    ) -> impl FnMut(&usize, usize) -> Result<(AttemptRecord, Option<usize>)> {
        move |n, _| {
            let record = AttemptRecord {
                objects_on_table: *n,
                outcome: if success {
                    OutcomeKind::Success
                } else {
                    OutcomeKind::Missed
                },
                success,
                target: None,
                lifted: Vec::new(),
                fell_off: Vec::new(),
                reason: String::new(),
                rectangle: None,
                grasp: None,
                refused: 0,
                rejection: None,
                opening: None,
            };
            Ok((record, success.then(|| n - 1)))
        }
    }

    #[test]
    fn always_succeeding_clears_n_objects_in_n_attempts() {
        for n in [1, 5, 7] {
            let mut attempts = Vec::new();
            let end = clear_table(n, |s| *s, 3, &mut attempts, scripted(true)).unwrap();
            assert_eq!(end, RoundEnd::Cleared);
            assert_eq!(attempts.len(), n);
            let seen: Vec<usize> = attempts.iter().map(|a| a.objects_on_table).collect();
            assert_eq!(seen, (1..=n).rev().collect::<Vec<_>>());
        }
    }

    #[test]
    fn always_missing_stops_at_the_failure_limit() {
        for limit in [1, 3, 4] {
            let mut attempts = Vec::new();
            let end = clear_table(5, |s| *s, limit, &mut attempts, scripted(false)).unwrap();
            assert_eq!(end, RoundEnd::FailureLimit);
            assert_eq!(attempts.len(), limit);
        }
    }

    #[test]
    fn a_success_resets_the_count_of_failures_in_a_row() {
        // Fail, fail, succeed, fail, fail, fail with a limit of 3: six attempts, four left.
        let script = [false, false, true, false, false, false, true];
        let mut attempts = Vec::new();
        let end = clear_table(
            5,
            |s| *s,
            3,
            &mut attempts,
            |n, k| scripted(script[k])(n, k),
        )
        .unwrap();
        assert_eq!(end, RoundEnd::FailureLimit);
        assert_eq!(attempts.len(), 6);
        assert_eq!(attempts.last().unwrap().objects_on_table, 4);
    }
}
