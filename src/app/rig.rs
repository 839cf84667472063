//! The rig commands behind the binary: `rig-emulator`, `rig` and `bench rig`. Each takes parsed
//! arguments and does the work, so the binary only parses.

use crate::backend::clock::{LoopTiming, RealTimeClock, TimingSummary};
use crate::backend::limits::CommandLimiter;
use crate::backend::modbus::{
    ChannelMap, Clocking, DaqModel, Emulator, EmulatorConfig, Fault, MapError, ModbusBackend,
};
use crate::backend::watchdog::{TripReason, Watchdog};
use crate::backend::{BackendError, Pacer, PlantBackend, SimulatedClock, TwinBackend};
use crate::metrics::{self, RunMetrics};
use crate::output::{self, OutputError};
use crate::scenario::{ControllerKind, NoiseKind, Scenario, ScenarioError};
use crate::sim::{self, LoopSettings, NoSink};
use serde::Serialize;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Spin (busy-wait) this long before each deadline for a tight wake-up [s].
pub const SPIN_S: f64 = 300e-6;

/// Why a rig command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RigError {
    /// Bad channel map.
    #[error(transparent)]
    Map(#[from] MapError),
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The map and the scenario disagree.
    #[error("{map} and {scenario}: {message}")]
    Mismatch {
        /// Map file.
        map: PathBuf,
        /// Scenario file.
        scenario: PathBuf,
        /// What differs.
        message: String,
    },
    /// The device could not be reached or armed.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The emulator could not start.
    #[error(transparent)]
    Emulator(#[from] crate::backend::modbus::emulator::EmulatorError),
    /// Results could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The watchdog stopped the run; the logs up to the fault are written.
    #[error("watchdog tripped at t = {at_s:.3} s (sample {sample}): {reason}; {action}{disarm}; logs in {out}")]
    Tripped {
        /// Why (boxed: the reasons carry their readings).
        reason: Box<TripReason>,
        /// Loop time [s].
        at_s: f64,
        /// Sample index.
        sample: usize,
        /// What was done about the outputs.
        action: String,
        /// ", but …" when the safe-state write failed.
        disarm: String,
        /// Output folder.
        out: String,
    },
    /// A calibration could not be read or applied.
    #[error(transparent)]
    Calibration(#[from] crate::calibrate::CalibrateError),
    /// The twin could not be built as the emulated rig.
    #[error("twin: {0}")]
    Twin(String),
}

/// Options of `facetwin rig`.
#[derive(Debug, Clone)]
pub struct RigOptions {
    /// Channel map.
    pub map: PathBuf,
    /// Scenario (controller, gains, reference, duration).
    pub scenario: PathBuf,
    /// Device address.
    pub connect: SocketAddr,
    /// Write outputs (otherwise read and report only).
    pub arm: bool,
    /// Controller override.
    pub controller: Option<ControllerKind>,
    /// Run length override [s].
    pub duration_s: Option<f64>,
    /// Output folder.
    pub out: PathBuf,
    /// Install a Ctrl-C handler that trips the watchdog.
    pub ctrl_c: bool,
    /// A calibration overlaid on the scenario: the controller's model.
    pub calibration: Option<PathBuf>,
}

/// Loop-timing summary of a real-time run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingReport {
    /// Cycles run.
    pub cycles: usize,
    /// Nominal period [s].
    pub period_s: f64,
    /// |period − T| [s].
    pub jitter: TimingSummary,
    /// Read → write [s].
    pub latency: TimingSummary,
    /// Cycles that overran.
    pub missed_deadlines: usize,
    /// Periods skipped after overruns (not run back-to-back).
    pub skipped_periods: usize,
    /// The most periods in a row that overran or were skipped (what `max_overruns` bounds).
    pub longest_overrun_run: usize,
}

impl TimingReport {
    /// The summary of `t`.
    pub fn of(t: &LoopTiming) -> Self {
        Self {
            cycles: t.cycles.len(),
            period_s: t.nominal_period_s,
            jitter: t.jitter_summary(),
            latency: t.latency_summary(),
            missed_deadlines: t.missed(),
            skipped_periods: t.skipped(),
            longest_overrun_run: t.longest_overrun_run(),
        }
    }

    /// One line per figure, in ms.
    pub fn to_text(&self) -> String {
        let ms = |s: f64| s * 1e3;
        format!(
            "{} cycles at {:.0} Hz\nperiod jitter  p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms\n\
             read→write     p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms\nmissed deadlines {}, \
             periods skipped {}, most overrun periods in a row {}",
            self.cycles,
            1.0 / self.period_s,
            ms(self.jitter.p50_s),
            ms(self.jitter.p99_s),
            ms(self.jitter.max_s),
            ms(self.latency.p50_s),
            ms(self.latency.p99_s),
            ms(self.latency.max_s),
            self.missed_deadlines,
            self.skipped_periods,
            self.longest_overrun_run
        )
    }
}

/// What `facetwin rig` produced.
#[derive(Debug, Clone, Serialize)]
pub struct RigReport {
    /// Tracking metrics (on the measured positions).
    pub metrics: RunMetrics,
    /// Loop timing.
    pub timing: TimingReport,
    /// Whether outputs were written.
    pub armed: bool,
}

/// The recording and timing of a rig run, also when it tripped.
#[derive(Debug, Clone)]
pub struct RigRun {
    /// The loop's outcome.
    pub outcome: sim::LoopOutcome,
    /// Its timing.
    pub timing: LoopTiming,
}

/// A flag that a Ctrl-C sets (a background thread waits for the signal).
pub fn ctrl_c_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    std::thread::spawn(move || {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        if rt.block_on(tokio::signal::ctrl_c()).is_ok() {
            f.store(true, Ordering::SeqCst);
        }
    });
    flag
}

