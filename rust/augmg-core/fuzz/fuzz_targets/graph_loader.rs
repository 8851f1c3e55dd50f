//! Saved motion graphs from arbitrary bytes, with the container checksum made right again:
//! each loads with an error, or walks and rates its transitions without a panic.
#![no_main]

use augmg_core::graph::{MotionGraph, WalkOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut file = data.to_vec();
    augmg_core_fuzz::reseal(&mut file);
    if let Ok(graph) = MotionGraph::from_bytes(&file, "fuzz.augmg") {
        let options = WalkOptions::default();
        let _ = graph.random_walk(1.0, 1, &options);
        if let Some(label) = graph.database().label_names().first() {
            let _ = graph.walk(&[(label.to_string(), 1.0)], &options, 1);
        }
        let _ = graph.transition_quality();
    }
});
