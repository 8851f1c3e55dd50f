//! Loaders against damaged input: arbitrary bytes and single-byte corruptions of real files
//! must give an error (or a graph that still works), never a panic or a hang.

mod common;

use augmg_core::graph::{BuildOptions, ClipDatabase, FrameLabels, MotionGraph, WalkOptions};
use augmg_core::motion::read_bvh;
use augmg_core::pose::parse_keypoints;
use proptest::prelude::*;
use std::sync::OnceLock;

/// A small saved graph (walk and run cycles), as bytes.
fn saved_graph() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = common::data_dir().join("mocap/deepmimic/bvh");
        let mut db = ClipDatabase::new(30.0).unwrap();
        for name in ["walk", "run"] {
            let m = read_bvh(&dir.join(format!("humanoid3d_{name}.bvh"))).unwrap();
            db.add(&m.looped(2, true).unwrap(), FrameLabels::Whole(name.into()))
                .unwrap();
        }
        let g = MotionGraph::build(db, &BuildOptions::default()).unwrap();
        let path = std::env::temp_dir().join(format!("augmg_fuzz_{}.augmg", std::process::id()));
        g.save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).ok();
        bytes
    })
}

/// Bytes before the body of a saved graph: magic (6), kind length (1), "motion_graph" (12),
/// version (4), CRC-32 (4).
const CONTAINER_HEADER: usize = 27;

fn load_bytes(bytes: &[u8]) -> Result<MotionGraph, augmg_core::graph::GraphError> {
    let path = std::env::temp_dir().join(format!(
        "augmg_fuzz_{}_{:?}.augmg",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&path, bytes).unwrap();
    let out = MotionGraph::load(&path);
    std::fs::remove_file(&path).ok();
    out
}

const OPENPOSE: &str = r#"{"version":1.3,"people":[{"person_id":[-1],"pose_keypoints_2d":[10,20,0.9,30,40,0.8,50,60,0.7]}]}"#;
const COCO: &str = r#"{"images":[{"id":1,"width":640,"height":480}],"annotations":[{"image_id":1,"keypoints":[1,2,2,3,4,1,5,6,0]}]}"#;
const FRAMES: &str = r#"{"normalized":true,"width":100,"height":50,"frames":[{"landmarks":{"nose":[0.5,0.5,0.9]}}]}"#;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn keypoint_json_never_panics(text in "\\PC{0,200}") {
        let _ = parse_keypoints(&text, None, None);
    }

    #[test]
    fn corrupted_keypoint_json_never_panics(doc in 0usize..3, at in 0usize..200, byte in any::<u8>()) {
        let mut bytes = [OPENPOSE, COCO, FRAMES][doc].as_bytes().to_vec();
        let i = at % bytes.len();
        bytes[i] = byte;
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = parse_keypoints(text, None, Some((64, 48)));
        }
    }

    #[test]
    fn arbitrary_graph_files_are_refused(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut file = b"AUGMGGRF".to_vec();
        file.extend_from_slice(&2u32.to_le_bytes());
        file.extend_from_slice(&bytes);
        let _ = load_bytes(&file);
        prop_assert!(load_bytes(&bytes).is_err());
    }

    #[test]
    fn damaged_graph_files_are_refused(at in any::<usize>(), flip in 1u8..=255) {
        let mut bytes = saved_graph().to_vec();
        let i = 16 + at % (bytes.len() - 16);
        bytes[i] ^= flip;
        let err = load_bytes(&bytes).expect_err("a damaged file loaded");
        prop_assert!(err.to_string().contains("damaged"), "{}", err);
    }

    /// Version 2 files carry no checksum: the loader's own checks must catch what would
    /// break a walk (or the graph must still work).
    #[test]
    fn corrupted_version_2_files_error_or_work(at in any::<usize>(), byte in any::<u8>()) {
        // A version-2 file: the graph's own layout around the same body.
        let saved = saved_graph();
        let mut bytes = b"AUGMGGRF".to_vec();
        bytes.extend_from_slice(&2u32.to_le_bytes());
        bytes.extend_from_slice(&saved[CONTAINER_HEADER..]);
        let i = 12 + at % (bytes.len() - 12);
        bytes[i] = byte;
        if let Ok(g) = load_bytes(&bytes) {
            let _ = g.random_walk(2.0, 1, &WalkOptions::default());
        }
    }
}

/// Found by `cargo fuzz run graph_loader`: a sealed graph whose database holds no clips loaded
/// and then panicked when its transitions were rated.
#[test]
fn a_graph_without_clips_is_refused() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/graph_without_clips.augmg");
    let err = MotionGraph::load(&path).expect_err("a graph without clips loaded");
    let text = err.to_string();
    assert!(
        text.contains("graph_without_clips.augmg") && text.contains("no clips"),
        "{text}"
    );
}