fn check_match(map: &ChannelMap, s: &Scenario) -> Result<(), RigError> {
    let fail = |message: String| RigError::Mismatch {
        map: map.source.clone(),
        scenario: s.source.clone(),
        message,
    };
    if map.cylinders() != s.cylinders {
        return Err(fail(format!(
            "the map has {} cylinders, the scenario {}",
            map.cylinders(),
            s.cylinders
        )));
    }
    if s.controller_kind == ControllerKind::Ideal {
        return Err(fail(
            "controller \"ideal\" needs the plant's true state, which only a simulation has; \
             use \"pi\" or \"roc\" on a rig"
                .to_string(),
        ));
    }
    if (map.period_s - s.control_period_s).abs() > 1e-12 {
        return Err(fail(format!(
            "the map's period_s {} s differs from the scenario's control_period_s {} s (the \
             controllers are discretised for the scenario's)",
            map.period_s, s.control_period_s
        )));
    }
    Ok(())
}

/// Run the scenario's controllers against the device behind `map` at `addr` in real time
/// (200 Hz for the shipped map) on the monotonic clock. Returns the recording and the timing
/// whether or not the watchdog tripped.
pub fn drive_rig(
    map: &ChannelMap,
    scenario: &Scenario,
    addr: SocketAddr,
    arm: bool,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<RigRun, RigError> {
    let mut clock = RealTimeClock::start(map.period_s, SPIN_S);
    let outcome = drive_rig_with(map, scenario, addr, arm, interrupt, &mut clock)?;
    Ok(RigRun {
        outcome,
        timing: clock.into_timing(),
    })
}

/// [`drive_rig`] with any pacer (a lockstep emulator can be driven as fast as it answers with
/// [`SimulatedClock`]).
pub fn drive_rig_with(
    map: &ChannelMap,
    scenario: &Scenario,
    addr: SocketAddr,
    arm: bool,
    interrupt: Option<Arc<AtomicBool>>,
    pacer: &mut dyn Pacer,
) -> Result<sim::LoopOutcome, RigError> {
    check_match(map, scenario)?;
    let device = ModbusBackend::connect(map.clone(), addr)?;
    let mut backend = CommandLimiter::new(device, map.valve_limits(), map.period_s);
    let mut watchdog = Watchdog::new(map.watchdog_config(), interrupt);
    let settings = rig_settings(map, scenario, arm);
    let mut controllers = scenario.build_controllers();
    Ok(sim::run_loop(
        &settings,
        &mut backend,
        &mut controllers,
        pacer,
        Some(&mut watchdog),
        &mut NoSink,
    ))
}

/// The loop settings of a rig run: the scenario's, with a bumpless start (the controllers
/// start from the measured positions, the command rises within the map's arming ramp; the loop
/// arms only after its start check) and the outputs written only when `arm`.
pub fn rig_settings(map: &ChannelMap, scenario: &Scenario, arm: bool) -> LoopSettings {
    LoopSettings {
        armed: arm,
        start_from_measured: true,
        arming_ramp_s: map.safety.arming_ramp_s,
        ..LoopSettings::from_scenario(scenario)
    }
}

/// The in-process run that a rig behind `map` should reproduce: the standalone plant seen
/// through the map's conversions ([`DaqModel`]: 16-bit readings and valve outputs) and behind
/// the same command limits, in simulated time.
pub fn in_process_reference(map: &ChannelMap, scenario: &Scenario) -> sim::Recording {
    let mut s = scenario.clone();
    s.sensor.quantisation_m = 0.0;
    let plant = DaqModel::new(PlantBackend::from_scenario(&s), map.clone());
    let mut backend = CommandLimiter::new(plant, map.valve_limits(), map.period_s);
    let mut clock = SimulatedClock {
        period_s: s.control_period_s,
    };
    let mut controllers = s.build_controllers();
    sim::run_loop(
        &rig_settings(map, &s, true),
        &mut backend,
        &mut controllers,
        &mut clock,
        None,
        &mut NoSink,
    )
    .recording
}

/// The rapier twin of `face` as an emulated rig's plant for `scenario`: its sensor noise, no
/// quantisation (the map's encoding quantises) and no computation delay.
pub fn twin_plant(
    face: &Path,
    scenario: &Scenario,
    supports: &[usize],
) -> Result<TwinBackend, RigError> {
    let mut s = scenario.clone();
    s.sensor.quantisation_m = 0.0;
    s.computation_delay_samples = 0;
    let cfg = crate::face::FaceScenario::load(face)?;
    TwinBackend::new(cfg, &s, supports).map_err(|e| RigError::Twin(e.to_string()))
}

/// [`in_process_reference`] on the rapier twin: what a lockstep emulator serving the same
/// twin should reproduce.
pub fn in_process_twin_reference(
    map: &ChannelMap,
    scenario: &Scenario,
    face: &Path,
    supports: &[usize],
) -> Result<sim::Recording, RigError> {
    let twin = twin_plant(face, scenario, supports)?;
    let plant = DaqModel::new(twin, map.clone());
    let mut backend = CommandLimiter::new(plant, map.valve_limits(), map.period_s);
    let mut clock = SimulatedClock {
        period_s: scenario.control_period_s,
    };
    let mut controllers = scenario.build_controllers();
    Ok(sim::run_loop(
        &rig_settings(map, scenario, true),
        &mut backend,
        &mut controllers,
        &mut clock,
        None,
        &mut NoSink,
    )
    .recording)
}

/// Write a rig run's logs into `out`: `timeseries.csv`, `metrics.json`, `loop_timing.csv`,
/// and `trip.json` when it tripped.
pub fn write_rig_logs(
    out: &Path,
    run: &RigRun,
    scenario: &Scenario,
    armed: bool,
) -> Result<RigReport, RigError> {
    let rec = &run.outcome.recording;
    let m = metrics::compute(rec, &scenario.name, scenario.controller_kind.as_str());
    output::write_run(out, rec, &m)?;
    let timing_csv = out.join("loop_timing.csv");
    run.timing.write_csv(&timing_csv)?;
    let report = RigReport {
        metrics: m,
        timing: TimingReport::of(&run.timing),
        armed,
    };
    output::write_json(&out.join("rig.json"), &report)?;
    if let Some(trip) = &run.outcome.trip {
        #[derive(Serialize)]
        struct TripFile<'a> {
            sample: usize,
            at_s: f64,
            reason: &'a TripReason,
            message: String,
            armed: bool,
            disarm_error: &'a Option<String>,
        }
        output::write_json(
            &out.join("trip.json"),
            &TripFile {
                sample: trip.sample,
                at_s: trip.t_s,
                reason: &trip.reason,
                message: trip.reason.to_string(),
                armed: run.outcome.armed,
                disarm_error: &run.outcome.disarm_error,
            },
        )?;
    }
    Ok(report)
}

