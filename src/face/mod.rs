//! The face twin: N URDF shield supports and N line pans in rapier3d, every hydraulic cylinder a
//! force element driven by the core's plant and controllers, the advance cycle and its
//! sequencer, and face-straightness metrics.

pub mod coal;
pub mod config;
pub mod cycle;
pub mod floor;
pub mod output;
pub mod pace;
pub mod report;
pub mod rerun_log;
pub mod roof;
pub mod run;
pub mod scaling;
pub mod scene;
pub mod soft_floor;
pub mod statics;
pub mod straightness;
pub mod world;

pub use config::FaceScenario;
pub use output::{run_face, CsvObserver, FaceInput, FaceObserver, FaceRunError};
pub use pace::Pacer;
pub use run::{CycleMetrics, FaceMetrics, FaceSim};
