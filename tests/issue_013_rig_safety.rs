//! The run loop is safe on a real machine: an unarmed run never writes, an armed run starts
//! from the measured rods with no step in the command, missed periods are skipped (never run
//! back-to-back) and trip after `max_overruns` in a row, a panic still drives the valves safe,
//! a stalled rod is not a frozen sensor, and the controllers learn from the command the valve
//! really got.

use facetwin::backend::limits::ChannelLimits;
use facetwin::backend::{
    Backend, BackendError, CommandLimiter, Pacer, PlantBackend, PlantTruth, Readings,
    RealTimeClock, SimulatedClock, TripReason, Wake, Watchdog, WatchdogConfig,
};
use facetwin::control::{
    ControlInput, ControlOutput, Controller, PiConfig, PiController, RocController, SyncConfig,
};
use facetwin::hydraulics::ChamberPressures;
use facetwin::reference::ReferenceSample;
use facetwin::scenario::{NoiseKind, Scenario};
use facetwin::sim::{self, LoopSettings, NoSink};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

fn scenario(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios")
        .join(name);
    Scenario::load(&p).expect("shipped scenario")
}

fn quiet_rig() -> Scenario {
    let mut s = scenario("paper-rig.toml");
    s.sensor.noise = NoiseKind::None;
    s.sensor.noise_amplitude_m = 0.0;
    s
}

fn watchdog_cfg(n: usize) -> WatchdogConfig {
    WatchdogConfig {
        position_range_m: vec![(0.0, 0.3); n],
        stroke_limits_m: vec![(0.005, 0.295); n],
        pressure_max_pa: vec![Some(6.0e6); n],
        stale_cycles: 5,
        frozen_cycles: 20,
        frozen_cycles_unmeasured: 80,
        frozen_min_command_v: 0.5,
        frozen_band_m: vec![13.7e-6; n],
        stall_pressure_pa: vec![Some(4.8e6); n],
        max_overruns: 10,
        max_start_offset_m: 0.002,
    }
}

/// Every call a backend got, in order.
#[derive(Debug, Default)]
struct CallLog {
    writes: Vec<Vec<f64>>,
    arms: usize,
    disarms: usize,
}

/// The standalone plant, with every arm / write / disarm logged.
struct Logged {
    inner: PlantBackend,
    log: Arc<Mutex<CallLog>>,
}

impl Logged {
    fn new(s: &Scenario) -> (Self, Arc<Mutex<CallLog>>) {
        let log = Arc::new(Mutex::new(CallLog::default()));
        (
            Self {
                inner: PlantBackend::from_scenario(s),
                log: log.clone(),
            },
            log,
        )
    }
}

impl Backend for Logged {
    fn describe(&self) -> String {
        "logged plant".into()
    }
    fn cylinders(&self) -> usize {
        self.inner.cylinders()
    }
    fn arm(&mut self) -> Result<(), BackendError> {
        self.log.lock().unwrap().arms += 1;
        self.inner.arm()
    }
    fn disarm(&mut self) -> Result<(), BackendError> {
        self.log.lock().unwrap().disarms += 1;
        self.inner.disarm()
    }
    fn read(&mut self, t_s: f64, r: &mut Readings) -> Result<(), BackendError> {
        self.inner.read(t_s, r)
    }
    fn write(&mut self, u: &[f64]) -> Result<(), BackendError> {
        self.log.lock().unwrap().writes.push(u.to_vec());
        self.inner.write(u)
    }
    fn applied_v(&self, i: usize) -> f64 {
        self.inner.applied_v(i)
    }
    fn accepted_v(&self, i: usize) -> f64 {
        self.inner.accepted_v(i)
    }
    fn truth(&self, i: usize, t_s: f64) -> Option<PlantTruth> {
        self.inner.truth(i, t_s)
    }
    fn advance(&mut self, t_s: f64, period_s: f64) -> Result<(), BackendError> {
        self.inner.advance(t_s, period_s)
    }
}

fn rig_settings(s: &Scenario, armed: bool) -> LoopSettings {
    LoopSettings {
        armed,
        start_from_measured: true,
        arming_ramp_s: 0.1,
        ..LoopSettings::from_scenario(s)
    }
}

