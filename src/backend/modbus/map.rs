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

pub use super::map_file::{ChamberFile as Chamber, TableFile as Table, TypeFile as ValueType};
use super::map_file::{MapFile, PositionFile, PressureFile, ValveFile, WordOrderFile};
use crate::backend::limits::ChannelLimits;
use crate::backend::watchdog::WatchdogConfig;
use crate::scenario::show;
use std::collections::BTreeMap;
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

/// Order of the two registers of a 32-bit value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WordOrder {
    /// High word first (at the lower address).
    HighFirst,
    /// Low word first.
    LowFirst,
}

impl ValueType {
    /// Registers the value occupies.
    pub fn width(self) -> u16 {
        match self {
            Self::U16 | Self::I16 => 1,
            Self::U32 | Self::I32 | Self::F32 => 2,
        }
    }

    fn range(self) -> (f64, f64) {
        match self {
            Self::U16 => (0.0, u16::MAX as f64),
            Self::I16 => (i16::MIN as f64, i16::MAX as f64),
            Self::U32 => (0.0, u32::MAX as f64),
            Self::I32 => (i32::MIN as f64, i32::MAX as f64),
            Self::F32 => (f32::MIN as f64, f32::MAX as f64),
        }
    }
}

impl Table {
    /// Word tables hold registers; bit tables hold coils and discrete inputs.
    pub fn is_word(self) -> bool {
        matches!(self, Self::Input | Self::Holding)
    }
}

/// A register: table, address and type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Register {
    /// Table.
    pub table: Table,
    /// Address of the first word.
    pub address: u16,
    /// Type.
    pub value_type: ValueType,
}

impl Register {
    /// The raw value from its words (`words[0]` at `address`).
    pub fn decode(&self, words: &[u16], order: WordOrder) -> f64 {
        let w0 = words.first().copied().unwrap_or(0);
        let w1 = words.get(1).copied().unwrap_or(0);
        let (hi, lo) = match order {
            WordOrder::HighFirst => (w0, w1),
            WordOrder::LowFirst => (w1, w0),
        };
        let u32v = (u32::from(hi) << 16) | u32::from(lo);
        match self.value_type {
            ValueType::U16 => f64::from(w0),
            ValueType::I16 => f64::from(w0 as i16),
            ValueType::U32 => f64::from(u32v),
            ValueType::I32 => f64::from(u32v as i32),
            ValueType::F32 => f64::from(f32::from_bits(u32v)),
        }
    }

    /// The words of the raw value `raw` (rounded to a count and saturated for integer types).
    pub fn encode(&self, raw: f64, order: WordOrder) -> [u16; 2] {
        let (lo_r, hi_r) = self.value_type.range();
        let c = if raw.is_nan() { 0.0 } else { raw };
        let bits: u32 = match self.value_type {
            ValueType::U16 => c.round().clamp(lo_r, hi_r) as u16 as u32,
            ValueType::I16 => c.round().clamp(lo_r, hi_r) as i16 as u16 as u32,
            ValueType::U32 => c.round().clamp(lo_r, hi_r) as u32,
            ValueType::I32 => c.round().clamp(lo_r, hi_r) as i32 as u32,
            ValueType::F32 => (raw as f32).to_bits(),
        };
        if self.value_type.width() == 1 {
            return [bits as u16, 0];
        }
        let (hi, lo) = ((bits >> 16) as u16, bits as u16);
        match order {
            WordOrder::HighFirst => [hi, lo],
            WordOrder::LowFirst => [lo, hi],
        }
    }
}

/// Raw ↔ SI: x = c·per_count + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// SI units per count.
    pub per_count: f64,
    /// SI offset.
    pub offset: f64,
}

impl Scaling {
    /// SI value of a raw value.
    pub fn to_si(&self, raw: f64) -> f64 {
        raw * self.per_count + self.offset
    }
    /// Raw value of an SI value (not rounded).
    pub fn to_raw(&self, si: f64) -> f64 {
        (si - self.offset) / self.per_count
    }
}

/// A scaled analogue channel.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    /// Name for messages.
    pub name: String,
    /// Where it lives.
    pub register: Register,
    /// Scaling.
    pub scaling: Scaling,
}

