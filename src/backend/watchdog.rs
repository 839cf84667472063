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
//! - a frozen sensor (see below);
//! - the e-stop input is active (a reply without its bit counts as active);
//! - an interrupt (Ctrl-C) was requested;
//! - `max_overruns` control periods in a row were overrun or missed (the loop counts them);
//! - at arming, |y_i − y_d,i(0)| > `max_start_offset_m`: the reference does not start where the
//!   rod is, so arming is refused with both positions (nothing is written).
//!
//! **Frozen sensor.** A driven valve must move the rod unless the rod is stalled against a load
//! or an end stop. The check watches a window of new conversions (scan counter moved) over
//! which the valve was driven one way, |u_i| ≥ `frozen_min_command_v` with one sign, and the
//! reading stayed within ±`frozen_band_m` of where the window began (a band above the sensor's
//! noise, so a stuck but noisy channel is caught, and not only bit-identical counts). Any
//! motion beyond the band, a change of direction or a resting valve starts a new window.
//! - With chamber pressures: a driven chamber (cap for u > 0, rod for u < 0) at or above
//!   `stall_pressure_pa` says the rod pushes against a load or a stop with the supply behind
//!   it, so the window starts again; below it oil flows through the open valve and the rod must
//!   move, so `frozen_cycles` conversions without motion trip.
//! - Without pressures the stall cannot be seen: only the consistency of command and motion
//!   over the longer window `frozen_cycles_unmeasured` trips (a rod held against a load that
//!   long by a driven valve is worth a stop too; the message says both causes).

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
    #[error(
        "cylinder {cylinder}: position within ±{band_m} m for {cycles} cycles while the valve \
         was driven one way{cause}"
    )]
    Frozen {
        /// Cylinder (from 1).
        cylinder: usize,
        /// Cycles.
        cycles: usize,
        /// The motion band [m].
        band_m: f64,
        /// What it means.
        cause: String,
    },
    /// Control periods overran or were missed in a row.
    #[error(
        "{cycles} control periods in a row overran or were missed (limit {max}): the loop \
         cannot keep its period"
    )]
    Overrun {
        /// Periods in a row.
        cycles: usize,
        /// The limit.
        max: usize,
    },
    /// Arming refused: the reference does not start at the rod.
    #[error(
        "cylinder {cylinder}: arming refused: the rod is at {measured_m:.6} m, the reference \
         starts at {reference_m:.6} m ({offset_m:.6} m apart, at most {max_m} m allowed); move \
         the rod or start the reference there"
    )]
    StartOffset {
        /// Cylinder (from 1).
        cylinder: usize,
        /// Measured position [m].
        measured_m: f64,
        /// Reference start [m].
        reference_m: f64,
        /// |difference| [m].
        offset_m: f64,
        /// Allowed [m].
        max_m: f64,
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
    /// New conversions without motion under a driven valve before a frozen trip, where the
    /// pressures are measured (0 = no check).
    pub frozen_cycles: usize,
    /// The same without pressure sensors (the longer window; 0 = no check).
    pub frozen_cycles_unmeasured: usize,
    /// |u| [V] above which the valve counts as driven.
    pub frozen_min_command_v: f64,
    /// Motion band of the frozen check, per cylinder [m].
    pub frozen_band_m: Vec<f64>,
    /// Driven-chamber pressure at or above which a motionless rod counts as stalled, per
    /// cylinder [Pa] (`None`: no pressure sensors).
    pub stall_pressure_pa: Vec<Option<f64>>,
    /// Control periods in a row that may overrun or be missed before a trip (0 = no check).
    pub max_overruns: usize,
    /// Largest |y − y_d(0)| at arming [m] (∞ = no check).
    pub max_start_offset_m: f64,
}

/// One cylinder's frozen-sensor window.
#[derive(Debug, Clone, Copy, Default)]
struct FrozenWindow {
    /// Sign of the command over the window (0: not driven).
    direction: f64,
    /// The reading where the window began [m].
    anchor_m: f64,
    /// New conversions in the window.
    cycles: usize,
}

