//! Face metrics (the **record** phase): the rams' tracking error e = q − r [mm] in each
//! support's main pull (with its base travel [mm]), in its main push, and in the alignment's
//! correction moves, reported apart; the synchronisation |e_i − e_j| [mm] of adjacent supports
//! in the same main move (pulling together, or pushing together) as the steps go; the
//! conveyor's and the supports' straightness [mm] at the end of each cycle; each leg's pressure
//! over the cycle (set pressure reached, final pressure before lowering, time-weighted mean,
//! yield-valve openings and time at yield); and the observer's view of a support.

use super::FaceSim;
use crate::face::cycle::{Phase, Sequencer};
use crate::face::straightness::{lsq_offsets_m, straightness, Straightness};
use crate::face::world::PITCH_M;
use serde::Serialize;

/// Tracking of one ram move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct MoveMetrics {
    /// Support index.
    pub support: usize,
    /// Max |e| [mm].
    pub max_abs_error_mm: f64,
    /// Mean |e| [mm].
    pub mean_abs_error_mm: f64,
    /// RMS e [mm].
    pub rms_error_mm: f64,
    /// Base travel over the advance, from the start of the lowering (a pre-load may move the
    /// base before the pull) to the end of the pull and its corrections [mm].
    pub base_travel_mm: f64,
    /// Alignment correction moves after the pull.
    pub corrections: usize,
}

/// Tracking of one ram's moves of one kind (its main push, or its correction moves).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct TrackingMetrics {
    /// Support index.
    pub support: usize,
    /// Max |e| [mm].
    pub max_abs_error_mm: f64,
    /// Mean |e| [mm].
    pub mean_abs_error_mm: f64,
    /// RMS e [mm].
    pub rms_error_mm: f64,
}

/// One leg's cap pressure over one cycle, as longwall engineers read it every shift.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct LegCycleMetrics {
    /// The pressure when the leg last finished setting in the cycle [MPa] (`None`: it did not
    /// set in this cycle).
    pub set_pressure_mpa: Option<f64>,
    /// The pressure just before the leg was lowered [MPa] (`None`: not lowered this cycle).
    pub final_pressure_mpa: Option<f64>,
    /// Time-weighted mean pressure over the cycle [MPa].
    pub mean_pressure_mpa: f64,
    /// Highest pressure [MPa].
    pub max_pressure_mpa: f64,
    /// How many times the yield valve opened.
    pub yield_count: u32,
    /// Time with the yield valve open [s].
    pub yield_time_s: f64,
}

/// The legs of one support over one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SupportLegMetrics {
    /// Support index.
    pub support: usize,
    /// Left and right leg.
    pub legs: [LegCycleMetrics; 2],
}

/// One leg's pressure record over the current cycle.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct LegAccumulator {
    /// The metrics so far, the mean as ∫P dt [Pa·s] until [`Self::metrics`].
    m: LegCycleMetrics,
    /// ∫P dt [Pa·s].
    pressure_time_pa_s: f64,
    /// Time summed [s].
    time_s: f64,
    /// The yield valve was open at the last step.
    yielding: bool,
}

impl LegAccumulator {
    /// One step of `dt_s` [s] at cap pressure `cap_pa` [Pa], the yield valve open or not.
    pub(super) fn add(&mut self, cap_pa: f64, yielding: bool, dt_s: f64) {
        self.pressure_time_pa_s += cap_pa * dt_s;
        self.time_s += dt_s;
        self.m.max_pressure_mpa = self.m.max_pressure_mpa.max(cap_pa * 1e-6);
        if yielding {
            if !self.yielding {
                self.m.yield_count += 1;
            }
            self.m.yield_time_s += dt_s;
        }
        self.yielding = yielding;
    }

    /// The leg finished setting at `cap_pa` [Pa].
    pub(super) fn set_at(&mut self, cap_pa: f64) {
        self.m.set_pressure_mpa = Some(cap_pa * 1e-6);
    }

