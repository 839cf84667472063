//! A synthetic face for developing and testing the renderer without the twin.
//!
//! `DemoFace::new(n)` lays `n` shield supports and line pans along the face
//! (world y, 1.5 m pitch, support `i` at y = 1.5·i) with the solids and
//! dimensions of `urdf/README.md`. Nothing is simulated: the legs breathe
//! slowly (stroke = 0.08 m · sin(0.25 t + 0.35 i)), the canopy rides on them,
//! and [`SceneSource::start_advance`] runs a push-then-pull wave along the
//! face (pan pushed 0.6 m, support lowered, pulled up to it, set again).

use glam::{Mat4, Quat, Vec3};

use super::scene::{
    Instance, Line, RenderScene, SceneSource, Shape, ShapeKind, SupportInfo, NO_PICK,
};
use crate::scenario::ControllerKind;

/// Centre distance of neighbouring supports along the face, m.
pub const SUPPORT_PITCH_M: f32 = 1.5;
/// Pan origin in the support's base frame with the ram retracted (x), m.
const PAN_X_M: f32 = 1.86;
/// Advancing step, m.
const STEP_M: f32 = 0.6;
/// Delay between neighbouring supports in an advance wave, s.
const WAVE_DELAY_S: f64 = 0.5;
/// Duration of one support's push / lower / pull / set cycle, s.
const CYCLE_S: f64 = 5.0;
/// Leg inclination from vertical (bottom pin to top socket), rad.
const LEG_TILT_RAD: f32 = 0.197_396;

const BASE_GREY: [f32; 4] = [0.35, 0.36, 0.38, 1.0];
const CANOPY_YELLOW: [f32; 4] = [0.95, 0.75, 0.1, 1.0];
const SHIELD_YELLOW: [f32; 4] = [0.85, 0.65, 0.1, 1.0];
const LINK_ORANGE: [f32; 4] = [0.9, 0.45, 0.1, 1.0];
const CYLINDER_RED: [f32; 4] = [0.7, 0.12, 0.1, 1.0];
const CHROME: [f32; 4] = [0.82, 0.84, 0.86, 1.0];
const PAN_STEEL: [f32; 4] = [0.45, 0.47, 0.5, 1.0];

/// Indices into the demo's shape list.
#[derive(Clone, Copy)]
enum Part {
    Pontoon,
    RearBlock,
    Canopy,
    CavingShield,
    FrontLink,
    RearLink,
    LegBarrel,
    LegPiston,
    JackBarrel,
    JackRod,
    RamBarrel,
    RamRod,
    PushBar,
    PanProfile,
    PanDeck,
    PanBottom,
}

fn cuboid(size_m: [f32; 3], rgba: [f32; 4]) -> Shape {
    Shape {
        kind: ShapeKind::Box {
            half_extents_m: [size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0],
        },
        rgba,
    }
}

fn cylinder(radius_m: f32, length_m: f32, rgba: [f32; 4]) -> Shape {
    Shape {
        kind: ShapeKind::Cylinder {
            radius_m,
            half_length_m: length_m / 2.0,
        },
        rgba,
    }
}

/// The demo's prototypes, in [`Part`] order.
fn demo_shapes() -> Vec<Shape> {
    vec![
        cuboid([2.4, 0.45, 0.3], BASE_GREY),
        cuboid([0.75, 0.4, 0.35], BASE_GREY),
        cuboid([3.1, 1.4, 0.25], CANOPY_YELLOW),
        cuboid([1.059, 1.4, 0.2], SHIELD_YELLOW),
        cuboid([0.707, 1.2, 0.15], LINK_ORANGE),
        cuboid([0.640, 1.2, 0.15], LINK_ORANGE),
        cylinder(0.135, 0.85, CYLINDER_RED),
        cylinder(0.105, 0.75, CHROME),
        cylinder(0.08, 0.45, CYLINDER_RED),
        cylinder(0.05, 0.40, CHROME),
        cylinder(0.085, 1.0, CYLINDER_RED),
        cylinder(0.0475, 0.95, CHROME),
        cuboid([1.25, 0.25, 0.18], BASE_GREY),
        cuboid([0.14, 1.5, 0.30], PAN_STEEL),
        cuboid([0.52, 1.5, 0.05], PAN_STEEL),
        cuboid([0.52, 1.5, 0.03], PAN_STEEL),
    ]
}