/// `facetwin rig --map M --scenario S [--arm]`.
pub fn run_rig(opts: &RigOptions) -> Result<RigReport, RigError> {
    let map = ChannelMap::load(&opts.map)?;
    let mut scenario = Scenario::load(&opts.scenario)?;
    if let Some(c) = &opts.calibration {
        crate::calibrate::overlay(&mut scenario, c)?;
    }
    if let Some(kind) = opts.controller {
        scenario.controller_kind = kind;
    }
    if let Some(d) = opts.duration_s {
        scenario.duration_s = d;
    }
    let interrupt = opts.ctrl_c.then(ctrl_c_flag);
    let run = drive_rig(&map, &scenario, opts.connect, opts.arm, interrupt)?;
    let report = write_rig_logs(&opts.out, &run, &scenario, opts.arm)?;
    match run.outcome.trip {
        Some(ref trip) => Err(tripped(
            trip.clone(),
            &run.outcome,
            opts.out.display().to_string(),
        )),
        None => Ok(report),
    }
}

/// The error of a run that `trip` ended.
fn tripped(trip: sim::Trip, outcome: &sim::LoopOutcome, out: String) -> RigError {
    RigError::Tripped {
        action: if outcome.armed {
            "valves driven to 0 V and disarmed".into()
        } else {
            "not armed: nothing was written".into()
        },
        reason: Box::new(trip.reason),
        at_s: trip.t_s,
        sample: trip.sample,
        disarm: outcome
            .disarm_error
            .as_ref()
            .map(|e| {
                format!(
                    ", but the safe-state write failed ({e}): the device's own output watchdog \
                     must stop it"
                )
            })
            .unwrap_or_default(),
        out,
    }
}

