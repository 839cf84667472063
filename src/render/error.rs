//! The renderer's error type.

use std::path::PathBuf;

/// Why the renderer could not open a window or draw a picture.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// There is no display to open a window on (`DISPLAY` and `WAYLAND_DISPLAY` unset,
    /// or the windowing system refused to connect): fall back to headless rendering.
    #[error("no display: {0}")]
    NoDisplay(String),
    /// No graphics adapter at all (not even a software one such as lavapipe).
    #[error("no graphics adapter: {0}")]
    NoAdapter(String),
    /// The adapter would not give a device.
    #[error("cannot open the graphics device: {0}")]
    Device(String),
    /// The window's surface could not be created or configured.
    #[error("window surface: {0}")]
    Surface(String),
    /// The event loop failed while running.
    #[error("window event loop: {0}")]
    EventLoop(String),
    /// Reading back the rendered image failed.
    #[error("reading the frame back from the GPU: {0}")]
    Readback(String),
    /// A script or output file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The PNG encoder failed.
    #[error("{}: PNG: {message}", path.display())]
    Png {
        /// The file being written.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// A line of a window script could not be parsed.
    #[error("{}:{line}: {message}", path.display())]
    Script {
        /// The script file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An argument is out of range (e.g. a zero image size).
    #[error("{0}")]
    Invalid(String),
}

impl RenderError {
    /// True for [`RenderError::NoDisplay`]: the caller should render headless instead.
    pub fn is_no_display(&self) -> bool {
        matches!(self, Self::NoDisplay(_))
    }
}
