//! Errors of the benchmark scenes.

use std::path::PathBuf;

/// What can go wrong while setting up or running a benchmark scene.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The directory that should hold `friction_N{N}.txt` files does not exist.
    #[error("friction directory {dir} does not exist")]
    FrictionDirMissing {
        /// The directory that was looked in.
        dir: PathBuf,
    },
    /// A friction file exists but could not be read.
    #[error("cannot read friction file {path}: {source}")]
    FrictionRead {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A line of a friction file is not a friction coefficient.
    #[error("{path}:{line}: {reason}")]
    FrictionMalformed {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A friction file holds fewer (or more) coefficients than there are supports.
    #[error("{path}: holds {found} friction coefficients, expected {expected} (one per support)")]
    FrictionCount {
        /// The file.
        path: PathBuf,
        /// Coefficients found.
        found: usize,
        /// Coefficients needed.
        expected: usize,
    },
    /// The configuration cannot describe a face.
    #[error("invalid bench configuration: {0}")]
    InvalidConfig(String),
    /// The simulation produced a non-finite state.
    #[error("simulation diverged at t = {time_s} s (body state became non-finite)")]
    Diverged {
        /// Simulated time when the divergence was detected.
        time_s: f64,
    },
}
