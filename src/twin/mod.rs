//! The twin's mechanical model: URDF robot descriptions (shield support, line
//! pan) loaded, checked and instanced as rapier bodies and joints.
//!
//! `load_model` → [`UrdfModel`] (parsed URDF + loop sidecar) → `instantiate`
//! → [`Instanced`] handles in the caller's rapier sets. The physics step and
//! hydraulics live elsewhere; this module only builds the mechanism.

mod error;
mod frame;
mod instantiate;
mod loops;
mod urdf_load;

pub use error::TwinError;
pub use frame::Frame;
pub use instantiate::{instantiate, self_excluding_groups, Instanced};
pub use loops::{parse_loops, read_loops, LoopJoint, LoopJointType, Origin};
pub use urdf_load::{
    load_model, parse_urdf, sidecar_path, UrdfModel, LOOP_CLOSURE_TOLERANCE_M,
    LOOP_CLOSURE_TOLERANCE_RAD,
};
