//! The BlazePose GHUM 3D landmark network (`pose_landmark_full.onnx` / `_lite.onnx`) under
//! tract: input `input_1` [1,256,256,3] float32 RGB 0..1 NHWC; outputs `Identity` [1,195] =
//! 39 x (x, y, z, visibility, presence) with x, y in pixels of the 256x256 input and the last
//! two as logits, and `Identity_1` [1,1] person presence (already a probability).
//!
//! A model is loaded, optimised and made runnable once per path and kept in a process-wide
//! cache; the other outputs (segmentation, heatmaps, world landmarks) are pruned away.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use tract_onnx::prelude::*;

use super::error::PoseError;

/// Side of the square network input, pixels.
pub const INPUT_SIZE: usize = 256;
/// Landmarks per output: 33 body landmarks and 6 auxiliary points.
pub const LANDMARK_COUNT: usize = 39;
/// Body landmarks (MediaPipe order); 33 and 34 are the auxiliary crop centre and scale point.
pub const BODY_LANDMARKS: usize = 33;

/// One landmark as the network gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// x, pixels of the 256x256 input.
    pub x: f32,
    /// y, pixels of the 256x256 input (down).
    pub y: f32,
    /// Relative depth on the x scale.
    pub z: f32,
    /// Visibility logit.
    pub visibility: f32,
    /// Presence logit.
    pub presence: f32,
}

/// The network's answer for one crop.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkOutput {
    /// `Identity`, the 195 raw numbers.
    pub raw: Vec<f32>,
    /// `Identity_1`, the probability that a person is in the crop.
    pub person: f32,
}

impl LandmarkOutput {
    /// Landmark `i` (0..39).
    pub fn landmark(&self, i: usize) -> Landmark {
        let r = &self.raw[i * 5..i * 5 + 5];
        Landmark {
            x: r[0],
            y: r[1],
            z: r[2],
            visibility: r[3],
            presence: r[4],
        }
    }
}

/// The logistic function, for visibility and presence logits.
pub fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

type Plan = TypedRunnableModel;

/// A loaded, optimised landmark network.
pub struct LandmarkModel {
    path: PathBuf,
    plan: Arc<Plan>,
}

impl std::fmt::Debug for LandmarkModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LandmarkModel")
            .field("path", &self.path)
            .finish()
    }
}

fn cache() -> &'static Mutex<HashMap<PathBuf, Arc<LandmarkModel>>> {
    static CACHE: OnceLock<Mutex<HashMap<PathBuf, Arc<LandmarkModel>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

impl LandmarkModel {
    /// The model at `path`, loaded and optimised on first use and cached after that.
    pub fn load(path: &Path) -> Result<Arc<LandmarkModel>, PoseError> {
        let key = path.canonicalize().map_err(|source| PoseError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if let Some(m) = cache().lock().expect("model cache").get(&key) {
            return Ok(m.clone());
        }
        // Optimising takes a second or two; two threads may both do it, the first one wins.
        let model = Arc::new(Self::load_uncached(&key)?);
        let mut guard = cache().lock().expect("model cache");
        Ok(guard.entry(key).or_insert(model).clone())
    }

    /// Loads and optimises the model without the cache.
    pub fn load_uncached(path: &Path) -> Result<LandmarkModel, PoseError> {
        let err = |e: TractError| PoseError::Model {
            path: path.to_path_buf(),
            message: format!("{e:#}"),
        };
        let mut model = tract_onnx::onnx().model_for_path(path).map_err(err)?;
        let outputs: Vec<String> = {
            let all = model.output_outlets().map_err(err)?.to_vec();
            let mut names = Vec::new();
            for o in all {
                let label = model.outlet_label(o).map(str::to_string);
                names.push(label.unwrap_or_else(|| model.node(o.node).name.clone()));
            }
            names
        };
        let wanted = ["Identity", "Identity_1"];
        if !wanted.iter().all(|w| outputs.iter().any(|o| o == w)) {
            return Err(PoseError::Model {
                path: path.to_path_buf(),
                message: format!(
                    "expected outputs Identity and Identity_1 (BlazePose landmark model), found {outputs:?}"
                ),
            });
        }
        model.select_outputs_by_name(wanted).map_err(err)?;
        let plan = model
            .with_input_fact(0, f32::fact([1, INPUT_SIZE, INPUT_SIZE, 3]).into())
            .map_err(err)?
            .into_optimized()
            .map_err(err)?
            .into_runnable()
            .map_err(err)?;
        Ok(LandmarkModel {
            path: path.to_path_buf(),
            plan,
        })
    }

    /// The file the model came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Runs the network on one crop: 256 x 256 x 3 floats, RGB 0..1, row-major NHWC.
    pub fn run(&self, input: &[f32]) -> Result<LandmarkOutput, PoseError> {
        let n = INPUT_SIZE * INPUT_SIZE * 3;
        if input.len() != n {
            return Err(PoseError::Invalid(format!(
                "landmark input must hold {n} floats (1x256x256x3), got {}",
                input.len()
            )));
        }
        let err = |e: TractError| PoseError::Model {
            path: self.path.clone(),
            message: format!("{e:#}"),
        };
        let tensor = Tensor::from_shape(&[1, INPUT_SIZE, INPUT_SIZE, 3], input).map_err(err)?;
        let out = self.plan.run(tvec!(tensor.into_tvalue())).map_err(err)?;
        let flat = |t: &TValue| -> Result<Vec<f32>, PoseError> {
            Ok(t.to_plain_array_view::<f32>()
                .map_err(err)?
                .iter()
                .copied()
                .collect())
        };
        let raw = flat(&out[0])?;
        let person = flat(&out[1])?;
        if raw.len() != LANDMARK_COUNT * 5 || person.len() != 1 {
            return Err(PoseError::Model {
                path: self.path.clone(),
                message: format!(
                    "unexpected output sizes {} and {} (want 195 and 1)",
                    raw.len(),
                    person.len()
                ),
            });
        }
        Ok(LandmarkOutput {
            raw,
            person: person[0],
        })
    }
}
