//! What the README's headline claim rests on: the default model's weights are the ones its card
//! names (the CI batches gate the claim itself: docs/batch.md#claims).

use std::path::Path;

/// The card's `weights HASH` line in the default model's section of models/README.md is the hash
/// of the committed `checkpoint.safetensors` (the FNV-1a the predictor's fingerprint carries).
#[test]
fn the_default_models_weights_are_the_ones_its_card_names() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let card = std::fs::read_to_string(root.join("models/README.md")).unwrap();
    let section = card
        .split("\n## ")
        .find(|s| s.starts_with("`ggcnn-rgbd-synth/` (the default"))
        .expect("the default model's section");
    let named: Vec<&str> = section
        .split('`')
        .filter_map(|s| s.strip_prefix("weights "))
        .collect();
    assert_eq!(
        named.len(),
        1,
        "one `weights HASH` in the section: {named:?}"
    );
    let file = root.join("models/ggcnn-rgbd-synth/checkpoint.safetensors");
    let hash = simgrasp::util::fsutil::file_hash(&file).unwrap();
    assert_eq!(hash, named[0], "{} against the card", file.display());
}