impl AnalogChannel {
    /// Decode the SI value from the words starting at the channel's address.
    pub fn read_si(&self, words: &[u16], order: WordOrder) -> f64 {
        self.scaling.to_si(self.register.decode(words, order))
    }
    /// The words that represent `si` (quantised).
    pub fn encode_si(&self, si: f64, order: WordOrder) -> [u16; 2] {
        self.register.encode(self.scaling.to_raw(si), order)
    }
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

/// One read request covering several channels of a word table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadBlock {
    /// Table.
    pub table: Table,
    /// First register.
    pub start: u16,
    /// Registers.
    pub count: u16,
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

/// Ranges of the safety settings (checked at load, named by key in the error).
const MAX_OVERRUNS_LIMIT: usize = 100_000;
const MAX_START_OFFSET_LIMIT_M: f64 = 1.0;
const ARMING_RAMP_LIMIT_S: f64 = 60.0;
const FROZEN_CYCLES_LIMIT: usize = 1_000_000;

impl RigSafety {
    fn check(c: &Checker<'_>, w: &super::map_file::WatchdogFile) -> Result<Self, MapError> {
        let unmeasured = w
            .frozen_cycles_unmeasured
            .unwrap_or_else(|| w.frozen_cycles.saturating_mul(4));
        if unmeasured > FROZEN_CYCLES_LIMIT {
            return Err(c.fail(
                "watchdog.frozen_cycles_unmeasured",
                format!("must be at most {FROZEN_CYCLES_LIMIT} (got {unmeasured})"),
            ));
        }
        if let Some(b) = w.frozen_band_m {
            if !(b.is_finite() && b > 0.0 && b <= 1.0) {
                return Err(c.fail(
                    "watchdog.frozen_band_m",
                    format!("must be in (0, 1] m (got {b})"),
                ));
            }
        }
        let f = w.stall_pressure_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(c.fail(
                "watchdog.stall_pressure_fraction",
                format!("must be in (0, 1] (got {f})"),
            ));
        }
        if w.max_overruns > MAX_OVERRUNS_LIMIT {
            return Err(c.fail(
                "watchdog.max_overruns",
                format!(
                    "must be at most {MAX_OVERRUNS_LIMIT} (got {})",
                    w.max_overruns
                ),
            ));
        }
        let o = w.max_start_offset_m;
        if !(o.is_finite() && o > 0.0 && o <= MAX_START_OFFSET_LIMIT_M) {
            return Err(c.fail(
                "watchdog.max_start_offset_m",
                format!("must be in (0, {MAX_START_OFFSET_LIMIT_M}] m (got {o})"),
            ));
        }
        let r = w.arming_ramp_s;
        if !(r.is_finite() && (0.0..=ARMING_RAMP_LIMIT_S).contains(&r)) {
            return Err(c.fail(
                "watchdog.arming_ramp_s",
                format!("must be in [0, {ARMING_RAMP_LIMIT_S}] s (got {r})"),
            ));
        }
        Ok(Self {
            frozen_cycles_unmeasured: unmeasured,
            frozen_band_m: w.frozen_band_m,
            stall_pressure_fraction: f,
            max_overruns: w.max_overruns,
            max_start_offset_m: o,
            arming_ramp_s: r,
        })
    }
}

/// The frozen band where none is given: 3 counts of the channel (10 µm for a float channel).
const FROZEN_BAND_COUNTS: f64 = 3.0;
const FROZEN_BAND_FLOAT_M: f64 = 10e-6;

/// The watchdog section's checks: its cycle counts, the rig's safety limits and the device's
/// output timeout (at least one period). Returns the limits and that timeout [s].
fn watchdog_checks(
    c: &Checker<'_>,
    w: &super::map_file::WatchdogFile,
    period_s: f64,
) -> Result<(RigSafety, f64), MapError> {
    c.count("watchdog.stale_cycles", w.stale_cycles, MAX_WATCHDOG_CYCLES)?;
    c.count(
        "watchdog.frozen_cycles",
        w.frozen_cycles,
        MAX_WATCHDOG_CYCLES,
    )?;
    c.finite("watchdog.frozen_min_command_v", w.frozen_min_command_v)?;
    let safety = RigSafety::check(c, w)?;
    let device_timeout_s = c.range(
        "watchdog.device_timeout_s",
        w.device_timeout_s,
        MIN_TIMEOUT_S,
        MAX_TIMEOUT_S,
    )?;
    if device_timeout_s < period_s {
        return Err(c.fail(
            "watchdog.device_timeout_s",
            format!(
                "must be at least period_s ({}) (got {}): the device would zero its \
                 outputs between two writes",
                show(period_s),
                show(device_timeout_s)
            ),
        ));
    }
    Ok((safety, device_timeout_s))
}

