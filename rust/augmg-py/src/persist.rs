//! The save/load plumbing every saved model shares: versioned bytes (`to_bytes`,
//! `from_bytes`) and files in the core's checksummed container (`save`, `load`), written once
//! for every class that wraps such a model in `inner`.

use std::path::Path;

use augmg_core::features::{Vocabulary, WordGrouping};
use augmg_core::learn::{persist, LearnError, Pca, Saved, Svm};
use augmg_core::recognition::{ActionRecognizer, PoseRecognizer, RecognitionError};

use crate::errors::ToPyErr;

/// A core model with versioned bytes and a file form.
pub trait Persisted: Sized + Sync {
    /// The core error its decoding (and file access) reports.
    type Error: ToPyErr + Send + From<LearnError>;

    /// The model as versioned bytes.
    fn to_bytes(&self) -> Vec<u8>;

    /// A model from `to_bytes` output.
    fn from_bytes(bytes: &[u8]) -> Result<Self, Self::Error>;

    /// Writes the bytes to `path` in the core's checksummed container.
    fn save(&self, path: &Path) -> Result<(), Self::Error> {
        Ok(persist::save(path, &self.to_bytes())?)
    }

    /// Reads a file written by `save`.
    fn load(path: &Path) -> Result<Self, Self::Error> {
        Self::from_bytes(&persist::load(path)?)
    }
}

/// `Persisted` for core models saved alone in the container ([`Saved`]).
macro_rules! persisted_saved {
    ($($model:ty),* $(,)?) => {$(
        impl Persisted for $model {
            type Error = LearnError;

            fn to_bytes(&self) -> Vec<u8> {
                Saved::to_bytes(self)
            }

            fn from_bytes(bytes: &[u8]) -> Result<Self, LearnError> {
                <$model as Saved>::from_bytes(bytes)
            }
        }
    )*};
}

persisted_saved!(Vocabulary, WordGrouping, Pca, Svm);

/// `Persisted` for the recognisers: their own bytes and files (load errors name the file).
macro_rules! persisted_recognizers {
    ($($model:ident),* $(,)?) => {$(
        impl Persisted for $model {
            type Error = RecognitionError;

            fn to_bytes(&self) -> Vec<u8> {
                $model::to_bytes(self)
            }

            fn from_bytes(bytes: &[u8]) -> Result<Self, RecognitionError> {
                $model::from_bytes(bytes)
            }

            fn save(&self, path: &Path) -> Result<(), RecognitionError> {
                $model::save(self, path)
            }

            fn load(path: &Path) -> Result<Self, RecognitionError> {
                $model::load(path)
            }
        }
    )*};
}

persisted_recognizers!(ActionRecognizer, PoseRecognizer);

/// The one `#[pymethods]` block of a class `$class { inner: M }` with `M: Persisted`: the
/// methods (and getter table) written after the header, as `class_methods!` takes them, then
/// `to_bytes` and `from_bytes` and, with files, `save`, `load` and `__eq__`. The header is
/// `Class as "noun"` (docs "The noun as versioned bytes.", "A noun from `to_bytes` output.",
/// "Writes the noun to a file.", "Reads a noun file.") or
/// `Class ["to_bytes doc", "from_bytes doc"] ["save doc", "load doc"]`; `with files` or the
/// second pair of docs adds the file methods.
macro_rules! persisted_pymethods {
    ($class:ident as $noun:literal with files; $($methods:tt)*) => {
        $crate::persist::persisted_pymethods! {
            $class [
                concat!("The ", $noun, " as versioned bytes."),
                concat!("A ", $noun, " from `to_bytes` output.")
            ] [concat!("Writes the ", $noun, " to a file."), concat!("Reads a ", $noun, " file.")];
            $($methods)*
        }
    };
    ($class:ident as $noun:literal; $($methods:tt)*) => {
        $crate::persist::persisted_pymethods! {
            $class [
                concat!("The ", $noun, " as versioned bytes."),
                concat!("A ", $noun, " from `to_bytes` output.")
            ];
            $($methods)*
        }
    };
    (
        $class:ident [$to_doc:expr, $from_doc:expr] $([$save_doc:expr, $load_doc:expr])?;
        $($methods:tt)*
    ) => {
        $crate::methods::class_methods! {
            impl $class {
                #[doc = $to_doc]
                fn to_bytes<'py>(
                    &self,
                    py: ::pyo3::Python<'py>,
                ) -> ::pyo3::Bound<'py, ::pyo3::types::PyBytes> {
                    let bytes = $crate::persist::Persisted::to_bytes(&self.inner);
                    ::pyo3::types::PyBytes::new(py, &bytes)
                }

                #[doc = $from_doc]
                #[staticmethod]
                fn from_bytes(py: ::pyo3::Python<'_>, data: &[u8]) -> ::pyo3::PyResult<Self> {
                    $crate::errors::guarded(py, || $crate::persist::Persisted::from_bytes(data))
                        .map(|inner| Self { inner })
                }

                $(
                    #[doc = $save_doc]
                    fn save(
                        &self,
                        py: ::pyo3::Python<'_>,
                        path: ::std::path::PathBuf,
                    ) -> ::pyo3::PyResult<()> {
                        let model = &self.inner;
                        $crate::errors::guarded(py, || {
                            $crate::persist::Persisted::save(model, &path)
                        })
                    }

                    #[doc = $load_doc]
                    #[staticmethod]
                    fn load(
                        py: ::pyo3::Python<'_>,
                        path: ::std::path::PathBuf,
                    ) -> ::pyo3::PyResult<Self> {
                        $crate::errors::guarded(py, || $crate::persist::Persisted::load(&path))
                            .map(|inner| Self { inner })
                    }

                    fn __eq__(&self, other: &Self) -> bool {
                        self.inner == other.inner
                    }
                )?
            }
            $($methods)*
        }
    };
}

pub(crate) use persisted_pymethods;