/// The per-cycle checker with its counters.
#[derive(Debug)]
pub struct Watchdog {
    cfg: WatchdogConfig,
    interrupt: Option<Arc<AtomicBool>>,
    last_heartbeat: Option<u32>,
    stale_count: usize,
    frozen: Vec<FrozenWindow>,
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
            frozen: vec![FrozenWindow::default(); n],
        }
    }

    /// The arming check: every reading within `max_start_offset_m` of its reference's start.
    pub fn check_start(&self, r: &Readings, reference_start_m: f64) -> Result<(), TripReason> {
        for (i, &y) in r.positions_m.iter().enumerate() {
            let offset_m = (y - reference_start_m).abs();
            // NaN readings are the per-cycle check's (NotFinite); here only a real offset.
            if offset_m > self.cfg.max_start_offset_m {
                return Err(TripReason::StartOffset {
                    cylinder: i + 1,
                    measured_m: y,
                    reference_m: reference_start_m,
                    offset_m,
                    max_m: self.cfg.max_start_offset_m,
                });
            }
        }
        Ok(())
    }

    /// The overrun check: `in_a_row` periods in a row overran or were missed.
    pub fn check_overruns(&self, in_a_row: usize) -> Result<(), TripReason> {
        let max = self.cfg.max_overruns;
        if max > 0 && in_a_row >= max {
            return Err(TripReason::Overrun {
                cycles: in_a_row,
                max,
            });
        }
        Ok(())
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
            let pressures = r.pressures.get(i).copied().flatten();
            if let Some(p) = pressures {
                self.check_pressure(i, p.cap_pa, "cap pressure")?;
                self.check_pressure(i, p.rod_pa, "rod pressure")?;
            }
            self.check_position(i, y)?;
            if fresh {
                self.check_frozen(i, y, u_v, pressures)?;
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

    fn check_position(&self, i: usize, y: f64) -> Result<(), TripReason> {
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
        Ok(())
    }

    /// One new conversion of cylinder `i` into its frozen-sensor window (see the module doc).
    fn check_frozen(
        &mut self,
        i: usize,
        y: f64,
        u_v: f64,
        pressures: Option<crate::hydraulics::ChamberPressures>,
    ) -> Result<(), TripReason> {
        let cfg = &self.cfg;
        let band_m = cfg.frozen_band_m.get(i).copied().unwrap_or(0.0);
        let Some(w) = self.frozen.get_mut(i) else {
            return Ok(());
        };
        let direction = if u_v.abs() >= cfg.frozen_min_command_v {
            u_v.signum()
        } else {
            0.0
        };
        let stall_pa = cfg.stall_pressure_pa.get(i).copied().flatten();
        let (limit, measured) = match (pressures, stall_pa) {
            (Some(p), Some(stall_pa)) => {
                let driven_pa = if direction > 0.0 { p.cap_pa } else { p.rod_pa };
                (cfg.frozen_cycles, Some(driven_pa >= stall_pa))
            }
            _ => (cfg.frozen_cycles_unmeasured, None),
        };
        let stalled = measured == Some(true);
        if direction == 0.0
            || direction != w.direction
            || (y - w.anchor_m).abs() > band_m
            || stalled
        {
            *w = FrozenWindow {
                direction,
                anchor_m: y,
                cycles: 0,
            };
            return Ok(());
        }
        w.cycles += 1;
        if limit > 0 && w.cycles >= limit {
            let cause = match measured {
                Some(_) => ", with the driven chamber below the stall pressure: the sensor is \
                            frozen"
                    .to_string(),
                None => " (no pressure sensors: a frozen sensor or a stalled rod)".to_string(),
            };
            return Err(TripReason::Frozen {
                cylinder: i + 1,
                cycles: w.cycles,
                band_m,
                cause,
            });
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
