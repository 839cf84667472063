//! The safety watchdog: checked every cycle between **measure** and **control**. Any trip makes
//! the loop drive every valve to its safe value (0 V) in the same cycle, disarm, record the
//! reason, flush the logs and end with an error.
//!
//! Trips (per cylinder i, reading y_i [m], chamber pressures P1,i, P2,i [Pa]):
//! - the backend could not read or write (timeout, disconnect, device exception);
//! - y_i or a pressure is not finite;
//! - y_i ∉ [y_valid,min, y_valid,max]: the sensor is outside its measuring range (broken wire,
//!   full-scale count);
//! - y_i ∉ [y_stroke,min, y_stroke,max]: the rod is past its soft stroke limits;
//! - max(P1,i, P2,i) > P_max,i;
//! - the device's scan counter has not moved for `stale_cycles` reads (stale values);
//! - y_i is bit-for-bit unchanged over `frozen_cycles` new conversions (scan counter moved)
//!   while |u_i| ≥ `frozen_min_command_v` (a frozen sensor: a driven valve must move the rod);
//! - the e-stop input is active;
//! - an interrupt (Ctrl-C) was requested.

use super::Readings;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Why the loop stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize)]
#[non_exhaustive]
pub enum TripReason {
    /// The backend failed to read.
    #[error("read failed: {0}")]
    ReadFailed(String),
    /// The backend failed to write.
    #[error("write failed: {0}")]
    WriteFailed(String),
    /// A reading was NaN or infinite.
    #[error("cylinder {cylinder}: {channel} reading is not finite")]
    NotFinite {
        /// Cylinder (from 1).
        cylinder: usize,
        /// "position", "cap pressure", "rod pressure".
        channel: String,
    },
    /// A position outside the sensor's range.
    #[error(
        "cylinder {cylinder}: position {value_m} m outside the sensor range [{min_m}, {max_m}] m"
    )]
    OutOfRange {
        /// Cylinder (from 1).
        cylinder: usize,
        /// Reading [m].
        value_m: f64,
        /// Range [m].
        min_m: f64,
        /// Range [m].
        max_m: f64,
    },
    /// A position past the soft stroke limits.
    #[error(
        "cylinder {cylinder}: position {value_m} m past the stroke limits [{min_m}, {max_m}] m"
    )]
    StrokeLimit {
        /// Cylinder (from 1).
        cylinder: usize,
        /// Reading [m].
        value_m: f64,
        /// Limit [m].
        min_m: f64,
        /// Limit [m].
        max_m: f64,
    },
    /// A chamber pressure above its limit.
    #[error("cylinder {cylinder}: pressure {value_pa} Pa above the limit {max_pa} Pa")]
    PressureLimit {
        /// Cylinder (from 1).
        cylinder: usize,
        /// Reading [Pa].
        value_pa: f64,
        /// Limit [Pa].
        max_pa: f64,
    },
    /// The scan counter stopped.
    #[error("stale readings: the device's scan counter has not moved for {cycles} cycles")]
    Stale {
        /// Cycles.
        cycles: usize,
    },
    /// A sensor stopped changing while its valve was driven.
    #[error("cylinder {cylinder}: position frozen for {cycles} cycles while the valve was driven")]
    Frozen {
        /// Cylinder (from 1).
        cylinder: usize,
        /// Cycles.
        cycles: usize,
    },
    /// The e-stop input is active.
    #[error("emergency stop input active")]
    EStop,
    /// Ctrl-C.
    #[error("interrupted (Ctrl-C)")]
    Interrupted,
}

/// Limits and thresholds, one entry per cylinder where per-cylinder.
#[derive(Debug, Clone, PartialEq)]
pub struct WatchdogConfig {
    /// Valid sensor range [min, max] [m].
    pub position_range_m: Vec<(f64, f64)>,
    /// Soft stroke limits [min, max] [m].
    pub stroke_limits_m: Vec<(f64, f64)>,
    /// Highest allowed chamber pressure [Pa] (`None`: no check).
    pub pressure_max_pa: Vec<Option<f64>>,
    /// Scan-counter reads without change before a stale trip (0 = no check).
    pub stale_cycles: usize,
    /// Unchanged-position cycles under a driven valve before a frozen trip (0 = no check).
    pub frozen_cycles: usize,
    /// |u| [V] above which the valve counts as driven.
    pub frozen_min_command_v: f64,
}

