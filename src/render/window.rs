//! The interactive viewer: a winit window with a wgpu surface and an egui overlay.
//!
//! Each frame: take the next script step (if any) → step the source by the
//! elapsed time × speed (fixed 1/60 s under a script) → record the selected support's
//! sample for the live plots → follow → update and draw the scene → draw the overlay →
//! present. Input becomes
//! [`Action`]s applied by [`ViewState`].

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::dpi::{LogicalSize, PhysicalPosition};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::camera::{CameraSpec, OrbitCamera};
use super::controls::{key_action, Action, ViewState, SINGLE_STEP_S};
use super::error::RenderError;
use super::gpu::Gpu;
use super::panel;
use super::renderer::{supported_sample_count, SceneRenderer};
use super::scene::SceneSource;
use super::script::ScriptStep;
use super::snapshot::MAX_STEP_S;

/// A press and release closer than this is a click, not a drag, px.
const CLICK_SLOP_PX: f64 = 4.0;
/// Longest real time one frame may advance the simulation by, s.
const MAX_FRAME_S: f64 = 0.1;

/// How to open the window.
#[derive(Debug, Clone)]
pub struct WindowOptions {
    /// Inner size, logical pixels.
    pub size: (u32, u32),
    /// Title.
    pub title: String,
    /// Initial camera (`None`: an overview of the supports).
    pub camera: Option<CameraSpec>,
    /// Scripted input, one step per frame; the window closes when the script says `quit`.
    pub script: Option<Vec<ScriptStep>>,
    /// At most this many MSAA samples (`None`: 4 where supported).
    pub max_msaa_samples: Option<u32>,
}

impl Default for WindowOptions {
    fn default() -> Self {
        Self {
            size: (1280, 720),
            title: "facetwin".to_string(),
            camera: None,
            script: None,
            max_msaa_samples: None,
        }
    }
}

/// What happened while the window was open.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowOutcome {
    /// Frames presented.
    pub frames: u64,
    /// Script steps applied (waits not counted).
    pub actions_applied: usize,
    /// One line per script step applied, `script frame N: STEP -> RESULT`, in order (also
    /// traced at INFO as they happen).
    pub script_log: Vec<String>,
    /// Support selected when the window closed.
    pub selected: Option<usize>,
    /// Simulated time when it closed, s.
    pub sim_time_s: f64,
    /// The source's summary of its results when the window closed.
    pub summary: Option<String>,
    /// The source's results as JSON when the window closed.
    pub metrics_json: Option<String>,
}

/// Whether a display is named in the environment (`DISPLAY` or `WAYLAND_DISPLAY`).
pub fn display_present() -> bool {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    set("DISPLAY") || set("WAYLAND_DISPLAY")
}

/// Opens the viewer on `source` and runs it until closed.
///
/// Returns [`RenderError::NoDisplay`] without touching the GPU when neither
/// `DISPLAY` nor `WAYLAND_DISPLAY` is set or the windowing system cannot be
/// reached, so the caller can render headless instead. Call it once per process
/// (winit allows one event loop).
pub fn try_open_window(
    source: Box<dyn SceneSource>,
    opts: WindowOptions,
) -> Result<WindowOutcome, RenderError> {
    if !display_present() {
        return Err(RenderError::NoDisplay(
            "neither DISPLAY nor WAYLAND_DISPLAY is set".to_string(),
        ));
    }
    let event_loop = EventLoop::new().map_err(|e| RenderError::NoDisplay(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App::new(source, opts);
    event_loop
        .run_app(&mut app)
        .map_err(|e| RenderError::EventLoop(e.to_string()))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(WindowOutcome {
            frames: app.frames,
            actions_applied: app.actions_applied,
            script_log: std::mem::take(&mut app.script_log),
            selected: app.view.selected,
            sim_time_s: app.source.sim_time_s(),
            summary: app.source.summary(),
            metrics_json: app.source.metrics_json(),
        }),
    }
}

/// The egui context, its winit adapter and its wgpu renderer.
struct Overlay {
    ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
}

/// Everything that exists only while the window does.
struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    scene: SceneRenderer,
    overlay: Overlay,
}

