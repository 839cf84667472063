//! `facetwin snapshot` and `facetwin view`: a face scenario's twin, or a synthetic demo face,
//! drawn offscreen to a PNG or in the interactive viewer (which falls back to a picture when
//! there is no display).

use super::AppError;
use crate::face::scene::{face_camera, FaceScene};
use crate::face::{FaceScenario, FaceSim};
use crate::render::{self, CameraSpec, DemoFace, SceneSource, ScriptStep, WindowOptions};
use crate::render::{WindowOutcome, SUPPORT_PITCH_M};
use crate::scenario::ControllerKind;
use std::path::Path;

/// What the renderer draws: a scene source with its overview camera and a window title.
pub struct FaceView {
    /// The face to draw (stepped by the renderer).
    pub source: Box<dyn SceneSource>,
    /// The camera the window and the snapshot start with: the face's first view, or an
    /// overview of the demo face.
    pub camera: CameraSpec,
    /// The window title.
    pub title: String,
}

/// A face's twin as the renderer's source, with its first view
/// ([`crate::face::scene::face_camera`]) and a window title.
pub fn face_scene(cfg: FaceScenario) -> Result<FaceView, AppError> {
    let camera = face_camera(&cfg);
    let title = format!("facetwin — {}", cfg.name);
    let path = cfg.source.clone();
    let sim = FaceSim::new(cfg).map_err(|source| AppError::Building { path, source })?;
    Ok(FaceView {
        source: Box::new(FaceScene::new(sim)),
        camera,
        title,
    })
}

/// The twin of a face scenario (with its rams' controller replaced when given).
pub fn face_source(path: &Path, controller: Option<ControllerKind>) -> Result<FaceView, AppError> {
    let cfg = super::run::load_face(path, controller).map_err(|e| AppError::Loading {
        path: path.to_path_buf(),
        source: Box::new(e),
    })?;
    face_scene(cfg)
}

/// The twin of the face scenario at `path`, served over OPC UA as `settings` say while the
/// window shows it.
#[cfg(feature = "opcua")]
fn served_face(path: &Path, settings: &crate::opcua::OpcUaSettings) -> Result<FaceView, AppError> {
    let cfg = super::run::load_face(path, None).map_err(|e| AppError::Loading {
        path: path.to_path_buf(),
        source: Box::new(e),
    })?;
    let camera = face_camera(&cfg);
    let title = format!("facetwin — {} (OPC UA {})", cfg.name, settings.url);
    let sim = FaceSim::new(cfg).map_err(|source| AppError::Building {
        path: path.to_path_buf(),
        source,
    })?;
    let server = crate::opcua::OpcUaServer::start(settings, &sim)?;
    Ok(FaceView {
        source: Box::new(FaceScene::new(sim).with_observer(Box::new(server))),
        camera,
        title,
    })
}

/// The twin of `scenario`, or without one a synthetic face of `demo_supports` supports.
pub fn scene_source(scenario: Option<&Path>, demo_supports: usize) -> Result<FaceView, AppError> {
    match scenario {
        Some(path) => face_source(path, None),
        None => Ok(FaceView {
            source: Box::new(DemoFace::new(demo_supports)),
            camera: CameraSpec::overview(demo_supports, SUPPORT_PITCH_M),
            title: "facetwin — demo face".to_string(),
        }),
    }
}

/// The viewer's input script, when one is given.
pub fn read_script(script: Option<&Path>) -> Result<Option<Vec<ScriptStep>>, AppError> {
    script
        .map(render::read_script)
        .transpose()
        .map_err(AppError::Script)
}

/// `facetwin snapshot`: the frame of `scenario` (or the demo face) at simulated time `at_s`,
/// seen by `camera` (default: the face's first view, the demo face's overview), written to the PNG `out`.
pub fn snapshot(
    scenario: Option<&Path>,
    demo_supports: usize,
    at_s: f64,
    size: (u32, u32),
    camera: Option<CameraSpec>,
    out: &Path,
) -> Result<(), AppError> {
    let mut face = scene_source(scenario, demo_supports)?;
    render::snapshot(
        face.source.as_mut(),
        at_s,
        size,
        camera.unwrap_or(face.camera),
        out,
    )
    .map_err(|source| AppError::Snapshot {
        path: out.to_path_buf(),
        source,
    })
}

