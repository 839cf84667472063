//! The renderer (issue 4): lit, instanced boxes and cylinders, a ground grid and
//! polylines, drawn with wgpu into a window (winit) or offscreen (snapshots,
//! benchmarks).
//!
//! It sees the world only through [`SceneSource`] / [`RenderScene`], so the face
//! twin, the bare [`DemoFace`] or a recording can all be drawn. Entry points:
//! [`snapshot`], [`bench_render`], [`try_open_window`].

mod bench;
mod camera;
mod controls;
mod demo;
mod error;
mod gpu;
mod mesh;
mod offscreen;
mod panel;
mod pick;
mod renderer;
mod scene;
mod script;
mod snapshot;
mod window;

pub use bench::{bench_render, FrameTimes};
pub use camera::{CameraSpec, OrbitCamera};
pub use controls::{key_action, Action, ColorMode, ViewState, HELP};
pub use demo::{DemoFace, SUPPORT_PITCH_M};
pub use error::RenderError;
pub use gpu::Gpu;
pub use mesh::{Mesh, Vertex};
pub use offscreen::{Offscreen, RgbaImage, OFFSCREEN_FORMAT};
pub use panel::{PlotHistory, HISTORY_S};
pub use pick::{pick_pixel, pick_ray};
pub use renderer::{InstanceStyle, SceneRenderer, DEPTH_FORMAT, MSAA_SAMPLES};
pub use scene::{
    FaceLineOffsets, Instance, Line, RenderScene, SceneSource, Shape, ShapeKind, SupportInfo,
    NO_PICK,
};
pub use script::{parse_script, read_script, ScriptStep};
pub use snapshot::{advance_to, render_image, snapshot, write_png};
pub use window::{display_present, try_open_window, WindowOptions, WindowOutcome};
