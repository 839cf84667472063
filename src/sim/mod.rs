//! The run loop: drives any [`Backend`] — the standalone plant, the twin or a real rig — with
//! the scenario's controllers. The loop and the controllers never know which backend it is.
//!
//! Each control sample k (t = k·T) goes through the phases
//! **wait** (the pacer: simulated time, or the monotonic clock on hardware; a sample whose
//! period has passed already is skipped, not run late, and the controllers are told) →
//! **measure** ([`Backend::read`]: positions, pressures where fitted) →
//! **check** (the watchdog, on hardware: readings, overruns; at the first sample of an armed
//! run also the start, which arms the backend only when the rod is where the reference
//! starts) →
//! **control** (each cylinder's controller, with its neighbours' estimates from the previous
//! sample; the arming ramp bounds the command) → **actuate** ([`Backend::write`], only while
//! armed; then the command as the device took it goes back to the controllers) → **record** →
//! **integrate** ([`Backend::advance`]: the plant over T in sub-steps; nothing on hardware).
//!
//! Safety: the loop writes nothing unless `armed`, and then only after the start check. A
//! watchdog trip or a failed read/write of an armed run drives every valve to its safe value
//! (0 V) in the same cycle ([`Backend::disarm`]), ends the loop and returns the reason with the
//! recording complete up to the last whole sample; a panic anywhere in the loop disarms too
//! (the backend is held by a guard whose `Drop` disarms). An unarmed run (a monitor) ends on a
//! fault with the reason and writes nothing, not even the safe state.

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
    /// Command limit, for the metrics and the arming ramp [V].
    pub command_limit_v: f64,
    /// Write commands to the backend (false: read and compute only; nothing is ever written).
    pub armed: bool,
    /// Reset each controller to its cylinder's first measured position rather than to
    /// `initial_position_m` (a bumpless start on hardware; a non-finite reading falls back on
    /// `initial_position_m`).
    pub start_from_measured: bool,
    /// Over this long after arming the command is held within ±limit·t/ramp (a bumpless
    /// start: the valve opens from 0 V) [s] (0 = no ramp).
    pub arming_ramp_s: f64,
}

impl LoopSettings {
    /// The settings of `scenario`: duration/T + 1 samples, armed, controllers reset to the
    /// reference's start, no arming ramp.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        let period_s = scenario.control_period_s;
        Self {
            period_s,
            samples: (scenario.duration_s / period_s).round() as usize + 1,
            initial_position_m: scenario.reference.initial_m,
            reference: scenario.reference.clone(),
            command_limit_v: scenario.command_limit_v,
            armed: true,
            start_from_measured: false,
            arming_ramp_s: 0.0,
        }
    }
}

/// Where and why a loop stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Trip {
    /// Sample index k (t = k·T).
    pub sample: usize,
    /// Loop time [s].
    pub t_s: f64,
    /// Why.
    pub reason: TripReason,
}

/// How a loop ended.
#[derive(Debug, Clone)]
pub struct LoopOutcome {
    /// Everything recorded (complete up to the last whole sample).
    pub recording: Recording,
    /// Why it stopped early, if it did.
    pub trip: Option<Trip>,
    /// Driving the outputs to the safe state failed (the device must then fall back on its
    /// own output watchdog).
    pub disarm_error: Option<String>,
    /// Whether the outputs were armed (written) at any time.
    pub armed: bool,
    /// Cycles that overran their deadline.
    pub overruns: usize,
    /// Samples skipped after overruns (not run, not recorded).
    pub skipped_samples: usize,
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

/// The backend while the loop holds it: once armed, dropping it (at the end, on an error or
/// in a panic's unwinding) drives the outputs safe.
struct ArmGuard<'a> {
    backend: &'a mut dyn Backend,
    armed: bool,
}

