//! Video-feature stages as thin numpy functions and classes: silhouettes, optical flow, salient
//! points, 3D SIFT, the whole extraction pass, the vocabulary tree and word histograms.
//!
//! Work runs without the GIL; core errors become `ValueError` (`OSError` for files) and a panic a
//! `RuntimeError`.

use augmg_core::features::{
    self, sift3d::Sift3d, Appearance, ExtractParams, FlowParams, GrayVideo, GroupingParams,
    PersonParams, SalientParams, SalientPoint, Sift3dParams, SilhouetteParams, Vocabulary,
    VocabularyParams, Volume, WordGrouping,
};
use augmg_core::learn::LearnError;
use numpy::{
    PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{cube, matrix, on_values, values, vector};
use crate::errors::guarded;
use crate::persist::persisted_pymethods;

/// The (height, width) of two frames of one shape (`ValueError` when the shapes differ).
fn frame_size(a: &[usize], b: &[usize]) -> PyResult<(usize, usize)> {
    if a != b {
        return Err(PyValueError::new_err(format!(
            "frame shapes differ: {a:?} vs {b:?}"
        )));
    }
    Ok((a[0], a[1]))
}

/// Binary silhouette (1 = moving) of two uint8 frames (H, W) by thresholded differencing and a
/// morphological opening then closing.
#[pyfunction]
#[pyo3(signature = (a, b, threshold=15, open_radius=1, close_radius=1))]
pub fn silhouette<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, u8>,
    b: PyReadonlyArray2<'py, u8>,
    threshold: u8,
    open_radius: usize,
    close_radius: usize,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let (h, w) = frame_size(a.shape(), b.shape())?;
    let (ra, rb) = (&*values(&a), &*values(&b));
    let params = SilhouetteParams {
        threshold,
        open_radius,
        close_radius,
        ..Default::default()
    };
    let m = guarded(py, || {
        Ok::<_, LearnError>(features::silhouette(ra, rb, w, h, &params))
    })?;
    Ok(matrix(py, h, w, m))
}

/// Dense optical flow (pyramidal iterative Lucas-Kanade) from frame `a` to frame `b`, both
/// float32 (H, W): returns (H, W, 2) displacements (dx, dy).
#[pyfunction]
#[pyo3(signature = (a, b, levels=3, window_radius=2, iterations=5, regularization=0.01, presmooth=true))]
#[allow(clippy::too_many_arguments)]
pub fn optical_flow<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f32>,
    b: PyReadonlyArray2<'py, f32>,
    levels: usize,
    window_radius: usize,
    iterations: usize,
    regularization: f32,
    presmooth: bool,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let (h, w) = frame_size(a.shape(), b.shape())?;
    if w < 2 || h < 2 {
        return Err(PyValueError::new_err("frames must be at least 2x2"));
    }
    let params = FlowParams {
        levels,
        window_radius,
        iterations,
        min_eigen: regularization,
        presmooth,
    };
    let (ra, rb) = (&*values(&a), &*values(&b));
    let f = guarded(py, || {
        Ok::<_, LearnError>(features::optical_flow_f32(ra, rb, w, h, &params))
    })?;
    let flat: Vec<f32> = f.u.iter().zip(&f.v).flat_map(|(u, v)| [*u, *v]).collect();
    Ok(cube(py, (h, w, 2), flat))
}

fn points_array<'py>(
    py: Python<'py>,
    pts: &[SalientPoint],
) -> (Bound<'py, PyArray2<u32>>, Bound<'py, PyArray1<f32>>) {
    let flat: Vec<u32> = pts
        .iter()
        .flat_map(|p| [p.t, p.y as u32, p.x as u32])
        .collect();
    let mags: Vec<f32> = pts.iter().map(|p| p.magnitude).collect();
    (matrix(py, pts.len(), 3, flat), vector(py, mags))
}

/// Salient points (N, 3) as (t, y, x) and their flow magnitudes (N,).
type PointsAndMagnitudes<'py> = (Bound<'py, PyArray2<u32>>, Bound<'py, PyArray1<f32>>);