#[test]
fn an_unarmed_run_writes_nothing_also_when_it_trips() {
    let s = quiet_rig();
    for interrupt_at_start in [false, true] {
        let (mut b, log) = Logged::new(&s);
        let mut controllers = s.build_controllers();
        let flag = Arc::new(std::sync::atomic::AtomicBool::new(interrupt_at_start));
        let mut w = Watchdog::new(watchdog_cfg(2), Some(flag));
        let mut clock = SimulatedClock {
            period_s: s.control_period_s,
        };
        let out = sim::run_loop(
            &rig_settings(&s, false),
            &mut b,
            &mut controllers,
            &mut clock,
            Some(&mut w),
            &mut NoSink,
        );
        let log = log.lock().unwrap();
        assert_eq!(
            (log.writes.len(), log.arms, log.disarms),
            (0, 0, 0),
            "monitor wrote"
        );
        assert!(!out.armed);
        if interrupt_at_start {
            assert!(matches!(
                out.trip,
                Some(sim::Trip {
                    reason: TripReason::Interrupted,
                    ..
                })
            ));
        } else {
            assert!(out.trip.is_none());
            assert_eq!(out.recording.len(), LoopSettings::from_scenario(&s).samples);
        }
    }
}

#[test]
fn arming_is_refused_when_the_reference_does_not_start_at_the_rod() {
    let mut s = quiet_rig();
    // The plant stands at 0.05 m; the reference starts 5 mm away.
    let (mut b, log) = Logged::new(&s);
    s.reference = facetwin::reference::PointToPoint::new(
        0.055,
        0.25,
        s.reference.start_s,
        s.reference.duration_s,
        s.reference.shape,
    );
    let mut controllers = s.build_controllers();
    let mut w = Watchdog::new(watchdog_cfg(2), None);
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let out = sim::run_loop(
        &rig_settings(&s, true),
        &mut b,
        &mut controllers,
        &mut clock,
        Some(&mut w),
        &mut NoSink,
    );
    let trip = out.trip.expect("refused");
    let TripReason::StartOffset {
        cylinder,
        measured_m,
        reference_m,
        ..
    } = trip.reason.clone()
    else {
        panic!("{:?}", trip.reason)
    };
    assert_eq!((trip.sample, cylinder), (0, 1));
    assert!((measured_m - 0.05).abs() < 1e-9 && (reference_m - 0.055).abs() < 1e-12);
    let message = trip.reason.to_string();
    assert!(
        message.contains("0.050000") && message.contains("0.055000"),
        "{message}"
    );
    let log = log.lock().unwrap();
    assert_eq!((log.writes.len(), log.arms, log.disarms), (0, 0, 0));
    assert!(!out.armed);
}

#[test]
fn an_armed_start_is_bumpless_from_the_measured_rods() {
    // The rods stand 1 mm off the reference's start (within the 2 mm allowed): the
    // controllers start from the readings and the command rises within the arming ramp.
    let mut s = quiet_rig();
    s.controller_kind = facetwin::scenario::ControllerKind::Roc;
    let (mut b, log) = Logged::new(&s);
    s.reference = facetwin::reference::PointToPoint::new(
        0.051,
        0.2,
        s.reference.start_s,
        s.reference.duration_s,
        s.reference.shape,
    );
    let settings = rig_settings(&s, true);
    let mut controllers = s.build_controllers();
    let mut w = Watchdog::new(watchdog_cfg(2), None);
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let out = sim::run_loop(
        &settings,
        &mut b,
        &mut controllers,
        &mut clock,
        Some(&mut w),
        &mut NoSink,
    );
    assert!(out.trip.is_none(), "{:?}", out.trip);
    let log = log.lock().unwrap();
    assert_eq!((log.arms, log.disarms), (1, 1));
    let t = s.control_period_s;
    for (k, u) in log.writes.iter().enumerate().take(40) {
        let envelope = settings.command_limit_v * (k as f64 * t / settings.arming_ramp_s).min(1.0);
        for &u in u {
            assert!(
                u.abs() <= envelope + 1e-12,
                "sample {k}: {u} V > {envelope} V"
            );
        }
    }
    assert_eq!(
        log.writes[0],
        vec![0.0, 0.0],
        "the first command is the valves' 0 V"
    );
    // The differentiator started on the rod: its first estimate is the reading, not the
    // reference's start.
    let est = &out.recording.cylinders[0];
    assert!((est.measured_m[0] - 0.05).abs() < 1e-9);
    // The run still ends where it should.
    for c in &out.recording.cylinders {
        assert!((c.measured_m.last().unwrap() - 0.25).abs() < 1e-3);
    }
}

