//! The commands behind the binary: each takes parsed arguments and does the work, so the binary
//! only parses (and everything here is testable).

use crate::face::{run_face, CsvObserver, FaceMetrics, FaceRunError, FaceScenario, FaceSim};
use crate::metrics::{self, RunMetrics};
use crate::output::{self, OutputError};
use crate::paper::{self, CaseResult, PaperError};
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
}

/// What `facetwin run` ran.
pub enum RunOutcome {
    /// A standalone cylinder scenario.
    Cylinders(RunMetrics),
    /// A face scenario.
    Face(Box<FaceMetrics>),
}

/// Where the benchmark scene's friction files live: `bench/` in the shared folder beside the
/// checkout (`FACETWIN_BENCH_DIR` overrides).
pub fn bench_friction_dir() -> PathBuf {
    if let Ok(d) = std::env::var("FACETWIN_BENCH_DIR") {
        return PathBuf::from(d);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/bench")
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
) -> Result<RunOutcome, AppError> {
    if is_face_scenario(scenario) {
        Ok(RunOutcome::Face(Box::new(run_face_scenario(
            scenario, out, controller,
        )?)))
    } else {
        Ok(RunOutcome::Cylinders(run_scenario(
            scenario, out, controller,
        )?))
    }
}

/// Run a face scenario headless: `DIR/metrics.json`, `DIR/face_timeseries.csv`,
/// `DIR/cycles.csv`.
pub fn run_face_scenario(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
) -> Result<FaceMetrics, AppError> {
    let mut cfg = FaceScenario::load(scenario)?;
    if let Some(kind) = controller {
        cfg.rams.controller_kind = kind;
    }
    let mut sim = FaceSim::new(cfg)?;
    let mut csv = CsvObserver::new(out)?;
    run_face(&mut sim, &mut [&mut csv])?;
    Ok(sim.metrics())
}

/// The folder of the shipped scenarios (`assets/scenarios` beside the crate, or next to the
/// current directory when the binary runs elsewhere).
pub fn scenarios_dir() -> PathBuf {
    let local = PathBuf::from("assets/scenarios");
    if local.is_dir() {
        return local;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios")
}

/// `facetwin run <scenario> --out DIR`: simulate on the standalone plant, write
/// `DIR/timeseries.csv` and `DIR/metrics.json`.
pub fn run_scenario(
    scenario: &Path,
    out: &Path,
    controller: Option<ControllerKind>,
) -> Result<RunMetrics, AppError> {
    let mut s = Scenario::load(scenario)?;
    if let Some(kind) = controller {
        s.controller_kind = kind;
    }
    let rec = sim::simulate(&s);
    let m = metrics::compute(&rec, &s.name, s.controller_kind.as_str());
    output::write_run(out, &rec, &m)?;
    Ok(m)
}

/// `facetwin paper --out DIR`: the six reproduction cases, plots and `summary.md`.
pub fn run_paper(out: &Path) -> Result<(Vec<CaseResult>, String), AppError> {
    Ok(paper::run_all(&scenarios_dir(), out)?)
}