/// Salient points (N, 3), their descriptors (N, D) and flow magnitudes (N,).
type PointsDescriptorsMagnitudes<'py> = (
    Bound<'py, PyArray2<u32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
);

/// Top-`count` pixels of `magnitude` (float32 (H, W)) inside `mask` (uint8 (H, W)), at least
/// `min_distance` apart: returns (points (N, 3) uint32 as (t, y, x), magnitudes (N,)).
#[pyfunction]
#[pyo3(signature = (magnitude, mask, t=0, count=10, min_distance=6.0, min_magnitude=0.25))]
pub fn salient_points<'py>(
    py: Python<'py>,
    magnitude: PyReadonlyArray2<'py, f32>,
    mask: PyReadonlyArray2<'py, u8>,
    t: usize,
    count: usize,
    min_distance: f32,
    min_magnitude: f32,
) -> PyResult<PointsAndMagnitudes<'py>> {
    let (_, w) = frame_size(magnitude.shape(), mask.shape())?;
    let params = SalientParams {
        count,
        min_distance,
        min_magnitude,
    };
    let (rm, rk) = (&*values(&magnitude), &*values(&mask));
    let pts = guarded(py, || {
        Ok::<_, LearnError>(features::salient_points(rm, rk, w, t, &params))
    })?;
    Ok(points_array(py, &pts))
}

#[allow(clippy::too_many_arguments)]
fn sift_params(
    radius: usize,
    sigma: Option<f32>,
    theta_bins: usize,
    phi_bins: usize,
    grid: usize,
    reorient: bool,
    clip: Option<f32>,
) -> Sift3dParams {
    Sift3dParams {
        radius,
        sigma,
        theta_bins,
        phi_bins,
        grid,
        reorient,
        clip,
    }
}

fn to_points(
    points: &PyReadonlyArray2<'_, i64>,
    dims: (usize, usize, usize),
) -> PyResult<Vec<SalientPoint>> {
    if points.shape()[1] != 3 {
        return Err(PyValueError::new_err("points must be (N, 3) as (t, y, x)"));
    }
    let (frames, h, w) = dims;
    let a = points.as_array();
    a.rows()
        .into_iter()
        .map(|r| {
            let (t, y, x) = (r[0], r[1], r[2]);
            if t < 0 || y < 0 || x < 0 || t as usize >= frames || y as usize >= h || x as usize >= w
            {
                return Err(PyValueError::new_err(format!(
                    "point (t={t}, y={y}, x={x}) outside the {frames}x{h}x{w} volume"
                )));
            }
            Ok(SalientPoint {
                t: t as u32,
                x: x as u16,
                y: y as u16,
                magnitude: 0.0,
            })
        })
        .collect()
}

/// 3D SIFT descriptors (Scovanner 2007) of `points` ((N, 3) int as (t, y, x)) in a float32
/// volume (T, H, W): returns (N, grid^3 * theta_bins * phi_bins) float32, rows L2-normalised.
#[pyfunction]
#[pyo3(signature = (volume, points, radius=8, sigma=None, theta_bins=8, phi_bins=4, grid=2, reorient=true, clip=None))]
#[allow(clippy::too_many_arguments)]
pub fn sift3d<'py>(
    py: Python<'py>,
    volume: PyReadonlyArray3<'py, f32>,
    points: PyReadonlyArray2<'py, i64>,
    radius: usize,
    sigma: Option<f32>,
    theta_bins: usize,
    phi_bins: usize,
    grid: usize,
    reorient: bool,
    clip: Option<f32>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let s = volume.shape();
    let (frames, h, w) = (s[0], s[1], s[2]);
    let pts = to_points(&points, (frames, h, w))?;
    let params = sift_params(radius, sigma, theta_bins, phi_bins, grid, reorient, clip);
    let d = &*values(&volume);
    let dim = params.dim();
    let out = guarded(py, || {
        let sift = Sift3d::new(params)?;
        let vol = Volume::new(d, w, h, frames)?;
        Ok::<_, features::FeatureError>(sift.describe_points(&vol, &pts))
    })?;
    Ok(matrix(py, pts.len(), dim, out))
}

