//! What the viewer's input does, independent of where the input comes from.
//!
//! Mouse and keys (window) and script lines (`--script`) both become an
//! [`Action`]; [`ViewState::apply`] carries it out on the camera, the playback
//! state and the [`SceneSource`]. Nothing here needs a GPU.

use glam::Vec3;

use super::camera::OrbitCamera;
use super::pick::pick_pixel;
use super::scene::{Instance, SceneSource, NO_PICK};
use crate::scenario::ControllerKind;

/// Orbit angle per pixel of mouse drag, rad.
const ORBIT_RAD_PER_PX: f32 = 0.005;
/// Distance factor per wheel step.
const ZOOM_PER_STEP: f32 = 0.88;
/// Playback speed factors offered by +/-.
const SPEEDS: [f64; 9] = [0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
/// The one simulation step taken by single-step (N), s.
pub const SINGLE_STEP_S: f64 = 1.0 / 60.0;

/// One user intention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Drag to orbit, pixels.
    Orbit { dx_px: f32, dy_px: f32 },
    /// Drag to pan, pixels.
    Pan { dx_px: f32, dy_px: f32 },
    /// Wheel steps (positive zooms in).
    Zoom { steps: f32 },
    /// A click at a pixel (top left origin): selects the support under it, or clears.
    Click { x_px: f32, y_px: f32 },
    /// Clicks where the canopy of support `i` appears.
    SelectSupport(usize),
    /// Space.
    TogglePause,
    /// N: one step while paused.
    Step,
    /// +.
    Faster,
    /// -.
    Slower,
    /// F: follow the source's follow point (or the selected support).
    ToggleFollow,
    /// C: switch the selected support PI ↔ ROC.
    ToggleController,
    /// A: start an advance sequence.
    StartAdvance,
    /// V: material → tracking error → straightness → leg pressure colours.
    CycleColor,
    /// H.
    ToggleHelp,
    /// Q / Escape / closing the window.
    Quit,
}

/// How supports are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorMode {
    /// The shapes' own colours.
    Material,
    /// |tracking error|: green 0 → yellow → red ≥ [`ERROR_FULL_SCALE_M`].
    TrackingError,
    /// Straightness offset: blue (behind) → white → red (ahead), ± [`STRAIGHTNESS_FULL_SCALE_M`].
    Straightness,
    /// The higher leg pressure: green 0 → yellow → red ≥ [`LEG_PRESSURE_FULL_SCALE_PA`] (a
    /// ZY3200-class leg's yield setting).
    LegPressure,
}

/// Leg pressure shown fully red, Pa.
pub const LEG_PRESSURE_FULL_SCALE_PA: f64 = 38.5e6;

/// Tracking error shown fully red, m.
pub const ERROR_FULL_SCALE_M: f64 = 0.005;
/// Straightness offset shown fully saturated, m.
pub const STRAIGHTNESS_FULL_SCALE_M: f64 = 0.3;

impl ColorMode {
    /// Name shown in the panel.
    pub fn label(&self) -> &'static str {
        match self {
            Self::Material => "material",
            Self::TrackingError => "tracking error",
            Self::Straightness => "straightness",
            Self::LegPressure => "leg pressure",
        }
    }
}

/// The keys, for the help overlay.
pub const HELP: &[(&str, &str)] = &[
    ("left drag", "orbit"),
    ("right / middle drag", "pan"),
    ("wheel", "zoom"),
    ("click", "select a support"),
    ("Space", "play / pause"),
    ("N", "single step (paused)"),
    ("+ / -", "speed"),
    ("F", "follow the advance / selection"),
    ("C", "selected support: PI <-> ROC"),
    ("A", "start an advance sequence"),
    (
        "V",
        "colour: material / tracking error / straightness / leg pressure",
    ),
    ("H", "this help"),
    ("Q / Esc", "quit"),
];