struct Checker<'a> {
    path: &'a Path,
    /// (table, address) → the key that claimed it.
    used: BTreeMap<(Table, u16), String>,
}

impl Checker<'_> {
    fn fail(&self, key: &str, message: impl Into<String>) -> MapError {
        MapError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn finite(&self, key: &str, v: f64) -> Result<f64, MapError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(key, format!("must be finite (got {})", show(v))))
        }
    }

    /// `v` in the closed range [lo, hi].
    fn range(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, MapError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be in [{}, {}] (got {})", show(lo), show(hi), show(v)),
            ))
        }
    }

    /// A count `n` from 0 to `hi`.
    fn count(&self, key: &str, n: usize, hi: usize) -> Result<usize, MapError> {
        if n <= hi {
            Ok(n)
        } else {
            Err(self.fail(key, format!("must be 0 to {hi} (got {n})")))
        }
    }

    fn scale(&self, key: &str, v: f64) -> Result<f64, MapError> {
        if v.is_finite() && v != 0.0 {
            Ok(v)
        } else {
            Err(self.fail(
                key,
                format!("must be finite and non-zero (got {})", show(v)),
            ))
        }
    }

    fn ordered(&self, key: &str, lo: f64, hi: f64) -> Result<(f64, f64), MapError> {
        if lo.is_finite() && hi.is_finite() && lo < hi {
            Ok((lo, hi))
        } else {
            Err(self.fail(
                key,
                format!(
                    "needs min < max, both finite (got {} and {})",
                    show(lo),
                    show(hi)
                ),
            ))
        }
    }

    /// Claim `width` registers (or one bit) at `address` in `table` for `key`.
    fn claim(
        &mut self,
        key: &str,
        table: Table,
        address: u32,
        width: u16,
    ) -> Result<u16, MapError> {
        // In u64: an address near u32::MAX must not wrap round to a small end.
        let end = u64::from(address) + u64::from(width);
        if end > 65_536 {
            return Err(self.fail(
                &format!("{key}.address"),
                format!("{address} (+{width} registers) is past the last Modbus address 65535"),
            ));
        }
        for a in u64::from(address)..end {
            let a = a as u16;
            if let Some(other) = self.used.get(&(table, a)) {
                return Err(self.fail(
                    &format!("{key}.address"),
                    format!("{address}: {table:?} address {a} is already used by `{other}`"),
                ));
            }
            self.used.insert((table, a), key.to_string());
        }
        Ok(address as u16)
    }

    fn register(
        &mut self,
        key: &str,
        table: Table,
        address: u32,
        value_type: ValueType,
        allowed: &[Table],
    ) -> Result<Register, MapError> {
        if !allowed.contains(&table) {
            return Err(self.fail(
                &format!("{key}.table"),
                format!("{table:?} is not allowed here (use one of {allowed:?})"),
            ));
        }
        let address = self.claim(key, table, address, value_type.width())?;
        Ok(Register {
            table,
            address,
            value_type,
        })
    }

    fn bit(
        &mut self,
        key: &str,
        table: Table,
        address: u32,
        allowed: &[Table],
    ) -> Result<Bit, MapError> {
        if !allowed.contains(&table) {
            return Err(self.fail(
                &format!("{key}.table"),
                format!("{table:?} is not allowed here (use one of {allowed:?})"),
            ));
        }
        Ok(Bit {
            table,
            address: self.claim(key, table, address, 1)?,
        })
    }
}