/// The whole feature pass over uint8 frames (T, H, W): silhouettes, flow, salient points and 3D
/// SIFT. Returns (points (N, 3) uint32 as (t, y, x), descriptors (N, D) float32, magnitudes (N,)).
#[pyfunction]
#[pyo3(signature = (
    frames, threshold=15, open_radius=1, close_radius=1, central_difference=false,
    flow_levels=3, flow_window_radius=2, flow_iterations=5, flow_regularization=0.01,
    count=10, min_distance=6.0, min_magnitude=0.25,
    radius=8, sigma=None, theta_bins=8, phi_bins=4, grid=2, reorient=true, clip=None
))]
#[allow(clippy::too_many_arguments)]
pub fn extract_features<'py>(
    py: Python<'py>,
    frames: PyReadonlyArray3<'py, u8>,
    threshold: u8,
    open_radius: usize,
    close_radius: usize,
    central_difference: bool,
    flow_levels: usize,
    flow_window_radius: usize,
    flow_iterations: usize,
    flow_regularization: f32,
    count: usize,
    min_distance: f32,
    min_magnitude: f32,
    radius: usize,
    sigma: Option<f32>,
    theta_bins: usize,
    phi_bins: usize,
    grid: usize,
    reorient: bool,
    clip: Option<f32>,
) -> PyResult<PointsDescriptorsMagnitudes<'py>> {
    let s = frames.shape();
    let (h, w) = (s[1], s[2]);
    let params = ExtractParams {
        silhouette: SilhouetteParams {
            threshold,
            open_radius,
            close_radius,
            difference: if central_difference {
                features::Difference::Central
            } else {
                features::Difference::Previous
            },
        },
        flow: FlowParams {
            levels: flow_levels,
            window_radius: flow_window_radius,
            iterations: flow_iterations,
            min_eigen: flow_regularization,
            presmooth: true,
        },
        salient: SalientParams {
            count,
            min_distance,
            min_magnitude,
        },
        sift: sift_params(radius, sigma, theta_bins, phi_bins, grid, reorient, clip),
    };
    let d = &*values(&frames);
    let k = guarded(py, || {
        let v = GrayVideo::new(d, w, h)?;
        features::extract(&v, &params)
    })?;
    let (pts, mags) = points_array(py, &k.points);
    Ok((pts, matrix(py, k.points.len(), k.dim, k.descriptors), mags))
}

/// Word counts over frames n-window..=n+window for every frame: `frames` (N,) frame index and
/// `words` (N,) word of each descriptor; returns (n_frames, vocab_size) float32.
#[pyfunction]
#[pyo3(signature = (frames, words, n_frames, vocab_size, window=2))]
pub fn word_histograms<'py>(
    py: Python<'py>,
    frames: PyReadonlyArray1<'py, u32>,
    words: PyReadonlyArray1<'py, u32>,
    n_frames: usize,
    vocab_size: usize,
    window: usize,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (rf, rw) = (&*values(&frames), &*values(&words));
    let h = guarded(py, || {
        features::frame_histograms(rf, rw, n_frames, vocab_size, window)
    })?;
    Ok(matrix(py, n_frames, vocab_size, h))
}

fn rows_of(shape: &[usize]) -> (usize, usize) {
    (shape[0], shape[1])
}

/// A hierarchical k-means vocabulary (vocabulary tree); words are its leaves.
#[pyclass(name = "Vocabulary", module = "augmg._native", frozen)]
pub struct PyVocabulary {
    inner: Vocabulary,
}

