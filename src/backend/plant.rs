//! The standalone hydraulic plant as a backend: one [`CylinderPlant`] per cylinder with its
//! load, a seeded position sensor (noise, quantisation) and the scenario's computation delay.
//!
//! - **read**: y_meas,i = Q(y_i + n_i) (see [`crate::sim::noise::PositionSensor`]); pressures
//!   are the plant's exact P1, P2.
//! - **write**: u_applied,i(k) = u_i(k − d) with d = `computation_delay_samples` (zeros before
//!   the first d commands), held over the period (zero-order hold of the D/A output).
//! - **advance**: integrates each plant over the period in sub-steps of at most
//!   `plant_substep_s`, the plants in lockstep (see [`CylinderPlant::advance_together`]).
//!
//! Arming is a no-op: a simulated valve is always live.

use super::delay::DelayLine;
use super::{Backend, BackendError, PlantTruth, Readings};
use crate::hydraulics::CylinderPlant;
use crate::load::FrictionLoad;
use crate::scenario::Scenario;
use crate::sim::noise::PositionSensor;

/// Simulated cylinders behind the [`Backend`] trait.
#[derive(Debug, Clone)]
pub struct PlantBackend {
    plants: Vec<CylinderPlant>,
    sensors: Vec<PositionSensor>,
    loads: Vec<FrictionLoad>,
    pending: DelayLine,
    applied_v: Vec<f64>,
    /// The commands of the last write, before the delay line [V].
    written_v: Vec<f64>,
    /// The plant's integration sub-step [s].
    substep_s: f64,
}

impl PlantBackend {
    /// The plant of `scenario`: every cylinder at rest at the reference's initial position.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        let n = scenario.cylinders;
        let y0 = scenario.reference.initial_m;
        let delay = scenario.computation_delay_samples;
        Self {
            plants: (0..n)
                .map(|_| {
                    CylinderPlant::at_rest(scenario.plant, y0, 0.0)
                        .with_imperfections(scenario.imperfections)
                })
                .collect(),
            sensors: (0..n)
                .map(|i| PositionSensor::new(scenario.sensor, scenario.seed, i))
                .collect(),
            loads: scenario.loads.clone(),
            pending: DelayLine::new(n, delay),
            applied_v: vec![0.0; n],
            written_v: vec![0.0; n],
            substep_s: scenario.plant_substep_s,
        }
    }

    /// The plants (for inspection in tests and by the emulator).
    pub fn plants(&self) -> &[CylinderPlant] {
        &self.plants
    }
}

impl Backend for PlantBackend {
    fn describe(&self) -> String {
        format!("standalone plant ({} cylinders)", self.plants.len())
    }

    fn cylinders(&self) -> usize {
        self.plants.len()
    }

    fn arm(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    fn disarm(&mut self) -> Result<(), BackendError> {
        self.pending.clear();
        self.applied_v.iter_mut().for_each(|u| *u = 0.0);
        self.written_v.iter_mut().for_each(|u| *u = 0.0);
        Ok(())
    }

    fn read(&mut self, t_s: f64, readings: &mut Readings) -> Result<(), BackendError> {
        readings.t_s = t_s;
        for (i, (plant, sensor)) in self.plants.iter().zip(&mut self.sensors).enumerate() {
            readings.positions_m[i] = sensor.measure(plant.state.position_m);
            readings.pressures[i] = Some(plant.state.pressures);
        }
        Ok(())
    }

    fn write(&mut self, commands_v: &[f64]) -> Result<(), BackendError> {
        if commands_v.len() != self.plants.len() {
            return Err(BackendError::Usage(format!(
                "{} commands for {} cylinders",
                commands_v.len(),
                self.plants.len()
            )));
        }
        for (i, &u) in commands_v.iter().enumerate() {
            self.applied_v[i] = self.pending.push(i, u);
            self.written_v[i] = u;
        }
        Ok(())
    }

    fn applied_v(&self, i: usize) -> f64 {
        self.applied_v.get(i).copied().unwrap_or(0.0)
    }

    fn accepted_v(&self, i: usize) -> f64 {
        self.written_v.get(i).copied().unwrap_or(0.0)
    }

    fn truth(&self, i: usize, t_s: f64) -> Option<PlantTruth> {
        let plant = self.plants.get(i)?;
        let load = &self.loads[i];
        let applied = self.applied_v[i];
        let s = plant.state;
        let (accel, jerk) = plant.acceleration_and_jerk(t_s, applied, load);
        Some(PlantTruth {
            position_m: s.position_m,
            velocity_m_s: s.velocity_m_s,
            accel_m_s2: accel,
            pressures: s.pressures,
            jerk_m_s3: jerk,
        })
    }

    fn advance(&mut self, t_s: f64, period_s: f64) -> Result<(), BackendError> {
        CylinderPlant::advance_together(
            &mut self.plants,
            &self.loads,
            &self.applied_v,
            t_s,
            period_s,
            self.substep_s,
        );
        Ok(())
    }
}
