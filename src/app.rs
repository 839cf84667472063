//! The commands behind the binary: each takes parsed arguments and does the work, so the binary
//! only parses (and everything here is testable).

use crate::face::rerun_log::RerunObserver;
use crate::face::{run_face, CsvObserver, FaceMetrics, FaceRunError, FaceScenario, FaceSim};
use crate::metrics::{self, RunMetrics};
use crate::output::{self, OutputError};
use crate::paper::{self, CaseResult, PaperError};
use crate::recording_log::{self, entity_path, LogError, LogTarget, RunLogger};
use crate::scenario::{ControllerKind, Scenario, ScenarioError};
use crate::sim;
use std::path::{Path, PathBuf};

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Results could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The paper reproduction failed.
    #[error(transparent)]
    Paper(#[from] PaperError),
    /// A face run failed (its results up to the failure are written).
    #[error(transparent)]
    Face(#[from] FaceRunError),
    /// The face model could not be built.
    #[error(transparent)]
    Model(#[from] crate::twin::TwinError),
    /// The run log could not be opened or written.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The twin backend could not be built.
    #[error(transparent)]
    TwinBackend(#[from] crate::backend::twin::TwinBackendError),
    /// A backend stopped a run (its results up to there are written).
    #[error("{0}")]
    Stopped(String),
}

/// What `facetwin run` ran.
pub enum RunOutcome {
    /// A standalone cylinder scenario.
    Cylinders(RunMetrics),
    /// A face scenario.
    Face(Box<FaceMetrics>),
}

/// Where the benchmark scene's friction draws live: `assets/bench/friction_N{N}.txt`, the same
/// draws the reference engines used (`FACETWIN_BENCH_DIR` overrides).
pub fn bench_friction_dir() -> PathBuf {
    if let Ok(d) = std::env::var("FACETWIN_BENCH_DIR") {
        return PathBuf::from(d);
    }
    crate::assets::dir("bench")
}

/// The shipped default face scenario.
pub fn default_face_scenario() -> PathBuf {
    scenarios_dir().join("face-30.toml")
}

/// Whether a scenario file describes a face (it has a top-level `supports` key).
pub fn is_face_scenario(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("supports"))
}

/// `facetwin run`: a face scenario through the twin, anything else on the standalone plant.
pub fn run_any(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
    log: Option<&LogTarget>,
) -> Result<RunOutcome, AppError> {
    if is_face_scenario(scenario) {
        Ok(RunOutcome::Face(Box::new(run_face_scenario(
            scenario, out, controller, log,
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
    let mut sim = FaceSim::new(load_face(scenario, controller)?)?;
    let mut csv = CsvObserver::new(out)?;
    let logger = open_logger(log)?;
    match logger {
        Some(logger) => {
            let mut rrd = RerunObserver::new(logger);
            run_face(&mut sim, &mut [&mut csv, &mut rrd])?;
        }
        None => run_face(&mut sim, &mut [&mut csv])?,
    }
    Ok(sim.metrics())
}

/// The rerun application id of everything facetwin logs (the viewer groups recordings by it).
pub const RERUN_APP_ID: &str = "facetwin";

/// The folder of the shipped scenarios (`assets/scenarios` beside the crate, or next to the
/// current directory when the binary runs elsewhere).
pub fn scenarios_dir() -> PathBuf {
    crate::assets::dir("scenarios")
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
    let s = load_scenario(scenario, controller)?;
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
) -> Result<RunMetrics, AppError> {
    let s = load_scenario(scenario, controller)?;
    let mut twin = crate::backend::TwinBackend::new(FaceScenario::load(face)?, &s, supports)?;
    run_on_backend(&s, &mut twin, out, log)
}

/// A cylinder scenario with its controller replaced by `controller` when given.
fn load_scenario(path: &Path, controller: Option<ControllerKind>) -> Result<Scenario, AppError> {
    let mut s = Scenario::load(path)?;
    if let Some(kind) = controller {
        s.controller_kind = kind;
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

/// The run loop of `s` on `backend` in simulated time, then `DIR/timeseries.csv`,
/// `DIR/metrics.json` and the log. The log target is opened before the run, so a missing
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
    let outcome = sim::run_loop(
        &sim::LoopSettings::from_scenario(s),
        backend,
        &mut controllers,
        &mut clock,
        None,
        &mut sim::NoSink,
    );
    let m = metrics::compute(&outcome.recording, &s.name, s.controller_kind.as_str());
    if let Some(logger) = logger {
        recording_log::log_recording(logger, &outcome.recording, &s.name)?;
    }
    output::write_run(out, &outcome.recording, &m)?;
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
