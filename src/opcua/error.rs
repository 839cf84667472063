//! What can go wrong starting the OPC UA server.

use std::path::PathBuf;

/// Why the OPC UA server could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OpcUaError {
    /// The endpoint URL of `--opcua` is not `opc.tcp://HOST:PORT[/PATH]`.
    #[error("--opcua {url:?}: {why}")]
    Endpoint {
        /// The URL given.
        url: String,
        /// What is wrong with it.
        why: String,
    },
    /// Security is required and no user file was given.
    #[error(
        "the OPC UA server on {url} requires security (Basic256Sha256 with user names and \
         passwords): give the users with --opcua-users FILE"
    )]
    NoUsers {
        /// The endpoint URL.
        url: String,
    },
    /// The user file could not be read.
    #[error("reading {}", .path.display())]
    ReadingUsers {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A line of the user file is not `name:password`.
    #[error("{}:{line}: {why}", .path.display())]
    Users {
        /// The file.
        path: PathBuf,
        /// Line number (from 1).
        line: usize,
        /// What is wrong with it.
        why: String,
    },
    /// A vendored NodeSet2 file could not be read.
    #[error("NodeSet {file}: {why}")]
    NodeSet {
        /// The file name under `assets/opcua/`.
        file: &'static str,
        /// Why.
        why: String,
    },
    /// The server's tokio runtime could not be started.
    #[error("starting the OPC UA server's runtime")]
    Runtime(#[source] std::io::Error),
    /// The endpoint's address could not be bound.
    #[error("binding the OPC UA endpoint {url}")]
    Bind {
        /// The endpoint URL.
        url: String,
        /// Why.
        source: std::io::Error,
    },
    /// The stack refused the configuration.
    #[error("OPC UA server: {0}")]
    Server(String),
}
