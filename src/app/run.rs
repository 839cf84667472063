//! `facetwin run` and `facetwin paper`: a face scenario through the twin (in the viewer when a
//! display is present, else headless with a rerun log), a cylinder scenario on the standalone
//! plant or on the twin's rams, and the paper's six cases.

use super::{scenarios_dir, AppError, RERUN_APP_ID};
use crate::face::rerun_log::RerunObserver;
use crate::face::{run_face, CsvObserver, FaceMetrics, FaceObserver, FaceScenario, FaceSim, Pacer};
use crate::metrics::{self, RunMetrics};
use crate::output::{self, OutputError};
use crate::paper::{self, CaseResult};
use crate::recording_log::{self, entity_path, LogTarget, RunLogger};
use crate::scenario::{ControllerKind, Scenario};
use crate::sim;
use std::path::Path;

/// What `facetwin run` ran.
pub enum RunOutcome {
    /// A standalone cylinder scenario.
    Cylinders(RunMetrics),
    /// A face scenario.
    Face(Box<FaceMetrics>),
}

/// Whether a scenario file describes a face (it has a top-level `supports` key).
pub fn is_face_scenario(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("supports"))
}

/// `facetwin run`: a face scenario through the twin (paced and served as `options` say),
/// anything else on the standalone plant.
pub fn run_any(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
    options: &FaceRunOptions,
) -> Result<RunOutcome, AppError> {
    if is_face_scenario(scenario) {
        Ok(RunOutcome::Face(Box::new(run_face_scenario_with(
            scenario, out, controller, log, options,
        )?)))
    } else {
        Ok(RunOutcome::Cylinders(run_scenario(
            scenario, out, controller, log,
        )?))
    }
}

/// Run a face scenario headless: `DIR/metrics.json`, `DIR/face_timeseries.csv`,
/// `DIR/cycles.csv`, and the rerun log to `log` when given (see [`crate::face::rerun_log`]).
/// A run that fails part-way still closes both with everything up to the failure.
pub fn run_face_scenario(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
) -> Result<FaceMetrics, AppError> {
    run_face_scenario_with(scenario, out, controller, log, &FaceRunOptions::default())
}

/// How a headless face run runs, beyond its scenario and outputs.
#[derive(Debug, Clone, Default)]
pub struct FaceRunOptions {
    /// Hold the run to this many simulated seconds per wall second (see [`Pacer`]).
    pub pace: Option<f64>,
    /// Serve the running face over OPC UA (see [`crate::opcua`]).
    #[cfg(feature = "opcua")]
    pub opcua: Option<crate::opcua::OpcUaSettings>,
}

/// [`run_face_scenario`], paced and served as `options` say.
pub fn run_face_scenario_with(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
    options: &FaceRunOptions,
) -> Result<FaceMetrics, AppError> {
    let mut sim = FaceSim::new(load_face(scenario, controller)?)?;
    let mut pacer = options.pace.map(Pacer::new);
    let mut extra: Vec<&mut dyn FaceObserver> = Vec::new();
    if let Some(p) = pacer.as_mut() {
        extra.push(p);
    }
    #[cfg(feature = "opcua")]
    let mut server = match &options.opcua {
        Some(settings) => Some(crate::opcua::OpcUaServer::start(settings, &sim)?),
        None => None,
    };
    #[cfg(feature = "opcua")]
    if let Some(s) = server.as_mut() {
        extra.push(s);
    }
    run_built_face(&mut sim, out, log, &mut extra)?;
    Ok(sim.metrics())
}

/// Run a built face to its end into `DIR` (the CSVs and `metrics.json`) and `log`, as
/// [`run_face_scenario`] does, with the `extra` observers after those.
pub(super) fn run_built_face(
    sim: &mut FaceSim,
    out: &Path,
    log: Option<&LogTarget>,
    extra: &mut [&mut dyn FaceObserver],
) -> Result<(), AppError> {
    let mut csv = CsvObserver::new(out)?;
    let logger = open_logger(log)?;
    let mut rrd = logger.map(RerunObserver::new);
    let mut observers: Vec<&mut dyn FaceObserver> = vec![&mut csv];
    if let Some(r) = rrd.as_mut() {
        observers.push(r);
    }
    for o in extra.iter_mut() {
        observers.push(&mut **o);
    }
    run_face(sim, &mut observers)?;
    Ok(())
}