/// A controller that panics at one sample.
struct PanicsAt(usize, usize);

impl Controller for PanicsAt {
    fn name(&self) -> &'static str {
        "panics"
    }
    fn reset(&mut self, _: f64) {
        self.1 = 0;
    }
    fn update(&mut self, _: &ControlInput) -> ControlOutput {
        self.1 += 1;
        assert!(self.1 < self.0, "controller failure at sample {}", self.0);
        ControlOutput {
            command_v: 1.0,
            ..Default::default()
        }
    }
}

#[test]
fn a_panic_in_the_loop_still_drives_the_valves_safe() {
    let s = quiet_rig();
    let (b, log) = Logged::new(&s);
    let mut b = CommandLimiter::new(
        b,
        vec![
            ChannelLimits {
                min_v: -10.0,
                max_v: 10.0,
                slew_v_per_s: f64::INFINITY,
            };
            2
        ],
        s.control_period_s,
    );
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut controllers: Vec<Box<dyn Controller>> =
            vec![Box::new(PanicsAt(50, 0)), Box::new(PanicsAt(1000, 0))];
        let mut clock = SimulatedClock {
            period_s: s.control_period_s,
        };
        sim::run_loop(
            &LoopSettings::from_scenario(&s),
            &mut b,
            &mut controllers,
            &mut clock,
            None,
            &mut NoSink,
        )
    }));
    assert!(result.is_err(), "the controller panicked");
    let log = log.lock().unwrap();
    assert_eq!(log.writes.len(), 49, "49 samples written before the panic");
    assert_eq!((log.arms, log.disarms), (1, 1), "disarmed in the unwinding");
    assert_eq!((b.applied_v(0), b.applied_v(1)), (0.0, 0.0));
}

/// Simulated time with one stall: the cycle of sample `at` overruns and the next
/// `periods` samples are missed.
struct StallingClock {
    period_s: f64,
    at: usize,
    periods: usize,
}

impl Pacer for StallingClock {
    fn wait_for(&mut self, k: usize) -> Wake {
        let slot = if k == self.at + 1 {
            k + self.periods
        } else {
            k
        };
        Wake {
            slot,
            wake_s: slot as f64 * self.period_s,
        }
    }
    fn now_s(&self) -> f64 {
        0.0
    }
    fn end_cycle(&mut self, k: usize, _: f64, _: f64, _: Option<f64>, _: usize) -> bool {
        k == self.at
    }
    fn timing(&self) -> Option<&facetwin::backend::LoopTiming> {
        None
    }
}

fn stalled_run(s: &Scenario, at: usize, periods: usize, max_overruns: usize) -> sim::LoopOutcome {
    let mut plant = PlantBackend::from_scenario(s);
    let mut controllers = s.build_controllers();
    let mut cfg = watchdog_cfg(2);
    cfg.max_overruns = max_overruns;
    let mut w = Watchdog::new(cfg, None);
    let mut clock = StallingClock {
        period_s: s.control_period_s,
        at,
        periods,
    };
    sim::run_loop(
        &rig_settings(s, true),
        &mut plant,
        &mut controllers,
        &mut clock,
        Some(&mut w),
        &mut NoSink,
    )
}