/// Maps a key (winit's logical key text, or "Space"/"Escape") to its action.
pub fn key_action(key: &str) -> Option<Action> {
    Some(match key {
        " " | "Space" | "space" => Action::TogglePause,
        "n" | "N" => Action::Step,
        "+" | "=" => Action::Faster,
        "-" | "_" => Action::Slower,
        "f" | "F" => Action::ToggleFollow,
        "c" | "C" => Action::ToggleController,
        "a" | "A" => Action::StartAdvance,
        "v" | "V" => Action::CycleColor,
        "h" | "H" => Action::ToggleHelp,
        "q" | "Q" | "Escape" => Action::Quit,
        _ => return None,
    })
}

/// Camera, playback and selection state of the viewer.
#[derive(Debug, Clone)]
pub struct ViewState {
    /// The camera.
    pub camera: OrbitCamera,
    /// Playback paused.
    pub paused: bool,
    speed_index: usize,
    /// Selected support.
    pub selected: Option<usize>,
    /// Camera follows a point.
    pub follow: bool,
    /// Colouring.
    pub color_mode: ColorMode,
    /// Help overlay shown.
    pub show_help: bool,
    /// Quit requested.
    pub quit: bool,
    /// A single step was requested and not yet taken.
    pub pending_step: bool,
}

impl ViewState {
    /// Playing at 1×, nothing selected, help shown.
    pub fn new(camera: OrbitCamera) -> Self {
        Self {
            camera,
            paused: false,
            speed_index: 3,
            selected: None,
            follow: false,
            color_mode: ColorMode::Material,
            show_help: true,
            quit: false,
            pending_step: false,
        }
    }

    /// Simulated seconds per real second.
    pub fn speed(&self) -> f64 {
        SPEEDS[self.speed_index]
    }

    /// Carries out `action`; returns a line saying what it did.
    pub fn apply(
        &mut self,
        action: Action,
        source: &mut dyn SceneSource,
        viewport_px: (u32, u32),
    ) -> String {
        match action {
            Action::Orbit { dx_px, dy_px } => {
                self.camera
                    .orbit(-dx_px * ORBIT_RAD_PER_PX, dy_px * ORBIT_RAD_PER_PX);
                format!(
                    "orbit: yaw {:.1} deg, pitch {:.1} deg",
                    self.camera.yaw_rad.to_degrees(),
                    self.camera.pitch_rad.to_degrees()
                )
            }
            Action::Pan { dx_px, dy_px } => {
                let h = viewport_px.1.max(1) as f32;
                self.camera.pan(-dx_px / h, dy_px / h);
                let t = self.camera.target_m;
                format!("pan: target ({:.2}, {:.2}, {:.2}) m", t.x, t.y, t.z)
            }
            Action::Zoom { steps } => {
                self.camera.zoom(ZOOM_PER_STEP.powf(steps));
                format!("zoom: distance {:.2} m", self.camera.distance_m)
            }
            Action::Click { x_px, y_px } => {
                self.selected = pick_pixel(source.scene(), &self.camera, x_px, y_px, viewport_px)
                    .map(|id| id as usize);
                match self.selected {
                    Some(i) => format!("selected support {i}"),
                    None => "selected nothing".to_string(),
                }
            }
            Action::SelectSupport(i) => match self.support_pixel(source, i, viewport_px) {
                Some([x, y]) => self.apply(Action::Click { x_px: x, y_px: y }, source, viewport_px),
                None => format!("support {i} is not in view"),
            },
            Action::TogglePause => {
                self.paused = !self.paused;
                if self.paused { "paused" } else { "playing" }.to_string()
            }
            Action::Step => {
                self.paused = true;
                self.pending_step = true;
                "single step".to_string()
            }
            Action::Faster | Action::Slower => {
                self.speed_index = if action == Action::Faster {
                    (self.speed_index + 1).min(SPEEDS.len() - 1)
                } else {
                    self.speed_index.saturating_sub(1)
                };
                format!("speed {}x", self.speed())
            }
            Action::ToggleFollow => {
                self.follow = !self.follow;
                format!("follow {}", if self.follow { "on" } else { "off" })
            }
            Action::ToggleController => self.toggle_controller(source),
            Action::StartAdvance => {
                source.start_advance();
                "advance started".to_string()
            }
            Action::CycleColor => {
                self.color_mode = match self.color_mode {
                    ColorMode::Material => ColorMode::TrackingError,
                    ColorMode::TrackingError => ColorMode::Straightness,
                    ColorMode::Straightness => ColorMode::LegPressure,
                    ColorMode::LegPressure => ColorMode::Material,
                };
                format!("colour by {}", self.color_mode.label())
            }
            Action::ToggleHelp => {
                self.show_help = !self.show_help;
                format!("help {}", if self.show_help { "shown" } else { "hidden" })
            }
            Action::Quit => {
                self.quit = true;
                "quit".to_string()
            }
        }
    }

