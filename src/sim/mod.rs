//! The run loop: drives any [`Backend`] — the standalone plant, the twin or a real rig — with
//! the scenario's controllers. The loop and the controllers never know which backend it is.
//!
//! Each control sample k (t = k·T) goes through the phases
//! **wait** (the pacer: simulated time, or the monotonic clock on hardware) →
//! **measure** ([`Backend::read`]: positions, pressures where fitted) →
//! **check** (the watchdog, on hardware) →
//! **control** (each cylinder's controller, with its neighbours' estimates from the previous
//! sample) → **actuate** ([`Backend::write`], only while armed) → **record** →
//! **integrate** ([`Backend::advance`]: the plant over T in sub-steps; nothing on hardware).
//!
//! A watchdog trip or a failed read/write drives every valve to its safe value (0 V) in the same
//! cycle ([`Backend::disarm`]), ends the loop and returns the reason with the recording
//! complete up to the last whole sample.

pub mod noise;
pub mod record;

use crate::backend::{
    Backend, Pacer, PlantBackend, Readings, SimulatedClock, TripReason, Watchdog,
};
use crate::control::{ControlInput, ControlOutput, Controller, TrackingEstimate};
use crate::reference::PointToPoint;
use crate::scenario::Scenario;
pub use record::{CylinderTrace, NoSink, Recording, SampleSink};

/// What the loop needs besides the backend and the controllers.
#[derive(Debug, Clone)]
pub struct LoopSettings {
    /// Control period T [s].
    pub period_s: f64,
    /// Number of samples.
    pub samples: usize,
    /// Initial position the controllers are reset to [m].
    pub initial_position_m: f64,
    /// The desired trajectory.
    pub reference: PointToPoint,
    /// Command limit, for the metrics [V].
    pub command_limit_v: f64,
    /// Write commands to the backend (false: read and compute only).
    pub armed: bool,
}

impl LoopSettings {
    /// The settings of `scenario`: duration/T + 1 samples, armed.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        let period_s = scenario.control_period_s;
        Self {
            period_s,
            samples: (scenario.duration_s / period_s).round() as usize + 1,
            initial_position_m: scenario.reference.initial_m,
            reference: scenario.reference.clone(),
            command_limit_v: scenario.command_limit_v,
            armed: true,
        }
    }
}

/// How a loop ended.
#[derive(Debug, Clone)]
pub struct LoopOutcome {
    /// Everything recorded (complete up to the last whole sample).
    pub recording: Recording,
    /// Why it stopped early, if it did: sample index, loop time [s] and reason.
    pub trip: Option<(usize, f64, TripReason)>,
    /// Driving the outputs to the safe state failed (the device must then fall back on its
    /// own output watchdog).
    pub disarm_error: Option<String>,
}

/// Run `scenario` on the standalone plant with its own controllers.
pub fn simulate(scenario: &Scenario) -> Recording {
    let mut controllers = scenario.build_controllers();
    simulate_with(scenario, &mut controllers)
}

/// Run `scenario` on the standalone plant with the given controllers (one per cylinder).
pub fn simulate_with(scenario: &Scenario, controllers: &mut [Box<dyn Controller>]) -> Recording {
    let mut plant = PlantBackend::from_scenario(scenario);
    let mut clock = SimulatedClock {
        period_s: scenario.control_period_s,
    };
    let settings = LoopSettings::from_scenario(scenario);
    run_loop(
        &settings,
        &mut plant,
        controllers,
        &mut clock,
        None,
        &mut NoSink,
    )
    .recording
}

