//! Headless run logging to rerun: a `.rrd` file or a live viewer.
//!
//! Sits at the end of the run loop's **record** phase. [`RunLogger`] knows nothing of rapier:
//! the twin's loop hands it poses as plain arrays ([`Pose`]), shapes as [`Shape`], and
//! scalars as `f64`. (The module is `recording_log`, not `log`, to stay clear of the `log`
//! crate's name.)
//!
//! # Use
//! ```no_run
//! use facetwin::recording_log::{entity_path, LogTarget, Pose, RunLogger, Shape};
//! # fn run() -> Result<(), facetwin::recording_log::LogError> {
//! let logger = RunLogger::new("facetwin", &LogTarget::File("run.rrd".into()))?;
//! let canopy = entity_path::support_link(17, "canopy");
//! logger.log_static_shape(
//!     &canopy,
//!     &Shape::Box { half_extents_m: [2.0, 0.75, 0.1] },
//!     Pose::IDENTITY,
//!     [90, 120, 200, 255],
//! )?;
//! for step in 0..100 {
//!     logger.set_time(step as f64 * 0.001, step);
//!     logger.log_transform(&canopy, Pose::from_translation_m([0.0, 0.0, 2.0]))?;
//!     logger.log_scalar(&entity_path::support_cylinder(17, "ram", entity_path::STROKE_M), 0.1)?;
//! }
//! logger.flush_and_close()
//! # }
//! ```
//!
//! # Errors and complete files
//! The file sink writes the `.rrd` footer when the logger is dropped. Callers return errors
//! (with `?`) through the function that owns the logger and never call `std::process::exit`
//! while it is alive; then a run that ends in an error still leaves a complete, readable file.
//! Log the error to [`entity_path::EVENTS`] with [`RunLogger::log_text_at_level`] first if the
//! viewer should show it.
//!
//! # Timelines
//! `sim_time` (duration, seconds of simulated time) and `step` (sequence, control or physics
//! step). Set both with [`RunLogger::set_time`] before each step's logs.
//!
//! # Cost
//! `benches/rerun_log.rs` (file sink, release, a shared 2-core machine): one `log_transform`
//! ≈ 7 µs, one `log_scalar` ≈ 4 µs on the calling thread; a face step of 50 supports (150
//! transforms + 252 scalars) ≈ 3 ms, and ≈ 170 k rows/s sustained including encoding, writing
//! and the footer. That is slower than the physics: log every n-th step (e.g. at 50–100 Hz of
//! simulated time), not every 1 kHz step. A whole series sent at once
//! ([`RunLogger::log_scalar_series`]) goes at ≈ 2.6 M samples/s.
//!
//! Rows logged one by one are batched by rerun into chunks by wall time, a few rows each on a
//! busy machine, and every chunk carries about 1.5 kB of schema: the face run gathers its
//! samples and sends them as columns ([`RunLogger::log_scalar_series`],
//! [`RunLogger::log_pose_series`], [`RunLogger::log_line_strip_series`]), which cut its
//! recording from 332 MB to tens of MB. [`RunLogger::send_blueprint`] ships the viewer layout.
//!
//! # Entity paths
//! World frame: right-handed, z up (as the URDF models), logged as `ViewCoordinates` at `/`.
//! No transform is logged on `/face`, `/face/support/NNN` or `/face/pan`, so each body's
//! `Transform3D` is `world_from_body`. Supports are numbered from 1 along the face, three digits.
//!
//! | path | archetype | holds |
//! |---|---|---|
//! | `/face/support/017/<link>` (`base`, `canopy`, `caving_shield`, `ram_rod`, ...) | `Transform3D` per step; static `Boxes3D` / `Cylinders3D` / `Mesh3D` | the URDF link's `world_from_body` [m], and its collider in body coordinates |
//! | `/face/support/017/<link>/<n>` | static shape | further colliders of a link with several |
//! | `/face/pan/017` | `Transform3D`; static shape | the conveyor pan in front of support 17 |
//! | `/face/support/017/ram/stroke_m` | `Scalars` | advancing ram stroke [m] |
//! | `/face/support/017/ram/cap_pressure_pa`, `.../rod_pressure_pa` | `Scalars` | chamber pressures [Pa] |
//! | `/face/support/017/ram/command_v` | `Scalars` | applied valve command [V] |
//! | `/face/support/017/ram/error_m` | `Scalars` | tracking error, reference − stroke [m] |
//! | `/face/support/017/leg_left/...` etc. | `Scalars` | the same channels for the other cylinders |
//! | `/face/straightness/conveyor_max_mm` | `Scalars` | worst pan deviation from the straight fit [mm] |
//! | `/face/straightness/support_rms_mm` | `Scalars` | RMS canopy-tip deviation from the straight fit [mm] |
//! | `/face/line/conveyor`, `/face/line/support` | `LineStrips3D` | the pan line and the canopy-tip line [m] |
//! | `/events` | `TextLog` | run start/end, errors, state-machine transitions |
//!
//! The standalone plant ([`log_recording`]) logs `/reference_m`, `/cylinder/<i>/<channel>`
//! (one per `timeseries.csv` column, `/cylinder/1/position_m` ↔ `c1_position_m`), a schematic
//! `/cylinder/<i>/barrel` and `/cylinder/<i>/rod`, and `/events`.
//! Millimetres appear only in the straightness channels, which are read by people; the rest is SI.

pub mod entity_path;
mod error;
mod pose;
mod rerun_sink;
mod shape;
mod sim_recording;

pub use error::LogError;
pub use pose::Pose;
pub use rerun_sink::{
    LogTarget, RunLogger, CLOSE_TIMEOUT, CONNECT_TIMEOUT, SIM_TIME_TIMELINE, STEP_TIMELINE,
};
pub use shape::{Axis, Shape};
pub use sim_recording::{log_recording, SCHEMATIC_PITCH_M};
