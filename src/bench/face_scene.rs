//! The straight-face benchmark scene: N supports (base, canopy, leg), N pans and N advancing
//! rams, built from boxes and joints as the engine-neutral scene description specifies.
//!
//! How the description maps onto rapier:
//! * **Floor**: the plane z = 0 as the top face of a fixed slab ([`floor_half_extents_m`],
//!   10 m beyond the face's ends and either side of it, farther than any body gets) with
//!   friction 1.0 and [`CoefficientCombineRule::Multiply`], so a base–floor pair has exactly the
//!   base's µ_i and a pan–floor pair the pan's 0.3. A slab rather than rapier's half-space: a
//!   half-space has an infinite extent, so rapier's contact recycling (keep a pair's contacts
//!   while the relative pose moves less than 5 cm, bounded by translation + rotation × the
//!   shapes' extent) never applied to a floor pair and every base and pan contact was
//!   regenerated every step; its infinite bounding box also paired every canopy with the floor.
//!   With the slab, the free variant at N = 300 steps ≈ 18 % faster, the held ≈ 27 %.
//! * **Leg**: a [`PrismaticJoint`] along z between base and canopy. The leg force
//!   `F = −K(q_leg − q_ref) − C·q̇_leg` is a *force element*: computed from the measured joint
//!   coordinate each step and applied equal and opposite on canopy and base (not a joint motor,
//!   whose implicit spring would depend on solver convergence).
//! * **Ram**: one [`GenericJoint`] between base and pan that locks x, roll, pitch and yaw and
//!   leaves **two** free linear axes, y (the ram stroke) and z (pan heave), so base and pan each
//!   carry their own weight on their own contacts. No intermediate rod body is needed. The ram
//!   force acts along the base's y axis through the pan's centre, on pan and base.
//! * **Chain** (variant free): a [`SphericalJoint`] at the centre of each 20.9 mm end gap, with
//!   no joint limits: as in the reference engines the ±3° yaw limit comes from the pan ends
//!   touching (pan–pan contacts stay enabled). The joint has the compliance of the MuJoCo
//!   build's `connect` (solref 0.004 s, damping ratio 1, i.e. a 1/(2π·0.004 s) ≈ 40 Hz,
//!   critically damped constraint, [`CHAIN_SOFTNESS`]). With rapier's default joint (10⁶ Hz,
//!   rigid) the under-converged chain solve leaks friction: pans under a 3 kN pull, well below
//!   their 4.4 kN breakaway, crept ~0.5 mm/s (still ~0.1 mm/s at 4 substeps).
//! * **Held** (variant held): the pans are welded to the world. By default ([`PanHold::FixedBody`])
//!   each pan is a fixed body at its starting pose: that *is* a rigid weld; it gives the joint's
//!   base travel within 0.05 mm at about half the cost of the whole step. [`PanHold::WeldJoint`] builds the
//!   literal weld, a [`FixedJoint`] to a collider-less fixed anchor per pan (not to the floor
//!   body: the narrow phase looks up the joints between the two bodies of every floor contact
//!   pair, and N joints on the floor body would make each step O(N²)).
//! * **Same-unit filter**: contacts between jointed bodies are switched off on the joints, and
//!   every collider of unit i is in collision group `i mod 32` and filters that group out, so
//!   base, canopy and pan of one unit never collide. Units sharing a group are ≥ 48 m apart and
//!   cannot touch.
//!
//! The scene is built in a frame shifted along x to the middle of the face (rapier is f32;
//! this halves the largest coordinate). Reported positions are in the description's frame.

use std::path::PathBuf;
use std::str::FromStr;
use std::time::Instant;

use rapier3d::prelude::*;

use super::hydraulics::{ram_reference_m, RamCylinder, RamCylinderParams, RamPi};
use super::report::{straightness_m, FaceBenchReport};
use super::settings::{face_integration_parameters, FACE_DT_S};
use super::{load_or_draw_friction, BenchError};

