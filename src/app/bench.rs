//! `facetwin bench face`, `bench face-scaling`, `bench face-cycle` and `bench render`: the
//! benchmark face of `bench/SCENE.md`, the twin's cost against the face's length, one full
//! cycle of a face timed by phase, and the renderer's frame
//! times (`bench rig` lives with the rig commands in [`super::rig`]).

use super::AppError;
use crate::bench::RamMode;
use crate::bench::{run_face_bench, BenchError, FaceBenchConfig, FaceBenchReport, FaceVariant};
use crate::face::run::timing::StepTimesSummary;
use crate::face::scaling::FaceScalingReport;
use crate::face::scaling::{run_face_scaling, FaceScalingConfig, FaceScalingError};
use crate::face::{FaceScenario, FaceSim};
use crate::recording_log::LogTarget;
use crate::render::{self, CameraSpec, DemoFace, FrameTimes, SUPPORT_PITCH_M};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `facetwin bench face`.
#[derive(Debug, Clone)]
pub struct BenchFaceOptions {
    /// Number of supports.
    pub supports: usize,
    /// Held or free pans.
    pub variant: FaceVariant,
    /// Hydraulic rams or a constant force.
    pub mode: RamMode,
    /// Simulated time [s] (default: the mode's).
    pub seconds: Option<f64>,
    /// Folder with `friction_N{N}.txt` (default: [`super::bench_friction_dir`]).
    pub friction_dir: Option<PathBuf>,
}

/// `facetwin bench face`: one run of the benchmark face.
pub fn bench_face(opts: &BenchFaceOptions) -> Result<FaceBenchReport, BenchError> {
    let dir = opts
        .friction_dir
        .clone()
        .unwrap_or_else(super::bench_friction_dir);
    let mut cfg = FaceBenchConfig::new(opts.supports, opts.variant, opts.mode, dir);
    if let Some(s) = opts.seconds {
        cfg.sim_seconds = s;
    }
    run_face_bench(&cfg)
}

/// `facetwin bench face-scaling`: `scenario` (default: the shipped face) built with each of
/// `supports` and stepped for `sim_seconds`.
pub fn bench_face_scaling(
    supports: Vec<usize>,
    sim_seconds: f64,
    scenario: Option<PathBuf>,
) -> Result<FaceScalingReport, FaceScalingError> {
    let cfg = FaceScalingConfig {
        scenario: scenario.unwrap_or_else(super::default_face_scenario),
        supports,
        sim_seconds,
    };
    run_face_scaling(&cfg)
}

/// Options of `facetwin bench render`.
#[derive(Debug, Clone)]
pub struct BenchRenderOptions {
    /// Supports on the face.
    pub supports: usize,
    /// Time this face scenario's twin (with `supports` supports) instead of a synthetic face.
    pub scenario: Option<PathBuf>,
    /// Frames timed.
    pub frames: usize,
    /// Frame size [px].
    pub size: (u32, u32),
    /// At most this many MSAA samples.
    pub max_msaa_samples: Option<u32>,
}

/// `facetwin bench render`: the offscreen frame times, and what was drawn ("a synthetic
/// face", or "the PATH twin" whose every frame also steps the simulation by 1/60 s).
pub fn bench_render(opts: &BenchRenderOptions) -> Result<(FrameTimes, String), AppError> {
    let supports = opts.supports;
    let (mut source, camera, what): (Box<dyn render::SceneSource>, _, _) = match &opts.scenario {
        Some(path) => {
            let n = toml::Value::Integer(supports as i64);
            let cfg = FaceScenario::load_with(path, &[("supports", n)]).map_err(|source| {
                AppError::Resized {
                    path: path.clone(),
                    supports,
                    source,
                }
            })?;
            let face = super::view::face_scene(cfg)?;
            (
                face.source,
                face.camera,
                format!("the {} twin", path.display()),
            )
        }
        None => (
            Box::new(DemoFace::new(supports)) as _,
            CameraSpec::overview(supports, SUPPORT_PITCH_M),
            "a synthetic face".to_string(),
        ),
    };
    let times = render::bench_render(
        source.as_mut(),
        opts.size,
        opts.frames,
        camera,
        opts.max_msaa_samples,
    )
    .map_err(AppError::RenderBench)?;
    Ok((times, what))
}

/// Options of `facetwin bench face-cycle`.
#[derive(Debug, Clone)]
pub struct BenchFaceCycleOptions {
    /// Supports on the face (default: the scenario's own; another number raises the time
    /// limit to at least [`CYCLE_LIMIT_BASE_S`] + [`CYCLE_LIMIT_PER_SUPPORT_S`] per support).
    pub supports: Option<usize>,
    /// Face scenario (default: the shipped face).
    pub scenario: Option<PathBuf>,
    /// Output folder of the run's CSVs (and `run.rrd` with `log`).
    pub out: PathBuf,
    /// Also write the rerun log.
    pub log: bool,
}

/// What `facetwin bench face-cycle` measured: one full cycle of a face.
#[derive(Debug, Clone, Serialize)]
pub struct FaceCycleReport {
    /// Scenario file.
    pub scenario: String,
    /// Supports on the face.
    pub supports: usize,
    /// Whether every cycle finished with every body finite.
    pub stable: bool,
    /// Wall time of the build [s].
    pub build_s: f64,
    /// Wall time of the run, observers included [s].
    pub wall_s: f64,
    /// Simulated time [s].
    pub sim_s: f64,
    /// Physics steps.
    pub steps: u64,
    /// `wall_s / sim_s`.
    pub wall_per_sim_s: f64,
    /// Where the steps' wall time went, and the supports simulated.
    pub times: StepTimesSummary,
    /// The process's peak resident memory [MB] (where the system reports it).
    pub peak_rss_mb: Option<f64>,
    /// The CSVs written [MB].
    pub csv_mb: f64,
    /// The rerun log written [MB] (with `--log`).
    pub rrd_mb: Option<f64>,
    /// Mean base travel per pull [mm] (unchanged by speed work).
    pub mean_base_travel_mm: f64,
    /// The last cycle's conveyor and support lines, least-squares max [mm].
    pub conveyor_lsq_max_mm: f64,
    /// As above, supports.
    pub supports_lsq_max_mm: f64,
}

