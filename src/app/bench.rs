//! `facetwin bench face`, `bench face-scaling` and `bench render`: the benchmark face of
//! `bench/SCENE.md`, the twin's cost against the face's length, and the renderer's frame
//! times (`bench rig` lives with the rig commands in [`super::rig`]).

use super::AppError;
use crate::bench::RamMode;
use crate::bench::{run_face_bench, BenchError, FaceBenchConfig, FaceBenchReport, FaceVariant};
use crate::face::scaling::FaceScalingReport;
use crate::face::scaling::{run_face_scaling, FaceScalingConfig, FaceScalingError};
use crate::face::FaceScenario;
use crate::render::{self, CameraSpec, DemoFace, FrameTimes, SUPPORT_PITCH_M};
use std::path::PathBuf;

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