/// Support pitch along the face, m.
pub const PITCH_M: f64 = 1.5;
/// Base box (x, y, z), m, and mass, kg.
const BASE_SIZE_M: [f32; 3] = [1.4, 2.5, 0.3];
const BASE_MASS_KG: f32 = 12_000.0;
/// Canopy box, m, and mass, kg; its centre is 1.5 m above the floor.
const CANOPY_SIZE_M: [f32; 3] = [1.4, 2.5, 0.2];
const CANOPY_MASS_KG: f32 = 3_000.0;
const CANOPY_Z_M: f32 = 1.5;
/// Pan box: 1.5 m pitch minus a 20.9 mm end gap (0.4·sin 3°), m, and mass, kg.
const PAN_SIZE_M: [f32; 3] = [1.479, 0.8, 0.3];
const PAN_MASS_KG: f32 = 1_500.0;
const PAN_Y_M: f32 = 2.45;
const PAN_FRICTION: f32 = 0.3;
/// Chain ball joints sit at the middle of the end gap, pan-local x = ±0.75 m.
const CHAIN_ANCHOR_X_M: f32 = 0.75;
/// Compliance of the conveyor-chain ball joints: MuJoCo `solref = (0.004 s, 1)` as rapier
/// spring coefficients, natural frequency `1/(2π·τ)` Hz and damping ratio 1.
pub const CHAIN_SOFTNESS: SpringCoefficients<f32> = SpringCoefficients {
    natural_frequency: 1.0 / (2.0 * std::f32::consts::PI * 0.004),
    damping_ratio: 1.0,
};
/// Leg stiffness K and damping C of the two legs together, N/m and N·s/m.
const LEG_STIFFNESS_N_PER_M: f64 = 2.0 * 2.2e7;
const LEG_DAMPING_N_S_PER_M: f64 = 2.0 * 1.1e5;
/// Roof load on the canopy, N (lower-advance: the canopy is passive).
const ROOF_LOAD_N: f64 = 0.0;
/// Constant ram force of mode const, N (below the pans' ~4.4 kN breakaway).
const CONST_RAM_FORCE_N: f64 = -3_000.0;
const GRAVITY_M_PER_S2: f64 = 9.81;

/// How the pans are held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FaceVariant {
    /// Pans chained to each other by ball joints, free on the floor: the rams drag them back.
    Free,
    /// Pans welded to the world: the rams pull the bases forward.
    Held,
}

/// What drives the rams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RamMode {
    /// Valve-controlled cylinder with the PI position loop.
    Hyd,
    /// A constant −3 kN on every ram.
    Const,
}

impl FromStr for FaceVariant {
    type Err = BenchError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "free" => Ok(Self::Free),
            "held" => Ok(Self::Held),
            other => Err(BenchError::InvalidConfig(format!(
                "variant `{other}`: expected free or held"
            ))),
        }
    }
}

impl FromStr for RamMode {
    type Err = BenchError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "hyd" => Ok(Self::Hyd),
            "const" => Ok(Self::Const),
            other => Err(BenchError::InvalidConfig(format!(
                "mode `{other}`: expected hyd or const"
            ))),
        }
    }
}

impl FaceVariant {
    /// The name used on the command line and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Free => "free",
            Self::Held => "held",
        }
    }
}

impl RamMode {
    /// The name used on the command line and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hyd => "hyd",
            Self::Const => "const",
        }
    }

    /// The description's run length: 7 s for hyd (6 s ramp + 1 s hold), 2 s for const.
    pub fn default_sim_seconds(self) -> f64 {
        match self {
            Self::Hyd => 7.0,
            Self::Const => 2.0,
        }
    }
}

/// How the pans of variant held are welded to the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PanHold {
    /// Each pan is a fixed body: a perfectly rigid weld.
    #[default]
    FixedBody,
    /// Each pan is dynamic and welded by a [`FixedJoint`] to its own fixed anchor body.
    WeldJoint,
}

