//! Python exceptions and the one boundary guard: work runs without the GIL, core errors become
//! the matching Python exception and a panic becomes an exception too (never an abort).

use augmg_core::behaviour::BehaviourError;
use augmg_core::features::FeatureError;
use augmg_core::graph::GraphError;
use augmg_core::learn::LearnError;
use augmg_core::motion::MotionError;
use augmg_core::png::PngError;
use augmg_core::pose::PoseError;
use augmg_core::recognition::RecognitionError;
use augmg_core::video::VideoError as CoreVideoError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    _native,
    BvhError,
    PyValueError,
    "A malformed BVH file; the message names the file and line."
);

pyo3::create_exception!(
    _native,
    Cancelled,
    pyo3::exceptions::PyException,
    "A long computation stopped because its Progress was cancelled."
);

pyo3::create_exception!(
    _native,
    VideoError,
    PyValueError,
    "A video or image sequence that cannot be decoded; the message names the file and frame."
);

/// A core error as the Python exception a caller sees.
pub trait ToPyErr {
    /// The exception for this error: `OSError` for files, `ValueError` for bad input, ...
    fn to_py_err(self) -> PyErr;

    /// The exception for a panic inside the work (`RuntimeError` unless a stage says otherwise).
    fn panic_err(message: String) -> PyErr {
        PyRuntimeError::new_err(message)
    }
}

impl ToPyErr for PyErr {
    fn to_py_err(self) -> PyErr {
        self
    }
}

impl ToPyErr for MotionError {
    fn to_py_err(self) -> PyErr {
        match self {
            MotionError::Bvh { .. } => BvhError::new_err(self.to_string()),
            MotionError::Io { .. } => PyOSError::new_err(self.to_string()),
            MotionError::Invalid(_) => PyValueError::new_err(self.to_string()),
        }
    }
}

impl ToPyErr for GraphError {
    fn to_py_err(self) -> PyErr {
        match self {
            GraphError::Motion(e) => e.to_py_err(),
            GraphError::Io { .. } => PyOSError::new_err(self.to_string()),
            GraphError::Invalid(_) => PyValueError::new_err(self.to_string()),
            GraphError::Cancelled => Cancelled::new_err("cancelled"),
        }
    }
}

/// `ToPyErr` for errors whose `Io` variant is an `OSError` and every other a `ValueError`.
macro_rules! io_or_value_error {
    ($($error:ty),*) => {$(
        impl ToPyErr for $error {
            fn to_py_err(self) -> PyErr {
                if matches!(self, Self::Io { .. }) {
                    PyOSError::new_err(self.to_string())
                } else {
                    PyValueError::new_err(self.to_string())
                }
            }
        }
    )*};
}

io_or_value_error!(LearnError, PngError, PoseError, BehaviourError);

impl ToPyErr for FeatureError {
    fn to_py_err(self) -> PyErr {
        match self {
            FeatureError::Learn(e) => e.to_py_err(),
            _ => PyValueError::new_err(self.to_string()),
        }
    }
}

impl ToPyErr for RecognitionError {
    fn to_py_err(self) -> PyErr {
        match self {
            RecognitionError::Cancelled => Cancelled::new_err("cancelled"),
            RecognitionError::Learn(LearnError::Io { .. }) => PyOSError::new_err(self.to_string()),
            RecognitionError::Pose(e) => e.to_py_err(),
            _ => PyValueError::new_err(self.to_string()),
        }
    }
}

impl ToPyErr for CoreVideoError {
    fn to_py_err(self) -> PyErr {
        VideoError::new_err(self.to_string())
    }

    fn panic_err(message: String) -> PyErr {
        VideoError::new_err(message)
    }
}

/// Maps a core error to the matching Python exception.
pub fn to_py<E: ToPyErr>(err: E) -> PyErr {
    err.to_py_err()
}

/// Runs `work` without the GIL; its error becomes the matching exception, a panic
/// "internal error in augmg core: ..." (a `RuntimeError`, a `VideoError` for decoding).
pub fn guarded<T, E, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    E: ToPyErr + Send,
    F: FnOnce() -> Result<T, E> + Send,
{
    let outcome = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)));
    match outcome {
        Ok(result) => result.map_err(E::to_py_err),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(E::panic_err(format!(
                "internal error in augmg core: {what}"
            )))
        }
    }
}