/// The per-cycle checker with its counters.
#[derive(Debug)]
pub struct Watchdog {
    cfg: WatchdogConfig,
    interrupt: Option<Arc<AtomicBool>>,
    last_heartbeat: Option<u32>,
    stale_count: usize,
    last_position_m: Vec<f64>,
    frozen_count: Vec<usize>,
}

impl Watchdog {
    /// A watchdog with `cfg`; `interrupt` (set by a Ctrl-C handler) trips it when true.
    pub fn new(cfg: WatchdogConfig, interrupt: Option<Arc<AtomicBool>>) -> Self {
        let n = cfg.position_range_m.len();
        Self {
            cfg,
            interrupt,
            last_heartbeat: None,
            stale_count: 0,
            last_position_m: vec![f64::NAN; n],
            frozen_count: vec![0; n],
        }
    }

    /// Check one cycle's readings; `last_commands_v` are the commands written in the previous
    /// cycle (they moved the rods since the last read).
    pub fn check(&mut self, r: &Readings, last_commands_v: &[f64]) -> Result<(), TripReason> {
        if self
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
        {
            return Err(TripReason::Interrupted);
        }
        if r.estop_active {
            return Err(TripReason::EStop);
        }
        let fresh = self.check_heartbeat(r.heartbeat)?;
        for (i, &y) in r.positions_m.iter().enumerate() {
            let u_v = last_commands_v.get(i).copied().unwrap_or(0.0);
            self.check_position(i, y, u_v, fresh)?;
            if let Some(p) = r.pressures.get(i).copied().flatten() {
                self.check_pressure(i, p.cap_pa, "cap pressure")?;
                self.check_pressure(i, p.rod_pa, "rod pressure")?;
            }
        }
        Ok(())
    }

    /// Whether this read brought a new conversion (always, without a scan counter).
    fn check_heartbeat(&mut self, hb: Option<u32>) -> Result<bool, TripReason> {
        let Some(hb) = hb else { return Ok(true) };
        let fresh = self.last_heartbeat != Some(hb);
        self.stale_count = if fresh { 0 } else { self.stale_count + 1 };
        self.last_heartbeat = Some(hb);
        if self.cfg.stale_cycles > 0 && self.stale_count >= self.cfg.stale_cycles {
            return Err(TripReason::Stale {
                cycles: self.stale_count,
            });
        }
        Ok(fresh)
    }

    /// `fresh`: the device made a new conversion since the last read; a repeated value without
    /// one is a stale-data matter (the scan counter's check), not a frozen sensor.
    fn check_position(
        &mut self,
        i: usize,
        y: f64,
        u_v: f64,
        fresh: bool,
    ) -> Result<(), TripReason> {
        let cylinder = i + 1;
        if !y.is_finite() {
            return Err(TripReason::NotFinite {
                cylinder,
                channel: "position".into(),
            });
        }
        if let Some(&(min_m, max_m)) = self.cfg.position_range_m.get(i) {
            if y < min_m || y > max_m {
                return Err(TripReason::OutOfRange {
                    cylinder,
                    value_m: y,
                    min_m,
                    max_m,
                });
            }
        }
        if let Some(&(min_m, max_m)) = self.cfg.stroke_limits_m.get(i) {
            if y < min_m || y > max_m {
                return Err(TripReason::StrokeLimit {
                    cylinder,
                    value_m: y,
                    min_m,
                    max_m,
                });
            }
        }
        let driven = u_v.abs() >= self.cfg.frozen_min_command_v;
        let same = self.last_position_m.get(i).is_some_and(|&p| p == y);
        if let Some(c) = self.frozen_count.get_mut(i) {
            if !(same && driven) {
                *c = 0;
            } else if fresh {
                *c += 1;
            }
            if self.cfg.frozen_cycles > 0 && *c >= self.cfg.frozen_cycles {
                return Err(TripReason::Frozen {
                    cylinder,
                    cycles: *c,
                });
            }
        }
        if let Some(p) = self.last_position_m.get_mut(i) {
            *p = y;
        }
        Ok(())
    }

    fn check_pressure(&self, i: usize, p_pa: f64, channel: &str) -> Result<(), TripReason> {
        if !p_pa.is_finite() {
            return Err(TripReason::NotFinite {
                cylinder: i + 1,
                channel: channel.into(),
            });
        }
        if let Some(Some(max_pa)) = self.cfg.pressure_max_pa.get(i) {
            if p_pa > *max_pa {
                return Err(TripReason::PressureLimit {
                    cylinder: i + 1,
                    value_pa: p_pa,
                    max_pa: *max_pa,
                });
            }
        }
        Ok(())
    }
}