/// Everything a face benchmark run needs.
#[derive(Debug, Clone)]
pub struct FaceBenchConfig {
    /// Number of supports N.
    pub supports: usize,
    /// Held or free pans.
    pub variant: FaceVariant,
    /// Hydraulic PI or constant ram force.
    pub mode: RamMode,
    /// Simulated time, s.
    pub sim_seconds: f64,
    /// Directory holding `friction_N{N}.txt`; a missing file for N means a seeded draw.
    pub friction_dir: PathBuf,
    /// Seed of the friction draw when no file exists for N.
    pub friction_seed: u64,
    /// How held pans are welded to the world (ignored by variant free).
    pub pan_hold: PanHold,
    /// Cylinder parameters (the benchmark's by default).
    pub cylinder: RamCylinderParams,
    /// Physics step, s (the description's 1 ms by default).
    pub physics_dt_s: f64,
    /// Hydraulic + PI sub-steps per physics step (1 by default). With `k > 1` the loop is
    /// multi-rate: the cylinder and PI advance `k` times at `physics_dt_s / k` inside each
    /// physics step and the ram gets the mean of their forces (see [`run_face_bench`]).
    /// Physics at 2 ms with 2 hydraulic sub-steps no longer agrees with the reference
    /// (straightness ~1.5 mm instead of 0.3 mm: the stick–slip of the bases against the
    /// cylinder's stiffness needs the 1 ms coupling), so the default stays single-rate.
    pub hydraulic_substeps: u32,
    /// Rapier parameters; their `dt` is replaced by `physics_dt_s`.
    pub integration_parameters: IntegrationParameters,
    /// Let rapier put resting bodies to sleep (off by default: timings then cover every body).
    pub allow_sleep: bool,
}

impl FaceBenchConfig {
    /// The description's run: dt = 1 ms, default run length for the mode, seed 0.
    pub fn new(
        supports: usize,
        variant: FaceVariant,
        mode: RamMode,
        friction_dir: impl Into<PathBuf>,
    ) -> Self {
        Self {
            supports,
            variant,
            mode,
            sim_seconds: mode.default_sim_seconds(),
            friction_dir: friction_dir.into(),
            friction_seed: 0,
            pan_hold: PanHold::default(),
            cylinder: RamCylinderParams::default(),
            physics_dt_s: FACE_DT_S,
            hydraulic_substeps: 1,
            integration_parameters: face_integration_parameters(FACE_DT_S),
            allow_sleep: false,
        }
    }
}

/// The rapier handles of one support unit.
#[derive(Debug, Clone, Copy)]
struct UnitBodies {
    base: RigidBodyHandle,
    canopy: RigidBodyHandle,
    pan: RigidBodyHandle,
}

/// The built scene: the world and what the step loop needs to reach into it.
struct FaceScene {
    world: PhysicsWorld,
    units: Vec<UnitBodies>,
    /// x of unit 0 in the simulation frame, m (simulation x = description x + this).
    x_shift_m: f64,
}

/// A joint coordinate along a base-fixed axis and its rate.
#[derive(Debug, Clone, Copy)]
struct AxisState {
    /// Coordinate, m.
    q_m: f64,
    /// Rate, m/s.
    v_m_per_s: f64,
    /// The axis in world coordinates.
    axis: Vector,
    /// The follower body's centre, world, where the force acts.
    point: Vector,
}

/// `q = (c₂ − a₁)·n`, `q̇ = (v₂ − v_{a₁})·n + (c₂ − a₁)·(ω₁ × n)`: the coordinate of body 2's centre
/// `c₂` along the base-fixed axis `n` from the base-fixed anchor `a₁`.
fn axis_state(
    base: &RigidBody,
    follower: &RigidBody,
    anchor_local: Vector,
    axis_local: Vector,
) -> AxisState {
    let pose = base.position();
    let anchor = pose.transform_point(anchor_local);
    let axis = pose.transform_vector(axis_local);
    let point = follower.translation();
    let offset = point - anchor;
    let rel_vel = follower.linvel() - base.velocity_at_point(anchor);
    let rate = rel_vel.dot(axis) + offset.dot(base.angvel().cross(axis));
    AxisState {
        q_m: f64::from(offset.dot(axis)),
        v_m_per_s: f64::from(rate),
        axis,
        point,
    }
}

