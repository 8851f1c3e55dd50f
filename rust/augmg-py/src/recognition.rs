//! `ActionRecognizer` bindings: training, prediction and evaluation on gray video arrays.

use std::collections::HashMap;

use augmg_core::features::GrayVideo;
use augmg_core::recognition::{
    ActionRecognizer, ConfusionCounts, RecognitionError, RecognizerParams, SettingError,
    SettingValue, Settings,
};
use numpy::{PyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use crate::convert::{confusions, matrix, prediction, values, Confusions, Prediction};
use crate::errors::guarded;
use crate::persist::persisted_pymethods;
use crate::progress::{progress_of, PyProgress};

/// A Python keyword value as a core setting value (`TypeError` for other kinds).
fn setting_value(v: &Bound<'_, PyAny>) -> PyResult<SettingValue> {
    if v.is_none() {
        Ok(SettingValue::Absent)
    } else if let Ok(s) = v.extract::<String>() {
        Ok(SettingValue::Text(s))
    } else if v.is_instance_of::<PyFloat>() {
        Ok(SettingValue::Float(v.extract()?))
    } else if let Ok(i) = v.extract::<i64>() {
        Ok(SettingValue::Int(i))
    } else {
        Ok(SettingValue::Float(v.extract()?))
    }
}

/// Parameters with `train`'s keywords set by name on the defaults.
pub(crate) fn params_from<P: Settings + Default>(
    given: Option<HashMap<String, Bound<'_, PyAny>>>,
) -> PyResult<P> {
    let settings = given
        .unwrap_or_default()
        .into_iter()
        .map(|(key, v)| Ok((key, setting_value(&v)?)))
        .collect::<PyResult<Vec<_>>>()?;
    let mut p = P::default();
    p.set_all(settings).map_err(setting_error)?;
    Ok(p)
}

/// A refused setting as `TypeError` (wrong kind of value) or `ValueError`.
fn setting_error(e: SettingError) -> PyErr {
    match e {
        SettingError::WrongType { .. } => PyTypeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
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

persisted_pymethods! {
    PyActionRecognizer ["Versioned bytes.", "From `to_bytes` output."]
        ["Writes the model to `path`.", "Reads a model written by `save`."];
    getters(inner) {
        /// Action names in class order.
        labels: Vec<String> = inner.labels.clone();
        /// Frame rate of the training videos.
        fps: f64 = inner.fps;
        /// Frame size (width, height) of the training videos.
        size: (usize, usize) = inner.size;
        /// Vocabulary words.
        vocabulary_size: usize = inner.vocabulary_size();
        /// Principal components the SVMs see.
        feature_dim: usize = inner.feature_dim();
        /// Support vectors over all machines.
        support_vector_count: usize = inner.support_vector_count();
        /// Related word pairs of the grouping histogram.
        grouping_pairs: usize = inner.grouping_pairs();
    }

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
        let params: RecognizerParams = params_from(params)?;
        let progress = progress_of(progress);
        let frames = Frames::new(&videos);
        let inner = guarded(py, || {
            ActionRecognizer::train(&frames.videos()?, &labels, &params, &progress)
        })?;
        Ok(Self { inner })
    }

    /// (raw (F,) uint32, smoothed (F,) uint32, scores (F, actions) float64) for a gray video.
    fn predict<'py>(&self, py: Python<'py>, video: PyReadonlyArray3<'py, u8>) -> PyResult<Prediction<'py>> {
        let one = [video];
        let frames = Frames::new(&one);
        let r = guarded(py, || self.inner.predict(&frames.videos()?[0]))?;
        Ok(prediction(py, r, self.inner.labels.len()))
    }

    /// Raw and smoothed confusion counts (actions, actions) uint64 over labelled videos.
    #[pyo3(signature = (videos, labels, progress=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        videos: Vec<PyReadonlyArray3<'py, u8>>,
        labels: Vec<Vec<Option<String>>>,
        progress: Option<PyRef<'py, PyProgress>>,
    ) -> PyResult<Confusions<'py>> {
        let progress = progress_of(progress);
        let frames = Frames::new(&videos);
        let counts = guarded(py, || self.inner.evaluate(&frames.videos()?, &labels, &progress))?;
        Ok(confusions(py, counts, self.inner.labels.len()))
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
        let x = guarded(py, || self.inner.features(&frames.videos()?[0]))?;
        Ok(matrix(py, n, self.inner.feature_dim(), x))
    }
}

/// Confusion counts (classes, classes) uint64 of true class indices (`None`: not counted)
/// against predicted ones; pairs with an index out of range are skipped.
#[pyfunction]
pub fn confusion_counts(
    py: Python<'_>,
    classes: usize,
    truth: Vec<Option<u32>>,
    predicted: Vec<u32>,
) -> PyResult<Bound<'_, PyArray2<u64>>> {
    if truth.len() != predicted.len() {
        return Err(PyValueError::new_err(format!(
            "{} true labels but {} predicted",
            truth.len(),
            predicted.len()
        )));
    }
    let c = ConfusionCounts::tally(classes, &truth, &predicted);
    Ok(matrix(py, classes, classes, c.counts))
}

/// Registers the recogniser class and `confusion_counts` on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(confusion_counts, m)?)?;
    m.add_class::<PyActionRecognizer>()?;
    crate::pose_recognition::register(m)
}
