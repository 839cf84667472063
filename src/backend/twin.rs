//! The rapier twin as a backend: the advancing rams of chosen supports of a face are the
//! backend's cylinders. Each is driven by the loop's commands instead of the face's own
//! controllers; its support is lowered first (legs down by the lowering distance and locked,
//! the base ungripped), so the ram drags a 12 t support over the floor against its friction,
//! while the neighbours stand set and the conveyor hangs in its chain — the load the paper's
//! rig stands in for.
//!
//! - **read**: y_meas,i = sensor(q_i), the ram's joint stroke through the scenario's seeded
//!   sensor; pressures are the ram's chamber pressures P1, P2.
//! - **write**: u_applied,i(k) = u_i(k − d) (the scenario's computation delay), held over the
//!   period.
//! - **advance**: whole physics steps of the face (its `physics_dt_s`, shortened so that a
//!   control period is a whole number of them); a period that is not a whole number of steps
//!   (a free-running emulator's) carries its remainder to the next call.
//!
//! The face is built and settled (every support set, the driven ones lowered) before the loop
//! starts; the loop's time 0 is that moment. Arming is a no-op: a simulated valve is live.

use super::delay::DelayLine;
use super::{Backend, BackendError, PlantTruth, Readings};
use crate::face::{FaceScenario, FaceSim};
use crate::scenario::Scenario;
use crate::sim::noise::PositionSensor;

/// Longest simulated time allowed for setting and lowering the driven supports [s].
const PREPARE_LIMIT_S: f64 = 30.0;

/// The twin behind the [`Backend`] trait.
pub struct TwinBackend {
    sim: FaceSim,
    supports: Vec<usize>,
    sensors: Vec<PositionSensor>,
    pending: DelayLine,
    applied_v: Vec<f64>,
    /// The commands of the last write, before the delay line [V].
    written_v: Vec<f64>,
    /// Simulated time not yet stepped [s].
    debt_s: f64,
    /// Face time at the loop's t = 0 [s].
    t0_s: f64,
    /// Ram velocities before the last step, for the acceleration [m/s].
    previous_v: Vec<f64>,
    accel: Vec<f64>,
}

/// Why the twin backend could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TwinBackendError {
    /// The face model.
    #[error(transparent)]
    Model(#[from] crate::twin::TwinError),
    /// The scenario and the face do not fit together.
    #[error("{0}")]
    Mismatch(String),
}

impl TwinBackend {
    /// The twin of `face` with the rams of `supports` as the cylinders of `scenario` (its
    /// sensor, seed, control period and computation delay; its plant is the face's ram).
    /// `supports` empty: the two middle supports of the face.
    pub fn new(
        mut face: FaceScenario,
        scenario: &Scenario,
        supports: &[usize],
    ) -> Result<Self, TwinBackendError> {
        let n = face.supports;
        let supports: Vec<usize> = if supports.is_empty() {
            let a = n.saturating_sub(1) / 2;
            (a..(a + scenario.cylinders).min(n)).collect()
        } else {
            supports.to_vec()
        };
        if supports.len() != scenario.cylinders {
            return Err(TwinBackendError::Mismatch(format!(
                "{}: `cylinders` = {} but the twin drives {} rams (supports {:?})",
                scenario.source.display(),
                scenario.cylinders,
                supports.len(),
                supports
            )));
        }
        if let Some(bad) = supports.iter().find(|&&i| i >= n) {
            return Err(TwinBackendError::Mismatch(format!(
                "support {bad} is not on the {n}-support face {}",
                face.source.display()
            )));
        }
        // A control period must be a whole number of physics steps.
        let period = scenario.control_period_s;
        let steps = (period / face.physics_dt_s - 1e-9).ceil().max(1.0);
        face.physics_dt_s = period / steps;
        face.hydraulic_substep_s = face.hydraulic_substep_s.min(face.physics_dt_s);
        // The face's own sequence never starts: the loop drives, and its rams stand extended by
        // one step as the rig scenarios expect (no alignment reserve: nothing corrects them).
        face.alignment.enabled = false;
        face.advance.ram_reserve_m = 0.0;
        face.settle_s = f64::INFINITY;
        face.max_duration_s = f64::INFINITY;
        let mut sim = FaceSim::new(face)?;
        for &i in &supports {
            sim.drive_externally(i, true);
        }
        while !sim.external_ready() {
            if sim.time_s() > PREPARE_LIMIT_S {
                return Err(TwinBackendError::Mismatch(format!(
                    "the driven supports {supports:?} were not set and lowered within \
                     {PREPARE_LIMIT_S} s"
                )));
            }
            sim.step();
        }
        // let the lowered supports come to rest on the floor
        let rest_until = sim.time_s() + 0.5;
        while sim.time_s() < rest_until {
            sim.step();
        }
        let c = supports.len();
        let delay = scenario.computation_delay_samples;
        Ok(Self {
            sensors: (0..c)
                .map(|k| PositionSensor::new(scenario.sensor, scenario.seed, k))
                .collect(),
            pending: DelayLine::new(c, delay),
            applied_v: vec![0.0; c],
            written_v: vec![0.0; c],
            debt_s: 0.0,
            t0_s: sim.time_s(),
            previous_v: supports.iter().map(|&i| sim.ram_stroke(i).1).collect(),
            accel: vec![0.0; c],
            supports,
            sim,
        })
    }