fn unit_groups(unit: usize) -> InteractionGroups {
    let own = Group::from_bits_truncate(1u32 << (unit % 32));
    InteractionGroups::new(own, Group::ALL.difference(own), InteractionTestMode::And)
}

fn cuboid(size_m: [f32; 3]) -> ColliderBuilder {
    ColliderBuilder::cuboid(size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0).restitution(0.0)
}

fn build_scene(cfg: &FaceBenchConfig, friction: &[f64]) -> FaceScene {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -GRAVITY_M_PER_S2 as f32);
    world.integration_parameters = IntegrationParameters {
        dt: cfg.physics_dt_s as f32,
        ..cfg.integration_parameters
    };

    let floor = world.insert_body(RigidBodyBuilder::fixed());
    let [half_x, half_y, half_z] = floor_half_extents_m(cfg.supports);
    world.colliders.insert_with_parent(
        ColliderBuilder::new(SharedShape::cuboid(half_x, half_y, half_z))
            .translation(Vector::new(0.0, 0.0, -half_z))
            .friction(1.0)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0),
        floor,
        &mut world.bodies,
    );

    let x_shift_m = -PITCH_M * (cfg.supports.saturating_sub(1)) as f64 / 2.0;
    let body = |x: f32, y: f32, z: f32| {
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(x, y, z))
            .can_sleep(cfg.allow_sleep)
    };
    let mut units = Vec::with_capacity(cfg.supports);
    for (i, &mu) in friction.iter().enumerate() {
        let x = (PITCH_M * i as f64 + x_shift_m) as f32;
        let groups = unit_groups(i);
        let (base, _) = world.insert(
            body(x, 0.0, BASE_SIZE_M[2] / 2.0),
            cuboid(BASE_SIZE_M)
                .mass(BASE_MASS_KG)
                .friction(mu as f32)
                .collision_groups(groups),
        );
        let (canopy, _) = world.insert(
            body(x, 0.0, CANOPY_Z_M),
            cuboid(CANOPY_SIZE_M)
                .mass(CANOPY_MASS_KG)
                .collision_groups(groups),
        );
        let pan_centre = Vector::new(x, PAN_Y_M, PAN_SIZE_M[2] / 2.0);
        let held = cfg.variant == FaceVariant::Held;
        let pan_body = if held && cfg.pan_hold == PanHold::FixedBody {
            RigidBodyBuilder::fixed().translation(pan_centre)
        } else {
            body(pan_centre.x, pan_centre.y, pan_centre.z)
        };
        let (pan, _) = world.insert(
            pan_body,
            cuboid(PAN_SIZE_M)
                .mass(PAN_MASS_KG)
                .friction(PAN_FRICTION)
                .collision_groups(groups),
        );
        let leg = PrismaticJointBuilder::new(Vector::Z)
            .local_anchor1(leg_anchor())
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false);
        world.impulse_joints.insert(base, canopy, leg, true);
        let ram = GenericJointBuilder::new(
            JointAxesMask::LIN_X
                | JointAxesMask::ANG_X
                | JointAxesMask::ANG_Y
                | JointAxesMask::ANG_Z,
        )
        .local_anchor1(ram_anchor())
        .local_anchor2(Vector::ZERO)
        .contacts_enabled(false);
        world.impulse_joints.insert(base, pan, ram, true);
        if held && cfg.pan_hold == PanHold::WeldJoint {
            let anchor = world.insert_body(RigidBodyBuilder::fixed().translation(pan_centre));
            world
                .impulse_joints
                .insert(anchor, pan, FixedJointBuilder::new(), true);
        }
        units.push(UnitBodies { base, canopy, pan });
    }
    if cfg.variant == FaceVariant::Free {
        for pair in units.windows(2) {
            let chain = SphericalJointBuilder::new()
                .local_anchor1(Vector::new(CHAIN_ANCHOR_X_M, 0.0, 0.0))
                .local_anchor2(Vector::new(-CHAIN_ANCHOR_X_M, 0.0, 0.0))
                .softness(CHAIN_SOFTNESS);
            world
                .impulse_joints
                .insert(pair[0].pan, pair[1].pan, chain, true);
        }
    }
    FaceScene {
        world,
        units,
        x_shift_m,
    }
}

