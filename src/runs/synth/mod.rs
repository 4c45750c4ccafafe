//! Physics-labelled grasp data: randomised scenes of the library, rendered, with candidate
//! rectangles each tried in simulation and written in the Cornell layout (`simgrasp synth`), in
//! one process or in shards joined by [`merge_synth`].

mod domain;
mod merge;
mod randomise;
mod run;

pub use domain::{CameraModel, DrawnDomain, Randomisation, randomise_scene, randomise_sensor};
pub use merge::{SynthMerge, merge_synth};
pub use randomise::randomised_scene;
pub use run::{
    DomainScene, FIRST_ID, KindCount, LabelledImage, Labelling, MAX_DRAWS, SceneSource,
    SynthConfig, SynthObjects, SynthRecord, SynthSummary, as_written, domain_seed, draw_seed,
    image_domain, image_location, image_scene, label_draw, objects_scene, randomised_domain,
    read_manifest, read_settings, run_synth, run_synth_from, sensor_seed,
};