    /// The leg is about to be lowered from `cap_pa` [Pa].
    pub(super) fn lowered_from(&mut self, cap_pa: f64) {
        self.m.final_pressure_mpa = Some(cap_pa * 1e-6);
    }

    /// The cycle's figures.
    fn metrics(&self) -> LegCycleMetrics {
        LegCycleMetrics {
            mean_pressure_mpa: if self.time_s > 0.0 {
                self.pressure_time_pa_s / self.time_s * 1e-6
            } else {
                0.0
            },
            ..self.m
        }
    }

    /// A new cycle: the figures restart, the valve's state carries over.
    fn restart(&mut self) {
        *self = Self {
            yielding: self.yielding,
            ..Self::default()
        };
    }
}

/// Metrics of one cycle (one pass of the shearer).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleMetrics {
    /// Cycle number from 1.
    pub cycle: usize,
    /// When it ended [s].
    pub end_s: f64,
    /// Pull tracking of every support that advanced.
    pub pulls: Vec<MoveMetrics>,
    /// Max |e_i − e_j| between adjacent supports of a group during their main pull [mm].
    pub sync_max_abs_mm: f64,
    /// Mean |e_i − e_j| [mm].
    pub sync_mean_abs_mm: f64,
    /// Push tracking of every pan pushed (its main push, the snake's reference).
    pub pushes: Vec<TrackingMetrics>,
    /// Max |e_i − e_j| between adjacent pans pushed at the same time in their main push [mm].
    pub push_sync_max_abs_mm: f64,
    /// Mean |e_i − e_j| [mm].
    pub push_sync_mean_abs_mm: f64,
    /// Tracking of every support's alignment correction moves, pulls and pushes together.
    pub corrections: Vec<TrackingMetrics>,
    /// Conveyor line (pan centres).
    pub conveyor: Straightness,
    /// Support line (base centres).
    pub supports: Straightness,
    /// The conveyor's vertical profile: the pan centres' heights against their head–tail and
    /// least-squares lines (straightness itself is measured in plan).
    pub conveyor_vertical: Straightness,
    /// Each base's offset from the least-squares support line [mm].
    pub support_offsets_mm: Vec<f64>,
    /// Each pan's offset from the least-squares conveyor line [mm].
    pub pan_offsets_mm: Vec<f64>,
    /// Every support's leg pressures over the cycle.
    pub legs: Vec<SupportLegMetrics>,
}

/// Everything `metrics.json` holds for a face run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceMetrics {
    /// Scenario name.
    pub scenario: String,
    /// "pi" or "roc".
    pub controller: String,
    /// Supports.
    pub supports: usize,
    /// Every position finite and every cycle finished.
    pub stable: bool,
    /// Simulated time [s].
    pub sim_seconds: f64,
    /// Physics steps.
    pub steps: u64,
    /// Per cycle.
    pub cycles: Vec<CycleMetrics>,
    /// Mean base travel of the supports that advanced [mm].
    pub mean_base_travel_mm: f64,
    /// Events (phase timeouts, etc.).
    pub events: Vec<String>,
    /// On a soft floor, each base's sinkage (absent on a rigid floor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub soft_floor: Option<Vec<crate::face::soft_floor::SinkageRecord>>,
}

/// One support as the observer sees it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SupportSample {
    /// Phase.
    pub phase: Phase,
    /// Ram stroke [m].
    pub ram_stroke_m: f64,
    /// Ram cap-side pressure [Pa].
    pub ram_cap_pa: f64,
    /// Ram rod-side pressure [Pa].
    pub ram_rod_pa: f64,
    /// Ram valve command [V].
    pub ram_command_v: f64,
    /// Ram tracking error [m] (0 when idle).
    pub ram_error_m: f64,
    /// Mean leg cap pressure [Pa].
    pub leg_cap_pa: f64,
    /// Each leg's cap pressure (left, right) [Pa].
    pub leg_caps_pa: [f64; 2],
    /// Base centre x (towards the coal) [m].
    pub base_x_m: f64,
    /// Pan centre x [m].
    pub pan_x_m: f64,
}

