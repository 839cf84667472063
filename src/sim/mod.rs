//! The run loop: drives any [`Backend`] — the standalone plant, the twin's rams, a real rig —
//! with the scenario's controllers; its **control** and **actuate** phases ([`control`],
//! [`actuate`]) also drive each step of the face ([`crate::face::FaceSim`], whose sequencer
//! brings its own demands). The loop and the controllers never know which backend it is.
//!
//! Each control sample k (t = k·T) goes through the phases
//! **wait** (the pacer: simulated time, or the monotonic clock on hardware; a sample whose
//! period has passed already is skipped, not run late, and the controllers are told) →
//! **measure** ([`Backend::read`]: positions, pressures where fitted) →
//! **check** (the watchdog, on hardware: readings, overruns; at the first sample of an armed
//! run also the start, which arms the backend only when the rod is where the reference
//! starts) →
//! **control** ([`ControlGroup`]: each cylinder's controller, with its neighbours' estimates
//! from the previous sample by the group's one neighbour rule; the arming ramp bounds the
//! command) → **actuate** ([`Backend::write`], only while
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
use crate::control::group::{ControlGroup, Demands, Measurement};
use crate::control::{ControlOutput, Controller};
use crate::reference::PointToPoint;
use crate::scenario::Scenario;
pub use record::{CylinderTrace, NoSink, Recording, SampleSink, TimeseriesStream};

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

/// The model the true lumped disturbance D of `scenario`'s runs is formed with (for the NNC
/// metric): the plant's own parameters, so that D is what the controller's model would have to
/// learn were it exact.
pub fn true_disturbance_model(scenario: &Scenario) -> crate::control::model::PreparedModel {
    crate::control::model::PreparedModel::new(scenario.plant)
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
    let mut recording = run_loop(
        &settings,
        &mut plant,
        controllers,
        &mut clock,
        None,
        &mut NoSink,
    )
    .recording;
    recording.form_true_disturbance(&true_disturbance_model(scenario));
    recording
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
    for c in controllers.iter_mut() {
        c.reset(settings.initial_position_m);
    }
    let mut run = LoopRun::new(settings, backend, controllers.len());
    pacer.start();
    let mut k = 0;
    while k < settings.samples {
        match run.cycle(k, controllers, pacer, watchdog.as_deref_mut(), sink) {
            Ok(next) => k = next,
            Err(trip) => {
                run.trip = Some(trip);
                break;
            }
        }
    }
    run.finish()
}

/// The state of one run of the loop.
struct LoopRun<'a> {
    settings: &'a LoopSettings,
    guard: ArmGuard<'a>,
    readings: Readings,
    ctl: ControlGroup,
    /// The commands applied in the last sample, for the watchdog (0 V while unarmed) [V].
    last_applied_v: Vec<f64>,
    rec: Recording,
    trip: Option<Trip>,
    ever_armed: bool,
    overruns: usize,
    skipped_samples: usize,
    overruns_in_a_row: usize,
    /// When the outputs were armed [s].
    armed_at_s: f64,
}

impl<'a> LoopRun<'a> {
    fn new(settings: &'a LoopSettings, backend: &'a mut dyn Backend, controllers: usize) -> Self {
        let n = backend.cylinders().min(controllers);
        Self {
            settings,
            guard: ArmGuard {
                backend,
                armed: false,
            },
            readings: Readings::new(n),
            ctl: ControlGroup::new(n),
            last_applied_v: vec![0.0; n],
            rec: Recording::with_capacity(n, settings.samples, settings.command_limit_v),
            trip: None,
            ever_armed: false,
            overruns: 0,
            skipped_samples: 0,
            overruns_in_a_row: 0,
            armed_at_s: 0.0,
        }
    }

    /// One cycle from sample `k` (or the first sample whose period has not passed yet): wait,
    /// measure, check, control, actuate, record, integrate. The next sample, or the trip.
    fn cycle(
        &mut self,
        k: usize,
        controllers: &mut [Box<dyn Controller>],
        pacer: &mut dyn Pacer,
        mut watchdog: Option<&mut Watchdog>,
        sink: &mut dyn SampleSink,
    ) -> Result<usize, Trip> {
        let period_s = self.settings.period_s;
        // wait
        let wake = pacer.wait_for(k);
        let skipped = wake.slot.saturating_sub(k).min(self.settings.samples - k);
        self.skip(k, skipped, controllers)?;
        let k = k + skipped;
        if k >= self.settings.samples {
            return Ok(k);
        }
        let t_s = k as f64 * period_s;
        let read_start_s = pacer.now_s();
        let fail = |reason| Trip {
            sample: k,
            t_s,
            reason,
        };
        // measure
        self.guard
            .backend
            .read(t_s, &mut self.readings)
            .map_err(|e| fail(TripReason::ReadFailed(e.to_string())))?;
        // check
        if let Some(w) = watchdog.as_deref_mut() {
            w.check(&self.readings, &self.last_applied_v)
                .and_then(|()| w.check_overruns(self.overruns_in_a_row))
                .map_err(fail)?;
        }
        if self.rec.time_s.is_empty() {
            let started = start(
                self.settings,
                &mut self.guard,
                controllers,
                watchdog,
                &self.readings,
            );
            self.ever_armed = self.guard.armed;
            self.armed_at_s = t_s;
            started.map_err(fail)?;
        }
        // control
        control(
            &mut self.ctl,
            controllers,
            &*self.guard.backend,
            &self.settings.reference,
            &self.readings,
            t_s,
            arming_envelope_v(self.settings, self.armed_at_s, t_s),
        );
        // actuate
        let write_done_s = if self.guard.armed {
            actuate(&mut *self.guard.backend, &self.ctl, controllers)
                .map_err(|e| fail(TripReason::WriteFailed(e.to_string())))?;
            Some(pacer.now_s())
        } else {
            None
        };
        // record
        self.record(t_s, sink);
        // integrate
        if k + 1 < self.settings.samples {
            self.guard
                .backend
                .advance(t_s, period_s)
                .map_err(|e| Trip {
                    sample: k + 1,
                    t_s: t_s + period_s,
                    reason: TripReason::ReadFailed(e.to_string()),
                })?;
        }
        if pacer.end_cycle(k, wake.wake_s, read_start_s, write_done_s, skipped) {
            self.overruns += 1;
            self.overruns_in_a_row += 1;
        } else {
            self.overruns_in_a_row = 0;
        }
        Ok(k + 1)
    }