/// The loop (see the module doc for its phases).
pub fn run_loop(
    settings: &LoopSettings,
    backend: &mut dyn Backend,
    controllers: &mut [Box<dyn Controller>],
    pacer: &mut dyn Pacer,
    mut watchdog: Option<&mut Watchdog>,
    sink: &mut dyn SampleSink,
) -> LoopOutcome {
    let n = backend.cylinders().min(controllers.len());
    let period_s = settings.period_s;
    let samples = settings.samples;
    for c in controllers.iter_mut() {
        c.reset(settings.initial_position_m);
    }
    let mut readings = Readings::new(n);
    let mut shared = vec![TrackingEstimate::default(); n];
    let mut previous = shared.clone();
    let mut neighbours: Vec<TrackingEstimate> = Vec::with_capacity(2);
    let mut outputs = vec![ControlOutput::default(); n];
    let mut commands_v = vec![0.0; n];
    let mut last_applied_v = vec![0.0; n];
    let mut rec = Recording::with_capacity(n, samples, settings.command_limit_v);
    let mut trip = None;

    pacer.start();
    for k in 0..samples {
        // wait
        let wake_s = pacer.wait_for(k);
        let t_s = k as f64 * period_s;
        let read_start_s = pacer.now_s();
        // measure
        if let Err(e) = backend.read(t_s, &mut readings) {
            trip = Some((k, t_s, TripReason::ReadFailed(e.to_string())));
            break;
        }
        // check
        if let Some(w) = watchdog.as_deref_mut() {
            if let Err(reason) = w.check(&readings, &last_applied_v) {
                trip = Some((k, t_s, reason));
                break;
            }
        }
        // control
        std::mem::swap(&mut previous, &mut shared);
        for i in 0..n {
            neighbours.clear();
            if i > 0 {
                neighbours.push(previous[i - 1]);
            }
            if i + 1 < n {
                neighbours.push(previous[i + 1]);
            }
            let ctl = &mut controllers[i];
            let out = ctl.update(&ControlInput {
                t_s,
                measured_position_m: readings.positions_m[i],
                reference: settings.reference.sample(t_s + ctl.reference_lead_s()),
                neighbours: &neighbours,
            });
            shared[i] = out.tracking;
            commands_v[i] = out.command_v;
            outputs[i] = out;
        }
        // actuate
        let mut write_done_s = None;
        if settings.armed {
            if let Err(e) = backend.write(&commands_v) {
                trip = Some((k, t_s, TripReason::WriteFailed(e.to_string())));
                break;
            }
            write_done_s = Some(pacer.now_s());
        }
        // record
        record_sample(&mut rec, settings, backend, &readings, &outputs, t_s);
        sink.sample(&rec, k);
        for (i, u) in last_applied_v.iter_mut().enumerate() {
            *u = backend.applied_v(i);
        }
        // integrate
        if k + 1 < samples {
            if let Err(e) = backend.advance(t_s, period_s) {
                trip = Some((k + 1, t_s + period_s, TripReason::ReadFailed(e.to_string())));
                break;
            }
        }
        pacer.end_cycle(k, wake_s, read_start_s, write_done_s);
    }
    let disarm_error = backend.disarm().err().map(|e| e.to_string());
    LoopOutcome {
        recording: rec,
        trip,
        disarm_error,
    }
}

/// The **record** phase: the reference, the readings, the applied command and — where the
/// backend knows it — the true state (hardware: the measured position stands for the true one,
/// the measured pressures for the plant's, the rest is NaN).
fn record_sample(
    rec: &mut Recording,
    settings: &LoopSettings,
    backend: &dyn Backend,
    readings: &Readings,
    outputs: &[ControlOutput],
    t_s: f64,
) {
    rec.time_s.push(t_s);
    rec.reference_m
        .push(settings.reference.sample(t_s).position_m);
    for (i, out) in outputs.iter().enumerate() {
        let measured = readings.positions_m[i];
        let applied = if settings.armed {
            backend.applied_v(i)
        } else {
            0.0
        };
        let truth = backend.truth(i, t_s);
        let est = out.state_estimate;
        let tr = rec.trace_mut(i);
        tr.measured_m.push(measured);
        match truth {
            Some(s) => {
                tr.position_m.push(s.position_m);
                tr.velocity_m_s.push(s.velocity_m_s);
                tr.accel_m_s2.push(s.accel_m_s2);
                tr.cap_pressure_pa.push(s.pressures.cap_pa);
                tr.rod_pressure_pa.push(s.pressures.rod_pa);
                tr.disturbance_m_s3.push(s.disturbance_m_s3);
            }
            None => {
                let p = readings.pressures.get(i).copied().flatten();
                tr.position_m.push(measured);
                tr.velocity_m_s.push(f64::NAN);
                tr.accel_m_s2.push(f64::NAN);
                tr.cap_pressure_pa.push(p.map_or(f64::NAN, |p| p.cap_pa));
                tr.rod_pressure_pa.push(p.map_or(f64::NAN, |p| p.rod_pa));
                tr.disturbance_m_s3.push(f64::NAN);
            }
        }
        tr.velocity_est_m_s.push(est.map_or(f64::NAN, |e| e[1]));
        tr.accel_est_m_s2.push(est.map_or(f64::NAN, |e| e[2]));
        tr.command_v.push(applied);
        tr.disturbance_est_m_s3
            .push(out.disturbance_estimate_m_s3.unwrap_or(f64::NAN));
    }
}
