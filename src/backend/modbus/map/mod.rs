//! The validated channel map of a Modbus TCP rig: which register holds which sensor or output,
//! its type, its raw-count ↔ SI scaling and its limits. Shared by the client backend and the
//! emulator, so both speak exactly the same registers.
//!
//! Scaling of every analogue channel: x_SI = c·s + o with the raw value c (a count for the
//! integer types, the float itself for `f32`), the scale s [SI unit/count] and the offset o
//! [SI unit]. Encoding inverts it and, for integer types, rounds to the nearest count and
//! saturates at the type's range — the 16-bit quantisation of a real DAQ.
//!
//! Errors name the file and the key (`position[2].address`); TOML syntax errors, unknown keys
//! and unknown types or tables carry the parser's line and column.
//!
//! The raw-count ↔ SI encodings are in `encoding`, the checks of the file against the schema
//! in `check` (`validate`), the planning of the sensor reads in `plan`.

mod check;
mod encoding;
mod plan;

use super::map_file::MapFile;
pub use super::map_file::{ChamberFile as Chamber, TableFile as Table, TypeFile as ValueType};
use crate::backend::limits::ChannelLimits;
use crate::backend::watchdog::WatchdogConfig;
pub use encoding::{AnalogChannel, Register, Scaling, WordOrder};
pub use plan::ReadBlock;
use std::path::{Path, PathBuf};

/// The most registers one read request may ask for (Modbus: 125).
pub const MAX_READ_REGISTERS: u16 = 125;
/// Shortest loop period [s] (10 kHz): a Modbus TCP read and write take some 0.1 ms even over
/// loopback.
pub const MIN_PERIOD_S: f64 = 1e-4;
/// Longest loop period [s] (10 Hz), the longest control period a scenario takes.
pub const MAX_PERIOD_S: f64 = crate::scenario::MAX_CONTROL_PERIOD_S;
/// Shortest reply or device timeout [s].
pub const MIN_TIMEOUT_S: f64 = 1e-4;
/// Longest reply or device timeout [s]: a rig whose device may stay silent longer than this is
/// not under control.
pub const MAX_TIMEOUT_S: f64 = 5.0;
/// Most cycles of the stale and frozen-sensor checks (50 s at 200 Hz; a longer wait is no
/// watchdog).
pub const MAX_WATCHDOG_CYCLES: usize = 10_000;

/// Why a channel map could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, a wrong or unknown type, table or key (the message has line and column).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A value out of range or inconsistent with another.
    #[error("{path}: `{key}` {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// A position sensor with its valid range and soft stroke limits [m].
#[derive(Debug, Clone, PartialEq)]
pub struct PositionChannel {
    /// Channel.
    pub channel: AnalogChannel,
    /// Valid reading range [m].
    pub valid_m: (f64, f64),
    /// Soft stroke limits [m].
    pub stroke_m: (f64, f64),
}

/// One cylinder's two pressure sensors and their limit [Pa].
#[derive(Debug, Clone, PartialEq)]
pub struct PressurePair {
    /// Cap side P1.
    pub cap: AnalogChannel,
    /// Rod side P2.
    pub rod: AnalogChannel,
    /// Limit [Pa] (the lower of the two sensors' limits).
    pub max_pa: f64,
}

/// A valve output with its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveChannel {
    /// Channel.
    pub channel: AnalogChannel,
    /// Limits.
    pub limits: ChannelLimits,
}

/// A bit (coil or discrete input).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bit {
    /// Table.
    pub table: Table,
    /// Address.
    pub address: u16,
}

/// Emergency-stop input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estop {
    /// Bit.
    pub bit: Bit,
    /// Value when pressed.
    pub active_when: bool,
}

