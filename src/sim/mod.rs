//! The run loop on the standalone hydraulic plant.
//!
//! Each control sample k (t = k·T) goes through the phases
//! **measure** (sensor noise, quantisation) → **control** (each cylinder's controller, with its
//! neighbours' estimates from the previous sample) → **actuate** (the command computed d samples
//! ago, zero-order held) → **integrate** (the plant over T in sub-steps) → **record**.

pub mod noise;
pub mod record;

use crate::control::{ControlInput, ControlOutput, Controller, NominalModel, TrackingEstimate};
use crate::hydraulics::CylinderPlant;
use crate::scenario::Scenario;
use noise::PositionSensor;
pub use record::{CylinderTrace, Recording};
use std::collections::VecDeque;

/// Run `scenario` with its own controllers.
pub fn simulate(scenario: &Scenario) -> Recording {
    let mut controllers = scenario.build_controllers();
    simulate_with(scenario, &mut controllers)
}

/// Run `scenario` with the given controllers (one per cylinder).
pub fn simulate_with(scenario: &Scenario, controllers: &mut [Box<dyn Controller>]) -> Recording {
    let n = scenario.cylinders;
    let period_s = scenario.control_period_s;
    let samples = (scenario.duration_s / period_s).round() as usize + 1;
    let y0 = scenario.reference.initial_m;
    let mut plants: Vec<CylinderPlant> = (0..n)
        .map(|_| CylinderPlant::at_rest(scenario.plant, y0, 0.0))
        .collect();
    let mut sensors: Vec<PositionSensor> = (0..n)
        .map(|i| PositionSensor::new(scenario.sensor, scenario.seed, i))
        .collect();
    for c in controllers.iter_mut() {
        c.reset(y0);
    }
    let model = NominalModel {
        params: scenario.plant,
    };
    let delay = scenario.computation_delay_samples;
    let mut pending: Vec<VecDeque<f64>> =
        (0..n).map(|_| VecDeque::from(vec![0.0; delay])).collect();
    let mut shared = vec![TrackingEstimate::default(); n];
    let mut previous = shared.clone();
    let mut neighbours: Vec<TrackingEstimate> = Vec::with_capacity(2);
    let mut rec = Recording::with_capacity(n, samples, scenario.command_limit_v);

    for k in 0..samples {
        let t_s = k as f64 * period_s;
        let reference_now = scenario.reference.sample(t_s);
        rec.time_s.push(t_s);
        rec.reference_m.push(reference_now.position_m);
        std::mem::swap(&mut previous, &mut shared);
        for i in 0..n {
            let plant = &mut plants[i];
            let load = &scenario.loads[i];
            // measure
            let measured = sensors[i].measure(plant.state.position_m);
            // control
            neighbours.clear();
            if i > 0 {
                neighbours.push(previous[i - 1]);
            }
            if i + 1 < n {
                neighbours.push(previous[i + 1]);
            }
            let ctl = &mut controllers[i];
            let out: ControlOutput = ctl.update(&ControlInput {
                t_s,
                measured_position_m: measured,
                reference: scenario.reference.sample(t_s + ctl.reference_lead_s()),
                neighbours: &neighbours,
            });
            shared[i] = out.tracking;
            // actuate
            let applied = if delay == 0 {
                out.command_v
            } else {
                pending[i].push_back(out.command_v);
                pending[i].pop_front().unwrap_or(0.0)
            };
            // record (state at t, before integrating)
            let s = plant.state;
            let accel = plant.acceleration_m_s2(t_s, load);
            let jerk = plant.jerk_m_s3(t_s, applied, load);
            let est = out.state_estimate;
            let tr = rec.trace_mut(i);
            tr.measured_m.push(measured);
            tr.position_m.push(s.position_m);
            tr.velocity_m_s.push(s.velocity_m_s);
            tr.velocity_est_m_s.push(est.map_or(f64::NAN, |e| e[1]));
            tr.accel_m_s2.push(accel);
            tr.accel_est_m_s2.push(est.map_or(f64::NAN, |e| e[2]));
            tr.command_v.push(applied);
            tr.cap_pressure_pa.push(s.pressures.cap_pa);
            tr.rod_pressure_pa.push(s.pressures.rod_pa);
            tr.disturbance_m_s3.push(model.lumped_disturbance_m_s3(
                s.position_m,
                s.velocity_m_s,
                accel,
                jerk,
                applied,
            ));
            tr.disturbance_est_m_s3
                .push(out.disturbance_estimate_m_s3.unwrap_or(f64::NAN));
            // integrate
            if k + 1 < samples {
                plant.advance_by(t_s, period_s, scenario.plant_substep_s, applied, load);
            }
        }
    }
    rec
}
