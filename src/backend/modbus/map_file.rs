//! The channel-map file as written on disk (TOML, `assets/rig/*.toml`). Every table rejects
//! unknown keys; [`super::map::ChannelMap`] is the validated form. The schema is documented in
//! `assets/rig/README.md`.

use serde::Deserialize;

/// Top level of a channel map.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// Map name (defaults to the file stem).
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Modbus unit (slave) id.
    #[serde(default = "default_unit_id")]
    pub unit_id: u8,
    /// Order of the two registers of a 32-bit value.
    #[serde(default)]
    pub word_order: WordOrderFile,
    /// Loop period [s], [`super::map::MIN_PERIOD_S`] to [`super::map::MAX_PERIOD_S`].
    #[serde(default = "default_period")]
    pub period_s: f64,
    /// Per-request reply timeout [s], [`super::map::MIN_TIMEOUT_S`] to
    /// [`super::map::MAX_TIMEOUT_S`].
    #[serde(default = "default_timeout")]
    pub read_timeout_s: f64,
    /// One per cylinder, in cylinder order.
    #[serde(default)]
    pub position: Vec<PositionFile>,
    /// Optional chamber pressure sensors.
    #[serde(default)]
    pub pressure: Vec<PressureFile>,
    /// One per cylinder, in cylinder order.
    #[serde(default)]
    pub valve: Vec<ValveFile>,
    /// The output-enable coil.
    pub enable: Option<BitFile>,
    /// The emergency-stop input.
    pub estop: Option<EstopFile>,
    /// The device's scan counter.
    pub heartbeat: Option<RegisterFile>,
    /// Watchdog thresholds.
    #[serde(default)]
    pub watchdog: WatchdogFile,
}

fn default_unit_id() -> u8 {
    1
}
fn default_period() -> f64 {
    0.005
}
fn default_timeout() -> f64 {
    0.01
}

/// `word_order`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WordOrderFile {
    /// High word at the lower address (Modbus convention).
    #[default]
    HighFirst,
    /// Low word at the lower address ("word-swapped").
    LowFirst,
}

/// The four Modbus tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TableFile {
    /// Input registers (read-only words).
    Input,
    /// Holding registers (read/write words).
    Holding,
    /// Coils (read/write bits).
    Coil,
    /// Discrete inputs (read-only bits).
    Discrete,
}

/// Register value types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TypeFile {
    /// Unsigned 16-bit.
    U16,
    /// Signed 16-bit.
    I16,
    /// Unsigned 32-bit (two registers).
    U32,
    /// Signed 32-bit (two registers).
    I32,
    /// IEEE-754 single (two registers).
    F32,
}

/// `[[position]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionFile {
    /// Channel name.
    pub name: Option<String>,
    /// Table.
    pub table: TableFile,
    /// Register address (0-based).
    pub address: u32,
    /// Value type.
    #[serde(rename = "type")]
    pub value_type: TypeFile,
    /// Scale [m/count].
    pub m_per_count: f64,
    /// Offset [m]: y = count·m_per_count + offset_m.
    #[serde(default)]
    pub offset_m: f64,
    /// Lowest valid reading [m].
    pub valid_min_m: f64,
    /// Highest valid reading [m].
    pub valid_max_m: f64,
    /// Soft stroke limit, low [m].
    pub stroke_min_m: f64,
    /// Soft stroke limit, high [m].
    pub stroke_max_m: f64,
}

/// `[[pressure]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureFile {
    /// Cylinder (from 1).
    pub cylinder: usize,
    /// "cap" or "rod".
    pub chamber: ChamberFile,
    /// Table.
    pub table: TableFile,
    /// Register address.
    pub address: u32,
    /// Value type.
    #[serde(rename = "type")]
    pub value_type: TypeFile,
    /// Scale [Pa/count].
    pub pa_per_count: f64,
    /// Offset [Pa].
    #[serde(default)]
    pub offset_pa: f64,
    /// Pressure limit [Pa].
    pub max_pa: f64,
}

/// Which chamber.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChamberFile {
    /// Cap side (P1).
    Cap,
    /// Rod side (P2).
    Rod,
}

