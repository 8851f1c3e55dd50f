//! Learning stages as thin numpy functions and classes: k-means, PCA, RBF SVMs, label smoothing.

use augmg_core::learn::{self, Components, Gamma, KMeansParams, Pca, Strategy, Svm, SvmParams};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{matrix, on_values, values, vector};
use crate::errors::guarded;
use crate::persist::persisted_pymethods;

/// Flat k-means (greedy k-means++ and Lloyd, scikit-learn's rules) of data (N, D) float32:
/// returns (centers (k, D), labels (N,), inertia, iterations).
#[pyfunction]
#[pyo3(signature = (data, k, seed=0, max_iter=300, tol=1e-4, n_init=1))]
#[allow(clippy::type_complexity)]
pub fn kmeans<'py>(
    py: Python<'py>,
    data: PyReadonlyArray2<'py, f32>,
    k: usize,
    seed: u64,
    max_iter: usize,
    tol: f64,
    n_init: usize,
) -> PyResult<(
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<u32>>,
    f64,
    usize,
)> {
    let dim = data.shape()[1];
    let params = KMeansParams {
        k,
        max_iter,
        tol,
        n_init,
        seed,
    };
    let fit = on_values(py, &data, |d| learn::kmeans(d, dim, &params))?;
    let k = fit.k();
    Ok((
        matrix(py, k, dim, fit.centers),
        vector(py, fit.labels),
        fit.inertia,
        fit.iterations,
    ))
}

/// Majority vote of per-frame labels over a window (thesis default 6 frames).
#[pyfunction]
#[pyo3(signature = (labels, window=learn::DEFAULT_SMOOTHING_WINDOW))]
pub fn smooth_labels<'py>(
    py: Python<'py>,
    labels: PyReadonlyArray1<'py, u32>,
    window: usize,
) -> Bound<'py, PyArray1<u32>> {
    let v = values(&labels);
    vector(py, learn::smooth_labels(&v, window))
}

/// Principal component analysis (fit on (N, D) float32).
#[pyclass(name = "Pca", module = "augmg._native", frozen)]
pub struct PyPca {
    inner: Pca,
}

persisted_pymethods! {
    PyPca as "model";

    /// Fits: keep `n_components` axes, or else the fewest explaining more than `variance`.
    #[staticmethod]
    #[pyo3(signature = (data, n_components=None, variance=0.95))]
    fn fit(
        py: Python<'_>,
        data: PyReadonlyArray2<'_, f32>,
        n_components: Option<usize>,
        variance: f64,
    ) -> PyResult<Self> {
        let dim = data.shape()[1];
        let keep = match n_components {
            Some(c) => Components::Count(c),
            None => Components::Variance(variance),
        };
        on_values(py, &data, |d| Pca::fit(d, dim, keep)).map(|inner| Self { inner })
    }

    /// Projects rows (N, D) onto the components: (N, m) float32.
    fn transform<'py>(
        &self,
        py: Python<'py>,
        data: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let out = on_values(py, &data, |d| self.inner.transform(d))?;
        Ok(matrix(py, data.shape()[0], self.inner.n_components(), out))
    }

    /// Principal axes (m, D), by decreasing variance.
    #[getter]
    fn components<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(
            py,
            self.inner.n_components(),
            self.inner.dim,
            self.inner.components.clone(),
        )
    }

    /// Variance along each axis.
    #[getter]
    fn explained_variance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.explained_variance.clone())
    }

    /// Fraction of the total variance along each axis.
    #[getter]
    fn explained_variance_ratio<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.explained_variance_ratio.clone())
    }

    /// Per-feature training mean.
    #[getter]
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.mean.clone())
    }
}

/// An RBF width from Python: a float, "scale" or "auto".
fn parse_gamma(g: &Bound<'_, PyAny>) -> PyResult<Gamma> {
    match g.extract::<String>() {
        Ok(s) => Gamma::parse(&s).map_err(PyValueError::new_err),
        Err(_) => Ok(Gamma::Value(g.extract::<f64>()?)),
    }
}

/// A multi-class scheme by name.
fn parse_strategy(s: &str) -> PyResult<Strategy> {
    Strategy::parse(s).map_err(PyValueError::new_err)
}

/// A multi-class RBF SVM (thesis: one-vs-all, one-vs-one breaks ties).
#[pyclass(name = "Svm", module = "augmg._native", frozen)]
pub struct PySvm {
    inner: Svm,
}

persisted_pymethods! {
    PySvm as "model" with files;
    getters(inner) {
        /// Class labels, ascending (score columns follow this order).
        classes: Vec<u32> = inner.classes.clone();
        /// The RBF width used.
        gamma: f64 = inner.gamma;
        /// The multi-class strategy.
        strategy: &'static str = inner.strategy.name();
        /// Number of distinct support vectors over all machines.
        support_vector_count: usize = inner.support_vector_count();
    }

    /// Trains on features (N, D) float32 and labels (N,) uint32. `gamma` is a float, "scale" or
    /// "auto"; `strategy` is "ova_ovo" (thesis), "ovo" (as scikit-learn SVC) or "ova".
    #[staticmethod]
    #[pyo3(signature = (x, y, c=1.0, gamma=None, strategy="ova_ovo", tol=1e-3, cache_mb=200))]
    #[allow(clippy::too_many_arguments)]
    fn train(
        py: Python<'_>,
        x: PyReadonlyArray2<'_, f32>,
        y: PyReadonlyArray1<'_, u32>,
        c: f64,
        gamma: Option<Bound<'_, PyAny>>,
        strategy: &str,
        tol: f64,
        cache_mb: usize,
    ) -> PyResult<Self> {
        let gamma = gamma
            .map(|g| parse_gamma(&g))
            .transpose()?
            .unwrap_or(Gamma::Scale);
        let params = SvmParams {
            c,
            gamma,
            tol,
            cache_mb,
            strategy: parse_strategy(strategy)?,
        };
        let dim = x.shape()[1];
        let (rx, ry) = (&*values(&x), &*values(&y));
        guarded(py, || Svm::train(rx, dim, ry, &params)).map(|inner| Self { inner })
    }

    /// Predicted labels (N,) of features (N, D).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let labels = on_values(py, &x, |d| self.inner.predict(d))?;
        Ok(vector(py, labels))
    }

    /// Labels (N,) and scores (N, classes): one-vs-all decision values (votes for "ovo").
    #[allow(clippy::type_complexity)]
    fn predict_scores<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(Bound<'py, PyArray1<u32>>, Bound<'py, PyArray2<f64>>)> {
        let p = on_values(py, &x, |d| self.inner.predict_scores(d))?;
        let (n, k) = (x.shape()[0], self.inner.classes.len());
        Ok((vector(py, p.labels), matrix(py, n, k, p.scores)))
    }
}

/// Registers the learning functions and classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::add_functions!(m; kmeans, smooth_labels);
    m.add_class::<PyPca>()?;
    m.add_class::<PySvm>()?;
    Ok(())
}
