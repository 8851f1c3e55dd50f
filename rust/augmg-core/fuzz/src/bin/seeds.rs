//! Writes the starting corpora of the fuzz targets: small real models and a small real graph,
//! saved as users' files are (`fuzz/corpus/<target>/`). Mocap from `AUGMG_DATA` (default
//! `../shared/data` from the repository root).

use augmg_core::behaviour::{BehaviourModel, FitOptions};
use augmg_core::features::GrayVideo;
use augmg_core::graph::{BuildOptions, ClipDatabase, FrameLabels, MotionGraph};
use augmg_core::motion::{read_bvh, Motion};
use augmg_core::progress::Progress;
use augmg_core::recognition::{ActionRecognizer, PoseParams, PoseRecognizer, RecognizerParams};
use std::error::Error;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let data = std::env::var_os("AUGMG_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../../../../shared/data"));
    let bvh = data.join("mocap/deepmimic/bvh");
    let clips: Vec<(&str, Motion)> = ["walk", "run", "punch"]
        .into_iter()
        .map(|name| Ok((name, read_bvh(&bvh.join(format!("humanoid3d_{name}.bvh")))?)))
        .collect::<Result<_, Box<dyn Error>>>()?;

    let models = root.join("corpus/model_loader");
    std::fs::create_dir_all(&models)?;
    let videos: Vec<Vec<u8>> = [(32, 24, 24), (32, 24, 24)]
        .iter()
        .enumerate()
        .map(|(i, &(w, h, n))| {
            let mut v = augmg_core_fuzz::sliding_block(w, h, n);
            if i == 1 {
                v.reverse();
            }
            v
        })
        .collect();
    let gray: Vec<GrayVideo<'_>> = videos
        .iter()
        .map(|v| GrayVideo::new(v, 32, 24))
        .collect::<Result<_, _>>()?;
    let labels: Vec<Vec<Option<String>>> = ["left", "right"]
        .iter()
        .zip(&gray)
        .map(|(a, v)| vec![Some(a.to_string()); v.len()])
        .collect();
    // A small vocabulary (9 words) keeps the seed small.
    let mut params = RecognizerParams::default();
    params.vocabulary.branching = 3;
    params.vocabulary.depth = 2;
    let action = ActionRecognizer::train(&gray, &labels, &params, &Progress::new())?;
    std::fs::write(models.join("action_recognizer"), action.to_bytes())?;

    let motions: Vec<&Motion> = clips.iter().map(|(_, m)| m).collect();
    let labels: Vec<Vec<Option<String>>> = clips
        .iter()
        .map(|(name, m)| vec![Some(name.to_string()); m.frame_count()])
        .collect();
    let pose =
        PoseRecognizer::train_mocap(&motions, &labels, &PoseParams::default(), &Progress::new())?;
    std::fs::write(models.join("pose_recognizer"), pose.to_bytes())?;

    let sequences = vec![
        vec!["walk", "walk", "run", "run", "run", "punch", "walk"],
        vec!["run", "punch", "punch", "walk", "walk"],
    ];
    let behaviour = BehaviourModel::fit(&sequences, None, &FitOptions::default())?;
    std::fs::write(models.join("behaviour.json"), behaviour.to_json())?;

    let graphs = root.join("corpus/graph_loader");
    std::fs::create_dir_all(&graphs)?;
    let mut db = ClipDatabase::new(30.0)?;
    for (name, m) in &clips {
        db.add(&m.looped(2, true)?, FrameLabels::Whole(name.to_string()))?;
    }
    MotionGraph::build(db, &BuildOptions::default())?.save(&graphs.join("walk_run_punch.augmg"))?;
    println!(
        "seeds written to {} and {}",
        models.display(),
        graphs.display()
    );
    Ok(())
}
