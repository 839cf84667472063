//! The schema checks of a channel-map file: every value in range (periods and timeouts in s,
//! scalings per count, positions in m, pressures in Pa, valve commands in V), every register
//! claimed once, each channel in a table it may live in, and the `[watchdog]` settings.

use super::{
    AnalogChannel, Bit, Chamber, ChannelMap, Estop, MapError, PositionChannel, PressurePair,
    Register, RigSafety, Scaling, Table, ValueType, ValveChannel, WordOrder, MAX_PERIOD_S,
    MAX_TIMEOUT_S, MAX_WATCHDOG_CYCLES, MIN_PERIOD_S, MIN_TIMEOUT_S,
};
use crate::backend::limits::ChannelLimits;
use crate::backend::modbus::map_file::{
    MapFile, PositionFile, PressureFile, ValveFile, WatchdogFile, WordOrderFile,
};
use crate::scenario::show;
use std::collections::BTreeMap;
use std::path::Path;

/// Ranges of the safety settings (checked at load, named by key in the error).
const MAX_OVERRUNS_LIMIT: usize = 100_000;
const MAX_START_OFFSET_LIMIT_M: f64 = 1.0;
const ARMING_RAMP_LIMIT_S: f64 = 60.0;
const FROZEN_CYCLES_LIMIT: usize = 1_000_000;

impl RigSafety {
    fn check(c: &Checker<'_>, w: &WatchdogFile) -> Result<Self, MapError> {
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

/// The watchdog section's checks: its cycle counts, the rig's safety limits and the device's
/// output timeout (at least one period). Returns the limits and that timeout [s].
fn watchdog_checks(
    c: &Checker<'_>,
    w: &WatchdogFile,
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

/// The file being checked and the registers claimed so far.
pub(super) struct Checker<'a> {
    path: &'a Path,
    /// (table, address) → the key that claimed it.
    used: BTreeMap<(Table, u16), String>,
}

impl Checker<'_> {
    pub(super) fn fail(&self, key: &str, message: impl Into<String>) -> MapError {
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
    /// Check a parsed file against the schema into a channel map.
    pub(super) fn validate(raw: MapFile, path: &Path) -> Result<Self, MapError> {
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