impl ArmGuard<'_> {
    /// Arm the backend (the start check has passed).
    fn arm(&mut self) -> Result<(), crate::backend::BackendError> {
        // Armed before the call: a partial arm (valves written, enable failed) is undone too.
        self.armed = true;
        self.backend.arm()
    }

    /// Drive the outputs safe now, where they were armed; the error, if any.
    fn disarm(&mut self) -> Option<String> {
        if !std::mem::take(&mut self.armed) {
            return None;
        }
        self.backend.disarm().err().map(|e| e.to_string())
    }
}

impl Drop for ArmGuard<'_> {
    fn drop(&mut self) {
        // Only reached armed on an unwinding panic: nothing is left to report the error to.
        let _ = self.disarm();
    }
}

/// Per-run state of the control phase.
struct ControlState {
    shared: Vec<TrackingEstimate>,
    previous: Vec<TrackingEstimate>,
    neighbours: Vec<TrackingEstimate>,
    outputs: Vec<ControlOutput>,
    commands_v: Vec<f64>,
}

impl ControlState {
    fn new(n: usize) -> Self {
        Self {
            shared: vec![TrackingEstimate::default(); n],
            previous: vec![TrackingEstimate::default(); n],
            neighbours: Vec::with_capacity(2),
            outputs: vec![ControlOutput::default(); n],
            commands_v: vec![0.0; n],
        }
    }

    /// The **control** phase: every controller on its reading, with its index neighbours'
    /// estimates of the previous sample; the commands within `envelope_v`.
    fn step(
        &mut self,
        settings: &LoopSettings,
        controllers: &mut [Box<dyn Controller>],
        readings: &Readings,
        t_s: f64,
        envelope_v: f64,
    ) {
        let n = self.commands_v.len();
        std::mem::swap(&mut self.previous, &mut self.shared);
        for i in 0..n {
            self.neighbours.clear();
            if i > 0 {
                self.neighbours.push(self.previous[i - 1]);
            }
            if i + 1 < n {
                self.neighbours.push(self.previous[i + 1]);
            }
            let ctl = &mut controllers[i];
            let out = ctl.update(&ControlInput {
                t_s,
                measured_position_m: readings.positions_m[i],
                reference: settings.reference.sample(t_s + ctl.reference_lead_s()),
                neighbours: &self.neighbours,
            });
            self.shared[i] = out.tracking;
            self.commands_v[i] = out.command_v.clamp(-envelope_v, envelope_v);
            self.outputs[i] = out;
        }
    }
}

/// The arming ramp's bound on |u| at `t_s`, armed at `armed_at_s` [V].
fn arming_envelope_v(settings: &LoopSettings, armed_at_s: f64, t_s: f64) -> f64 {
    if settings.arming_ramp_s > 0.0 {
        settings.command_limit_v * ((t_s - armed_at_s) / settings.arming_ramp_s).clamp(0.0, 1.0)
    } else {
        f64::INFINITY
    }
}