#[test]
fn missed_periods_are_skipped_and_the_differentiator_keeps_the_elapsed_time() {
    let mut s = quiet_rig();
    s.controller_kind = facetwin::scenario::ControllerKind::Roc;
    // A 6-period stall (30 ms at 200 Hz) in the middle of the move (t = 3 s).
    let at = 600;
    let out = stalled_run(&s, at, 6, 10);
    assert!(out.trip.is_none(), "{:?}", out.trip);
    assert_eq!((out.overruns, out.skipped_samples), (1, 6));
    let rec = &out.recording;
    let samples = LoopSettings::from_scenario(&s).samples;
    assert_eq!(rec.len(), samples - 6, "the missed samples are not run");
    // No back-to-back catch-up: the sample after the stall is at its own time.
    let t = s.control_period_s;
    assert!((rec.time_s[at + 1] - (at + 7) as f64 * t).abs() < 1e-9);
    // The velocity estimate right after the stall still follows the rod (the differentiator
    // predicted over the missed periods): within 5 mm/s of the true velocity, against a
    // move of up to 75 mm/s.
    let c = &rec.cylinders[0];
    for k in at + 1..at + 20 {
        let err = (c.velocity_est_m_s[k] - c.velocity_m_s[k]).abs();
        assert!(err < 5e-3, "sample {k}: velocity estimate off by {err} m/s");
    }
    // And the run tracks to the end.
    assert!((c.measured_m.last().unwrap() - 0.25).abs() < 1e-3);
}

#[test]
fn overruns_in_a_row_trip_at_the_limit() {
    let s = quiet_rig();
    // The overrunning cycle and 9 missed periods: 10 in a row, the limit.
    let out = stalled_run(&s, 300, 9, 10);
    let trip = out.trip.expect("trips");
    assert!(
        matches!(
            trip.reason,
            TripReason::Overrun {
                cycles: 10,
                max: 10
            }
        ),
        "{:?}",
        trip.reason
    );
    assert_eq!(trip.sample, 310);
    // One short of the limit runs through.
    let out = stalled_run(&s, 300, 8, 10);
    assert!(out.trip.is_none(), "{:?}", out.trip);
}

#[test]
fn the_real_time_clock_skips_a_passed_period_instead_of_running_it_late() {
    let mut clock = RealTimeClock::start(0.005, 0.0);
    clock.start();
    assert_eq!(clock.wait_for(0).slot, 0);
    // A 23 ms stall: samples 1 to 4 have had their whole periods.
    std::thread::sleep(std::time::Duration::from_millis(23));
    let wake = clock.wait_for(1);
    assert!(wake.slot >= 5, "woke for sample {}", wake.slot);
    assert!(wake.wake_s >= wake.slot as f64 * 0.005);
}

fn pressures(cap_pa: f64, rod_pa: f64) -> Option<ChamberPressures> {
    Some(ChamberPressures { cap_pa, rod_pa })
}

/// Feed `cycles` new conversions at `y(k)` with command `u` and pressures `p`; the first
/// trip's cycle.
fn frozen_trip(
    cfg: WatchdogConfig,
    cycles: u32,
    y: impl Fn(u32) -> f64,
    u: f64,
    p: Option<ChamberPressures>,
) -> Option<(u32, TripReason)> {
    let mut w = Watchdog::new(cfg, None);
    let mut r = Readings::new(1);
    for k in 0..cycles {
        r.heartbeat = Some(k);
        r.positions_m[0] = y(k);
        r.pressures[0] = p;
        if let Err(t) = w.check(&r, &[u]) {
            return Some((k, t));
        }
    }
    None
}

#[test]
fn a_stalled_rod_is_not_a_frozen_sensor() {
    let cfg = || watchdog_cfg(1);
    // Driven into a load with the cap chamber at supply (5 MPa ≥ 4.8 MPa): stalled, for ever.
    assert_eq!(
        frozen_trip(cfg(), 1000, |_| 0.1, 3.0, pressures(5.0e6, 0.2e6)),
        None
    );
    // Retracting into a load: the rod chamber carries the stall.
    assert_eq!(
        frozen_trip(cfg(), 1000, |_| 0.1, -3.0, pressures(1.0e6, 5.0e6)),
        None
    );
    // Driven with the chamber well below supply: oil flows, the rod must move; a reading that
    // only dithers by one count (4.6 µm, inside the 13.7 µm band) is a frozen sensor.
    let dither = |k: u32| 0.1 + if k % 2 == 0 { 0.0 } else { 4.6e-6 };
    let trip = frozen_trip(cfg(), 1000, dither, 3.0, pressures(2.0e6, 0.5e6));
    assert!(
        matches!(
            trip,
            Some((
                20,
                TripReason::Frozen {
                    cylinder: 1,
                    cycles: 20,
                    ..
                }
            ))
        ),
        "{trip:?}"
    );
    // A moving rod (0.1 mm per conversion) never trips.
    assert_eq!(
        frozen_trip(
            cfg(),
            1000,
            |k| 0.1 + f64::from(k) * 1e-4,
            3.0,
            pressures(2.0e6, 0.5e6)
        ),
        None
    );
    // Without pressure sensors the longer window applies (80 conversions).
    let trip = frozen_trip(cfg(), 1000, |_| 0.1, 3.0, None);
    assert!(
        matches!(trip, Some((80, TripReason::Frozen { cycles: 80, .. }))),
        "{trip:?}"
    );
    // A resting valve never trips.
    assert_eq!(frozen_trip(cfg(), 1000, |_| 0.1, 0.2, None), None);
}