/// The runs of one comparison.
pub struct Comparison {
    /// Under PI.
    pub pi: FaceMetrics,
    /// Under ROC.
    pub roc: FaceMetrics,
    /// Under the ideal reference, where asked for.
    pub ideal: Option<FaceMetrics>,
}

/// `facetwin compare <face> --out DIR [--ideal]`: the face under PI and under ROC (and the
/// ideal reference), same scenario and seed, one run per thread, into `DIR/pi`, `DIR/roc`
/// (and `DIR/ideal`) (as [`run_face_scenario`], without a rerun log), for
/// [`crate::face::report::comparison`].
pub fn compare_face(scenario: &Path, out: &Path, ideal: bool) -> Result<Comparison, AppError> {
    let run = |kind: ControllerKind| {
        run_face_scenario(scenario, &out.join(kind.as_str()), Some(kind), None)
    };
    let failed = |what: &str| AppError::Stopped(format!("the {what} run of the comparison failed"));
    let (pi, roc, best) = std::thread::scope(|s| {
        let pi = s.spawn(|| run(ControllerKind::Pi));
        let best = ideal.then(|| s.spawn(|| run(ControllerKind::Ideal)));
        let roc = run(ControllerKind::Roc);
        (pi.join(), roc, best.map(|b| b.join()))
    });
    let ideal = match best {
        Some(b) => Some(b.map_err(|_| failed("ideal"))??),
        None => None,
    };
    Ok(Comparison {
        pi: pi.map_err(|_| failed("PI"))??,
        roc: roc?,
        ideal,
    })
}

/// `facetwin run <scenario> --out DIR [--save FILE | --connect [ADDR]]`: simulate on the
/// standalone plant, write `DIR/timeseries.csv` and `DIR/metrics.json`, and log the run to
/// `log` when given (see [`recording_log::log_recording`]).
///
/// The log target is opened before the run, so a missing viewer fails fast. When the run fails
/// after that, the error is logged to `/events` and the logger is dropped before the error is
/// returned: the `.rrd` is complete either way.
pub fn run_scenario(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
) -> Result<RunMetrics, AppError> {
    run_calibrated(scenario, None, out, controller, log)
}

/// [`run_scenario`] with the calibration file `calibration` overlaid on the scenario
/// (`facetwin run --calibration FILE`; see [`crate::calibrate::file`]).
pub fn run_calibrated(
    scenario: &Path,
    calibration: Option<&Path>,
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
) -> Result<RunMetrics, AppError> {
    let s = load_scenario(scenario, controller, calibration)?;
    let mut plant = crate::backend::PlantBackend::from_scenario(&s);
    run_on_backend(&s, &mut plant, out, log)
}

/// `facetwin run <scenario> --twin <face>`: the scenario's controllers drive the rams of
/// `supports` (empty: the middle two) of the face's rapier twin through the backend trait
/// ([`crate::backend::TwinBackend`]), with the same loop, outputs and log as a plant run.
pub fn run_scenario_on_twin(
    scenario: &Path,
    face: &Path,
    supports: &[usize],
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
    calibration: Option<&Path>,
) -> Result<RunMetrics, AppError> {
    let s = load_scenario(scenario, controller, calibration)?;
    let mut twin = crate::backend::TwinBackend::new(FaceScenario::load(face)?, &s, supports)?;
    run_on_backend(&s, &mut twin, out, log)
}

/// A cylinder scenario with its controller replaced by `controller` and the calibration
/// `calibration` overlaid, when given.
fn load_scenario(
    path: &Path,
    controller: Option<ControllerKind>,
    calibration: Option<&Path>,
) -> Result<Scenario, AppError> {
    let mut s = Scenario::load(path)?;
    if let Some(kind) = controller {
        s.controller_kind = kind;
    }
    if let Some(c) = calibration {
        crate::calibrate::overlay(&mut s, c)?;
    }
    Ok(s)
}