/// The first sample: reset the controllers (to the readings where the settings say so) and,
/// for an armed run, check the start and arm.
fn start(
    settings: &LoopSettings,
    guard: &mut ArmGuard<'_>,
    controllers: &mut [Box<dyn Controller>],
    watchdog: Option<&mut Watchdog>,
    readings: &Readings,
) -> Result<(), TripReason> {
    for (i, c) in controllers.iter_mut().enumerate() {
        let y = readings.positions_m.get(i).copied().unwrap_or(f64::NAN);
        let y0 = if settings.start_from_measured && y.is_finite() {
            y
        } else {
            settings.initial_position_m
        };
        c.reset(y0);
    }
    if !settings.armed {
        return Ok(());
    }
    if let Some(w) = watchdog {
        w.check_start(readings, settings.reference.sample(0.0).position_m)?;
    }
    guard
        .arm()
        .map_err(|e| TripReason::WriteFailed(format!("arming: {e}")))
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
    let mut guard = ArmGuard {
        backend,
        armed: false,
    };
    let mut readings = Readings::new(n);
    let mut ctl = ControlState::new(n);
    let mut last_applied_v = vec![0.0; n];
    let mut rec = Recording::with_capacity(n, samples, settings.command_limit_v);
    let (mut trip, mut ever_armed) = (None, false);
    let (mut overruns, mut skipped_samples, mut overruns_in_a_row) = (0, 0, 0);
    let mut armed_at_s = 0.0;

    pacer.start();
    let mut k = 0;
    while k < samples {
        // wait
        let wake = pacer.wait_for(k);
        let skipped = wake.slot.saturating_sub(k).min(samples - k);
        if skipped > 0 {
            skipped_samples += skipped;
            overruns_in_a_row += skipped;
            for c in controllers.iter_mut() {
                c.skip(skipped);
            }
            // The valves held their commands over the missed periods (a no-op on hardware,
            // where that time has passed).
            if let Err(e) = guard
                .backend
                .advance(k as f64 * period_s, skipped as f64 * period_s)
            {
                trip = Some(Trip {
                    sample: k,
                    t_s: k as f64 * period_s,
                    reason: TripReason::ReadFailed(e.to_string()),
                });
                break;
            }
        }
        k += skipped;
        if k >= samples {
            break;
        }
        let t_s = k as f64 * period_s;
        let read_start_s = pacer.now_s();
        let fail = move |reason| {
            Some(Trip {
                sample: k,
                t_s,
                reason,
            })
        };
        // measure
        if let Err(e) = guard.backend.read(t_s, &mut readings) {
            trip = fail(TripReason::ReadFailed(e.to_string()));
            break;
        }
        // check
        if let Some(w) = watchdog.as_deref_mut() {
            let checked = w
                .check(&readings, &last_applied_v)
                .and_then(|()| w.check_overruns(overruns_in_a_row));
            if let Err(reason) = checked {
                trip = fail(reason);
                break;
            }
        }
        if rec.time_s.is_empty() {
            let started = start(
                settings,
                &mut guard,
                controllers,
                watchdog.as_deref_mut(),
                &readings,
            );
            ever_armed = guard.armed;
            armed_at_s = t_s;
            if let Err(reason) = started {
                trip = fail(reason);
                break;
            }
        }
        // control
        ctl.step(
            settings,
            controllers,
            &readings,
            t_s,
            arming_envelope_v(settings, armed_at_s, t_s),
        );
        // actuate
        let mut write_done_s = None;
        if guard.armed {
            if let Err(e) = guard.backend.write(&ctl.commands_v) {
                trip = fail(TripReason::WriteFailed(e.to_string()));
                break;
            }
            write_done_s = Some(pacer.now_s());
            for (i, c) in controllers.iter_mut().enumerate().take(n) {
                c.observe_applied(guard.backend.accepted_v(i));
            }
        }
        // record
        record_sample(
            &mut rec,
            settings,
            &*guard.backend,
            &readings,
            &ctl.outputs,
            t_s,
        );
        sink.sample(&rec, rec.time_s.len() - 1);
        for (i, u) in last_applied_v.iter_mut().enumerate() {
            *u = if guard.armed {
                guard.backend.applied_v(i)
            } else {
                0.0
            };
        }
        // integrate
        if k + 1 < samples {
            if let Err(e) = guard.backend.advance(t_s, period_s) {
                trip = Some(Trip {
                    sample: k + 1,
                    t_s: t_s + period_s,
                    reason: TripReason::ReadFailed(e.to_string()),
                });
                break;
            }
        }
        let overran = pacer.end_cycle(k, wake.wake_s, read_start_s, write_done_s, skipped);
        if overran {
            overruns += 1;
            overruns_in_a_row += 1;
        } else {
            overruns_in_a_row = 0;
        }
        k += 1;
    }
    let disarm_error = guard.disarm();
    LoopOutcome {
        recording: rec,
        trip,
        disarm_error,
        armed: ever_armed,
        overruns,
        skipped_samples,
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
