//! The commands behind the binary: each takes parsed arguments and does the work, so the binary
//! only parses and prints (and everything here is testable).
//!
//! - [`run`]: `facetwin run` (a face through the twin, a cylinder scenario on the plant or the
//!   twin, the viewer when a display is present) and `facetwin paper`;
//! - [`rig`]: `rig-emulator`, `rig` and `bench rig`, the commands that speak Modbus TCP;
//! - [`view`]: `snapshot` and `view`, a face drawn offscreen or in a window;
//! - [`bench`]: `bench face`, `bench face-scaling` and `bench render`;
//! - [`study`]: `study run`, `merge`, `export` and `report`.

pub mod bench;
pub mod rig;
pub mod run;
pub mod study;
pub mod view;

use crate::face::FaceRunError;
use crate::output::OutputError;
use crate::paper::PaperError;
use crate::recording_log::LogError;
use crate::render::RenderError;
use crate::scenario::ScenarioError;
use std::path::PathBuf;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Results could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The paper reproduction failed.
    #[error(transparent)]
    Paper(#[from] PaperError),
    /// A face run failed (its results up to the failure are written).
    #[error(transparent)]
    Face(#[from] FaceRunError),
    /// The face model could not be built.
    #[error(transparent)]
    Model(#[from] crate::twin::TwinError),
    /// The run log could not be opened or written.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The twin backend could not be built.
    #[error(transparent)]
    TwinBackend(#[from] crate::backend::twin::TwinBackendError),
    /// A calibration could not be read or applied.
    #[error(transparent)]
    Calibration(#[from] crate::calibrate::CalibrateError),
    /// The OPC UA server could not start.
    #[cfg(feature = "opcua")]
    #[error(transparent)]
    OpcUa(#[from] crate::opcua::OpcUaError),
    /// A backend stopped a run (its results up to there are written).
    #[error("{0}")]
    Stopped(String),
    /// A face scenario could not be loaded for the viewer.
    #[error("loading {}", .path.display())]
    Loading {
        /// Scenario file.
        path: PathBuf,
        /// Why.
        source: Box<AppError>,
    },
    /// A face scenario's twin could not be built for the viewer.
    #[error("building {}", .path.display())]
    Building {
        /// Scenario file.
        path: PathBuf,
        /// Why.
        source: crate::twin::TwinError,
    },
    /// A face scenario could not be loaded with another number of supports.
    #[error("{} with {supports} supports", .path.display())]
    Resized {
        /// Scenario file.
        path: PathBuf,
        /// The number of supports asked for.
        supports: usize,
        /// Why.
        source: ScenarioError,
    },
    /// The viewer's input script could not be read.
    #[error("reading the script")]
    Script(#[source] RenderError),
    /// The window failed (a missing display is not this: the caller falls back).
    #[error("viewer")]
    Viewer(#[source] RenderError),
    /// A frame could not be rendered to a PNG.
    #[error("snapshot to {}", .path.display())]
    Snapshot {
        /// The PNG.
        path: PathBuf,
        /// Why.
        source: RenderError,
    },
    /// The render benchmark failed.
    #[error("render benchmark")]
    RenderBench(#[source] RenderError),
    /// A folder could not be created.
    #[error("creating {}", .path.display())]
    Creating {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("writing {}", .path.display())]
    Writing {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The rerun application id of everything facetwin logs (the viewer groups recordings by it).
pub const RERUN_APP_ID: &str = "facetwin";

/// The folder of the shipped scenarios (`assets/scenarios`, see [`crate::assets::dir`]).
pub fn scenarios_dir() -> PathBuf {
    crate::assets::dir("scenarios")
}

/// The shipped default face scenario.
pub fn default_face_scenario() -> PathBuf {
    scenarios_dir().join("face-30.toml")
}

/// Where the shipped rig maps live (`assets/rig`, see [`crate::assets::dir`]).
pub fn rig_dir() -> PathBuf {
    crate::assets::dir("rig")
}

/// Where the benchmark scene's friction draws live: `assets/bench/friction_N{N}.txt`, the same
/// draws the reference engines used (`FACETWIN_BENCH_DIR` overrides).
pub fn bench_friction_dir() -> PathBuf {
    if let Ok(d) = std::env::var("FACETWIN_BENCH_DIR") {
        return PathBuf::from(d);
    }
    crate::assets::dir("bench")
}
