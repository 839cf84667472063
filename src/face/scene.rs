//! The face twin as a [`SceneSource`] for the renderer: every collider of every support and pan
//! becomes an instance of one mesh prototype per URDF collision solid (the supports share their
//! prototypes, so a 300-support face is a handful of instanced draws), plus the coal face (the
//! cut wall, one block per support), the shearer, and the conveyor and support lines.

use super::run::FaceSim;
use super::world::PITCH_M;
use crate::render::{Instance, Line, RenderScene, SceneSource, Shape, ShapeKind, SupportInfo};
use crate::scenario::ControllerKind;
use glam::{Mat4, Quat};
use rapier3d::prelude::*;

/// A running face that the renderer can draw and steer.
pub struct FaceScene {
    sim: FaceSim,
    /// (support body index in `all`, collider index on that body) → prototype.
    prototypes: Vec<(usize, usize, usize)>,
    /// Each prototype's pose in its body's frame (cylinders turned from rapier's y to z).
    body_from_shape: Vec<Mat4>,
    /// Prototypes of the coal block in front of a support, the shearer body and its drum.
    coal: usize,
    shearer: usize,
    drum: usize,
    scene: RenderScene,
    /// Observers of the running face beside the window (an OPC UA server), each started at
    /// the first step: their `step` after every physics step, their inputs taken after it.
    observers: Vec<(Box<dyn crate::face::FaceObserver>, bool)>,
}

/// The coal's colour (RGBA, 0–1): dark blue-grey, lighter than the background.
pub const COAL_RGBA: [f32; 4] = [0.30, 0.30, 0.35, 1.0];
/// The shearer's colour: teal, unlike any support part.
pub const SHEARER_RGBA: [f32; 4] = [0.15, 0.65, 0.60, 1.0];
/// Depth of the drawn coal block behind the wall [m].
const COAL_DEPTH_M: f32 = 1.0;
/// The shearer body's half extents [m] and its centre's height [m]: a thin-seam machine, low on
/// the pans (top 0.6 m), so that the first view sees the conveyor past it.
pub const SHEARER_HALF_EXTENTS_M: [f32; 3] =
    [0.45, (super::coal::SHEARER_LENGTH_M / 2.0) as f32, 0.15];
/// See [`SHEARER_HALF_EXTENTS_M`].
pub const SHEARER_Z_M: f32 = 0.45;
/// A cutting drum: radius and half width [m] (its axis along x, its width the web).
const DRUM_RADIUS_M: f32 = 0.5;
const DRUM_HALF_WIDTH_M: f32 = 0.3;

/// The display colour of a link by the part it is (RGBA, 0–1): pans dark, legs red, rams and
/// push bar blue, canopy and caving shield yellow, the rest steel grey.
pub fn part_colour(link: &str) -> [f32; 4] {
    if link.starts_with("pan/") {
        [0.30, 0.32, 0.36, 1.0]
    } else if link.starts_with("leg") {
        [0.80, 0.25, 0.20, 1.0]
    } else if link.starts_with("ram") || link == "push_bar" {
        [0.25, 0.45, 0.80, 1.0]
    } else if link == "canopy" || link == "caving_shield" {
        [0.92, 0.72, 0.16, 1.0]
    } else {
        [0.58, 0.58, 0.60, 1.0]
    }
}

fn mat(p: &Pose) -> Mat4 {
    Mat4::from_rotation_translation(p.rotation, p.translation)
}

impl FaceScene {
    /// Wrap a built face.
    pub fn new(sim: FaceSim) -> Self {
        let mut shapes = Vec::new();
        let mut prototypes = Vec::new();
        let mut body_from_shape = Vec::new();
        // support 0 stands for all: the same URDFs
        let s0 = &sim.face.supports[0];
        let world = &sim.face.world;
        for (b, (h, name)) in s0.all.iter().zip(&s0.names).enumerate() {
            for (k, ch) in world.bodies[*h].colliders().iter().enumerate() {
                let c = &world.colliders[*ch];
                let Some(rel) = c.position_wrt_parent() else {
                    continue;
                };
                let (kind, turn) = if let Some(cu) = c.shape().as_cuboid() {
                    (
                        ShapeKind::Box {
                            half_extents_m: cu.half_extents.to_array(),
                        },
                        Quat::IDENTITY,
                    )
                } else if let Some(cy) = c.shape().as_cylinder() {
                    (
                        ShapeKind::Cylinder {
                            radius_m: cy.radius,
                            half_length_m: cy.half_height,
                        },
                        Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
                    )
                } else {
                    continue;
                };
                prototypes.push((b, k, shapes.len()));
                body_from_shape.push(mat(rel) * Mat4::from_quat(turn));
                shapes.push(Shape {
                    kind,
                    rgba: part_colour(name),
                });
            }
        }
        let roof_m = sim.cfg.roof_height_m as f32;
        let mut add = |kind, rgba| {
            shapes.push(Shape { kind, rgba });
            shapes.len() - 1
        };
        let coal = add(
            ShapeKind::Box {
                half_extents_m: [COAL_DEPTH_M / 2.0, (PITCH_M / 2.0) as f32, roof_m / 2.0],
            },
            COAL_RGBA,
        );
        let shearer = add(
            ShapeKind::Box {
                half_extents_m: SHEARER_HALF_EXTENTS_M,
            },
            SHEARER_RGBA,
        );
        let drum = add(
            ShapeKind::Cylinder {
                radius_m: DRUM_RADIUS_M,
                half_length_m: DRUM_HALF_WIDTH_M,
            },
            SHEARER_RGBA,
        );
        let mut me = Self {
            sim,
            prototypes,
            body_from_shape,
            coal,
            shearer,
            drum,
            scene: RenderScene {
                shapes,
                ground_extent_m: 0.0,
                ..Default::default()
            },
            observers: Vec::new(),
        };
        me.rebuild();
        me
    }