/// Smooth 0→1 ramp of `t` over `[t0, t1]`.
fn ramp(t: f64, t0: f64, t1: f64) -> f32 {
    let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    (u * u * (3.0 - 2.0 * u)) as f32
}

/// Where support `i` is in one advance cycle started at `t_start_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AdvancePose {
    /// Pan displacement towards the face, m.
    pan_x_m: f32,
    /// Base displacement towards the face, m.
    base_x_m: f32,
    /// Canopy drop while the support is lowered, m.
    lowered_m: f32,
}

fn advance_pose(i: usize, t_start_s: f64, t_s: f64) -> AdvancePose {
    let t0 = t_start_s + WAVE_DELAY_S * i as f64;
    AdvancePose {
        pan_x_m: STEP_M * ramp(t_s, t0, t0 + 2.0),
        base_x_m: STEP_M * ramp(t_s, t0 + 2.5, t0 + 4.5),
        lowered_m: 0.12 * (ramp(t_s, t0 + 2.0, t0 + 2.5) - ramp(t_s, t0 + 4.5, t0 + CYCLE_S)),
    }
}

/// A pose whose local x axis runs from `a` to `b` (both in the support's xz plane at `y`).
fn beam(a_xz: [f32; 2], b_xz: [f32; 2], y: f32) -> Mat4 {
    let (dx, dz) = (b_xz[0] - a_xz[0], b_xz[1] - a_xz[1]);
    let centre = Vec3::new((a_xz[0] + b_xz[0]) / 2.0, y, (a_xz[1] + b_xz[1]) / 2.0);
    Mat4::from_rotation_translation(Quat::from_rotation_y(-dz.atan2(dx)), centre)
}

/// A pose whose local z axis points along `dir`, centred at `centre`.
fn along(dir: Vec3, centre: Vec3) -> Mat4 {
    Mat4::from_rotation_translation(Quat::from_rotation_arc(Vec3::Z, dir.normalize()), centre)
}

/// A synthetic face of `n` supports; see the module doc.
#[derive(Debug, Clone)]
pub struct DemoFace {
    n_supports: usize,
    time_s: f64,
    controllers: Vec<ControllerKind>,
    /// Completed advances (each moved the whole face by one step).
    steps_done: u32,
    /// Start of the running advance wave, if any.
    advance_start_s: Option<f64>,
    scene: RenderScene,
}

impl DemoFace {
    /// A face of `n_supports` supports at t = 0, all on PI control.
    pub fn new(n_supports: usize) -> Self {
        let mut face = Self {
            n_supports,
            time_s: 0.0,
            controllers: vec![ControllerKind::Pi; n_supports],
            steps_done: 0,
            advance_start_s: None,
            scene: RenderScene {
                shapes: demo_shapes(),
                instances: Vec::with_capacity(n_supports * 19),
                lines: Vec::new(),
                ground_extent_m: 8.0,
            },
        };
        face.rebuild();
        face
    }

    /// y of support `i`'s centre plane, m.
    pub fn support_y_m(i: usize) -> f32 {
        SUPPORT_PITCH_M * i as f32
    }

    /// Leg stroke of support `i` about the reference, m.
    fn leg_stroke_m(&self, i: usize) -> f32 {
        0.08 * (0.25 * self.time_s + 0.35 * i as f64).sin() as f32
    }

    fn pose(&self, i: usize) -> AdvancePose {
        let done = STEP_M * self.steps_done as f32;
        let running = self
            .advance_start_s
            .map(|t0| advance_pose(i, t0, self.time_s))
            .unwrap_or(AdvancePose {
                pan_x_m: 0.0,
                base_x_m: 0.0,
                lowered_m: 0.0,
            });
        AdvancePose {
            pan_x_m: done + running.pan_x_m,
            base_x_m: done + running.base_x_m,
            lowered_m: running.lowered_m,
        }
    }

    /// Synthetic tracking error of support `i`: a slow wobble, larger during an advance,
    /// a third as large under ROC.
    fn error_m(&self, i: usize) -> f64 {
        let wobble = 0.004 * (1.3 * self.time_s + 0.9 * i as f64).sin();
        let advancing = f64::from(self.pose(i).lowered_m) * 0.1;
        let gain = match self.controllers[i] {
            ControllerKind::Pi => 1.0,
            ControllerKind::Roc | ControllerKind::Ideal => 1.0 / 3.0,
        };
        gain * (wobble + advancing)
    }