/// `[[valve]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveFile {
    /// Channel name.
    pub name: Option<String>,
    /// Table (holding).
    pub table: TableFile,
    /// Register address.
    pub address: u32,
    /// Value type.
    #[serde(rename = "type")]
    pub value_type: TypeFile,
    /// Scale [V/count].
    pub v_per_count: f64,
    /// Offset [V]: u = count·v_per_count + offset_v.
    #[serde(default)]
    pub offset_v: f64,
    /// Lowest command [V].
    pub min_v: f64,
    /// Highest command [V].
    pub max_v: f64,
    /// Slew limit [V/s].
    #[serde(default = "default_slew")]
    pub slew_v_per_s: f64,
}

fn default_slew() -> f64 {
    f64::INFINITY
}

/// A single bit (`[enable]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BitFile {
    /// Table.
    pub table: TableFile,
    /// Bit address.
    pub address: u32,
}

/// `[estop]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstopFile {
    /// Table.
    pub table: TableFile,
    /// Bit address.
    pub address: u32,
    /// The bit's value when the e-stop is pressed.
    #[serde(default = "default_true")]
    pub active_when: bool,
}

fn default_true() -> bool {
    true
}

/// A register (`[heartbeat]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegisterFile {
    /// Table.
    pub table: TableFile,
    /// Register address.
    pub address: u32,
    /// Value type.
    #[serde(rename = "type")]
    pub value_type: TypeFile,
}

/// `[watchdog]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WatchdogFile {
    /// Unchanged scan-counter reads before a stale trip (0 = off).
    #[serde(default = "default_stale")]
    pub stale_cycles: usize,
    /// Unchanged-position cycles under a driven valve before a frozen trip (0 = off).
    #[serde(default = "default_frozen")]
    pub frozen_cycles: usize,
    /// |u| above which a valve counts as driven [V].
    #[serde(default = "default_frozen_v")]
    pub frozen_min_command_v: f64,
    /// The device forces its outputs safe when no valve write arrives for this long [s].
    #[serde(default = "default_device_timeout")]
    pub device_timeout_s: f64,
    /// The frozen-sensor window without pressure sensors [new conversions] (default: 4 ×
    /// `frozen_cycles`).
    #[serde(default)]
    pub frozen_cycles_unmeasured: Option<usize>,
    /// Motion band of the frozen check [m] (default: 3 counts of each position channel).
    #[serde(default)]
    pub frozen_band_m: Option<f64>,
    /// A driven chamber at or above this fraction of its `max_pa` counts as stalled [-].
    #[serde(default = "default_stall_fraction")]
    pub stall_pressure_fraction: f64,
    /// Control periods in a row that may overrun before a trip (0 = off).
    #[serde(default = "default_max_overruns")]
    pub max_overruns: usize,
    /// Largest |rod − reference start| at arming [m].
    #[serde(default = "default_max_start_offset")]
    pub max_start_offset_m: f64,
    /// After arming the command rises within a ramp from 0 to its limit over this long [s]
    /// (0 = no ramp).
    #[serde(default = "default_arming_ramp")]
    pub arming_ramp_s: f64,
}

impl Default for WatchdogFile {
    fn default() -> Self {
        Self {
            stale_cycles: default_stale(),
            frozen_cycles: default_frozen(),
            frozen_min_command_v: default_frozen_v(),
            device_timeout_s: default_device_timeout(),
            frozen_cycles_unmeasured: None,
            frozen_band_m: None,
            stall_pressure_fraction: default_stall_fraction(),
            max_overruns: default_max_overruns(),
            max_start_offset_m: default_max_start_offset(),
            arming_ramp_s: default_arming_ramp(),
        }
    }
}

fn default_stall_fraction() -> f64 {
    0.8
}
/// 50 periods (250 ms at 200 Hz): longer than the longest scheduling stall measured on a
/// shared 2-core machine (196 ms, 39 periods); meanwhile the DAQ's own output timeout has
/// zeroed the valves (see the README's safety section for the measurements).
fn default_max_overruns() -> usize {
    50
}
fn default_max_start_offset() -> f64 {
    0.002
}
fn default_arming_ramp() -> f64 {
    0.1
}

fn default_stale() -> usize {
    5
}
fn default_frozen() -> usize {
    20
}
fn default_frozen_v() -> f64 {
    0.5
}
fn default_device_timeout() -> f64 {
    0.05
}