impl Gfx {
    fn init(event_loop: &ActiveEventLoop, opts: &WindowOptions) -> Result<Self, RenderError> {
        let attributes = Window::default_attributes()
            .with_title(opts.title.clone())
            .with_inner_size(LogicalSize::new(opts.size.0, opts.size.1));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| RenderError::NoDisplay(e.to_string()))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| RenderError::Surface(e.to_string()))?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        // egui blends in gamma space and prefers a non-sRGB target; the scene shader adapts.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| RenderError::Surface("the surface offers no format".to_string()))?;
        let mut config = surface
            .get_default_config(&gpu.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| {
                RenderError::Surface("surface not supported by the adapter".to_string())
            })?;
        config.format = format;
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&gpu.device, &config);
        let samples = supported_sample_count(&gpu.adapter, format)
            .min(opts.max_msaa_samples.unwrap_or(u32::MAX).max(1));
        let scene =
            SceneRenderer::init(&gpu.device, format, samples, (config.width, config.height));
        let ctx = egui::Context::default();
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window.as_ref(),
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        tracing::info!(
            "window on {} ({format:?}, {samples}x MSAA)",
            gpu.adapter_summary()
        );
        Ok(Self {
            window,
            surface,
            config,
            gpu,
            scene,
            overlay: Overlay {
                ctx,
                state,
                renderer,
            },
        })
    }

    fn size_px(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.gpu.device, &self.config);
        self.scene.resize(&self.gpu.device, (width, height));
    }

    /// Draws scene and overlay into the next surface texture and presents it.
    /// Returns whether a frame was presented.
    fn draw(
        &mut self,
        source: &mut dyn SceneSource,
        view: &ViewState,
        history: &panel::PlotHistory,
        fps: f32,
    ) -> Result<bool, RenderError> {
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(false)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.gpu.device, &self.config);
                return Ok(false);
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                return Err(RenderError::Surface(
                    "validation error acquiring the frame".to_string(),
                ))
            }
        };
        let target = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let Gpu { device, queue, .. } = &self.gpu;
        let colors = view.support_colors(&*source);
        let style = |inst: &super::scene::Instance, rgba| view.style(colors.as_deref(), inst, rgba);
        self.scene
            .update(device, queue, source.scene(), &view.camera, &style);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("window frame"),
        });
        self.scene.render(&mut encoder, &target);

        let overlay = &mut self.overlay;
        let input = overlay.state.take_egui_input(&self.window);
        let output = overlay
            .ctx
            .run_pass(input, |ctx| panel::draw(ctx, view, &*source, history, fps));
        overlay
            .state
            .handle_platform_output(&self.window, output.platform_output);
        let primitives = overlay
            .ctx
            .tessellate(output.shapes, output.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point: output.pixels_per_point,
        };
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                overlay.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let extra =
            overlay
                .renderer
                .update_buffers(device, queue, &mut encoder, &primitives, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("overlay pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            overlay
                .renderer
                .render(&mut pass.forget_lifetime(), &primitives, &screen);
        }
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        for id in &output.textures_delta.free {
            overlay.renderer.free_texture(id);
        }
        self.window.pre_present_notify();
        queue.present(frame);
        Ok(true)
    }
}

/// Mouse buttons held and where the cursor is.
#[derive(Debug, Default)]
struct Mouse {
    position: PhysicalPosition<f64>,
    left_down_at: Option<PhysicalPosition<f64>>,
    dragged: bool,
    pan_held: bool,
}

struct App {
    source: Box<dyn SceneSource>,
    opts: WindowOptions,
    view: ViewState,
    history: panel::PlotHistory,
    gfx: Option<Gfx>,
    mouse: Mouse,
    script: Option<VecDeque<ScriptStep>>,
    wait_frames: u32,
    frames: u64,
    actions_applied: usize,
    script_log: Vec<String>,
    last_frame: Option<Instant>,
    fps: f32,
    error: Option<RenderError>,
}

impl App {
    fn new(mut source: Box<dyn SceneSource>, opts: WindowOptions) -> Self {
        let spec = opts.camera.unwrap_or_else(|| {
            CameraSpec::overview(source.support_count(), super::demo::SUPPORT_PITCH_M)
        });
        // Touch the scene once so sources that build lazily are ready for picking.
        let _ = source.scene();
        Self {
            source,
            script: opts.script.clone().map(VecDeque::from),
            opts,
            view: ViewState::new(OrbitCamera::from_spec(&spec)),
            history: panel::PlotHistory::default(),
            gfx: None,
            mouse: Mouse::default(),
            wait_frames: 0,
            frames: 0,
            actions_applied: 0,
            script_log: Vec::new(),
            last_frame: None,
            fps: 0.0,
            error: None,
        }
    }

    fn viewport(&self) -> (u32, u32) {
        self.gfx.as_ref().map_or(self.opts.size, Gfx::size_px)
    }

    fn act(&mut self, action: Action) -> String {
        let viewport = self.viewport();
        self.view.apply(action, self.source.as_mut(), viewport)
    }

    /// Applies the next script step; prints one line per applied step.
    fn run_script(&mut self) {
        if self.wait_frames > 0 {
            self.wait_frames -= 1;
            return;
        }
        let Some(step) = self.script.as_mut().and_then(VecDeque::pop_front) else {
            return;
        };
        let (text, result) = match step {
            ScriptStep::Wait(n) => {
                self.wait_frames = n;
                return;
            }
            ScriptStep::Do(action, text) => (text, self.act(action)),
            ScriptStep::SetPaused(paused, text) => {
                self.view.paused = paused;
                (text, if paused { "paused" } else { "playing" }.to_string())
            }
        };
        self.actions_applied += 1;
        let line = format!("script frame {}: {text} -> {result}", self.frames);
        tracing::info!("{line}");
        self.script_log.push(line);
    }