/// max |e|, Σ|e| and Σe² of one ram's tracking error over the steps of its moves [m].
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TrackingAccumulator {
    /// Largest |e| [m].
    max: f64,
    /// Σ|e| [m].
    sum_abs: f64,
    /// Σe² [m²].
    sum_sq: f64,
    /// Steps summed.
    n: u64,
}

impl TrackingAccumulator {
    /// One step's tracking error e [m].
    pub(super) fn add(&mut self, e_m: f64) {
        self.max = self.max.max(e_m.abs());
        self.sum_abs += e_m.abs();
        self.sum_sq += e_m * e_m;
        self.n += 1;
    }

    /// Whether any step was summed.
    pub(super) fn any(&self) -> bool {
        self.n > 0
    }

    /// The metrics of support `support` [mm].
    fn metrics(&self, support: usize) -> TrackingMetrics {
        let n = self.n.max(1) as f64;
        TrackingMetrics {
            support,
            max_abs_error_mm: self.max * 1e3,
            mean_abs_error_mm: self.sum_abs / n * 1e3,
            rms_error_mm: (self.sum_sq / n).sqrt() * 1e3,
        }
    }
}

/// One support's main pull: its tracking and its base's travel.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PullAccumulator {
    /// Tracking error over the main pull.
    pub(super) tracking: TrackingAccumulator,
    /// Base x at the start of the lowering [m].
    pub(super) base_x0: f64,
    /// Base travel over the pull [m].
    pub(super) travel: f64,
    /// The pull has ended.
    pub(super) finished: bool,
    /// Alignment corrections after it.
    pub(super) corrections: usize,
}

impl PullAccumulator {
    /// A pull starting with its base at `base_x0` [m].
    pub(super) fn starting_at(base_x0: f64) -> Self {
        Self {
            base_x0,
            ..Self::default()
        }
    }
}

/// The synchronisation error |e_i − e_j| of adjacent supports in the same move over one
/// cycle [m].
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SyncStats {
    /// Largest |e_i − e_j| [m].
    max_abs_m: f64,
    /// Sum of |e_i − e_j| [m].
    sum_abs_m: f64,
    /// Pairs and steps summed.
    pairs: u64,
}

impl SyncStats {
    /// One pair's |e_i − e_j| [m].
    pub(super) fn add(&mut self, abs_m: f64) {
        self.max_abs_m = self.max_abs_m.max(abs_m);
        self.sum_abs_m += abs_m;
        self.pairs += 1;
    }

    /// Largest |e_i − e_j| [mm].
    fn max_abs_mm(&self) -> f64 {
        self.max_abs_m * 1e3
    }

    /// Mean |e_i − e_j| [mm] (0 with no pair).
    fn mean_abs_mm(&self) -> f64 {
        if self.pairs > 0 {
            self.sum_abs_m / self.pairs as f64 * 1e3
        } else {
            0.0
        }
    }
}

impl FaceSim {
    /// The **record** phase for the legs, before this step's forces: a support that has just
    /// finished setting records its legs' set pressure, one that has just begun lowering their
    /// pressure before it; every leg's pressure and yield valve over the step of `dt_s`.
    pub(super) fn record_legs(&mut self, dt_s: f64) {
        for i in 0..self.cfg.supports {
            let phase = self.cycles[i].phase;
            let was = std::mem::replace(&mut self.leg_phases[i], phase);
            for k in 0..2 {
                let e = &self.legs[i][k];
                let acc = &mut self.leg_stats[i][k];
                if was == Phase::Setting && phase != Phase::Setting {
                    acc.set_at(e.pressures.cap_pa);
                }
                if was != Phase::Lowering && phase == Phase::Lowering {
                    acc.lowered_from(e.pressures.cap_pa);
                }
                acc.add(e.pressures.cap_pa, e.yielding, dt_s);
            }
        }
    }