/// `facetwin bench face-cycle`: one full cycle of `scenario` (default: the shipped face) with
/// `supports` supports (default: its own), its CSVs into `out`, the rerun log only with `log`; timed by phase.
pub fn bench_face_cycle(opts: &BenchFaceCycleOptions) -> Result<FaceCycleReport, AppError> {
    let path = opts
        .scenario
        .clone()
        .unwrap_or_else(super::default_face_scenario);
    let t0 = Instant::now();
    let own = FaceScenario::load(&path)?;
    let cfg = match opts.supports {
        Some(n) if n != own.supports => {
            // a cycle takes about 9 s per support: the time limit is raised to leave room
            let limit_s = own
                .max_duration_s
                .max(CYCLE_LIMIT_BASE_S + CYCLE_LIMIT_PER_SUPPORT_S * n as f64);
            let resized = [
                ("supports", toml::Value::Integer(n as i64)),
                ("max_duration_s", toml::Value::Float(limit_s)),
            ];
            FaceScenario::load_with(&path, &resized).map_err(|source| AppError::Resized {
                path: path.clone(),
                supports: n,
                source,
            })?
        }
        _ => own,
    };
    let n = cfg.supports;
    let mut sim = FaceSim::new(cfg)?;
    let build_s = t0.elapsed().as_secs_f64();
    let rrd = opts.out.join("run.rrd");
    let log = opts.log.then(|| LogTarget::File(rrd.clone()));
    let t0 = Instant::now();
    super::run::run_built_face(&mut sim, &opts.out, log.as_ref(), &mut [])?;
    let wall_s = t0.elapsed().as_secs_f64();
    let m = sim.metrics();
    let last = m.cycles.last();
    let mb = |p: &std::path::Path| std::fs::metadata(p).map_or(0.0, |m| m.len() as f64 / 1e6);
    Ok(FaceCycleReport {
        scenario: path.display().to_string(),
        supports: n,
        stable: m.stable,
        build_s,
        wall_s,
        sim_s: m.sim_seconds,
        steps: m.steps,
        wall_per_sim_s: wall_s / m.sim_seconds.max(f64::MIN_POSITIVE),
        times: sim.step_times().summary(),
        peak_rss_mb: peak_rss_bytes().map(|b| b as f64 / 1e6),
        csv_mb: mb(&opts.out.join("face_timeseries.csv")) + mb(&opts.out.join("cycles.csv")),
        rrd_mb: opts.log.then(|| mb(&rrd)),
        mean_base_travel_mm: m.mean_base_travel_mm,
        conveyor_lsq_max_mm: last.map_or(f64::NAN, |c| c.conveyor.lsq_max_mm),
        supports_lsq_max_mm: last.map_or(f64::NAN, |c| c.supports.lsq_max_mm),
    })
}

/// A face-cycle bench's time limit: this, plus [`CYCLE_LIMIT_PER_SUPPORT_S`] per support [s].
const CYCLE_LIMIT_BASE_S: f64 = 300.0;
/// See [`CYCLE_LIMIT_BASE_S`] [s].
const CYCLE_LIMIT_PER_SUPPORT_S: f64 = 20.0;

/// The process's peak resident set size [bytes] (Linux: `VmHWM` of `/proc/self/status`).
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The report as text.
pub fn format_face_cycle(r: &FaceCycleReport) -> String {
    let mut s = format!(
        "face cycle ({}, {} supports): {}, {:.1} s simulated in {} steps\n  \
         build {:.2} s, run {:.1} s wall = {:.3} wall s per simulated s\n  \
         supports simulated: {:.1} on average ({:.1} of them only pan and push bar), at most {}; \
         rapier: {:.0} active bodies, {:.0} contact pairs on average\n  \
         peak memory {} MB; CSV {:.1} MB{}\n",
        r.scenario,
        r.supports,
        if r.stable { "stable" } else { "NOT finished" },
        r.sim_s,
        r.steps,
        r.build_s,
        r.wall_s,
        r.wall_per_sim_s,
        r.times.mean_simulated_supports,
        r.times.mean_push_only_supports,
        r.times.max_simulated_supports,
        r.times.mean_active_bodies,
        r.times.mean_contact_pairs,
        r.peak_rss_mb.map_or("?".into(), |m| format!("{m:.0}")),
        r.csv_mb,
        r.rrd_mb
            .map_or(String::new(), |m| format!(", rerun log {m:.1} MB")),
    );
    s += "  wall time by phase:\n";
    for p in &r.times.phases {
        s += &format!(
            "    {:<30} {:>8.2} s  {:>5.1} %\n",
            p.phase,
            p.wall_s,
            100.0 * p.share
        );
    }
    s += &format!(
        "  mean base travel {:.2} mm; conveyor {:.2} mm, supports {:.2} mm off straight (LSQ max)",
        r.mean_base_travel_mm, r.conveyor_lsq_max_mm, r.supports_lsq_max_mm
    );
    s
}