/// A validated channel map.
#[derive(Debug, Clone)]
pub struct ChannelMap {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Modbus unit id.
    pub unit_id: u8,
    /// 32-bit word order.
    pub word_order: WordOrder,
    /// Loop period [s].
    pub period_s: f64,
    /// Reply timeout [s].
    pub read_timeout_s: f64,
    /// One per cylinder.
    pub positions: Vec<PositionChannel>,
    /// One per cylinder; `None` where no pressure sensors are fitted.
    pub pressures: Vec<Option<PressurePair>>,
    /// One per cylinder.
    pub valves: Vec<ValveChannel>,
    /// Output-enable coil.
    pub enable: Option<Bit>,
    /// E-stop input.
    pub estop: Option<Estop>,
    /// Scan counter.
    pub heartbeat: Option<Register>,
    /// Stale / frozen thresholds (the ranges and limits come from the channels).
    pub stale_cycles: usize,
    /// Frozen-sensor cycles.
    pub frozen_cycles: usize,
    /// Frozen-sensor command threshold [V].
    pub frozen_min_command_v: f64,
    /// Device-side output timeout [s] (the emulator honours it; a real DAQ should too).
    pub device_timeout_s: f64,
    /// The loop's safety settings beyond the thresholds above.
    pub safety: RigSafety,
    /// The sensor reads, one request per word table.
    pub read_blocks: Vec<ReadBlock>,
    /// Where it came from.
    pub source: PathBuf,
}

/// The `[watchdog]` settings of arming, overruns and the frozen-sensor check.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSafety {
    /// Frozen-sensor window without pressure sensors [new conversions].
    pub frozen_cycles_unmeasured: usize,
    /// Motion band of the frozen check [m] (`None`: 3 counts of each position channel).
    pub frozen_band_m: Option<f64>,
    /// Stall pressure as a fraction of each chamber's `max_pa` [-].
    pub stall_pressure_fraction: f64,
    /// Periods in a row that may overrun before a trip (0 = off).
    pub max_overruns: usize,
    /// Largest |rod − reference start| at arming [m].
    pub max_start_offset_m: f64,
    /// Arming ramp [s] (0 = none).
    pub arming_ramp_s: f64,
}

/// The frozen band where none is given: 3 counts of the channel (10 µm for a float channel).
const FROZEN_BAND_COUNTS: f64 = 3.0;
const FROZEN_BAND_FLOAT_M: f64 = 10e-6;

impl ChannelMap {
    /// Read and validate a channel map.
    pub fn load(path: &Path) -> Result<Self, MapError> {
        let text = std::fs::read_to_string(path).map_err(|source| MapError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Parse and validate TOML text; `path` is used for messages and the default name.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, MapError> {
        let raw: MapFile = toml::from_str(text).map_err(|e| MapError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        Self::validate(raw, path)
    }

    /// Number of cylinders.
    pub fn cylinders(&self) -> usize {
        self.positions.len()
    }

    /// The limits of every valve.
    pub fn valve_limits(&self) -> Vec<ChannelLimits> {
        self.valves.iter().map(|v| v.limits).collect()
    }

    /// The watchdog configuration this map implies.
    pub fn watchdog_config(&self) -> WatchdogConfig {
        WatchdogConfig {
            position_range_m: self.positions.iter().map(|p| p.valid_m).collect(),
            stroke_limits_m: self.positions.iter().map(|p| p.stroke_m).collect(),
            pressure_max_pa: self
                .pressures
                .iter()
                .map(|p| p.as_ref().map(|p| p.max_pa))
                .collect(),
            stale_cycles: self.stale_cycles,
            frozen_cycles: self.frozen_cycles,
            frozen_cycles_unmeasured: self.safety.frozen_cycles_unmeasured,
            frozen_min_command_v: self.frozen_min_command_v,
            frozen_band_m: (0..self.cylinders())
                .map(|i| {
                    self.safety.frozen_band_m.unwrap_or_else(|| {
                        let step = self.position_step_m(i);
                        if step > 0.0 {
                            FROZEN_BAND_COUNTS * step
                        } else {
                            FROZEN_BAND_FLOAT_M
                        }
                    })
                })
                .collect(),
            stall_pressure_pa: self
                .pressures
                .iter()
                .map(|p| {
                    p.as_ref()
                        .map(|p| self.safety.stall_pressure_fraction * p.max_pa)
                })
                .collect(),
            max_overruns: self.safety.max_overruns,
            max_start_offset_m: self.safety.max_start_offset_m,
        }
    }

    /// Quantisation step of cylinder `i`'s position channel [m] (0 for `f32`).
    pub fn position_step_m(&self, i: usize) -> f64 {
        let ch = &self.positions[i].channel;
        match ch.register.value_type {
            ValueType::F32 => 0.0,
            _ => ch.scaling.per_count.abs(),
        }
    }
}
