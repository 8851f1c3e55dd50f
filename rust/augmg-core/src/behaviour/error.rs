//! Errors of the behaviour model and its HMMs.

/// What can go wrong when building, fitting, applying or reading a behaviour model.
#[derive(Debug, thiserror::Error)]
pub enum BehaviourError {
    /// Parameters or data the model cannot use (the message says which and where).
    #[error("{0}")]
    Invalid(String),
    /// A sequence that has probability zero under the model (the message says which).
    #[error("{0}")]
    Impossible(String),
    /// A saved model that cannot be read (wrong kind, version or corrupt text).
    #[error("cannot read behaviour model: {0}")]
    Format(String),
    /// Reading or writing a model file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

pub(crate) fn invalid(message: impl Into<String>) -> BehaviourError {
    BehaviourError::Invalid(message.into())
}