    /// `skipped` samples from `k` were missed: the controllers are told and the backend
    /// advances over them with the valves holding their commands (a no-op on hardware, where
    /// that time has passed).
    fn skip(
        &mut self,
        k: usize,
        skipped: usize,
        controllers: &mut [Box<dyn Controller>],
    ) -> Result<(), Trip> {
        if skipped == 0 {
            return Ok(());
        }
        self.skipped_samples += skipped;
        self.overruns_in_a_row += skipped;
        for c in controllers.iter_mut() {
            c.skip(skipped);
        }
        let (t_s, period_s) = (k as f64 * self.settings.period_s, self.settings.period_s);
        self.guard
            .backend
            .advance(t_s, skipped as f64 * period_s)
            .map_err(|e| Trip {
                sample: k,
                t_s,
                reason: TripReason::ReadFailed(e.to_string()),
            })
    }

    /// The **record** phase, and the applied commands for the next check.
    fn record(&mut self, t_s: f64, sink: &mut dyn SampleSink) {
        let backend = &*self.guard.backend;
        record_sample(
            &mut self.rec,
            self.settings,
            backend,
            &self.readings,
            &self.ctl.outputs,
            t_s,
        );
        sink.sample(&self.rec, self.rec.time_s.len() - 1);
        let armed = self.guard.armed;
        for (i, u) in self.last_applied_v.iter_mut().enumerate() {
            *u = if armed { backend.applied_v(i) } else { 0.0 };
        }
    }

    /// Drive the outputs safe where they were armed, and the outcome.
    fn finish(mut self) -> LoopOutcome {
        let disarm_error = self.guard.disarm();
        LoopOutcome {
            recording: std::mem::take(&mut self.rec),
            trip: self.trip.take(),
            disarm_error,
            armed: self.ever_armed,
            overruns: self.overruns,
            skipped_samples: self.skipped_samples,
        }
    }
}

/// The **control** phase of every loop (the cylinder loop's and the face's step): the
/// group's controllers on the readings, with the backend's own demands where it has them
/// (the face), else `reference` for every cylinder; commands within ±`envelope_v` [V].
pub fn control(
    group: &mut ControlGroup,
    controllers: &mut [Box<dyn Controller>],
    backend: &dyn Backend,
    reference: &dyn Demands,
    readings: &Readings,
    t_s: f64,
    envelope_v: f64,
) {
    let demands = backend.demands().unwrap_or(reference);
    group.step(
        controllers,
        demands,
        |i, wants_true_state| Measurement {
            position_m: readings.positions_m[i],
            pressures: readings.pressures.get(i).copied().flatten(),
            true_state: if wants_true_state {
                backend.truth(i, t_s).map(|s| s.state())
            } else {
                None
            },
        },
        t_s,
        envelope_v,
    );
}

/// The **actuate** phase of every loop: write the group's commands, then tell each
/// controller the command the device took ([`Backend::accepted_v`]).
pub fn actuate(
    backend: &mut dyn Backend,
    group: &ControlGroup,
    controllers: &mut [Box<dyn Controller>],
) -> Result<(), crate::backend::BackendError> {
    backend.write(&group.commands_v)?;
    let n = group.commands_v.len();
    for (i, c) in controllers.iter_mut().enumerate().take(n) {
        c.observe_applied(backend.accepted_v(i));
    }
    Ok(())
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
                tr.jerk_m_s3.push(s.jerk_m_s3);
                tr.disturbance_m_s3.push(f64::NAN);
            }
            None => {
                let p = readings.pressures.get(i).copied().flatten();
                tr.position_m.push(measured);
                tr.velocity_m_s.push(f64::NAN);
                tr.accel_m_s2.push(f64::NAN);
                tr.cap_pressure_pa.push(p.map_or(f64::NAN, |p| p.cap_pa));
                tr.rod_pressure_pa.push(p.map_or(f64::NAN, |p| p.rod_pa));
                tr.jerk_m_s3.push(f64::NAN);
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
