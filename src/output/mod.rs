//! Writing a run's results: `timeseries.csv` (see [`crate::sim::Recording::write_csv`]) and
//! `metrics.json` (see [`crate::metrics::RunMetrics`]). Every CSV table goes through
//! [`CsvTable`].

pub mod csv_table;

pub use csv_table::CsvTable;

use crate::metrics::RunMetrics;
use crate::sim::Recording;
use std::path::{Path, PathBuf};

/// A result file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Creating or writing a file failed.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The run log could not be written.
    #[error("run log: {message}")]
    Log {
        /// What went wrong.
        message: String,
    },
    /// A plot could not be drawn.
    #[error("{path}: cannot draw the plot: {message}")]
    Plot {
        /// The image.
        path: PathBuf,
        /// The plotting library's message.
        message: String,
    },
}

impl OutputError {
    pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Write `dir/timeseries.csv` and `dir/metrics.json`, creating `dir`.
pub fn write_run(dir: &Path, rec: &Recording, metrics: &RunMetrics) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::io(dir))?;
    let csv = dir.join("timeseries.csv");
    rec.write_csv(&csv)?;
    write_json(&dir.join("metrics.json"), metrics)
}

/// Write any serialisable value as pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| OutputError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(path, text + "\n").map_err(OutputError::io(path))
}
