//! The one error type of weldcheck-detect: every failure as one line naming what and where.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    #[error(transparent)]
    Record(#[from] weldcheck_record::RecordError),
    /// A record that cannot be analysed as it is (no ABA, too short, bad rate).
    #[error("{name}: {message}")]
    Unusable { name: String, message: String },
    /// An option outside its range.
    #[error("option {name} = {value} is out of range, expected {expected}")]
    Option { name: &'static str, value: f64, expected: &'static str },
    /// A model file that cannot be read, parsed or used.
    #[error("{path}: {message}")]
    Model { path: PathBuf, message: String },
    /// A set file (set.json, a Parquet shard) that cannot be read.
    #[error(transparent)]
    SetFile(#[from] weldcheck_set::SetFileError),
    /// A set folder whose shards are not one whole set.
    #[error(transparent)]
    Incomplete(#[from] weldcheck_set::Incomplete),
    /// A training set that cannot be used.
    #[error("{0}")]
    Training(String),
}

impl DetectError {
    pub(crate) fn record(name: impl Into<String>, message: impl Into<String>) -> Self {
        DetectError::Unusable { name: name.into(), message: message.into() }
    }
}
