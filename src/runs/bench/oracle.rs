//! The bench's ceiling (`bench --ceiling N`): what can be lifted at all on the bench's own
//! placements. Each attempt's table state, reached as a bench round reaches it, is searched with up
//! to N candidate rectangles (those `synth` and `ceiling` draw: antipodal pairs, rim and wall
//! pinches, random ones; [`crate::grasp::candidates`]), each projected and tried in physics from
//! the same settled table, until one lifts exactly one object. That one is the attempt, and the
//! round goes on from the table it left. When none lifts, nothing is executed: the table stays as
//! it was, and the round ends at its failure limit. Every predictor's rate is read beside it.

use super::ScenarioConfig;
use crate::grasp::candidates::{CandidateConfig, search_order};
use crate::grasp::{Grasp5, Projection, project};
use crate::gripper::GripperModel;
use crate::perception::rgbd::Rgbd;
use crate::predict::Predictor;
use crate::scene::LoadedScene;
use crate::sim::{TargetRule, Trial};
use crate::util::error::{Error, Result};

/// The search as the predictor a ceiling run records: it names the run (`ceiling`) and its
/// candidates per attempt; it proposes nothing itself (the round searches instead).
pub struct CeilingSearch(pub usize);

impl Predictor for CeilingSearch {
    fn name(&self) -> &str {
        "ceiling"
    }

    fn fingerprint(&self) -> String {
        format!("ceiling:candidates-{}", self.0)
    }

    fn predict(&self, _: &Rgbd) -> Result<Vec<Grasp5>> {
        Err(Error::invalid(
            "ceiling",
            "the ceiling search tries candidates in physics; it proposes no rectangles on its own",
        ))
    }
}

/// What a search found: the candidate that lifted exactly one object (its rectangle, kind, pose,
/// opening and clutter trial), and how many were drawn, tried in physics and refused.
pub struct Search {
    /// The lifting candidate, if any.
    pub found: Option<Found>,
    /// Candidates drawn.
    pub drawn: usize,
    /// Candidates tried in physics (the lifting one included).
    pub tried: usize,
    /// Candidates the projection refused.
    pub refused: usize,
}

/// The candidate that lifted.
pub struct Found {
    /// Its rectangle.
    pub rectangle: Grasp5,
    /// Its kind (antipodal, pinch, random).
    pub kind: crate::grasp::candidates::CandidateKind,
    /// What the projection made of it.
    pub projected: crate::grasp::ProjectedGrasp,
    /// Its trial.
    pub trial: crate::sim::ClutterTrial,
}

/// Searches the settled `state` with up to `count` candidates drawn from `seed` (see the module
/// docs).
pub fn search(
    state: &LoadedScene,
    gripper: &GripperModel,
    config: &ScenarioConfig,
    count: usize,
    seed: u64,
) -> Result<Search> {
    let rgbd = crate::sim::capture::render_settled(state)?;
    let geometry = gripper.geometry();
    let generator = CandidateConfig {
        pad_width_m: geometry.pad_width_m(),
        ..CandidateConfig::default()
    };
    let list = search_order(&rgbd, state.scene.table.height_m, count, &generator, seed);
    let trial = Trial::new(state, gripper).with_target(TargetRule::Grasped);
    let mut out = Search {
        found: None,
        drawn: list.len(),
        tried: 0,
        refused: 0,
    };
    for c in list {
        match project(&c.rect, &rgbd, &geometry, &config.projection)? {
            Projection::Grasp(g) => {
                out.tried += 1;
                let run = trial.run_in_clutter(&g.pose, None)?;
                if run.result.success {
                    out.found = Some(Found {
                        rectangle: c.rect,
                        kind: c.kind,
                        projected: g,
                        trial: run,
                    });
                    return Ok(out);
                }
            }
            Projection::Rejected(_) => out.refused += 1,
        }
    }
    Ok(out)
}
