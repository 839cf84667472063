//! facetwin: a digital twin of a longwall face's hydraulic support group.
//!
//! Subsystems: [`hydraulics`] (valve-controlled cylinder plant), [`load`] (friction and
//! disturbance forces), [`reference`] (trajectories), [`control`] (PI, the robust
//! output-feedback controller, and the control group every loop steps them in),
//! [`scenario`] (TOML scenarios), [`backend`] (what the loop drives: the standalone plant, the
//! twin's rams or a rig over Modbus TCP), [`sim`] (the run loop), [`metrics`], [`bench`] (the
//! engine-neutral benchmark face), [`calibrate`] (the cylinder model's parameters from a logged
//! run), [`paper`] (the reproduction of the seed paper's results),
//! [`study`] (what-if studies of face straightness), [`twin`] (URDF supports and conveyor pans
//! in rapier3d) and [`face`] (the face run on the twin); [`render`] draws a face in a window
//! or offscreen; [`app`] holds the commands behind the binary and [`assets`] finds the shipped
//! folders.

// Index loops mirror the equations (z_i, v_i, node j) more plainly than iterator chains.
#![allow(clippy::needless_range_loop)]

pub mod app;
pub mod assets;
pub mod backend;
pub mod bench;
pub mod calibrate;
pub mod control;
pub mod face;
pub mod hydraulics;
pub mod load;
pub mod math;
pub mod metrics;
#[cfg(feature = "opcua")]
pub mod opcua;
pub mod output;
pub mod paper;
pub mod recording_log;
pub mod reference;
pub mod render;
pub mod scenario;
pub mod sim;
pub mod study;
pub mod twin;
