//! The renderer's view of the world: mesh prototypes, their instances and polylines.
//!
//! The renderer draws whatever a [`SceneSource`] hands it and knows nothing of
//! rapier, URDF or hydraulics; the face twin (or [`super::DemoFace`]) builds the
//! [`RenderScene`] each frame. World frame: x towards the coal face, y along the
//! face, z up, metres (the URDF convention, see `urdf/README.md`).

use crate::scenario::ControllerKind;

/// The geometry of a mesh prototype, in its own frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// An axis-aligned box centred on the origin.
    Box {
        /// Half the edge lengths along x, y, z.
        half_extents_m: [f32; 3],
    },
    /// A cylinder centred on the origin, its axis along local z (as URDF's).
    Cylinder {
        /// Radius.
        radius_m: f32,
        /// Half the length along z.
        half_length_m: f32,
    },
}

impl ShapeKind {
    /// Half extents of the shape's axis-aligned bounding box in its own frame.
    pub fn half_extents_m(&self) -> [f32; 3] {
        match *self {
            Self::Box { half_extents_m } => half_extents_m,
            Self::Cylinder {
                radius_m,
                half_length_m,
            } => [radius_m, radius_m, half_length_m],
        }
    }
}

/// A mesh prototype: geometry and its base colour (linear 0..1 RGBA as in URDF `<color>`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Geometry.
    pub kind: ShapeKind,
    /// Colour used when an instance has no tint.
    pub rgba: [f32; 4],
}

/// One placed copy of a [`Shape`]. All instances of one shape go into one draw call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Index into [`RenderScene::shapes`].
    pub shape: usize,
    /// Rigid pose (rotation and translation only) of the shape in the world.
    pub world_from_shape: glam::Mat4,
    /// Colour replacing the shape's own, if any.
    pub tint: Option<[f32; 4]>,
    /// The support this solid belongs to (what a click selects), or [`NO_PICK`].
    pub pick_id: u32,
}

/// [`Instance::pick_id`] of solids that belong to no support (pans, ground props).
pub const NO_PICK: u32 = u32::MAX;

/// A polyline in world coordinates (face line, head–tail line, …).
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Vertices, metres; consecutive points are joined.
    pub points_m: Vec<[f32; 3]>,
    /// Colour.
    pub rgba: [f32; 4],
}

/// Everything the renderer draws in one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RenderScene {
    /// Mesh prototypes; their indices must stay the same from frame to frame.
    pub shapes: Vec<Shape>,
    /// Placed solids.
    pub instances: Vec<Instance>,
    /// Polylines.
    pub lines: Vec<Line>,
    /// The ground grid covers the scene's bounding box grown by this margin on each side.
    pub ground_extent_m: f32,
}

impl RenderScene {
    /// Axis-aligned bounds `(min, max)` of all instance origins, or `None` for an empty scene.
    pub fn instance_bounds_m(&self) -> Option<(glam::Vec3, glam::Vec3)> {
        let mut points = self
            .instances
            .iter()
            .map(|i| i.world_from_shape.w_axis.truncate());
        let first = points.next()?;
        Some(points.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
}

/// What the window's panel shows about one support (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct SupportInfo {
    /// Leg (or ram) stroke, m.
    pub stroke_m: f64,
    /// Cap-end (piston side) chamber pressure, Pa.
    pub cap_pressure_pa: f64,
    /// Rod-end chamber pressure, Pa.
    pub rod_pressure_pa: f64,
    /// Valve command, V.
    pub command_v: f64,
    /// The stroke's reference, m.
    pub reference_m: f64,
    /// Reference minus measured stroke, m.
    pub error_m: f64,
    /// Offset of the support from the straight face line (along x), m.
    pub straightness_m: f64,
    /// The higher of its two legs' cap pressures, Pa.
    pub leg_pressure_pa: f64,
    /// Each leg's cap pressure (left, right), Pa.
    pub leg_pressures_pa: [f64; 2],
    /// Which controller drives it.
    pub controller: ControllerKind,
}

/// Where the bases and pans stand against their straight lines (see
/// [`SceneSource::face_line_offsets_m`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FaceLineOffsets {
    /// Each support's place along the face, m.
    pub y_m: Vec<f64>,
    /// Each base's offset from the bases' line, m.
    pub bases_m: Vec<f64>,
    /// Each pan's offset from the pans' line, m.
    pub pans_m: Vec<f64>,
}

/// A world that can be drawn and stepped: the face twin, or [`super::DemoFace`].
pub trait SceneSource {
    /// The scene at the current simulated time.
    fn scene(&mut self) -> &RenderScene;
    /// Advances the simulation by `dt_s` seconds.
    fn step(&mut self, dt_s: f64);
    /// Simulated time, s.
    fn sim_time_s(&self) -> f64;
    /// Number of supports (valid `pick_id`s are `0..support_count()`).
    fn support_count(&self) -> usize;
    /// State of support `i`, `None` if out of range.
    fn support_info(&self, i: usize) -> Option<SupportInfo>;
    /// Each base's and each pan's offset from its least-squares line along the face (towards
    /// the coal), m, with the supports' positions along the face, m; `None` where the source
    /// has no face line.
    fn face_line_offsets_m(&self) -> Option<FaceLineOffsets> {
        None
    }
    /// A point the camera may follow ('F'), e.g. the shearer or the advancing support.
    fn follow_point_m(&self) -> Option<[f32; 3]> {
        None
    }
    /// Switches the controller of support `i`.
    fn set_controller(&mut self, _i: usize, _controller: ControllerKind) {}
    /// Starts an advance sequence along the face.
    fn start_advance(&mut self) {}
    /// A text summary of the results so far (printed when the window closes).
    fn summary(&self) -> Option<String> {
        None
    }
    /// The results so far as JSON (written as `metrics.json` when the window closes).
    fn metrics_json(&self) -> Option<String> {
        None
    }
}
