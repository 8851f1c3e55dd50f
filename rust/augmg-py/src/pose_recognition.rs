//! `PoseRecognizer` bindings: joint tracks as (frames, 14, 2) float64 arrays (NaN: missing),
//! mocap training views, and BlazePose tracks of RGB videos.

use std::collections::HashMap;
use std::path::PathBuf;

use augmg_core::pose::{BBox, LandmarkModel, PoseOptions, RgbImage};
use augmg_core::recognition::{
    estimate_joint_track, JointTrack, PoseParams, PoseRecognizer, RecognitionError, TRACK_JOINTS,
};
use numpy::PyUntypedArrayMethods;
use numpy::{PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3, PyReadonlyArray4};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{confusions, joint_array, matrix, prediction, values, Confusions, Prediction};
use crate::errors::guarded;
use crate::motion::PyMotion;
use crate::persist::persisted_pymethods;
use crate::progress::{progress_of, PyProgress};
use crate::recognition::params_from;

/// A (frames, 14, 2) float64 array as a core track.
fn track_of(a: &PyReadonlyArray3<'_, f64>, i: usize) -> PyResult<JointTrack> {
    let shape = a.shape();
    if shape[1] != TRACK_JOINTS.len() || shape[2] != 2 {
        return Err(PyValueError::new_err(format!(
            "track {i}: expected shape (frames, {}, 2), got {shape:?}",
            TRACK_JOINTS.len()
        )));
    }
    let xy = values(a).chunks_exact(2).map(|p| [p[0], p[1]]).collect();
    JointTrack::new(xy).map_err(|e| PyValueError::new_err(format!("track {i}: {e}")))
}

fn tracks_of(a: &[PyReadonlyArray3<'_, f64>]) -> PyResult<Vec<JointTrack>> {
    a.iter().enumerate().map(|(i, t)| track_of(t, i)).collect()
}

/// A core track as a (frames, 14, 2) array.
fn track_array<'py>(py: Python<'py>, t: &JointTrack) -> Bound<'py, PyArray3<f64>> {
    joint_array(py, t.len(), TRACK_JOINTS.len(), t.points().iter().copied())
}

/// A trained pose recogniser: actions from 2D joint tracks.
#[pyclass(name = "PoseRecognizer", module = "augmg._native", frozen)]
pub struct PyPoseRecognizer {
    inner: PoseRecognizer,
}

