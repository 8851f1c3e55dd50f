//! Saved models (action and pose recognisers, behaviour models) from arbitrary bytes, with
//! the container checksum made right again: each loads with an error or predicts and samples
//! without a panic.
#![no_main]

use augmg_core::behaviour::BehaviourModel;
use augmg_core::features::GrayVideo;
use augmg_core::recognition::{ActionRecognizer, JointTrack, PoseRecognizer, TRACK_JOINTS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut file = data.to_vec();
    augmg_core_fuzz::reseal(&mut file);
    if let Ok(model) = ActionRecognizer::from_bytes(&file) {
        let frames = augmg_core_fuzz::sliding_block(32, 24, 6);
        let video = GrayVideo::new(&frames, 32, 24).expect("a whole video");
        let _ = model.predict(&video);
    }
    if let Ok(model) = PoseRecognizer::from_bytes(&file) {
        let xy = (0..8 * TRACK_JOINTS.len())
            .map(|i| [(i % 7) as f64, (i % 11) as f64])
            .collect();
        let _ = model.predict(&JointTrack::new(xy).expect("a whole track"));
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(model) = BehaviourModel::from_json(text) {
            let _ = model.sample(None, 3.0, 1);
            let _ = model.decode(&model.labels().to_vec());
        }
    }
});
