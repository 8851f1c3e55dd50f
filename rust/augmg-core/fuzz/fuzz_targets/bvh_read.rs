//! Fuzzes the BVH reader: any bytes must give a Motion or an error, never a panic, and a
//! Motion it accepts must survive writing and reading back.
#![no_main]

use augmg_core::motion::{bvh_string, parse_bvh};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(motion) = parse_bvh(data, "fuzz.bvh") {
        let _ = motion.world_positions();
        let text = bvh_string(&motion);
        let back =
            parse_bvh(text.as_bytes(), "fuzz-rewritten.bvh").expect("written BVH reads back");
        assert_eq!(back.frame_count(), motion.frame_count());
        assert_eq!(back.joint_count(), motion.joint_count());
    }
});