    pub(super) fn finish_cycle(&mut self, t_s: f64) {
        let (bases, pans) = self.lines();
        let pulls: Vec<MoveMetrics> = self
            .pull_stats
            .iter()
            .enumerate()
            .filter(|(_, p)| p.finished)
            .map(|(i, p)| {
                let t = p.tracking.metrics(i);
                MoveMetrics {
                    support: i,
                    max_abs_error_mm: t.max_abs_error_mm,
                    mean_abs_error_mm: t.mean_abs_error_mm,
                    rms_error_mm: t.rms_error_mm,
                    base_travel_mm: p.travel * 1e3,
                    corrections: p.corrections,
                }
            })
            .collect();
        let of_each = |stats: &[TrackingAccumulator]| -> Vec<TrackingMetrics> {
            stats
                .iter()
                .enumerate()
                .filter(|(_, a)| a.any())
                .map(|(i, a)| a.metrics(i))
                .collect()
        };
        let pushes = of_each(&self.push_stats);
        let corrections = of_each(&self.correction_stats);
        self.cycle_metrics.push(CycleMetrics {
            cycle: self.sequencer.cycles_done + 1,
            end_s: t_s,
            pulls,
            sync_max_abs_mm: self.sync.max_abs_mm(),
            sync_mean_abs_mm: self.sync.mean_abs_mm(),
            pushes,
            push_sync_max_abs_mm: self.push_sync.max_abs_mm(),
            push_sync_mean_abs_mm: self.push_sync.mean_abs_mm(),
            corrections,
            conveyor: straightness(&pans),
            supports: straightness(&bases),
            conveyor_vertical: straightness(&self.conveyor_profile()),
            support_offsets_mm: lsq_offsets_m(&bases).iter().map(|x| x * 1e3).collect(),
            pan_offsets_mm: lsq_offsets_m(&pans).iter().map(|x| x * 1e3).collect(),
            legs: (0..self.cfg.supports).map(|i| self.leg_record(i)).collect(),
        });
        for l in self.leg_stats.iter_mut().flatten() {
            l.restart();
        }
        self.sequencer.cycles_done += 1;
        self.sync = SyncStats::default();
        self.push_sync = SyncStats::default();
        self.push_stats.fill(TrackingAccumulator::default());
        self.correction_stats.fill(TrackingAccumulator::default());
        for (c, p) in self.cycles.iter_mut().zip(self.pull_stats.iter_mut()) {
            c.advanced_this_cycle = false;
            c.pushed_this_cycle = false;
            *p = PullAccumulator::default();
        }
        if self.sequencer.cycles_done >= self.cfg.advance.cycles {
            self.done = true;
        } else {
            let first_y = self.face.supports[self.cfg.advance.first_support].y_m;
            let done = self.sequencer.cycles_done;
            self.sequencer = Sequencer::new(&self.cfg.advance, t_s, first_y - 0.5 * PITCH_M);
            self.sequencer.cycles_done = done;
        }
    }

    /// Support `i`'s leg record of the cycle under way.
    pub fn leg_record(&self, i: usize) -> SupportLegMetrics {
        let l = &self.leg_stats[i];
        SupportLegMetrics {
            support: i,
            legs: [l[0].metrics(), l[1].metrics()],
        }
    }

    /// Metrics of the run so far.
    pub fn metrics(&self) -> FaceMetrics {
        let travels: Vec<f64> = self
            .cycle_metrics
            .iter()
            .flat_map(|c| c.pulls.iter().map(|p| p.base_travel_mm))
            .collect();
        FaceMetrics {
            scenario: self.cfg.name.clone(),
            controller: self.cfg.rams.controller_kind.as_str().into(),
            supports: self.cfg.supports,
            stable: self.all_finite() && self.cycle_metrics.len() == self.cfg.advance.cycles,
            sim_seconds: self.time_s(),
            steps: self.step,
            cycles: self.cycle_metrics.clone(),
            mean_base_travel_mm: if travels.is_empty() {
                0.0
            } else {
                travels.iter().sum::<f64>() / travels.len() as f64
            },
            events: self.events.clone(),
            soft_floor: self
                .face
                .soft_floor
                .as_ref()
                .map(|f| (0..self.cfg.supports).map(|i| f.record(i, i)).collect()),
        }
    }
}
