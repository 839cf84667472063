//! The one error type of the twin's model loading and instancing.

use std::path::{Path, PathBuf};

/// Why a robot description could not be loaded or instanced.
///
/// Every variant names the file it came from; the ones about content also name
/// the element (`link 'canopy'`, `joint 'ram'`, `loop joint 'leg_left_canopy'`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TwinError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file that was being read.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The file is not well-formed XML/URDF or TOML; `message` is the parser's.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file that failed to parse.
        path: PathBuf,
        /// The parser's own message.
        message: String,
    },
    /// The file parses but one of its elements is inconsistent or unsupported.
    #[error("{}: {element}: {message}", path.display())]
    Invalid {
        /// The file holding the element.
        path: PathBuf,
        /// The element, e.g. `joint 'ram'`.
        element: String,
        /// What is wrong with it.
        message: String,
    },
}

impl TwinError {
    pub(crate) fn invalid(
        path: &Path,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            element: element.into(),
            message: message.into(),
        }
    }
}
