//! The commands behind the binary: each takes parsed arguments and does the work, so the binary
//! only parses (and everything here is testable).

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