    fn toggle_controller(&mut self, source: &mut dyn SceneSource) -> String {
        let Some(i) = self.selected else {
            return "no support selected".to_string();
        };
        let Some(info) = source.support_info(i) else {
            return format!("support {i} does not exist");
        };
        let next = match info.controller {
            ControllerKind::Pi => ControllerKind::Roc,
            ControllerKind::Roc | ControllerKind::Ideal => ControllerKind::Pi,
        };
        source.set_controller(i, next);
        let now = source.support_info(i).map(|s| s.controller);
        format!(
            "support {i} controller {} -> {}",
            info.controller.as_str(),
            now.map_or("?", |c| c.as_str())
        )
    }

    /// Centre of the solids of support `i`, m.
    pub fn support_centre_m(source: &mut dyn SceneSource, i: usize) -> Option<Vec3> {
        let points: Vec<Vec3> = source
            .scene()
            .instances
            .iter()
            .filter(|inst| inst.pick_id as usize == i && inst.pick_id != NO_PICK)
            .map(|inst| inst.world_from_shape.w_axis.truncate())
            .collect();
        (!points.is_empty()).then(|| points.iter().sum::<Vec3>() / points.len() as f32)
    }

    /// A pixel showing support `i`: the first point of its solids (the top, then the centre of
    /// each, highest first) where a click picks it; else the first in view.
    fn support_pixel(
        &self,
        source: &mut dyn SceneSource,
        i: usize,
        viewport_px: (u32, u32),
    ) -> Option<[f32; 2]> {
        let scene = source.scene();
        // the support's solids from the highest down, each by the top of its box and its
        // centre: the first of those points that a click would pick (from a low camera the
        // canopy's top is hidden and a nearer support's solid may lie in front of it)
        let mut solids: Vec<_> = scene
            .instances
            .iter()
            .filter(|inst| inst.pick_id as usize == i && inst.pick_id != NO_PICK)
            .collect();
        solids.sort_by(|a, b| {
            b.world_from_shape
                .w_axis
                .z
                .total_cmp(&a.world_from_shape.w_axis.z)
        });
        let (w, h) = (viewport_px.0 as f32, viewport_px.1 as f32);
        let mut in_view = solids.iter().flat_map(|inst| {
            let half_z = scene
                .shapes
                .get(inst.shape)
                .map_or(0.0, |s| s.kind.half_extents_m()[2]);
            [0.9 * half_z, 0.0].map(|z| {
                let p = inst
                    .world_from_shape
                    .transform_point3(Vec3::new(0.0, 0.0, z));
                self.camera
                    .project(p, w, h)
                    .filter(|[x, y]| *x >= 0.0 && *y >= 0.0 && *x < w && *y < h)
            })
        });
        let first = in_view.clone().flatten().next();
        in_view
            .find_map(|p| {
                p.filter(|[x, y]| {
                    pick_pixel(scene, &self.camera, *x, *y, viewport_px) == Some(i as u32)
                })
            })
            .or(first)
    }

