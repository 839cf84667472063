//! Where a face run's wall time goes: each physics step's phases timed as they run, and how many
//! supports the solver simulated. The figures are wall clock and describe the machine as much
//! as the run; they never feed back into the simulation (the same scenario and seed give the
//! same numbers with or without them) and no test asserts them. `facetwin bench face-cycle`
//! prints them.

use serde::Serialize;
use std::time::{Duration, Instant};

/// A phase of the face's step (and the logging around it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepPhase {
    /// The sequencer, the face alignment's survey and corrections, the snake's references.
    Sequencing,
    /// Which supports are simulated (freezing and thawing bodies) and the bases' grips.
    Modes,
    /// The sensors, the controllers (PI / ROC / ideal, the legs' open loop) and the writes.
    Control,
    /// Every simulated cylinder's chambers at the hydraulic sub-step and its joint forces.
    Hydraulics,
    /// The conveyor's drive frames, the roof, one rapier step.
    Physics,
    /// Pull, push, sync and leg records.
    Metrics,
    /// The observers: the CSVs and the rerun log.
    Logging,
}

impl StepPhase {
    /// Every phase, in the order of a step.
    pub const ALL: [StepPhase; 7] = [
        Self::Sequencing,
        Self::Modes,
        Self::Control,
        Self::Hydraulics,
        Self::Physics,
        Self::Metrics,
        Self::Logging,
    ];

    /// Label for reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Sequencing => "sequencing, alignment, survey",
            Self::Modes => "simulated set, grips",
            Self::Control => "sensors, controllers",
            Self::Hydraulics => "hydraulics",
            Self::Physics => "rapier step",
            Self::Metrics => "metrics",
            Self::Logging => "logging, CSV",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The accumulated wall time of each phase and the count of simulated supports.
#[derive(Debug, Clone, Default)]
pub struct StepTimes {
    wall: [Duration; 7],
    steps: u64,
    simulated_sum: u64,
    simulated_max: usize,
    push_only_sum: u64,
    world_samples: u64,
    active_bodies_sum: u64,
    contact_pairs_sum: u64,
}

impl StepTimes {
    /// Add `elapsed` to `phase`.
    pub fn add(&mut self, phase: StepPhase, elapsed: Duration) {
        self.wall[phase.index()] += elapsed;
    }

    /// Time `f` into `phase`.
    pub fn time<T>(&mut self, phase: StepPhase, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.add(phase, start.elapsed());
        out
    }

    /// Count one step that simulated `supports` supports, `push_only` of them only their
    /// pushed pan, ram rod and push bar.
    pub fn count_step(&mut self, supports: usize, push_only: usize) {
        self.steps += 1;
        self.simulated_sum += supports as u64;
        self.simulated_max = self.simulated_max.max(supports);
        self.push_only_sum += push_only as u64;
    }

    /// Count, at a sampled step, rapier's active bodies and its narrow phase's contact pairs.
    pub fn sample_world(&mut self, active_bodies: usize, contact_pairs: usize) {
        self.world_samples += 1;
        self.active_bodies_sum += active_bodies as u64;
        self.contact_pairs_sum += contact_pairs as u64;
    }

    /// The phases' wall seconds, the mean and most supports simulated.
    pub fn summary(&self) -> StepTimesSummary {
        let total: f64 = self.wall.iter().map(Duration::as_secs_f64).sum();
        StepTimesSummary {
            phases: StepPhase::ALL
                .iter()
                .map(|p| PhaseTime {
                    phase: p.as_str(),
                    wall_s: self.wall[p.index()].as_secs_f64(),
                    share: if total > 0.0 {
                        self.wall[p.index()].as_secs_f64() / total
                    } else {
                        0.0
                    },
                })
                .collect(),
            timed_wall_s: total,
            mean_simulated_supports: if self.steps > 0 {
                self.simulated_sum as f64 / self.steps as f64
            } else {
                0.0
            },
            max_simulated_supports: self.simulated_max,
            mean_push_only_supports: if self.steps > 0 {
                self.push_only_sum as f64 / self.steps as f64
            } else {
                0.0
            },
            mean_active_bodies: self.active_bodies_sum as f64 / self.world_samples.max(1) as f64,
            mean_contact_pairs: self.contact_pairs_sum as f64 / self.world_samples.max(1) as f64,
        }
    }
}

/// One phase's share.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseTime {
    /// Its label.
    pub phase: &'static str,
    /// Wall time in it [s].
    pub wall_s: f64,
    /// Its share of the timed wall time.
    pub share: f64,
}

/// What [`StepTimes::summary`] gives.
#[derive(Debug, Clone, Serialize)]
pub struct StepTimesSummary {
    /// Each phase.
    pub phases: Vec<PhaseTime>,
    /// The phases together [s].
    pub timed_wall_s: f64,
    /// Supports simulated per step, on average.
    pub mean_simulated_supports: f64,
    /// Most supports simulated in one step.
    pub max_simulated_supports: usize,
    /// Of the mean simulated, those with only their pan, ram rod and push bar simulated.
    pub mean_push_only_supports: f64,
    /// Rapier's active bodies, sampled every [`WORLD_SAMPLE_STEPS`] steps.
    pub mean_active_bodies: f64,
    /// The narrow phase's contact pairs, sampled alike.
    pub mean_contact_pairs: f64,
}

/// How often the world's sizes are sampled [steps].
pub const WORLD_SAMPLE_STEPS: u64 = 100;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_add_up_and_supports_are_counted() {
        let mut t = StepTimes::default();
        t.add(StepPhase::Physics, Duration::from_millis(30));
        t.add(StepPhase::Hydraulics, Duration::from_millis(10));
        t.count_step(4, 1);
        t.count_step(8, 2);
        let s = t.summary();
        assert!((s.timed_wall_s - 0.04).abs() < 1e-12);
        let physics = s.phases.iter().find(|p| p.phase == "rapier step").unwrap();
        assert!((physics.share - 0.75).abs() < 1e-12);
        let sum: f64 = s.phases.iter().map(|p| p.share).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert_eq!(s.max_simulated_supports, 8);
        assert!((s.mean_simulated_supports - 6.0).abs() < 1e-12);
        assert!((s.mean_push_only_supports - 1.5).abs() < 1e-12);
    }
}
