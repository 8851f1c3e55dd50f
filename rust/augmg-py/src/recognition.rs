//! `ActionRecognizer` bindings: training, prediction and evaluation on gray video arrays.

use std::collections::HashMap;
use std::path::PathBuf;

use augmg_core::features::{Difference, GrayVideo, GroupingParams};
use augmg_core::learn::Components;
use augmg_core::recognition::{ActionRecognizer, RecognitionError, RecognizerParams};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::Cancelled;
use crate::features::{matrix, values};
use crate::graph::PyProgress;
use crate::learn::{parse_gamma, parse_strategy};

/// The keyword settings `train` accepts (see `python/augmg/recognition.py` for their meaning).
const PARAMS: &[&str] = &[
    "fps",
    "points",
    "min_distance",
    "min_magnitude",
    "silhouette_threshold",
    "difference",
    "flow_levels",
    "flow_window",
    "sift_radius",
    "sift_grid",
    "branching",
    "depth",
    "kmeans_iter",
    "seed",
    "vocabulary_sample",
    "histogram_window",
    "grouping_threshold",
    "pca",
    "svm_c",
    "svm_gamma",
    "svm_strategy",
    "svm_sample",
    "smoothing_window",
];

fn to_py(e: RecognitionError) -> PyErr {
    use augmg_core::learn::LearnError;
    match e {
        RecognitionError::Cancelled => Cancelled::new_err("cancelled"),
        RecognitionError::Learn(LearnError::Io { .. }) => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Runs `work` without the GIL; panics become `RuntimeError`.
fn detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, RecognitionError> + Send,
) -> PyResult<T> {
    match py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(work))) {
        Ok(r) => r.map_err(to_py),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in augmg core: {what}"
            )))
        }
    }
}

fn parse_params(given: HashMap<String, Bound<'_, PyAny>>) -> PyResult<RecognizerParams> {
    let mut p = RecognizerParams::default();
    for (key, v) in given {
        match key.as_str() {
            "fps" => p.fps = v.extract()?,
            "points" => p.extract.salient.count = v.extract()?,
            "min_distance" => p.extract.salient.min_distance = v.extract()?,
            "min_magnitude" => p.extract.salient.min_magnitude = v.extract()?,
            "silhouette_threshold" => p.extract.silhouette.threshold = v.extract()?,
            "difference" => {
                p.extract.silhouette.difference = match v.extract::<String>()?.as_str() {
                    "previous" => Difference::Previous,
                    "central" => Difference::Central,
                    other => {
                        return Err(PyValueError::new_err(format!(
                            "difference {other:?}: 'previous' or 'central'"
                        )))
                    }
                }
            }
            "flow_levels" => p.extract.flow.levels = v.extract()?,
            "flow_window" => p.extract.flow.window_radius = v.extract()?,
            "sift_radius" => p.extract.sift.radius = v.extract()?,
            "sift_grid" => p.extract.sift.grid = v.extract()?,
            "branching" => p.vocabulary.branching = v.extract()?,
            "depth" => p.vocabulary.depth = v.extract()?,
            "kmeans_iter" => p.vocabulary.max_iter = v.extract()?,
            "seed" => p.vocabulary.seed = v.extract()?,
            "vocabulary_sample" => p.vocabulary_sample = v.extract()?,
            "histogram_window" => p.histogram_window = v.extract()?,
            "grouping_threshold" => {
                p.grouping = v
                    .extract::<Option<f32>>()?
                    .map(|threshold| GroupingParams { threshold })
            }
            "pca" => {
                p.pca = if let Ok(n) = v.extract::<usize>() {
                    Components::Count(n)
                } else {
                    Components::Variance(v.extract::<f64>()?)
                }
            }
            "svm_c" => p.svm.c = v.extract()?,
            "svm_gamma" => p.svm.gamma = parse_gamma(&v)?,
            "svm_strategy" => p.svm.strategy = parse_strategy(&v.extract::<String>()?)?,
            "svm_sample" => p.svm_sample = v.extract()?,
            "smoothing_window" => p.smoothing_window = v.extract()?,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "unknown recogniser setting {key:?}; known: {}",
                    PARAMS.join(", ")
                )))
            }
        }
    }
    Ok(p)
}

/// Contiguous copies (or views) of gray videos (F, H, W) and their sizes.
struct Frames<'a> {
    data: Vec<std::borrow::Cow<'a, [u8]>>,
    sizes: Vec<(usize, usize)>,
}

impl<'a> Frames<'a> {
    fn new(videos: &'a [PyReadonlyArray3<'_, u8>]) -> Self {
        Self {
            data: videos.iter().map(values).collect(),
            sizes: videos
                .iter()
                .map(|v| (v.shape()[2], v.shape()[1]))
                .collect(),
        }
    }

    fn videos(&self) -> Result<Vec<GrayVideo<'_>>, RecognitionError> {
        self.data
            .iter()
            .zip(&self.sizes)
            .enumerate()
            .map(|(i, (d, &(w, h)))| {
                GrayVideo::new(d, w, h)
                    .map_err(|e| RecognitionError::Invalid(format!("video {i}: {e}")))
            })
            .collect()
    }
}