    fn advance_sim(&mut self, real_dt_s: f64) {
        if self.view.pending_step {
            self.view.pending_step = false;
            self.source.step(SINGLE_STEP_S);
            return;
        }
        if self.view.paused {
            return;
        }
        let dt = if self.script.is_some() {
            MAX_STEP_S
        } else {
            real_dt_s.min(MAX_FRAME_S)
        };
        let mut left = dt * self.view.speed();
        while left > 1e-9 {
            let h = left.min(MAX_STEP_S);
            self.source.step(h);
            left -= h;
        }
    }

    fn frame(&mut self, event_loop: &ActiveEventLoop) {
        let now = Instant::now();
        let real_dt = self
            .last_frame
            .map_or(MAX_STEP_S, |t| now.duration_since(t).as_secs_f64());
        self.last_frame = Some(now);
        if real_dt > 0.0 {
            self.fps = 0.9 * self.fps + 0.1 * (1.0 / real_dt) as f32;
        }
        self.run_script();
        self.advance_sim(real_dt);
        self.history.record(self.view.selected, &*self.source);
        self.view.follow_step(self.source.as_mut(), 0.15);
        if self.view.quit {
            tracing::debug!("quit after {} frames", self.frames);
            event_loop.exit();
            return;
        }
        let Some(gfx) = self.gfx.as_mut() else {
            return;
        };
        match gfx.draw(self.source.as_mut(), &self.view, &self.history, self.fps) {
            Ok(true) => self.frames += 1,
            Ok(false) => {}
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn on_key(&mut self, key: &Key) {
        let name = match key {
            Key::Named(NamedKey::Space) => "Space".to_string(),
            Key::Named(NamedKey::Escape) => "Escape".to_string(),
            Key::Character(c) => c.to_string(),
            _ => return,
        };
        if let Some(action) = key_action(&name) {
            let line = self.act(action);
            tracing::debug!("key {name}: {line}");
        }
    }

    fn on_mouse_button(&mut self, button: MouseButton, state: ElementState) {
        match (button, state) {
            (MouseButton::Left, ElementState::Pressed) => {
                self.mouse.left_down_at = Some(self.mouse.position);
                self.mouse.dragged = false;
            }
            (MouseButton::Left, ElementState::Released) => {
                let was_down = self.mouse.left_down_at.take().is_some();
                if was_down && !self.mouse.dragged {
                    let p = self.mouse.position;
                    let line = self.act(Action::Click {
                        x_px: p.x as f32,
                        y_px: p.y as f32,
                    });
                    tracing::debug!("{line}");
                }
            }
            (MouseButton::Right | MouseButton::Middle, s) => {
                self.mouse.pan_held = s == ElementState::Pressed;
            }
            _ => {}
        }
    }

    fn on_cursor(&mut self, position: PhysicalPosition<f64>) {
        let (dx, dy) = (
            (position.x - self.mouse.position.x) as f32,
            (position.y - self.mouse.position.y) as f32,
        );
        self.mouse.position = position;
        if let Some(down) = self.mouse.left_down_at {
            let moved = (position.x - down.x).hypot(position.y - down.y);
            if self.mouse.dragged || moved > CLICK_SLOP_PX {
                self.mouse.dragged = true;
                self.act(Action::Orbit {
                    dx_px: dx,
                    dy_px: dy,
                });
            }
        } else if self.mouse.pan_held {
            self.act(Action::Pan {
                dx_px: dx,
                dy_px: dy,
            });
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match Gfx::init(event_loop, &self.opts) {
            Ok(gfx) => {
                gfx.window.request_redraw();
                self.gfx = Some(gfx);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let consumed = match self.gfx.as_mut() {
            Some(gfx) => {
                gfx.overlay
                    .state
                    .on_window_event(&gfx.window, &event)
                    .consumed
            }
            None => false,
        };
        match event {
            WindowEvent::CloseRequested => {
                self.view.quit = true;
                tracing::debug!("window closed after {} frames", self.frames);
                event_loop.exit();
            }
            WindowEvent::Resized(size) => {
                if let Some(gfx) = self.gfx.as_mut() {
                    gfx.resize(size.width, size.height);
                }
            }
            WindowEvent::RedrawRequested => self.frame(event_loop),
            _ if consumed => {}
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                self.on_key(&event.logical_key);
            }
            WindowEvent::MouseInput { state, button, .. } => self.on_mouse_button(button, state),
            WindowEvent::CursorMoved { position, .. } => self.on_cursor(position),
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                self.act(Action::Zoom { steps });
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(gfx) = &self.gfx {
            gfx.window.request_redraw();
        }
    }
}