    /// The face.
    pub fn sim(&self) -> &FaceSim {
        &self.sim
    }

    /// Add an observer of the running face (e.g. an OPC UA server): started before the first
    /// step the window makes, stepped after each physics step, its inputs taken after that.
    /// A failing observer is logged and left out from then on.
    pub fn with_observer(mut self, observer: Box<dyn crate::face::FaceObserver>) -> Self {
        self.observers.push((observer, false));
        self
    }

    fn observe(&mut self) {
        let sim = &mut self.sim;
        self.observers.retain_mut(|(o, started)| {
            let result = if *started {
                o.step(sim)
            } else {
                *started = true;
                o.start(sim).and_then(|()| o.step(sim))
            };
            if let Err(e) = result {
                tracing::error!("an observer of the face stopped: {e}");
                return false;
            }
            while let Some(input) = o.input() {
                sim.apply_input(input);
            }
            true
        });
    }

    fn rebuild(&mut self) {
        let world = &self.sim.face.world;
        let n = self.sim.cfg.supports;
        self.scene.instances.clear();
        for (i, s) in self.sim.face.supports.iter().enumerate() {
            for (p, &(b, _, shape)) in self.prototypes.iter().enumerate() {
                let body = &world.bodies[s.all[b]];
                self.scene.instances.push(Instance {
                    shape,
                    world_from_shape: mat(body.position()) * self.body_from_shape[p],
                    tint: None,
                    pick_id: i as u32,
                });
            }
        }
        self.add_coal_and_shearer();
        let (bases, pans) = self.sim.lines();
        let line = |l: &[(f64, f64)], rgba| Line {
            points_m: l
                .iter()
                .map(|(y, x)| [*x as f32, *y as f32, 0.32])
                .collect(),
            rgba,
        };
        let ht = |l: &[(f64, f64)], rgba| Line {
            points_m: [l[0], l[l.len() - 1]]
                .iter()
                .map(|(y, x)| [*x as f32, *y as f32, 0.34])
                .collect(),
            rgba,
        };
        self.scene.lines = vec![
            line(&pans, [0.2, 0.85, 0.45, 1.0]),
            ht(&pans, [0.9, 0.9, 0.9, 1.0]),
            line(&bases, [0.95, 0.55, 0.2, 1.0]),
        ];
        self.scene.ground_extent_m = (n as f32 * 1.5 * 0.5 + 10.0).max(20.0);
    }
}

impl FaceScene {
    /// The coal block in front of every support (its face at the cut wall) and the shearer:
    /// its body on the pans, its leading drum high in the cut, its trailing drum low.
    fn add_coal_and_shearer(&mut self) {
        use super::coal;
        let sim = &self.sim;
        let roof_m = sim.cfg.roof_height_m as f32;
        let place = |shape, t: [f32; 3], r: Quat| Instance {
            shape,
            world_from_shape: Mat4::from_rotation_translation(r, t.into()),
            tint: None,
            pick_id: crate::render::NO_PICK,
        };
        for (y, x) in coal::wall_line(sim) {
            self.scene.instances.push(place(
                self.coal,
                [x as f32 + COAL_DEPTH_M / 2.0, y as f32, roof_m / 2.0],
                Quat::IDENTITY,
            ));
        }
        let (x, y) = (coal::shearer_x_m(sim) as f32, coal::shearer_y_m(sim) as f32);
        self.scene
            .instances
            .push(place(self.shearer, [x, y, SHEARER_Z_M], Quat::IDENTITY));
        let drum_x = x + coal::PAN_FACE_SIDE_M as f32 + DRUM_HALF_WIDTH_M;
        let ahead = SHEARER_HALF_EXTENTS_M[1] + DRUM_RADIUS_M;
        let along_x = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        for (dy, z) in [(ahead, roof_m - DRUM_RADIUS_M), (-ahead, DRUM_RADIUS_M)] {
            self.scene
                .instances
                .push(place(self.drum, [drum_x, y + dy, z], along_x));
        }
    }
}

