//! Engine-neutral benchmark scenes, built in rapier so the twin's speed and behaviour can be
//! compared with other engines running the same scene.
//!
//! [`run_face_bench`] builds the straight face of N supports and pans (base, canopy, pan, leg,
//! advancing ram, conveyor chain or held pans), drives every ram with the valve-controlled
//! cylinder and its PI loop, and reports timing and the face's geometry (travel, straightness).
//! It sits outside the twin's control loop: it exercises the same physics settings
//! ([`face_integration_parameters`]) the twin uses.

mod error;
mod face_scene;
mod friction;
mod hydraulics;
mod report;
mod settings;

pub use error::BenchError;
pub use face_scene::{
    run_face_bench, FaceBenchConfig, FaceVariant, PanHold, RamMode, CHAIN_SOFTNESS,
};
pub use friction::{load_or_draw_friction, FrictionSource, FRICTION_MAX, FRICTION_MIN};
pub use hydraulics::{RamCylinder, RamCylinderParams, RamPi};
pub use report::{format_human, straightness_m, FaceBenchReport};
pub use settings::{face_integration_parameters, FACE_DT_S};