persisted_pymethods! {
    PyPoseRecognizer as "pose recogniser" with files;
    getters(inner) {
        /// Action names in class order.
        labels: Vec<String> = inner.labels.clone();
        /// Frame rate of the training tracks.
        fps: f64 = inner.fps;
        /// Length of a feature row.
        feature_dim: usize = inner.feature_dim();
        /// Support vectors over all machines.
        support_vector_count: usize = inner.support_vector_count();
        /// Frame offsets of the feature window.
        offsets: Vec<i32> = inner.offsets().to_vec();
    }

    /// Trains on joint tracks with per-frame action names (None: unused).
    #[staticmethod]
    #[pyo3(signature = (tracks, labels, params=None, progress=None))]
    fn train(
        py: Python<'_>,
        tracks: Vec<PyReadonlyArray3<'_, f64>>,
        labels: Vec<Vec<Option<String>>>,
        params: Option<HashMap<String, Bound<'_, PyAny>>>,
        progress: Option<PyRef<'_, PyProgress>>,
    ) -> PyResult<Self> {
        let params: PoseParams = params_from(params)?;
        let progress = progress_of(progress);
        let tracks = tracks_of(&tracks)?;
        let inner = guarded(py, || PoseRecognizer::train(&tracks, &labels, &params, &progress))?;
        Ok(Self { inner })
    }

    /// Trains on mocap clips with per-source-frame action names, seen by virtual cameras.
    #[staticmethod]
    #[pyo3(signature = (motions, labels, params=None, progress=None))]
    fn train_mocap(
        py: Python<'_>,
        motions: Vec<PyRef<'_, PyMotion>>,
        labels: Vec<Vec<Option<String>>>,
        params: Option<HashMap<String, Bound<'_, PyAny>>>,
        progress: Option<PyRef<'_, PyProgress>>,
    ) -> PyResult<Self> {
        let params: PoseParams = params_from(params)?;
        let progress = progress_of(progress);
        let clips: Vec<&_> = motions.iter().map(|m| &m.inner).collect();
        let inner = guarded(py, || {
            PoseRecognizer::train_mocap(&clips, &labels, &params, &progress)
        })?;
        Ok(Self { inner })
    }

    /// The training tracks (frames, 14, 2) and per-frame labels `train_mocap` builds.
    #[staticmethod]
    #[pyo3(signature = (motions, labels, params=None))]
    #[allow(clippy::type_complexity)]
    fn mocap_tracks<'py>(
        py: Python<'py>,
        motions: Vec<PyRef<'py, PyMotion>>,
        labels: Vec<Vec<Option<String>>>,
        params: Option<HashMap<String, Bound<'py, PyAny>>>,
    ) -> PyResult<(Vec<Bound<'py, PyArray3<f64>>>, Vec<Vec<Option<String>>>)> {
        let params: PoseParams = params_from(params)?;
        let clips: Vec<&_> = motions.iter().map(|m| &m.inner).collect();
        let (tracks, labels) =
            guarded(py, || PoseRecognizer::mocap_tracks(&clips, &labels, &params))?;
        Ok((tracks.iter().map(|t| track_array(py, t)).collect(), labels))
    }

    /// (raw (F,) uint32, smoothed (F,) uint32, scores (F, actions) float64) for a track.
    fn predict<'py>(&self, py: Python<'py>, track: PyReadonlyArray3<'py, f64>) -> PyResult<Prediction<'py>> {
        let t = track_of(&track, 0)?;
        let r = guarded(py, || self.inner.predict(&t))?;
        Ok(prediction(py, r, self.inner.labels.len()))
    }

    /// Raw and smoothed confusion counts (actions, actions) uint64 over labelled tracks.
    #[pyo3(signature = (tracks, labels, progress=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        tracks: Vec<PyReadonlyArray3<'py, f64>>,
        labels: Vec<Vec<Option<String>>>,
        progress: Option<PyRef<'py, PyProgress>>,
    ) -> PyResult<Confusions<'py>> {
        let progress = progress_of(progress);
        let tracks = tracks_of(&tracks)?;
        let counts = guarded(py, || self.inner.evaluate(&tracks, &labels, &progress))?;
        Ok(confusions(py, counts, self.inner.labels.len()))
    }

    /// Standardised per-frame features (F, feature_dim) float32 of a track.
    fn features<'py>(
        &self,
        py: Python<'py>,
        track: PyReadonlyArray3<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let t = track_of(&track, 0)?;
        let x = guarded(py, || self.inner.features(&t))?;
        Ok(matrix(py, t.len(), self.inner.feature_dim(), x))
    }
}

/// The BlazePose joint track (frames, 14, 2) of RGB frames (F, H, W, 3) uint8, one estimate
/// per frame in `boxes` (F, 4) x0, y0, x1, y1 (pixels of those frames).
#[pyfunction]
#[pyo3(signature = (model, frames, boxes, refine_passes=2, box_scale=1.25, progress=None))]
pub fn estimate_joint_track_rgb<'py>(
    py: Python<'py>,
    model: PathBuf,
    frames: PyReadonlyArray4<'py, u8>,
    boxes: PyReadonlyArray2<'py, f64>,
    refine_passes: usize,
    box_scale: f64,
    progress: Option<PyRef<'py, PyProgress>>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let shape = frames.shape().to_vec();
    if shape[3] != 3 || shape[1] == 0 || shape[2] == 0 || boxes.shape() != [shape[0], 4] {
        return Err(PyValueError::new_err(format!(
            "frames must be (F, H, W, 3) uint8 and boxes (F, 4), got {shape:?} and {:?}",
            boxes.shape()
        )));
    }
    let progress = progress_of(progress);
    let (data, b) = (values(&frames), values(&boxes));
    let opts = PoseOptions {
        box_scale,
        refine_passes,
        ..PoseOptions::default()
    };
    let track = guarded(py, || {
        let m = LandmarkModel::load(&model).map_err(RecognitionError::from)?;
        let size = shape[1] * shape[2] * 3;
        let images: Vec<RgbImage<'_>> = data
            .chunks_exact(size)
            .map(|d| RgbImage {
                data: d,
                width: shape[2],
                height: shape[1],
            })
            .collect();
        let boxes: Vec<BBox> = b
            .chunks_exact(4)
            .map(|c| BBox {
                x0: c[0],
                y0: c[1],
                x1: c[2],
                y1: c[3],
            })
            .collect();
        estimate_joint_track(&m, &images, &boxes, &opts, &progress)
    })?;
    Ok(track_array(py, &track))
}

/// Registers the pose recogniser, its joint names and the BlazePose track function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("TRACK_JOINTS", TRACK_JOINTS.to_vec())?;
    m.add_function(wrap_pyfunction!(estimate_joint_track_rgb, m)?)?;
    m.add_class::<PyPoseRecognizer>()
}
