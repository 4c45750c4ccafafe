//! Physics-labelled grasp data: randomised scenes of the library, rendered, with candidate
//! rectangles each tried in simulation and written in the Cornell layout (`simgrasp synth`), in
//! one process or in shards joined by [`merge_synth`].

mod domain;
mod labelling;
mod merge;
mod randomise;
mod run;
mod settings;

pub use domain::{CameraModel, DrawnDomain, Randomisation, randomise_scene, randomise_sensor};
pub use labelling::{
    DomainScene, Labelling, as_written, domain_seed, draw_seed, image_domain, image_location,
    image_scene, label_draw, randomised_domain, sensor_seed,
};
pub use merge::{SynthMerge, merge_synth};
pub use randomise::randomised_scene;
pub use run::{SynthSummary, run_synth, run_synth_from, run_synth_on_objects};
pub use settings::{
    FIRST_ID, KindCount, LabelledImage, MAX_DRAWS, SceneSource, SynthConfig, SynthObjects,
    SynthRecord, objects_scene, read_manifest, read_settings,
};
