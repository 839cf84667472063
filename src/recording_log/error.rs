//! Why logging a run failed.

use std::path::PathBuf;

/// A run log could not be opened, written or closed.
///
/// Every variant names the entity path or the target that failed, so a caller can report it
/// once and return it; the logger itself never prints.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The application id is empty.
    #[error("application id {app_id:?}: must not be empty")]
    AppId {
        /// The id given.
        app_id: String,
    },
    /// The `.rrd` file could not be created.
    #[error("{path}: cannot create the recording: {source}")]
    Create {
        /// The file.
        path: PathBuf,
        /// rerun's reason.
        source: re_sdk::RecordingStreamError,
    },
    /// The gRPC address is not a valid rerun proxy URL.
    #[error("{url}: not a rerun viewer address: {source}")]
    Address {
        /// The URL built from the address.
        url: String,
        /// rerun's reason.
        source: re_sdk::RecordingStreamError,
    },
    /// No viewer answered at the address within the connect timeout.
    #[error("{url}: no rerun viewer answered ({message}); start one with `rerun` first")]
    Connect {
        /// The URL.
        url: String,
        /// rerun's reason.
        message: String,
    },
    /// Logging to one entity failed.
    #[error("{entity}: cannot log: {source}")]
    Log {
        /// The entity path.
        entity: String,
        /// rerun's reason.
        source: re_sdk::RecordingStreamError,
    },
    /// A column of values for one entity could not be serialised.
    #[error("{entity}: cannot serialise the column: {source}")]
    Serialize {
        /// The entity path.
        entity: String,
        /// rerun's reason.
        source: re_sdk::SerializationError,
    },
    /// A value handed to the logger is unusable (non-finite pose, bad mesh index, ...).
    #[error("{entity}: {reason}")]
    Invalid {
        /// The entity path.
        entity: String,
        /// What is wrong.
        reason: String,
    },
    /// Pending data could not be flushed to the target.
    #[error("{target}: cannot flush the recording: {message}")]
    Flush {
        /// The file or URL.
        target: String,
        /// rerun's reason.
        message: String,
    },
}