const SENSOR_TABLES: &[Table] = &[Table::Input, Table::Holding];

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

    fn validate(raw: MapFile, path: &Path) -> Result<Self, MapError> {
        let mut c = Checker {
            path,
            used: BTreeMap::new(),
        };
        if raw.position.is_empty() {
            return Err(c.fail("position", "at least one [[position]] channel is needed"));
        }
        if raw.valve.len() != raw.position.len() {
            return Err(c.fail(
                "valve",
                format!(
                    "{} [[valve]] channels for {} [[position]] channels: one of each per cylinder",
                    raw.valve.len(),
                    raw.position.len()
                ),
            ));
        }
        let period_s = c.range("period_s", raw.period_s, MIN_PERIOD_S, MAX_PERIOD_S)?;
        let read_timeout_s = c.range(
            "read_timeout_s",
            raw.read_timeout_s,
            MIN_TIMEOUT_S,
            MAX_TIMEOUT_S,
        )?;
        let positions = raw
            .position
            .iter()
            .enumerate()
            .map(|(i, p)| position(&mut c, i, p))
            .collect::<Result<Vec<_>, _>>()?;
        let pressures = pressures(&mut c, &raw.pressure, positions.len())?;
        let valves = raw
            .valve
            .iter()
            .enumerate()
            .map(|(i, v)| valve(&mut c, i, v))
            .collect::<Result<Vec<_>, _>>()?;
        let enable = match &raw.enable {
            Some(b) => Some(c.bit("enable", b.table, b.address, &[Table::Coil])?),
            None => None,
        };
        let estop = match &raw.estop {
            Some(e) => Some(Estop {
                bit: c.bit("estop", e.table, e.address, &[Table::Discrete, Table::Coil])?,
                active_when: e.active_when,
            }),
            None => None,
        };
        let heartbeat = match &raw.heartbeat {
            Some(h) => {
                Some(c.register("heartbeat", h.table, h.address, h.value_type, SENSOR_TABLES)?)
            }
            None => None,
        };
        let w = &raw.watchdog;
        let (safety, device_timeout_s) = watchdog_checks(&c, w, period_s)?;
        let mut map = Self {
            name: raw.name.clone().unwrap_or_else(|| {
                path.file_stem()
                    .map_or_else(|| "rig".into(), |s| s.to_string_lossy().into_owned())
            }),
            description: raw.description.clone(),
            unit_id: raw.unit_id,
            word_order: match raw.word_order {
                WordOrderFile::HighFirst => WordOrder::HighFirst,
                WordOrderFile::LowFirst => WordOrder::LowFirst,
            },
            period_s,
            read_timeout_s,
            positions,
            pressures,
            valves,
            enable,
            estop,
            heartbeat,
            stale_cycles: w.stale_cycles,
            frozen_cycles: w.frozen_cycles,
            frozen_min_command_v: w.frozen_min_command_v,
            device_timeout_s,
            safety,
            read_blocks: Vec::new(),
            source: path.to_path_buf(),
        };
        map.read_blocks = map.plan_reads(&c)?;
        Ok(map)
    }

    /// Every sensor register (positions, pressures, heartbeat).
    pub fn sensor_registers(&self) -> Vec<Register> {
        let mut v: Vec<Register> = self.positions.iter().map(|p| p.channel.register).collect();
        for pair in self.pressures.iter().flatten() {
            v.push(pair.cap.register);
            v.push(pair.rod.register);
        }
        v.extend(self.heartbeat);
        v
    }

    fn plan_reads(&self, c: &Checker) -> Result<Vec<ReadBlock>, MapError> {
        let mut blocks = Vec::new();
        for table in [Table::Input, Table::Holding] {
            let regs: Vec<Register> = self
                .sensor_registers()
                .into_iter()
                .filter(|r| r.table == table)
                .collect();
            let Some(start) = regs.iter().map(|r| r.address).min() else {
                continue;
            };
            let end = regs
                .iter()
                .map(|r| u32::from(r.address) + u32::from(r.value_type.width()))
                .max()
                .unwrap_or(u32::from(start));
            let count = (end - u32::from(start)) as u16;
            if count > MAX_READ_REGISTERS {
                return Err(c.fail(
                    "position",
                    format!(
                        "the sensor channels in the {table:?} table span {count} registers \
                         ({start}..{end}); one read takes at most {MAX_READ_REGISTERS}"
                    ),
                ));
            }
            blocks.push(ReadBlock {
                table,
                start,
                count,
            });
        }
        Ok(blocks)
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

fn position(c: &mut Checker, i: usize, p: &PositionFile) -> Result<PositionChannel, MapError> {
    let key = format!("position[{}]", i + 1);
    let register = c.register(&key, p.table, p.address, p.value_type, SENSOR_TABLES)?;
    let scaling = Scaling {
        per_count: c.scale(&format!("{key}.m_per_count"), p.m_per_count)?,
        offset: c.finite(&format!("{key}.offset_m"), p.offset_m)?,
    };
    let valid_m = c.ordered(&format!("{key}.valid_min_m"), p.valid_min_m, p.valid_max_m)?;
    let stroke_m = c.ordered(
        &format!("{key}.stroke_min_m"),
        p.stroke_min_m,
        p.stroke_max_m,
    )?;
    Ok(PositionChannel {
        channel: AnalogChannel {
            name: p.name.clone().unwrap_or_else(|| format!("y{}", i + 1)),
            register,
            scaling,
        },
        valid_m,
        stroke_m,
    })
}

fn pressures(
    c: &mut Checker,
    raw: &[PressureFile],
    cylinders: usize,
) -> Result<Vec<Option<PressurePair>>, MapError> {
    let mut cap: Vec<Option<(AnalogChannel, f64)>> = vec![None; cylinders];
    let mut rod: Vec<Option<(AnalogChannel, f64)>> = vec![None; cylinders];
    for (j, p) in raw.iter().enumerate() {
        let key = format!("pressure[{}]", j + 1);
        if p.cylinder == 0 || p.cylinder > cylinders {
            return Err(c.fail(
                &format!("{key}.cylinder"),
                format!("must be 1..={cylinders} (got {})", p.cylinder),
            ));
        }
        let register = c.register(&key, p.table, p.address, p.value_type, SENSOR_TABLES)?;
        let scaling = Scaling {
            per_count: c.scale(&format!("{key}.pa_per_count"), p.pa_per_count)?,
            offset: c.finite(&format!("{key}.offset_pa"), p.offset_pa)?,
        };
        let max_pa = c.finite(&format!("{key}.max_pa"), p.max_pa)?;
        let slot = match p.chamber {
            Chamber::Cap => &mut cap[p.cylinder - 1],
            Chamber::Rod => &mut rod[p.cylinder - 1],
        };
        if slot.is_some() {
            return Err(c.fail(
                &format!("{key}.chamber"),
                format!(
                    "cylinder {} already has a {:?} sensor",
                    p.cylinder, p.chamber
                ),
            ));
        }
        let name = format!("p{}_{:?}", p.cylinder, p.chamber).to_lowercase();
        *slot = Some((
            AnalogChannel {
                name,
                register,
                scaling,
            },
            max_pa,
        ));
    }
    cap.into_iter()
        .zip(rod)
        .enumerate()
        .map(|(i, pair)| match pair {
            (Some((cap, m1)), Some((rod, m2))) => Ok(Some(PressurePair {
                cap,
                rod,
                max_pa: m1.min(m2),
            })),
            (None, None) => Ok(None),
            _ => Err(c.fail(
                "pressure",
                format!(
                    "cylinder {} has one chamber's sensor: fit both or neither",
                    i + 1
                ),
            )),
        })
        .collect()
}

fn valve(c: &mut Checker, i: usize, v: &ValveFile) -> Result<ValveChannel, MapError> {
    let key = format!("valve[{}]", i + 1);
    let register = c.register(&key, v.table, v.address, v.value_type, &[Table::Holding])?;
    let scaling = Scaling {
        per_count: c.scale(&format!("{key}.v_per_count"), v.v_per_count)?,
        offset: c.finite(&format!("{key}.offset_v"), v.offset_v)?,
    };
    let (min_v, max_v) = c.ordered(&format!("{key}.min_v"), v.min_v, v.max_v)?;
    if !(min_v <= 0.0 && max_v >= 0.0) {
        return Err(c.fail(
            &format!("{key}.min_v"),
            format!("the range [{min_v}, {max_v}] V must contain the safe value 0 V"),
        ));
    }
    if v.slew_v_per_s.is_nan() || v.slew_v_per_s <= 0.0 {
        return Err(c.fail(
            &format!("{key}.slew_v_per_s"),
            format!("must be > 0 (got {})", v.slew_v_per_s),
        ));
    }
    Ok(ValveChannel {
        channel: AnalogChannel {
            name: v.name.clone().unwrap_or_else(|| format!("u{}", i + 1)),
            register,
            scaling,
        },
        limits: ChannelLimits {
            min_v,
            max_v,
            slew_v_per_s: v.slew_v_per_s,
        },
    })
}
