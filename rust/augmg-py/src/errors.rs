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
use pyo3::PyErrArguments;
use std::fmt::Display;
use std::io;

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

/// The arguments of `OSError(errno, strerror, filename)`: Python picks the subclass from the
/// errno (`FileNotFoundError`, `IsADirectoryError`, `PermissionError`, ...).
struct OsErrorArgs {
    errno: Option<i32>,
    kind: io::ErrorKind,
    strerror: String,
    filename: String,
}

impl PyErrArguments for OsErrorArgs {
    fn arguments(self, py: Python<'_>) -> Py<PyAny> {
        // The platform's own number for errors that did not come from the OS.
        let name = match self.kind {
            io::ErrorKind::NotFound => Some("ENOENT"),
            io::ErrorKind::PermissionDenied => Some("EACCES"),
            io::ErrorKind::IsADirectory => Some("EISDIR"),
            io::ErrorKind::NotADirectory => Some("ENOTDIR"),
            io::ErrorKind::AlreadyExists => Some("EEXIST"),
            io::ErrorKind::InvalidInput => Some("EINVAL"),
            io::ErrorKind::FileTooLarge => Some("EFBIG"),
            io::ErrorKind::OutOfMemory => Some("ENOMEM"),
            _ => None,
        };
        let errno = self.errno.or_else(|| {
            let module = py.import("errno").ok()?;
            module.getattr(name?).ok()?.extract::<i32>().ok()
        });
        let args = match errno {
            Some(n) => (n, self.strerror, self.filename).into_pyobject(py),
            // No number: a plain OSError whose message names the file.
            None => (format!("{}: {}", self.filename, self.strerror),).into_pyobject(py),
        };
        args.map_or_else(|_| py.None(), |t| t.into_any().unbind())
    }
}

/// An `OSError` of the right subclass for `source`, naming `path`: str() reads
/// "[Errno 21] is a directory, not a BVH file: '/tmp'".
pub fn os_error(path: impl Display, source: &io::Error) -> PyErr {
    let text = source.to_string();
    let strerror = match source.raw_os_error() {
        Some(n) => text
            .strip_suffix(&format!(" (os error {n})"))
            .unwrap_or(&text)
            .to_string(),
        None => text,
    };
    PyOSError::new_err(OsErrorArgs {
        errno: source.raw_os_error(),
        kind: source.kind(),
        strerror,
        filename: path.to_string(),
    })
}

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
            MotionError::Io { path, source } => os_error(path.display(), &source),
            MotionError::Invalid(_) => PyValueError::new_err(self.to_string()),
        }
    }
}

impl ToPyErr for GraphError {
    fn to_py_err(self) -> PyErr {
        match self {
            GraphError::Motion(e) => e.to_py_err(),
            GraphError::Io { path, source } => os_error(path.display(), &source),
            GraphError::Invalid(_) => PyValueError::new_err(self.to_string()),
            GraphError::Cancelled => Cancelled::new_err("cancelled"),
        }
    }
}

/// `ToPyErr` for errors whose `Io` variant is an `OSError` and every other a `ValueError`;
/// `$shown` turns the variant's path into text.
macro_rules! io_or_value_error {
    ($($error:ty => $shown:expr),*) => {$(
        impl ToPyErr for $error {
            fn to_py_err(self) -> PyErr {
                match self {
                    Self::Io { path, source } => os_error($shown(&path), &source),
                    other => PyValueError::new_err(other.to_string()),
                }
            }
        }
    )*};
}

io_or_value_error!(
    LearnError => |p: &String| p.clone(),
    BehaviourError => |p: &String| p.clone(),
    PoseError => |p: &std::path::PathBuf| p.display().to_string(),
    PngError => |p: &std::path::PathBuf| p.display().to_string()
);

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
            RecognitionError::Learn(e @ LearnError::Io { .. }) => e.to_py_err(),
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