persisted_pymethods! {
    PyVocabulary as "vocabulary" with files;

    /// Trains on descriptors (N, D) float32: `branching` children per node, `depth` levels.
    #[staticmethod]
    #[pyo3(signature = (data, branching=10, depth=3, seed=0, max_iter=100, tol=1e-4, n_init=1))]
    #[allow(clippy::too_many_arguments)]
    fn train(
        py: Python<'_>,
        data: PyReadonlyArray2<'_, f32>,
        branching: usize,
        depth: usize,
        seed: u64,
        max_iter: usize,
        tol: f64,
        n_init: usize,
    ) -> PyResult<Self> {
        let (_, dim) = rows_of(data.shape());
        let params = VocabularyParams {
            branching,
            depth,
            max_iter,
            tol,
            n_init,
            seed,
        };
        on_values(py, &data, |d| Vocabulary::train(d, dim, &params)).map(|inner| Self { inner })
    }

    /// Word of each descriptor row (N,) uint32, by descending the tree.
    fn words<'py>(
        &self,
        py: Python<'py>,
        data: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let w = on_values(py, &data, |d| self.inner.words(d))?;
        Ok(vector(py, w))
    }

    /// Sum of squared distances of descriptors to their words' centres.
    fn inertia(&self, py: Python<'_>, data: PyReadonlyArray2<'_, f32>) -> PyResult<f64> {
        on_values(py, &data, |d| self.inner.inertia(d))
    }

    /// Word centres (K, D).
    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        matrix(
            py,
            self.inner.len(),
            self.inner.dim,
            self.inner.word_centers(),
        )
    }

    /// Descriptor dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }
}

/// Related words from word co-occurrence; makes grouping histograms (thesis §4.2).
#[pyclass(name = "WordGrouping", module = "augmg._native", frozen)]
pub struct PyWordGrouping {
    inner: WordGrouping,
}

persisted_pymethods! {
    PyWordGrouping as "grouping";

    /// Learns related words from window histograms (N, K) float32.
    #[staticmethod]
    #[pyo3(signature = (histograms, threshold=0.9))]
    fn fit(
        py: Python<'_>,
        histograms: PyReadonlyArray2<'_, f32>,
        threshold: f32,
    ) -> PyResult<Self> {
        let params = GroupingParams { threshold };
        let k = histograms.shape()[1];
        on_values(py, &histograms, |d| WordGrouping::fit(d, k, &params)).map(|inner| Self { inner })
    }

    /// Grouping histograms of histograms (N, K): each word plus its related words' counts.
    fn transform<'py>(
        &self,
        py: Python<'py>,
        histograms: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, k) = rows_of(histograms.shape());
        let out = on_values(py, &histograms, |d| self.inner.transform(d))?;
        Ok(matrix(py, n, k, out))
    }

    /// For each word, the other words related to it.
    #[getter]
    fn related(&self) -> Vec<Vec<u32>> {
        self.inner.related.clone()
    }

    /// The correlation threshold used.
    #[getter]
    fn threshold(&self) -> f32 {
        self.inner.threshold
    }
}

/// A person-centred view (F, size, size) and its boxes (F, 4).
type PersonArrays<'py> = (Bound<'py, PyArray3<u8>>, Bound<'py, PyArray2<f32>>);

/// The person-centred view of gray frames (F, H, W): the (F, size, size) view and the
/// performer's box per frame (F, 4: centre x, centre y, width, height in input pixels).
#[pyfunction]
#[pyo3(signature = (frames, size=112, margin=1.25, appearance="silhouette", threshold=20))]
pub fn person_view<'py>(
    py: Python<'py>,
    frames: PyReadonlyArray3<'py, u8>,
    size: usize,
    margin: f32,
    appearance: &str,
    threshold: u8,
) -> PyResult<PersonArrays<'py>> {
    let s = frames.shape();
    let (n, h, w) = (s[0], s[1], s[2]);
    let params = PersonParams {
        size,
        margin,
        appearance: Appearance::parse(appearance).map_err(PyValueError::new_err)?,
        threshold,
        ..PersonParams::default()
    };
    let data = values(&frames);
    let (view, boxes) = guarded(py, || {
        features::person_view(&GrayVideo::new(&data, w, h)?, &params)
    })?;
    let boxes = boxes
        .iter()
        .flat_map(|b| [b.cx, b.cy, b.width, b.height])
        .collect();
    Ok((cube(py, (n, size, size), view), matrix(py, n, 4, boxes)))
}

/// Registers the feature functions and classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::add_functions!(m; silhouette, optical_flow, salient_points, sift3d, extract_features,
        word_histograms, person_view);
    m.add_class::<PyVocabulary>()?;
    m.add_class::<PyWordGrouping>()?;
    Ok(())
}