    fn rebuild(&mut self) {
        let mut instances = std::mem::take(&mut self.scene.instances);
        instances.clear();
        let mut pans = Vec::with_capacity(self.n_supports);
        for i in 0..self.n_supports {
            let pose = self.pose(i);
            let world_from_support =
                Mat4::from_translation(Vec3::new(pose.base_x_m, Self::support_y_m(i), 0.0));
            let lift_m = self.leg_stroke_m(i) * LEG_TILT_RAD.cos() - pose.lowered_m;
            push_support(
                &mut instances,
                world_from_support,
                i as u32,
                lift_m,
                pose.pan_x_m - pose.base_x_m,
            );
            let pan_x_m = PAN_X_M + pose.pan_x_m;
            push_pan(&mut instances, pan_x_m, Self::support_y_m(i));
            pans.push([pan_x_m, Self::support_y_m(i), 0.32]);
        }
        self.scene.instances = instances;
        self.scene.lines.clear();
        if let (Some(first), Some(last)) = (pans.first().copied(), pans.last().copied()) {
            self.scene.lines.push(Line {
                points_m: pans,
                rgba: [0.1, 0.9, 1.0, 1.0],
            });
            self.scene.lines.push(Line {
                points_m: vec![[first[0], first[1], 0.34], [last[0], last[1], 0.34]],
                rgba: [1.0, 0.3, 0.9, 1.0],
            });
        }
    }
}

/// Appends one support's solids. `lift_m` raises the canopy group (canopy, shield,
/// balance jack); the legs' pistons slide out along the leg axis to meet it.
/// The ram's rod and the push bar slide out by `ram_m`.
fn push_support(
    out: &mut Vec<Instance>,
    world_from_support: Mat4,
    id: u32,
    lift_m: f32,
    ram_m: f32,
) {
    let mut put = |part: Part, support_from_shape: Mat4| {
        out.push(Instance {
            shape: part as usize,
            world_from_shape: world_from_support * support_from_shape,
            tint: None,
            pick_id: id,
        });
    };
    let up = Vec3::new(0.0, 0.0, lift_m);
    for y in [0.425, -0.425] {
        put(
            Part::Pontoon,
            Mat4::from_translation(Vec3::new(0.0, y, 0.15)),
        );
    }
    put(
        Part::RearBlock,
        Mat4::from_translation(Vec3::new(-0.825, 0.0, 0.475)),
    );
    put(
        Part::Canopy,
        Mat4::from_translation(Vec3::new(0.8, 0.0, 1.375) + up),
    );
    put(
        Part::CavingShield,
        beam([-1.80, 0.93 + lift_m], [-0.80, 1.28 + lift_m], 0.0),
    );
    // The links keep their base pins and reach up to the (lifted) shield pins.
    put(
        Part::FrontLink,
        beam([-0.60, 0.55], [-1.10, 1.05 + lift_m], 0.0),
    );
    put(
        Part::RearLink,
        beam([-1.05, 0.45], [-1.55, 0.85 + lift_m], 0.0),
    );
    for y in [0.425, -0.425] {
        let bottom = Vec3::new(0.15, y, 0.15);
        let top = Vec3::new(0.40, y, 1.40) + up;
        let dir = (top - bottom).normalize();
        put(Part::LegBarrel, along(dir, bottom + dir * 0.425));
        put(Part::LegPiston, along(dir, top - dir * 0.375));
    }
    let jack_a = Vec3::new(-0.95, 0.0, 0.98) + up;
    let jack_b = Vec3::new(-0.25, 0.0, 1.20) + up;
    let jack_dir = (jack_b - jack_a).normalize();
    put(Part::JackBarrel, along(jack_dir, jack_a + jack_dir * 0.225));
    put(Part::JackRod, along(jack_dir, jack_b - jack_dir * 0.2));
    put(Part::RamBarrel, along(Vec3::X, Vec3::new(-0.45, 0.0, 0.12)));
    put(
        Part::RamRod,
        along(Vec3::X, Vec3::new(-0.30 + ram_m, 0.0, 0.12)),
    );
    put(
        Part::PushBar,
        Mat4::from_translation(Vec3::new(0.775 + ram_m, 0.0, 0.12)),
    );
}