/// Half extents (x, y, z) of the floor slab under a face of `supports` units, m: 10 m beyond the
/// end units along the face, ±10 m across it (bases and pans stay within −1.3…2.9 m), 1 m thick.
fn floor_half_extents_m(supports: usize) -> [f32; 3] {
    [(PITCH_M * supports as f64 / 2.0 + 10.0) as f32, 10.0, 0.5]
}

/// Leg anchor on the base: the canopy centre at q_leg = 0, base-local.
fn leg_anchor() -> Vector {
    Vector::new(0.0, 0.0, CANOPY_Z_M - BASE_SIZE_M[2] / 2.0)
}

/// Ram anchor on the base: the pan centre at q_ram = 0, base-local.
fn ram_anchor() -> Vector {
    Vector::new(0.0, PAN_Y_M, 0.0)
}

/// Per-unit controller and cylinder state.
#[derive(Debug, Clone, Copy)]
struct UnitDrive {
    cylinder: RamCylinder,
    pi: RamPi,
}

/// Measures legs and rams, runs PI + cylinder, and sets this step's forces on every body.
///
/// Leg: `F_leg = −K(q_leg − q_ref) − C·q̇_leg`, `q_ref = (m_c·g + roof)/K`, on canopy (+) and base
/// (−). Ram: `e = r(t) − q`, `u = PI(e)`, `F = A1·P1 − A2·P2` on pan (+y_base) and base (−), then
/// the pressures advance one explicit-Euler step with u, q and v. With `k` hydraulic sub-steps of
/// `h = dt/k`, sub-step `j` uses `t + j·h` and the extrapolated `q + j·h·v`, and the ram force is
/// the mean of the `k` forces.
fn actuate(scene: &mut FaceScene, drives: &mut [UnitDrive], cfg: &FaceBenchConfig, time_s: f64) {
    let substeps = cfg.hydraulic_substeps.max(1);
    let hyd_dt_s = cfg.physics_dt_s / f64::from(substeps);
    let leg_ref_m =
        (f64::from(CANOPY_MASS_KG) * GRAVITY_M_PER_S2 + ROOF_LOAD_N) / LEG_STIFFNESS_N_PER_M;
    let bodies = &mut scene.world.bodies;
    for (unit, drive) in scene.units.iter().zip(drives.iter_mut()) {
        let base = &bodies[unit.base];
        let leg = axis_state(base, &bodies[unit.canopy], leg_anchor(), Vector::Z);
        let ram = axis_state(base, &bodies[unit.pan], ram_anchor(), Vector::Y);
        let leg_force_n =
            -LEG_STIFFNESS_N_PER_M * (leg.q_m - leg_ref_m) - LEG_DAMPING_N_S_PER_M * leg.v_m_per_s;
        let ram_force_n = match cfg.mode {
            RamMode::Const => CONST_RAM_FORCE_N,
            RamMode::Hyd => {
                let mut force_sum_n = 0.0;
                for j in 0..substeps {
                    let lead_s = f64::from(j) * hyd_dt_s;
                    let q_m = ram.q_m + lead_s * ram.v_m_per_s;
                    let valve = drive
                        .pi
                        .update(ram_reference_m(time_s + lead_s) - q_m, hyd_dt_s);
                    force_sum_n += drive.cylinder.force_n(&cfg.cylinder);
                    drive
                        .cylinder
                        .step(&cfg.cylinder, valve, q_m, ram.v_m_per_s, hyd_dt_s);
                }
                force_sum_n / f64::from(substeps)
            }
        };
        let leg_force = leg.axis * leg_force_n as f32;
        let ram_force = ram.axis * ram_force_n as f32;
        let canopy = &mut bodies[unit.canopy];
        canopy.reset_forces(false);
        canopy.add_force(leg_force, true);
        let pan = &mut bodies[unit.pan];
        pan.reset_forces(false);
        pan.add_force(ram_force, true);
        let base = &mut bodies[unit.base];
        base.reset_forces(false);
        base.reset_torques(false);
        base.add_force_at_point(-leg_force, leg.point, true);
        base.add_force_at_point(-ram_force, ram.point, true);
    }
}

