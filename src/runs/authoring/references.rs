//! `simgrasp scene ceiling-refs`: reference grasps for a scene nobody wrote poses for. The scene's
//! settled image (its `top` view, unperturbed) gives candidate rectangles (as `ceiling` makes
//! them); each goes through the projection and a trial, in the ceiling's order, until one lifts.
//! The lifting grasp becomes `ceiling_lift` (expected `Success`) and the first candidate that
//! failed otherwise than by unstable physics becomes `ceiling_<outcome>`; when every candidate
//! tried lifted, the failing one is the lifting grasp moved 15 cm sideways (a miss). Both are
//! re-run as the file will write them (rounded to a micrometre) and kept only when they do what
//! they are said to do, so the scene's regression suite passes as written.

use super::text::{ReferenceText, insert_field, references_field};
use crate::grasp::candidates::{CandidateConfig, search_order};
use crate::grasp::outcome::OutcomeKind;
use crate::grasp::{Pose7, Projection, ProjectionConfig, project};
use crate::gripper::GripperModel;
use crate::scene::LoadedScene;
use crate::sim::Trial;
use crate::sim::capture::render_settled;
use crate::util::error::{Error, Result};
use nalgebra::Vector3;

/// A grasp as a scene file writes it, read back (micrometre, microradian rounding).
fn written(name: &str, expected: OutcomeKind, pose: &Pose7) -> ReferenceText {
    let round = super::text::rounded;
    let t = pose.position_m;
    let (r, p, y) = pose.orientation.euler_angles();
    ReferenceText {
        name: name.to_string(),
        expected,
        position_m: [round(t.x), round(t.y), round(t.z)],
        rpy_rad: [round(r), round(p), round(y)],
        opening_m: round(pose.opening_m),
    }
}

fn pose_of(r: &ReferenceText) -> Pose7 {
    let [x, y, z] = r.position_m;
    let [ro, pi, ya] = r.rpy_rad;
    Pose7::new(
        Vector3::new(x, y, z),
        crate::util::frames::rotation_from_rpy(ro, pi, ya),
        r.opening_m,
    )
}

/// A lifting and a failing reference grasp for `scene` (see the module docs), from at most
/// `candidates` rectangles drawn with `seed`.
pub fn ceiling_references(
    scene: &LoadedScene,
    gripper: &GripperModel,
    candidates_max: usize,
    seed: u64,
    projection: &ProjectionConfig,
) -> Result<Vec<ReferenceText>> {
    let rgbd = render_settled(scene)?;
    let geometry = gripper.geometry();
    let generator = CandidateConfig {
        pad_width_m: geometry.pad_width_m(),
        antipodal_share: 0.4,
        pinch_share: 0.4,
        ..CandidateConfig::default()
    };
    let list = search_order(
        &rgbd,
        scene.scene.table.height_m,
        candidates_max,
        &generator,
        seed,
    );
    let trial = Trial::new(scene, gripper);
    let outcome =
        |r: &ReferenceText| -> Result<OutcomeKind> { Ok(trial.run(&pose_of(r), None)?.outcome) };
    let mut lift: Option<ReferenceText> = None;
    let mut fail: Option<ReferenceText> = None;
    for c in &list {
        if lift.is_some() && fail.is_some() {
            break;
        }
        let Projection::Grasp(g) = project(&c.rect, &rgbd, &geometry, projection)? else {
            continue;
        };
        let result = trial.run(&g.pose, None)?;
        if result.success && lift.is_none() {
            let r = written("ceiling_lift", OutcomeKind::Success, &g.pose);
            if outcome(&r)? == OutcomeKind::Success {
                lift = Some(r);
            }
        } else if !result.success
            && result.outcome != OutcomeKind::PhysicsUnstable
            && fail.is_none()
        {
            let name = format!("ceiling_{}", result.outcome.as_str());
            let r = written(&name, result.outcome, &g.pose);
            if outcome(&r)? == result.outcome {
                fail = Some(r);
            }
        }
    }
    let Some(lift) = lift else {
        return Err(Error::invalid(
            "scene",
            format!(
                "{}: none of the {} candidate rectangles tried lifts the object, so there is no lifting reference to write (`simgrasp ceiling` shows what lifts under perturbation)",
                scene.path.display(),
                list.len()
            ),
        ));
    };
    let fail = match fail {
        Some(f) => f,
        None => failing_beside(scene, &lift, &outcome)?,
    };
    Ok(vec![lift, fail])
}

/// When no candidate failed: the lifting reference moved 15 cm aside, which must fail (a failure
/// other than an unstable simulation), named for how it failed.
fn failing_beside(
    scene: &LoadedScene,
    lift: &ReferenceText,
    outcome: &dyn Fn(&ReferenceText) -> Result<OutcomeKind>,
) -> Result<ReferenceText> {
    let mut beside = lift.clone();
    beside.position_m[1] += 0.15;
    let kind = outcome(&beside)?;
    if kind == OutcomeKind::Success || kind == OutcomeKind::PhysicsUnstable {
        return Err(Error::invalid(
            "scene",
            format!(
                "{}: found no failing grasp to write (every candidate lifted, and one 15 cm beside it gave {})",
                scene.path.display(),
                kind.as_str()
            ),
        ));
    }
    Ok(ReferenceText {
        name: format!("ceiling_{}", kind.as_str()),
        expected: kind,
        ..beside
    })
}

/// The scene file's text with `references` added as its `reference_grasps`; an error when the
/// file already has that field (they are not merged: edit it by hand).
pub fn with_references(
    scene: &LoadedScene,
    text: &str,
    references: &[ReferenceText],
) -> Result<String> {
    if !scene.scene.reference_grasps.is_empty() || text.contains("reference_grasps") {
        return Err(Error::field(
            &scene.path,
            "reference_grasps",
            "the scene already has this field: ceiling-refs adds it to scenes without one (remove it, or add grasps by hand)",
        ));
    }
    insert_field(text, &references_field(references)).ok_or_else(|| {
        Error::field(
            &scene.path,
            "Scene",
            "the file does not end with the closing parenthesis of `Scene(...)`",
        )
    })
}

/// `scene ceiling-refs`: finds a lifting and a failing reference grasp for the scene file at
/// `path` ([`ceiling_references`]) and writes them into it in place, after checking that the file
/// as it will be written loads; returns them.
pub fn add_ceiling_references(
    path: &std::path::Path,
    candidates_max: usize,
    seed: u64,
    projection: &ProjectionConfig,
) -> Result<Vec<ReferenceText>> {
    // The scene file itself is the lock (held until the new text replaces it): a second run on
    // it is refused at once instead of both writing and one set of grasps lost.
    let _lock = crate::util::lock::WriteLock::take(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let scene = crate::scene::parse_scene(&text, path)?;
    let gripper = GripperModel::load(&scene.gripper_urdf)?;
    let references = ceiling_references(&scene, &gripper, candidates_max, seed, projection)?;
    let updated = with_references(&scene, &text, &references)?;
    crate::scene::parse_scene(&updated, path)?;
    crate::util::fsutil::write_atomic(path, updated.as_bytes())?;
    Ok(references)
}