/// Appends one line pan's solids, its origin at (`x_m`, `y_m`, 0).
fn push_pan(out: &mut Vec<Instance>, x_m: f32, y_m: f32) {
    let mut put = |part: Part, offset: Vec3| {
        out.push(Instance {
            shape: part as usize,
            world_from_shape: Mat4::from_translation(Vec3::new(x_m, y_m, 0.0) + offset),
            tint: None,
            pick_id: NO_PICK,
        });
    };
    put(Part::PanProfile, Vec3::new(-0.33, 0.0, 0.15));
    put(Part::PanProfile, Vec3::new(0.33, 0.0, 0.15));
    put(Part::PanDeck, Vec3::new(0.0, 0.0, 0.165));
    put(Part::PanBottom, Vec3::new(0.0, 0.0, 0.015));
}

impl SceneSource for DemoFace {
    fn scene(&mut self) -> &RenderScene {
        &self.scene
    }

    fn step(&mut self, dt_s: f64) {
        self.time_s += dt_s;
        if let Some(t0) = self.advance_start_s {
            let end = t0 + WAVE_DELAY_S * self.n_supports.saturating_sub(1) as f64 + CYCLE_S;
            if self.time_s >= end {
                self.advance_start_s = None;
                self.steps_done += 1;
            }
        }
        self.rebuild();
    }

    fn sim_time_s(&self) -> f64 {
        self.time_s
    }

    fn support_count(&self) -> usize {
        self.n_supports
    }

    fn support_info(&self, i: usize) -> Option<SupportInfo> {
        if i >= self.n_supports {
            return None;
        }
        let mean_base_x = (0..self.n_supports)
            .map(|j| f64::from(self.pose(j).base_x_m))
            .sum::<f64>()
            / self.n_supports as f64;
        let error_m = self.error_m(i);
        Some(SupportInfo {
            stroke_m: f64::from(self.leg_stroke_m(i)),
            cap_pressure_pa: 25.0e6 + 2.0e6 * (0.25 * self.time_s + 0.35 * i as f64).cos(),
            rod_pressure_pa: 1.2e6,
            command_v: (error_m / 0.01 * 10.0).clamp(-10.0, 10.0),
            reference_m: f64::from(self.leg_stroke_m(i)) + error_m,
            error_m,
            straightness_m: f64::from(self.pose(i).base_x_m) - mean_base_x,
            leg_pressure_pa: 20.0e6 + 4.0e6 * (0.25 * self.time_s + 0.35 * i as f64).sin(),
            leg_pressures_pa: [20.0e6 + 4.0e6 * (0.25 * self.time_s + 0.35 * i as f64).sin(); 2],
            controller: self.controllers[i],
        })
    }

    fn follow_point_m(&self) -> Option<[f32; 3]> {
        let t0 = self.advance_start_s?;
        let i = (((self.time_s - t0 - 2.5) / WAVE_DELAY_S).max(0.0) as usize)
            .min(self.n_supports.saturating_sub(1));
        Some([self.pose(i).base_x_m, Self::support_y_m(i), 1.0])
    }

    fn set_controller(&mut self, i: usize, controller: ControllerKind) {
        if let Some(c) = self.controllers.get_mut(i) {
            *c = controller;
        }
    }

    fn start_advance(&mut self) {
        if self.advance_start_s.is_none() {
            self.advance_start_s = Some(self.time_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_face_has_one_pick_id_per_support_and_moves() {
        let mut face = DemoFace::new(3);
        let before = face.scene().clone();
        let ids: std::collections::BTreeSet<u32> = before
            .instances
            .iter()
            .map(|i| i.pick_id)
            .filter(|&p| p != NO_PICK)
            .collect();
        assert_eq!(ids.into_iter().collect::<Vec<_>>(), vec![0, 1, 2]);
        assert!(before
            .instances
            .iter()
            .all(|i| i.shape < before.shapes.len()));
        face.step(2.0);
        assert_ne!(face.scene().instances, before.instances);
    }

    #[test]
    fn advance_moves_every_support_one_step() {
        let mut face = DemoFace::new(4);
        face.start_advance();
        for _ in 0..200 {
            face.step(0.05);
        }
        for i in 0..4 {
            assert!((face.pose(i).base_x_m - STEP_M).abs() < 1e-6);
            assert!(face
                .support_info(i)
                .is_some_and(|s| s.straightness_m.abs() < 1e-6));
        }
    }
}