/// A face scenario with its rams' controller replaced by `controller` when given.
pub fn load_face(
    path: &Path,
    controller: Option<ControllerKind>,
) -> Result<FaceScenario, AppError> {
    let mut cfg = FaceScenario::load(path)?;
    if let Some(kind) = controller {
        cfg.rams.controller_kind = kind;
    }
    Ok(cfg)
}

/// The run loop of `s` on `backend` in simulated time, `DIR/timeseries.csv` written as it
/// goes ([`sim::TimeseriesStream`]), then `DIR/metrics.json` and the log. The log target is opened before the run, so a missing
/// viewer fails fast; when anything fails after that, the error is logged to `/events` and the
/// logger is dropped before the error is returned: the `.rrd` is complete either way.
fn run_on_backend(
    s: &Scenario,
    backend: &mut dyn crate::backend::Backend,
    out: &Path,
    log: Option<&LogTarget>,
) -> Result<RunMetrics, AppError> {
    let logger = open_logger(log)?;
    let result = loop_and_write(s, backend, out, logger.as_ref());
    if let Some(logger) = logger {
        match &result {
            Ok(_) => {
                logger.log_text(entity_path::EVENTS, "run finished")?;
                logger.flush_and_close()?;
            }
            Err(e) => {
                // The run's error is the one reported; failing to also log it changes nothing.
                let _ = logger.log_text_at_level(entity_path::EVENTS, &e.to_string(), "ERROR");
                drop(logger); // writes the footer
            }
        }
    }
    result
}

fn loop_and_write(
    s: &Scenario,
    backend: &mut dyn crate::backend::Backend,
    out: &Path,
    logger: Option<&RunLogger>,
) -> Result<RunMetrics, AppError> {
    let mut controllers = s.build_controllers();
    let mut clock = crate::backend::SimulatedClock {
        period_s: s.control_period_s,
    };
    std::fs::create_dir_all(out).map_err(OutputError::io(out))?;
    let mut csv = sim::TimeseriesStream::create(
        &out.join("timeseries.csv"),
        controllers.len(),
        sim::true_disturbance_model(s),
    )?;
    let outcome = sim::run_loop(
        &sim::LoopSettings::from_scenario(s),
        backend,
        &mut controllers,
        &mut clock,
        None,
        &mut csv,
    );
    let mut recording = outcome.recording;
    let csv_written = csv.finish(&mut recording);
    let m = metrics::compute(&recording, &s.name, s.controller_kind.as_str());
    if let Some(logger) = logger {
        recording_log::log_recording(logger, &recording, &s.name)?;
    }
    csv_written?;
    output::write_json(&out.join("metrics.json"), &m)?;
    if let Some(trip) = outcome.trip {
        return Err(AppError::Stopped(format!(
            "{} stopped at sample {} (t = {:.3} s): {}; results up to there are in {}",
            backend.describe(),
            trip.sample,
            trip.t_s,
            trip.reason,
            out.display()
        )));
    }
    Ok(m)
}

/// Open the run log, creating the folder of a log file first.
fn open_logger(log: Option<&LogTarget>) -> Result<Option<RunLogger>, AppError> {
    if let Some(LogTarget::File(path)) = log {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(OutputError::io(dir))?;
        }
    }
    Ok(log.map(|t| RunLogger::new(RERUN_APP_ID, t)).transpose()?)
}

/// `facetwin paper --out DIR`: the six reproduction cases, plots and `summary.md`.
pub fn run_paper(out: &Path) -> Result<(Vec<CaseResult>, String), AppError> {
    Ok(paper::run_all(&scenarios_dir(), out)?)
}

/// The rerun log of a headless run: `log` when given, else `DIR/run.rrd` for a face scenario.
pub fn headless_log(face: bool, out: &Path, log: Option<LogTarget>) -> Option<LogTarget> {
    log.or_else(|| face.then(|| LogTarget::File(out.join("run.rrd"))))
}
