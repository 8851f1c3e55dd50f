//! `Progress`: the one progress-and-cancel handle every long binding takes.

use std::sync::Arc;

use augmg_core::progress::Progress;
use pyo3::prelude::*;

/// Progress of a long computation; `cancel()` stops it (it raises `Cancelled`).
#[pyclass(name = "Progress", module = "augmg._native", frozen)]
pub struct PyProgress {
    pub inner: Arc<Progress>,
}

#[pymethods]
impl PyProgress {
    #[new]
    fn new() -> Self {
        PyProgress {
            inner: Arc::new(Progress::new()),
        }
    }

    /// Fraction of the work done, 0..1.
    #[getter]
    fn fraction(&self) -> f64 {
        self.inner.fraction()
    }

    /// Ask the computation to stop.
    fn cancel(&self) {
        self.inner.cancel()
    }

    /// True once cancelled.
    #[getter]
    fn cancelled(&self) -> bool {
        self.inner.is_cancelled()
    }

    /// Adds `units` of work to the total (for work driven from Python, such as the parts of
    /// a build on an executor).
    fn add_work(&self, units: u64) {
        self.inner.add_total(units)
    }

    /// Marks `units` of that work done.
    fn advance(&self, units: u64) {
        self.inner.advance(units)
    }
}

/// The core handle of an optional `progress` argument (a fresh one when none is given).
pub fn progress_of(progress: Option<PyRef<'_, PyProgress>>) -> Arc<Progress> {
    progress.map(|p| p.inner.clone()).unwrap_or_default()
}
