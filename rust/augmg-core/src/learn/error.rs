//! Errors of the learning stages.

/// What can go wrong when fitting or applying a model.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// Input shapes or values that the model cannot use (the message says which).
    #[error("invalid input: {0}")]
    Invalid(String),
    /// A saved model that cannot be read (wrong kind, version or corrupt bytes).
    #[error("cannot read model: {0}")]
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

/// Checks that `data` holds whole rows of `dim` values and returns the row count.
pub(crate) fn rows(data_len: usize, dim: usize, what: &str) -> Result<usize, LearnError> {
    if dim == 0 {
        return Err(LearnError::Invalid(format!("{what}: dimension is 0")));
    }
    if !data_len.is_multiple_of(dim) {
        return Err(LearnError::Invalid(format!(
            "{what}: {data_len} values are not whole rows of {dim}"
        )));
    }
    Ok(data_len / dim)
}