/// A trained frame-wise action recogniser (thesis ch. 4).
#[pyclass(name = "ActionRecognizer", module = "augmg._native", frozen)]
pub struct PyActionRecognizer {
    inner: ActionRecognizer,
}

#[pymethods]
impl PyActionRecognizer {
    /// Trains on gray videos (F, H, W) uint8 with per-frame action names (None: unused).
    #[staticmethod]
    #[pyo3(signature = (videos, labels, params=None, progress=None))]
    fn train(
        py: Python<'_>,
        videos: Vec<PyReadonlyArray3<'_, u8>>,
        labels: Vec<Vec<Option<String>>>,
        params: Option<HashMap<String, Bound<'_, PyAny>>>,
        progress: Option<PyRef<'_, PyProgress>>,
    ) -> PyResult<Self> {
        let params = parse_params(params.unwrap_or_default())?;
        let progress = progress.map(|p| p.inner.clone()).unwrap_or_default();
        let frames = Frames::new(&videos);
        let inner = detached(py, || {
            ActionRecognizer::train(&frames.videos()?, &labels, &params, &progress)
        })?;
        Ok(Self { inner })
    }

    /// (raw (F,) uint32, smoothed (F,) uint32, scores (F, actions) float64) for a gray video.
    #[allow(clippy::type_complexity)]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        video: PyReadonlyArray3<'py, u8>,
    ) -> PyResult<(
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray1<u32>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let n = video.shape()[0];
        let one = [video];
        let frames = Frames::new(&one);
        let r = detached(py, || self.inner.predict(&frames.videos()?[0]))?;
        let a = self.inner.labels.len();
        Ok((
            Array1::from(r.raw).into_pyarray(py),
            Array1::from(r.smoothed).into_pyarray(py),
            matrix(py, n, a, r.scores),
        ))
    }

    /// Raw and smoothed confusion counts (actions, actions) uint64 over labelled videos.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (videos, labels, progress=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        videos: Vec<PyReadonlyArray3<'py, u8>>,
        labels: Vec<Vec<Option<String>>>,
        progress: Option<PyRef<'py, PyProgress>>,
    ) -> PyResult<(Bound<'py, PyArray2<u64>>, Bound<'py, PyArray2<u64>>)> {
        let progress = progress.map(|p| p.inner.clone()).unwrap_or_default();
        let frames = Frames::new(&videos);
        let (raw, smoothed) = detached(py, || {
            self.inner.evaluate(&frames.videos()?, &labels, &progress)
        })?;
        let a = self.inner.labels.len();
        Ok((
            matrix(py, a, a, raw.counts),
            matrix(py, a, a, smoothed.counts),
        ))
    }

    /// Per-frame PCA features (F, feature_dim) float32 of a gray video.
    fn features<'py>(
        &self,
        py: Python<'py>,
        video: PyReadonlyArray3<'py, u8>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = video.shape()[0];
        let one = [video];
        let frames = Frames::new(&one);
        let x = detached(py, || self.inner.features(&frames.videos()?[0]))?;
        Ok(matrix(py, n, self.inner.feature_dim(), x))
    }

    /// Action names in class order.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.inner.labels.clone()
    }

    /// Frame rate of the training videos.
    #[getter]
    fn fps(&self) -> f64 {
        self.inner.fps
    }

    /// Frame size (width, height) of the training videos.
    #[getter]
    fn size(&self) -> (usize, usize) {
        self.inner.size
    }

    /// Vocabulary words.
    #[getter]
    fn vocabulary_size(&self) -> usize {
        self.inner.vocabulary_size()
    }

    /// Principal components the SVMs see.
    #[getter]
    fn feature_dim(&self) -> usize {
        self.inner.feature_dim()
    }

    /// Support vectors over all machines.
    #[getter]
    fn support_vector_count(&self) -> usize {
        self.inner.support_vector_count()
    }

    /// Related word pairs of the grouping histogram.
    #[getter]
    fn grouping_pairs(&self) -> usize {
        self.inner.grouping_pairs()
    }

    /// Versioned bytes.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.to_bytes())
    }

    /// From `to_bytes` output.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let inner = detached(py, || ActionRecognizer::from_bytes(data))?;
        Ok(Self { inner })
    }

    /// Writes the model to `path`.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        detached(py, || self.inner.save(&path))
    }

    /// Reads a model written by `save`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = detached(py, || ActionRecognizer::load(&path))?;
        Ok(Self { inner })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyActionRecognizer>()
}