/// Options of `facetwin rig-emulator`.
#[derive(Debug, Clone)]
pub struct EmulatorOptions {
    /// Channel map.
    pub map: PathBuf,
    /// Scenario for the plant, loads and sensor noise.
    pub scenario: PathBuf,
    /// Listen address.
    pub listen: SocketAddr,
    /// Lockstep instead of free-running.
    pub lockstep: bool,
    /// Uniform sensor noise amplitude override [m].
    pub noise_m: Option<f64>,
    /// Reply latency [s].
    pub latency_s: f64,
    /// Faults.
    pub faults: Vec<Fault>,
    /// Stop after this long [s] (otherwise at Ctrl-C).
    pub duration_s: Option<f64>,
    /// Serve the rapier twin of this face scenario instead of the standalone plant.
    pub twin: Option<PathBuf>,
    /// The twin's driven supports (empty: the middle ones).
    pub twin_supports: Vec<usize>,
    /// A calibration overlaid on the scenario: the emulated plant.
    pub calibration: Option<PathBuf>,
}

/// Build an emulator configuration from files.
pub fn emulator_config(opts: &EmulatorOptions) -> Result<EmulatorConfig, RigError> {
    let map = ChannelMap::load(&opts.map)?;
    let mut scenario = Scenario::load(&opts.scenario)?;
    if let Some(c) = &opts.calibration {
        crate::calibrate::overlay(&mut scenario, c)?;
    }
    if let Some(a) = opts.noise_m {
        scenario.sensor.noise = if a > 0.0 {
            NoiseKind::Uniform
        } else {
            NoiseKind::None
        };
        scenario.sensor.noise_amplitude_m = a.max(0.0);
    }
    Ok(EmulatorConfig {
        map,
        scenario,
        listen: opts.listen,
        clocking: if opts.lockstep {
            Clocking::Lockstep
        } else {
            Clocking::FreeRunning
        },
        latency_s: opts.latency_s,
        faults: opts.faults.clone(),
    })
}

/// `facetwin rig-emulator`: serve until Ctrl-C (or the duration). `on_ready` gets the bound
/// address once listening.
pub fn run_emulator(
    opts: &EmulatorOptions,
    on_ready: impl FnOnce(SocketAddr),
) -> Result<(), RigError> {
    let cfg = emulator_config(opts)?;
    let stop = ctrl_c_flag();
    let emulator = match &opts.twin {
        Some(face) => {
            let twin = twin_plant(face, &cfg.scenario, &opts.twin_supports)?;
            Emulator::start_with_plant(cfg, Box::new(twin))?
        }
        None => Emulator::start(cfg)?,
    };
    on_ready(emulator.addr());
    let start = std::time::Instant::now();
    while !stop.load(Ordering::SeqCst)
        && opts
            .duration_s
            .is_none_or(|d| start.elapsed().as_secs_f64() < d)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    emulator.stop();
    Ok(())
}

/// Options of `facetwin bench rig`.
#[derive(Debug, Clone)]
pub struct BenchRigOptions {
    /// Channel map.
    pub map: PathBuf,
    /// Scenario (controllers and plant).
    pub scenario: PathBuf,
    /// How long to run [s].
    pub duration_s: f64,
}

/// `facetwin bench rig`: the loop against an in-process free-running emulator over loopback
/// Modbus TCP, armed; returns its timing. The emulator shares the machine with the loop, so
/// its own scheduling stalls are not rig faults here: the stale and frozen checks are off and
/// the reply timeout is 0.5 s (every other check stays on).
pub fn bench_rig(opts: &BenchRigOptions) -> Result<TimingReport, RigError> {
    let mut map = ChannelMap::load(&opts.map)?;
    map.stale_cycles = 0;
    map.frozen_cycles = 0;
    map.read_timeout_s = map.read_timeout_s.max(0.5);
    let mut scenario = Scenario::load(&opts.scenario)?;
    scenario.duration_s = opts.duration_s;
    let emulator = Emulator::start(EmulatorConfig {
        map: map.clone(),
        scenario: scenario.clone(),
        listen: SocketAddr::from(([127, 0, 0, 1], 0)),
        clocking: Clocking::FreeRunning,
        latency_s: 0.0,
        faults: Vec::new(),
    })?;
    let run = drive_rig(&map, &scenario, emulator.addr(), true, None)?;
    emulator.stop();
    if let Some(trip) = run.outcome.trip.clone() {
        return Err(tripped(trip, &run.outcome, "(bench: none)".into()));
    }
    Ok(TimingReport::of(&run.timing))
}