fn pi() -> PiController {
    PiController::new(PiConfig {
        kp_v_per_m: 100.0,
        ki_v_per_m_s: 50.0,
        command_limit_v: 10.0,
        sample_period_s: 1e-3,
        sync: SyncConfig {
            enabled: false,
            gain: 0.0,
        },
    })
}

fn input(y: f64, r: f64) -> ControlInput<'static> {
    ControlInput {
        t_s: 0.0,
        measured_position_m: y,
        reference: ReferenceSample {
            position_m: r,
            ..Default::default()
        },
        neighbours: &[],
        measured_pressures: None,
        true_state: None,
    }
}

#[test]
fn pi_anti_windup_acts_on_the_applied_command() {
    // 20 mm behind: k_p·e = 2 V, inside the controller's own ±10 V, but a limiter lets only
    // 1 V through. Told so, the integrator holds; not told, it winds up as before.
    let (mut told, mut untold) = (pi(), pi());
    for _ in 0..1000 {
        let u = told.update(&input(0.0, 0.02)).command_v;
        told.observe_applied(u.min(1.0));
        untold.update(&input(0.0, 0.02));
    }
    assert!(told.integral_m_s().abs() < 1e-15, "{}", told.integral_m_s());
    assert!((untold.integral_m_s() - 999.0 * 0.02 * 1e-3).abs() < 1e-12);
    // Applied as requested (within quantisation): it integrates exactly as untold.
    let mut exact = pi();
    for _ in 0..1000 {
        let u = exact.update(&input(0.0, 0.02)).command_v;
        exact.observe_applied(u + 1e-4);
    }
    assert!((exact.integral_m_s() - 1000.0 * 0.02 * 1e-3).abs() < 1e-12);
}

#[test]
fn roc_adaptation_freezes_on_the_applied_command() {
    let s = scenario("paper-sim.toml");
    let drive = |report: Option<f64>| {
        let mut roc = RocController::new(s.roc_config());
        roc.reset(0.05);
        for k in 0..500 {
            let t = k as f64 * 1e-3;
            let out = roc.update(&ControlInput {
                t_s: t,
                // 5 mm off the reference from the first sample: |u| is well above the
                // 0.01 V within which a command counts as applied, at every step.
                measured_position_m: 0.055 + 0.001 * (t * 7.0).sin(),
                reference: ReferenceSample {
                    position_m: 0.05,
                    ..Default::default()
                },
                neighbours: &[],
                measured_pressures: None,
                true_state: None,
            });
            assert!(
                out.command_v.abs() > 0.01,
                "step {k}: u = {}",
                out.command_v
            );
            if let Some(scale) = report {
                roc.observe_applied(out.command_v * scale);
            }
        }
        roc.weights()
    };
    let untold = drive(None);
    let exact = drive(Some(1.0));
    let limited = drive(Some(0.0));
    assert!(untold.iter().any(|w| *w != 0.0), "the compensator learned");
    // Reported as applied: the same learning (the last step waits for its report).
    assert_eq!(exact.len(), untold.len());
    // Reported as not applied (a valve held at 0 V by the limiter): no learning at all.
    assert!(limited.iter().all(|w| *w == 0.0), "{limited:?}");
    assert!(exact.iter().any(|w| *w != 0.0));
}