    /// Moves the camera target towards the follow point (or the selection) by `blend` (0..1).
    pub fn follow_step(&mut self, source: &mut dyn SceneSource, blend: f32) {
        if !self.follow {
            return;
        }
        let point = source.follow_point_m().map(Vec3::from).or_else(|| {
            self.selected
                .and_then(|i| Self::support_centre_m(source, i))
        });
        if let Some(p) = point {
            self.camera.target_m = self.camera.target_m.lerp(p, blend.clamp(0.0, 1.0));
        }
    }

    /// Per-support colours for this frame (index = pick id), `None` in material mode.
    pub fn support_colors(&self, source: &dyn SceneSource) -> Option<Vec<[f32; 4]>> {
        if self.color_mode == ColorMode::Material {
            return None;
        }
        Some(
            (0..source.support_count())
                .map(|i| match (source.support_info(i), self.color_mode) {
                    (Some(s), ColorMode::TrackingError) => {
                        heat((s.error_m.abs() / ERROR_FULL_SCALE_M) as f32)
                    }
                    (Some(s), ColorMode::LegPressure) => {
                        heat((s.leg_pressure_pa / LEG_PRESSURE_FULL_SCALE_PA) as f32)
                    }
                    (Some(s), _) => {
                        diverging((s.straightness_m / STRAIGHTNESS_FULL_SCALE_M) as f32)
                    }
                    (None, _) => [0.5, 0.5, 0.5, 1.0],
                })
                .collect(),
        )
    }

    /// The colour of `inst` given its resolved colour `rgba`, the frame's support
    /// colours and the selection.
    pub fn style(&self, colors: Option<&[[f32; 4]]>, inst: &Instance, rgba: [f32; 4]) -> [f32; 4] {
        let id = inst.pick_id as usize;
        let mut c = colors
            .filter(|_| inst.pick_id != NO_PICK)
            .and_then(|cs| cs.get(id).copied())
            .unwrap_or(rgba);
        if inst.pick_id != NO_PICK && self.selected == Some(id) {
            let highlight = [0.2, 0.85, 1.0];
            for k in 0..3 {
                c[k] = c[k] * 0.45 + highlight[k] * 0.55;
            }
        }
        c
    }
}

/// Green (0) → yellow (0.5) → red (≥ 1).
fn heat(u: f32) -> [f32; 4] {
    let u = u.clamp(0.0, 1.0);
    if u < 0.5 {
        [0.15 + 1.6 * u, 0.8, 0.15, 1.0]
    } else {
        [0.95, 0.8 - 1.5 * (u - 0.5), 0.15, 1.0]
    }
}

/// Blue (−1) → white (0) → red (+1).
fn diverging(u: f32) -> [f32; 4] {
    let u = u.clamp(-1.0, 1.0);
    if u < 0.0 {
        [1.0 + 0.85 * u, 1.0 + 0.6 * u, 1.0, 1.0]
    } else {
        [1.0, 1.0 - 0.85 * u, 1.0 - 0.85 * u, 1.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{CameraSpec, DemoFace};

    #[test]
    fn select_then_switch_controller_reaches_the_source() {
        let mut face = DemoFace::new(8);
        let mut view = ViewState::new(OrbitCamera::from_spec(&CameraSpec::overview(8, 1.5)));
        let size = (1280, 720);
        assert_eq!(
            view.apply(Action::SelectSupport(3), &mut face, size),
            "selected support 3"
        );
        view.apply(Action::ToggleController, &mut face, size);
        assert_eq!(
            face.support_info(3).map(|s| s.controller),
            Some(ControllerKind::Roc)
        );
        assert_eq!(
            face.support_info(2).map(|s| s.controller),
            Some(ControllerKind::Pi)
        );
        view.apply(Action::TogglePause, &mut face, size);
        assert!(view.paused);
        view.apply(Action::CycleColor, &mut face, size);
        let colors = view.support_colors(&face).expect("error colours");
        assert_eq!(colors.len(), 8);
    }
}