/// The first view of a face: standing on the face side, beyond the first support at working
/// height, between the conveyor and the coal, looking along the face at the legs, the rams and
/// the conveyor of the first supports. Derived from the face's layout (support pitch, the
/// conveyor's place), so it fits any number of supports.
pub fn face_camera(cfg: &super::FaceScenario) -> crate::render::CameraSpec {
    let first_y = -(cfg.supports.saturating_sub(1) as f64) * PITCH_M / 2.0;
    let eye_x = super::coal::initial_wall_x_m(cfg) - FIRST_VIEW_WALL_GAP_M;
    crate::render::CameraSpec {
        eye_m: [
            eye_x as f32,
            (first_y - FIRST_VIEW_BACK_M) as f32,
            FIRST_VIEW_EYE_Z_M,
        ],
        target_m: [
            FIRST_VIEW_TARGET_X_M,
            (first_y + FIRST_VIEW_AHEAD_M) as f32,
            FIRST_VIEW_TARGET_Z_M,
        ],
        fov_y_deg: 45.0,
    }
}

/// The first view's eye: this far in front of the uncut wall [m], this far beyond the first
/// support along the face [m], at this height [m] (working height, under the canopies).
const FIRST_VIEW_WALL_GAP_M: f64 = 0.25;
const FIRST_VIEW_BACK_M: f64 = 4.25;
const FIRST_VIEW_EYE_Z_M: f32 = 1.0;
/// The point it looks at: behind the legs [m], this far along the face from the first support
/// [m], at this height [m].
const FIRST_VIEW_TARGET_X_M: f32 = -1.0;
const FIRST_VIEW_AHEAD_M: f64 = 3.75;
const FIRST_VIEW_TARGET_Z_M: f32 = 0.8;

/// An overview of an `n`-support face as the twin lays it out (centred on y = 0).
pub fn overview_camera(n: usize) -> crate::render::CameraSpec {
    let mut c = crate::render::CameraSpec::overview(n, super::world::PITCH_M as f32);
    let shift = (n.saturating_sub(1)) as f32 * super::world::PITCH_M as f32 / 2.0;
    c.eye_m[1] -= shift;
    c.target_m[1] -= shift;
    c
}

impl SceneSource for FaceScene {
    fn scene(&mut self) -> &RenderScene {
        self.rebuild();
        &self.scene
    }

    fn step(&mut self, dt_s: f64) {
        let steps = (dt_s / self.sim.cfg.physics_dt_s).round().max(0.0) as usize;
        for _ in 0..steps {
            if self.sim.finished() {
                break;
            }
            self.sim.step();
            self.observe();
        }
    }

    fn sim_time_s(&self) -> f64 {
        self.sim.time_s()
    }

    fn support_count(&self) -> usize {
        self.sim.cfg.supports
    }

    fn support_info(&self, i: usize) -> Option<SupportInfo> {
        if i >= self.sim.cfg.supports {
            return None;
        }
        let s = self.sim.sample(i);
        let (bases, _) = self.sim.lines();
        let offsets = super::straightness::lsq_offsets_m(&bases);
        Some(SupportInfo {
            stroke_m: s.ram_stroke_m,
            cap_pressure_pa: s.ram_cap_pa,
            rod_pressure_pa: s.ram_rod_pa,
            command_v: s.ram_command_v,
            reference_m: s.ram_stroke_m + s.ram_error_m,
            error_m: s.ram_error_m,
            straightness_m: offsets[i],
            leg_pressure_pa: s.leg_caps_pa[0].max(s.leg_caps_pa[1]),
            leg_pressures_pa: s.leg_caps_pa,
            controller: self.sim.controller_kind(i),
        })
    }

    fn face_line_offsets_m(&self) -> Option<crate::render::FaceLineOffsets> {
        let (bases, pans) = self.sim.lines();
        Some(crate::render::FaceLineOffsets {
            y_m: bases.iter().map(|(y, _)| *y).collect(),
            bases_m: super::straightness::lsq_offsets_m(&bases),
            pans_m: super::straightness::lsq_offsets_m(&pans),
        })
    }

    fn follow_point_m(&self) -> Option<[f32; 3]> {
        let i = self.sim.cycles.iter().position(|c| c.is_busy())?;
        let p = self.sim.face.world.bodies[self.sim.face.supports[i].base].translation();
        Some([p.x, p.y, p.z + 1.0])
    }

    fn set_controller(&mut self, i: usize, controller: ControllerKind) {
        self.sim.set_controller(i, controller);
    }

    fn start_advance(&mut self) {
        self.sim.start_another_cycle();
    }

    fn summary(&self) -> Option<String> {
        Some(super::report::summary(&self.sim.metrics()))
    }

    fn metrics_json(&self) -> Option<String> {
        serde_json::to_string_pretty(&self.sim.metrics()).ok()
    }
}