    /// The face (for inspection).
    pub fn sim(&self) -> &FaceSim {
        &self.sim
    }

    /// The supports whose rams are the cylinders.
    pub fn supports(&self) -> &[usize] {
        &self.supports
    }

    /// Ram strokes now [m] (where the loop's reference should start).
    pub fn strokes_m(&self) -> Vec<f64> {
        self.supports
            .iter()
            .map(|&i| self.sim.ram_stroke(i).0)
            .collect()
    }
}

impl Backend for TwinBackend {
    fn describe(&self) -> String {
        format!(
            "rapier twin ({} supports, rams of supports {:?})",
            self.sim.cfg.supports, self.supports
        )
    }

    fn cylinders(&self) -> usize {
        self.supports.len()
    }

    fn arm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    fn disarm(&mut self) -> Result<(), BackendError> {
        self.pending.clear();
        for (k, &i) in self.supports.iter().enumerate() {
            self.applied_v[k] = 0.0;
            self.written_v[k] = 0.0;
            self.sim.set_ram_command(i, 0.0);
        }
        Ok(())
    }

    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError> {
        readings.t_s = t_s;
        for (k, &i) in self.supports.iter().enumerate() {
            readings.positions_m[k] = self.sensors[k].measure(self.sim.ram_stroke(i).0);
            readings.pressures[k] = Some(self.sim.ram_pressures(i));
        }
        Ok(())
    }

    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        if commands_v.len() != self.supports.len() {
            return Err(BackendError::Usage(format!(
                "{} commands for {} cylinders",
                commands_v.len(),
                self.supports.len()
            )));
        }
        for (k, &u) in commands_v.iter().enumerate() {
            self.applied_v[k] = self.pending.push(k, u);
            self.written_v[k] = u;
            self.sim
                .set_ram_command(self.supports[k], self.applied_v[k]);
        }
        Ok(())
    }

    fn applied_v(&self, i: usize) -> f64 {
        self.applied_v.get(i).copied().unwrap_or(0.0)
    }

    fn accepted_v(&self, i: usize) -> f64 {
        self.written_v.get(i).copied().unwrap_or(0.0)
    }

    fn truth(&self, k: usize, _t_s: f64) -> Option<PlantTruth> {
        let i = *self.supports.get(k)?;
        let (q, v) = self.sim.ram_stroke(i);
        Some(PlantTruth {
            position_m: q,
            velocity_m_s: v,
            accel_m_s2: self.accel[k],
            pressures: self.sim.ram_pressures(i),
            // The twin's load is the rigid-body dynamics: its jerk (and so D of eq 5) is not
            // formed.
            jerk_m_s3: f64::NAN,
        })
    }

    fn advance(&mut self, t_s: f64, period_s: f64) -> Result<(), BackendError> {
        let dt = self.sim.cfg.physics_dt_s;
        // keep the face on the loop's clock even if a call was skipped
        let behind = (t_s - (self.sim.time_s() - self.t0_s)).max(0.0);
        self.debt_s = self.debt_s.max(behind) + period_s;
        let mut stepped = 0.0;
        while self.debt_s >= dt * (1.0 - 1e-6) {
            self.sim.step();
            self.debt_s -= dt;
            stepped += dt;
        }
        if stepped > 0.0 {
            for (k, &i) in self.supports.iter().enumerate() {
                let v = self.sim.ram_stroke(i).1;
                self.accel[k] = (v - self.previous_v[k]) / stepped;
                self.previous_v[k] = v;
            }
        }
        // the driven rams carry the loop: a non-finite stroke is a divergence it would see
        if self
            .supports
            .iter()
            .any(|&i| !self.sim.ram_stroke(i).0.is_finite())
        {
            return Err(BackendError::Transport {
                what: "twin".into(),
                message: format!("diverged at t = {:.3} s", self.sim.time_s() - self.t0_s),
            });
        }
        Ok(())
    }
}
