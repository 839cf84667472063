//! One case: its face scenario through the twin, headless and without files.

use super::{Case, Study};
use crate::face::{run_face, FaceMetrics, FaceSim};

/// What one case produced.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Its metrics (up to the failure, if it failed).
    pub metrics: Option<FaceMetrics>,
    /// Why it failed: the scenario did not build, the run diverged, or its cycles did not all
    /// finish within the scenario's time limit.
    pub error: Option<String>,
    /// Wall time of the case [s] (kept only in `_secs` columns: it is not a result).
    pub wall_secs: f64,
}

impl CaseResult {
    /// Whether it ran to the end of its cycles with finite states.
    pub fn ok(&self) -> bool {
        self.error.is_none() && self.metrics.as_ref().is_some_and(|m| m.stable)
    }

    /// Why it did not succeed.
    pub fn failure(&self) -> Option<String> {
        if let Some(e) = &self.error {
            return Some(e.clone());
        }
        match &self.metrics {
            Some(m) if !m.stable => Some("unstable (a state left the finite numbers)".into()),
            Some(_) => None,
            None => Some("no metrics".into()),
        }
    }
}

/// Run `case` of `study` to its end.
pub fn run_case(study: &Study, case: &Case) -> CaseResult {
    let start = std::time::Instant::now();
    let done = |metrics, error| CaseResult {
        case: case.clone(),
        metrics,
        error,
        wall_secs: start.elapsed().as_secs_f64(),
    };
    let cfg = match study.scenario(case) {
        Ok(c) => c,
        Err(e) => return done(None, Some(e.to_string())),
    };
    let cycles = cfg.advance.cycles;
    let mut sim = match FaceSim::new(cfg) {
        Ok(s) => s,
        Err(e) => return done(None, Some(e.to_string())),
    };
    let outcome = run_face(&mut sim, &mut []);
    let metrics = sim.metrics();
    let error = match outcome {
        Err(e) => Some(e.to_string()),
        Ok(()) if metrics.cycles.len() < cycles => Some(format!(
            "{} of {cycles} cycles finished within max_duration_s ({:.1} s)",
            metrics.cycles.len(),
            metrics.sim_seconds
        )),
        Ok(()) => None,
    };
    done(Some(metrics), error)
}