/// Builds the face described by `cfg`, runs it for `cfg.sim_seconds` and reports timing and the
/// face's geometry.
///
/// Each step: measure (leg and ram coordinates from the bodies) → control (PI) → actuate (leg and
/// ram forces, pressure update) → integrate (one rapier step, timed alone as `physics_seconds`).
pub fn run_face_bench(cfg: &FaceBenchConfig) -> Result<FaceBenchReport, BenchError> {
    if cfg.supports == 0 {
        return Err(BenchError::InvalidConfig(
            "supports must be at least 1".into(),
        ));
    }
    let dt_s = cfg.physics_dt_s;
    if !(dt_s > 0.0 && cfg.sim_seconds.is_finite() && cfg.sim_seconds >= 0.0) {
        return Err(BenchError::InvalidConfig(format!(
            "need dt > 0 and a finite sim_seconds ≥ 0 (dt = {dt_s} s, sim_seconds = {})",
            cfg.sim_seconds
        )));
    }
    let (friction, friction_source) =
        load_or_draw_friction(&cfg.friction_dir, cfg.supports, cfg.friction_seed)?;
    let mut scene = build_scene(cfg, &friction);
    let start = face_positions(&scene);
    let mut drives = vec![
        UnitDrive {
            cylinder: RamCylinder::new(&cfg.cylinder),
            pi: RamPi::default(),
        };
        cfg.supports
    ];
    let steps = (cfg.sim_seconds / dt_s).round() as u64;
    let mut physics_seconds = 0.0;
    let loop_start = Instant::now();
    for step in 0..steps {
        actuate(&mut scene, &mut drives, cfg, step as f64 * dt_s);
        let step_start = Instant::now();
        scene.world.step();
        physics_seconds += step_start.elapsed().as_secs_f64();
    }
    let wall_seconds = loop_start.elapsed().as_secs_f64();
    let end = face_positions(&scene);
    if !end.iter().flatten().all(|p| p.is_finite()) {
        return Err(BenchError::Diverged {
            time_s: steps as f64 * dt_s,
        });
    }
    Ok(FaceBenchReport::from_run(
        cfg,
        friction_source,
        steps,
        wall_seconds,
        physics_seconds,
        &start,
        &end,
        scene.x_shift_m,
    ))
}

/// Base and pan centres of every unit, `[base, pan]`, simulation frame, m.
fn face_positions(scene: &FaceScene) -> Vec<[Vector; 2]> {
    scene
        .units
        .iter()
        .map(|u| {
            [
                scene.world.bodies[u.base].translation(),
                scene.world.bodies[u.pan].translation(),
            ]
        })
        .collect()
}

/// Straightness of base centres in the description's frame, m (see [`straightness_m`]).
pub(crate) fn base_straightness_m(end: &[[Vector; 2]], x_shift_m: f64) -> f64 {
    let points: Vec<(f64, f64)> = end
        .iter()
        .map(|p| (f64::from(p[0].x) - x_shift_m, f64::from(p[0].y)))
        .collect();
    straightness_m(&points)
}
