//! How the face twin's cost grows with the length of the face: the same scenario built with
//! N supports and stepped for the same simulated time, timed apart from the build.
//!
//! Only the supports near the moving group are simulated (the rest are frozen, see
//! [`super::world::FaceWorld::set_frozen`]), so the cost per simulated second should barely
//! depend on N. `facetwin bench face-scaling` prints what [`run_face_scaling`] measures.

use super::config::FaceScenario;
use super::run::FaceSim;
use crate::scenario::{parse_toml, read_file, ScenarioError};
use crate::twin::TwinError;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to measure.
#[derive(Debug, Clone)]
pub struct FaceScalingConfig {
    /// Face scenario every run starts from (its `supports` and `max_duration_s` are replaced).
    pub scenario: PathBuf,
    /// Face lengths to run, in supports.
    pub supports: Vec<usize>,
    /// Simulated time each face is stepped for [s].
    pub sim_seconds: f64,
}

/// One face length's timing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceScalingRun {
    /// Supports on the face.
    pub supports: usize,
    /// Wall time of loading the scenario and building the face [s].
    pub build_seconds: f64,
    /// Simulated time [s].
    pub sim_seconds: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Wall time of the step loop alone [s].
    pub step_seconds: f64,
    /// `step_seconds / sim_seconds`.
    pub wall_per_sim_second: f64,
    /// Mean number of supports simulated (not frozen) per step.
    pub mean_simulated_supports: f64,
    /// Most supports simulated in any step.
    pub max_simulated_supports: usize,
    /// Rigid bodies in the world.
    pub bodies: usize,
    /// Impulse joints in the world.
    pub joints: usize,
}

/// Every face length's timing and the ratio of the longest face's cost to the shortest's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceScalingReport {
    /// Scenario the faces were built from.
    pub scenario: String,
    /// One entry per face length, in the order asked for.
    pub runs: Vec<FaceScalingRun>,
    /// wall-per-sim-second of the most supports over that of the fewest.
    pub ratio: f64,
}

/// Why a scaling run could not be done.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FaceScalingError {
    /// The scenario could not be read or, with N supports, is not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The face could not be built.
    #[error(transparent)]
    Model(#[from] TwinError),
    /// The scenario file is not a TOML table with a `supports` key.
    #[error("{path}: not a face scenario (no top-level `supports`)")]
    NotAFace {
        /// The file.
        path: PathBuf,
    },
    /// Nothing to measure.
    #[error("no face length given (supports list is empty) or sim_seconds is not positive")]
    Empty,
}

/// The scenario of `path` with `supports = n` and `max_duration_s` at least `seconds`.
fn scenario_with(path: &Path, n: usize, seconds: f64) -> Result<FaceScenario, FaceScalingError> {
    let mut table: toml::Table = parse_toml(&read_file(path)?, path)?;
    if !table.contains_key("supports") {
        return Err(FaceScalingError::NotAFace {
            path: path.to_path_buf(),
        });
    }
    table.insert("supports".into(), toml::Value::Integer(n as i64));
    let max = table
        .get("max_duration_s")
        .and_then(toml::Value::as_float)
        .unwrap_or(0.0)
        .max(seconds);
    table.insert("max_duration_s".into(), toml::Value::Float(max));
    Ok(FaceScenario::from_toml(&table.to_string(), path)?)
}

/// Build and step one face of `n` supports.
fn run_one(path: &Path, n: usize, seconds: f64) -> Result<FaceScalingRun, FaceScalingError> {
    let t0 = Instant::now();
    let mut sim = FaceSim::new(scenario_with(path, n, seconds)?)?;
    let build_seconds = t0.elapsed().as_secs_f64();
    let (mut sum, mut max) = (0usize, 0usize);
    let t0 = Instant::now();
    while sim.time_s() < seconds {
        sim.step();
        let k = sim.simulated_supports();
        sum += k;
        max = max.max(k);
    }
    let step_seconds = t0.elapsed().as_secs_f64();
    let steps = sim.steps();
    let sim_seconds = sim.time_s();
    Ok(FaceScalingRun {
        supports: n,
        build_seconds,
        sim_seconds,
        steps,
        step_seconds,
        wall_per_sim_second: step_seconds / sim_seconds,
        mean_simulated_supports: sum as f64 / steps.max(1) as f64,
        max_simulated_supports: max,
        bodies: sim.face.world.bodies.len(),
        joints: sim.face.world.impulse_joints.len(),
    })
}

/// Run every face length of `cfg` in turn (one thread) and compare their costs.
pub fn run_face_scaling(cfg: &FaceScalingConfig) -> Result<FaceScalingReport, FaceScalingError> {
    if cfg.supports.is_empty() || cfg.sim_seconds.is_nan() || cfg.sim_seconds <= 0.0 {
        return Err(FaceScalingError::Empty);
    }
    let runs = cfg
        .supports
        .iter()
        .map(|&n| run_one(&cfg.scenario, n, cfg.sim_seconds))
        .collect::<Result<Vec<_>, _>>()?;
    let cost_of = |pick: fn(usize, usize) -> bool| {
        runs.iter()
            .reduce(|a, b| if pick(b.supports, a.supports) { b } else { a })
            .map_or(f64::NAN, |r| r.wall_per_sim_second)
    };
    let ratio = cost_of(|b, a| b > a) / cost_of(|b, a| b < a);
    Ok(FaceScalingReport {
        scenario: cfg.scenario.display().to_string(),
        runs,
        ratio,
    })
}

/// The report as a few lines of text.
pub fn format_scaling(r: &FaceScalingReport) -> String {
    let mut s = format!("face scaling ({}):\n", r.scenario);
    for run in &r.runs {
        s += &format!(
            "  N = {:3}: build {:.2} s, {:.1} s simulated in {:.2} s = {:.3} wall s per simulated s \
             ({} bodies, {} joints; {:.1} supports simulated on average, at most {})\n",
            run.supports,
            run.build_seconds,
            run.sim_seconds,
            run.step_seconds,
            run.wall_per_sim_second,
            run.bodies,
            run.joints,
            run.mean_simulated_supports,
            run.max_simulated_supports,
        );
    }
    s += &format!("  most supports / fewest: {:.2}×", r.ratio);
    s
}