/// What the viewer did.
pub enum Viewer {
    /// The window was opened and closed.
    Closed(WindowOutcome),
    /// There is no display to open a window on (why).
    NoDisplay(render::RenderError),
}

/// Options of `facetwin view`.
pub struct ViewOptions<'a> {
    /// Face scenario (default: a synthetic demo face).
    pub scenario: Option<&'a Path>,
    /// Supports of the demo face.
    pub demo_supports: usize,
    /// Scripted input, one step per frame.
    pub script: Option<&'a Path>,
    /// Window size [logical px].
    pub size: (u32, u32),
    /// Camera (default: the face's first view, the demo face's overview).
    pub camera: Option<CameraSpec>,
    /// At most this many MSAA samples.
    pub max_msaa_samples: Option<u32>,
    /// Serve the face over OPC UA while the window is open (a face scenario only).
    #[cfg(feature = "opcua")]
    pub opcua: Option<crate::opcua::OpcUaSettings>,
}

/// `facetwin view`: the face in the interactive viewer until the window closes. Without a
/// display it returns [`Viewer::NoDisplay`]; the caller then draws a [`snapshot`] instead.
pub fn view(opts: &ViewOptions) -> Result<Viewer, AppError> {
    let script = read_script(opts.script)?;
    #[cfg(feature = "opcua")]
    let face = match (&opts.opcua, opts.scenario) {
        (Some(settings), Some(path)) => served_face(path, settings)?,
        (Some(settings), None) => {
            return Err(AppError::Stopped(format!(
                "--opcua {} serves a face scenario: name one (the demo face has no twin)",
                settings.url
            )))
        }
        (None, _) => scene_source(opts.scenario, opts.demo_supports)?,
    };
    #[cfg(not(feature = "opcua"))]
    let face = scene_source(opts.scenario, opts.demo_supports)?;
    let window = WindowOptions {
        size: opts.size,
        camera: Some(opts.camera.unwrap_or(face.camera)),
        script,
        max_msaa_samples: opts.max_msaa_samples,
        title: face.title,
    };
    match render::try_open_window(face.source, window) {
        Ok(outcome) => Ok(Viewer::Closed(outcome)),
        Err(e) if e.is_no_display() => Ok(Viewer::NoDisplay(e)),
        Err(e) => Err(AppError::Viewer(e)),
    }
}

/// `facetwin run` on a face scenario with a display named: the twin of `scenario` in the
/// viewer, driven by `script` when given. `None` when no display is named.
pub fn face_window(
    scenario: &Path,
    controller: Option<ControllerKind>,
    script: Option<&Path>,
) -> Result<Option<Viewer>, AppError> {
    if !render::display_present() {
        return Ok(None);
    }
    let script = read_script(script)?;
    let face = face_source(scenario, controller)?;
    let window = WindowOptions {
        camera: Some(face.camera),
        script,
        title: face.title,
        ..Default::default()
    };
    match render::try_open_window(face.source, window) {
        Ok(outcome) => Ok(Some(Viewer::Closed(outcome))),
        Err(e) if e.is_no_display() => Ok(Some(Viewer::NoDisplay(e))),
        Err(e) => Err(AppError::Viewer(e)),
    }
}

/// Write the results a closed viewer reported to `DIR/metrics.json`; returns that file.
pub fn write_window_metrics(out: &Path, json: &str) -> Result<std::path::PathBuf, AppError> {
    std::fs::create_dir_all(out).map_err(|source| AppError::Creating {
        path: out.to_path_buf(),
        source,
    })?;
    let path = out.join("metrics.json");
    std::fs::write(&path, json).map_err(|source| AppError::Writing {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}
