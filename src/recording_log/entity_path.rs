//! The entity paths a run logs under, so the twin, the standalone plant and the read-back check
//! agree on one convention (see the [module docs](super) for the table).

/// Root of everything on the face.
pub const FACE: &str = "/face";
/// Run events: errors, state-machine transitions, start and end (`TextLog`).
pub const EVENTS: &str = "/events";
/// Largest deviation of the conveyor (pan) line from its straight fit [mm] (`Scalars`).
pub const CONVEYOR_STRAIGHTNESS_MAX_MM: &str = "/face/straightness/conveyor_max_mm";
/// RMS deviation of the support (canopy tip) line from its straight fit [mm] (`Scalars`).
pub const SUPPORT_STRAIGHTNESS_RMS_MM: &str = "/face/straightness/support_rms_mm";
/// The conveyor line through the pans, world frame [m] (`LineStrips3D`).
pub const CONVEYOR_LINE: &str = "/face/line/conveyor";
/// The line through the canopy tips, world frame [m] (`LineStrips3D`).
pub const SUPPORT_LINE: &str = "/face/line/support";

/// Standalone plant: the reference y_d [m] (`Scalars`).
pub const STANDALONE_REFERENCE_M: &str = "/reference_m";

/// Per-cylinder channels under `.../<cylinder>/`: stroke [m].
pub const STROKE_M: &str = "stroke_m";
/// Cap-side pressure [Pa].
pub const CAP_PRESSURE_PA: &str = "cap_pressure_pa";
/// Rod-side pressure [Pa].
pub const ROD_PRESSURE_PA: &str = "rod_pressure_pa";
/// Applied valve command [V].
pub const COMMAND_V: &str = "command_v";
/// Tracking error, reference minus stroke [m].
pub const ERROR_M: &str = "error_m";

/// A support's rigid body, named as its URDF link: `support_link(17, "canopy")` is
/// `/face/support/017/canopy`. Supports are numbered from 1 along the face, three digits
/// (wider past 999) so paths sort in face order.
pub fn support_link(support: usize, link: &str) -> String {
    format!("{FACE}/support/{support:03}/{link}")
}

/// A channel of one of a support's cylinders: `support_cylinder(17, "ram", STROKE_M)` is
/// `/face/support/017/ram/stroke_m`. Cylinders are named as in the URDF without the
/// `_barrel`/`_rod` suffix (`ram`, `leg_left`, `leg_right`, `balance_jack`).
pub fn support_cylinder(support: usize, cylinder: &str, channel: &str) -> String {
    format!("{FACE}/support/{support:03}/{cylinder}/{channel}")
}

/// The conveyor pan in front of support `support`: `/face/pan/017`.
pub fn pan(support: usize) -> String {
    format!("{FACE}/pan/{support:03}")
}

/// A standalone-plant channel: `standalone_cylinder(1, "position_m")` is
/// `/cylinder/1/position_m`; `channel` is the `timeseries.csv` column without its `c1_` prefix.
pub fn standalone_cylinder(cylinder: usize, channel: &str) -> String {
    format!("/cylinder/{cylinder}/{channel}")
}
