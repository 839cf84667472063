//! Building the face in rapier: a floor and a roof, N shield supports and N line pans from
//! their URDFs, the pans chained with yaw-limited joints, each push bar pinned to its pan with
//! the pan's heave and yaw left free.
//!
//! World frame: x towards the coal face (the advance direction), y along the face, z up — the
//! URDFs' own frames. Support i stands at y_i = 1.5·(i − (N − 1)/2): the face is centred on
//! the origin, so f32 positions keep ≈ 10 µm resolution even on a 300-support (450 m) face.
//! Every support starts set with its ram extended by one step plus its reserve (the conveyor
//! was pushed).

use super::config::FaceScenario;
use super::floor::FloorProfile;
use super::soft_floor::SoftFloor;
use crate::twin::{instantiate, load_model, Instanced, TwinError};
use rapier3d::prelude::*;

/// Centre pitch of the supports along the face [m].
pub const PITCH_M: f64 = 1.5;
/// Pan origin ahead of the base origin with the ram retracted [m] (`urdf/README.md`).
pub const PAN_OFFSET_M: f64 = 1.86;
/// Yaw range of the pan about its push-bar pin [rad].
const PUSH_PIN_YAW_LIMIT_RAD: f32 = 0.1;
/// Half-length of a pan: its chain connectors sit at its ends [m].
const PAN_HALF_LENGTH_M: f32 = 0.75;
/// Height of the pan-to-pan connectors [m].
const PAN_CONNECTOR_Z_M: f32 = 0.15;
/// Yaw freedom between adjacent pans [rad] (±3°, what the dogbone pockets allow).
pub const PAN_YAW_LIMIT_RAD: f32 = 3.0 * std::f32::consts::PI / 180.0;
/// Pitch and roll freedom between adjacent pans [rad].
const PAN_TILT_LIMIT_RAD: f32 = 1.0 * std::f32::consts::PI / 180.0;

/// A prismatic joint seen as a cylinder's stroke: body 2 slides along body 1's local axis.
#[derive(Debug, Clone, Copy)]
pub struct Stroke {
    /// Barrel side.
    pub body1: RigidBodyHandle,
    /// Rod side.
    pub body2: RigidBodyHandle,
    /// Joint frame in body 1 (its x axis is the slide axis).
    pub frame1: Pose,
    /// Joint frame in body 2.
    pub frame2: Pose,
}

/// The stroke coordinate and what applying a force needs.
#[derive(Debug, Clone, Copy)]
pub struct StrokeState {
    /// Joint coordinate q [m] (0 at the URDF reference pose).
    pub q_m: f64,
    /// q̇ [m/s].
    pub v_m_s: f64,
    /// Slide axis, world.
    pub axis: Vector,
    /// Where body 2's joint frame is, world.
    pub point: Vector,
}

impl Stroke {
    /// q = (p2 − p1)·n with p_k the joint frame origins and n body 1's slide axis;
    /// q̇ = (v2(p2) − v1(p2))·n.
    pub fn state(&self, bodies: &RigidBodySet) -> StrokeState {
        let (b1, b2) = (&bodies[self.body1], &bodies[self.body2]);
        let p1 = b1.position().transform_point(self.frame1.translation);
        let p2 = b2.position().transform_point(self.frame2.translation);
        let axis = b1
            .position()
            .transform_vector(self.frame1.rotation * Vector::X);
        let rel = b2.velocity_at_point(p2) - b1.velocity_at_point(p2);
        StrokeState {
            q_m: f64::from((p2 - p1).dot(axis)),
            v_m_s: f64::from(rel.dot(axis)),
            axis,
            point: p2,
        }
    }

    /// Apply `force_n` extending the stroke: +F·n on body 2 and −F·n on body 1, both at body 2's
    /// joint point (equal and opposite, no net torque from the pair).
    pub fn apply(&self, bodies: &mut RigidBodySet, s: &StrokeState, force_n: f64) {
        let f = s.axis * force_n as f32;
        bodies[self.body2].add_force_at_point(f, s.point, true);
        bodies[self.body1].add_force_at_point(-f, s.point, true);
    }
}

/// The handles of one support and its pan.
#[derive(Debug, Clone)]
pub struct SupportBodies {
    /// Every body of the support, then of its pan.
    pub all: Vec<RigidBodyHandle>,
    /// Base.
    pub base: RigidBodyHandle,
    /// Canopy.
    pub canopy: RigidBodyHandle,
    /// Pan.
    pub pan: RigidBodyHandle,
    /// The advancing ("moving") cylinder.
    pub ram: Stroke,
    /// The two legs.
    pub legs: [Stroke; 2],
    /// URDF link name of each body in `all` (pan links prefixed "pan/").
    pub names: Vec<String>,
    /// y of the support along the face [m].
    pub y_m: f64,
    /// The base's static-friction grip on the floor (see [`FaceWorld::set_grip`]).
    pub grip: ImpulseJointHandle,
}

/// One of the conveyor's drive frames at a gate end: a kinematic body moved with the snake.
#[derive(Debug, Clone, Copy)]
pub struct DriveFrame {
    /// The body.
    pub body: RigidBodyHandle,
    /// Its y along the face [m].
    pub y_m: f64,
    /// Its x as built (towards the coal) [m].
    pub x0_m: f64,
}

/// The built face.
pub struct FaceWorld {
    /// The rapier world.
    pub world: PhysicsWorld,
    /// One entry per support.
    pub supports: Vec<SupportBodies>,
    /// The conveyor's drive frames at the two gate ends (kinematic, advanced with the snake),
    /// each with its y along the face and its starting x [m].
    pub drive_frames: [DriveFrame; 2],
    /// Mass of one support, the sum of its URDF links' masses (its pan not included) [kg].
    pub support_mass_kg: f64,
    /// Mass of one line pan, the sum of its URDF links' masses [kg].
    pub pan_mass_kg: f64,
    /// Load on each leg (left, right) at rest before the support is set, from the URDF's
    /// masses and geometry (see [`super::statics`]) [N].
    pub leg_static_load_n: [f64; 2],
    /// A body that was simulated has been frozen since the last step (see [`FaceWorld::step`]).
    frozen_since_step: bool,
    /// The roof above each support, where the roof moves (else one fixed plane, none here).
    pub roof: Vec<RoofSlab>,
    /// The floor the face stands on.
    pub floor: FloorProfile,
    /// The soft floor under the bases, support i's base its base i (none: a rigid floor).
    pub soft_floor: Option<SoftFloor>,
}

/// The roof above one support: a kinematic slab [`FaceWorld::lower_roof`] moves down.
#[derive(Debug, Clone, Copy)]
pub struct RoofSlab {
    /// The body.
    pub body: RigidBodyHandle,
    /// How far it has been lowered [m].
    pub lowered_m: f64,
    /// Its centre's height as built [m].
    z0_m: f64,
}

/// The roof slab's half extents along x (the advance: it covers 30 cycles of a 0.6 m step
/// either way of the face line) and z [m]; along y it is half the pitch.
const ROOF_SLAB_HALF_X_M: f64 = 20.0;
const ROOF_SLAB_HALF_Z_M: f64 = 0.25;
/// The roof moves in steps of at least this much [m]: f32 at 1.5 m resolves 0.12 µm, and a
/// face's 1–100 mm/h is nanometres per physics step.
const ROOF_STEP_M: f64 = 1e-6;

/// Rapier settings for the face: friction solved in the biased pass too (without it resting
/// boxes creep under the soft-contact penetration recovery — see [`crate::bench`] settings),
/// `solver_iterations` substeps, no CCD (nothing moves fast).
pub fn integration_parameters(dt_s: f64, solver_iterations: usize) -> IntegrationParameters {
    IntegrationParameters {
        dt: dt_s as f32,
        friction_in_bias_pass: true,
        num_solver_iterations: solver_iterations,
        num_internal_pgs_iterations: 2,
        max_ccd_substeps: 0,
        ..IntegrationParameters::default()
    }
}

fn stroke(
    inst: &Instanced,
    joints: &ImpulseJointSet,
    name: &str,
    urdf: &str,
) -> Result<Stroke, TwinError> {
    let h = inst.joints.get(name).ok_or_else(|| {
        TwinError::invalid(
            std::path::Path::new(urdf),
            format!("joint '{name}'"),
            "is missing (the face drives it)",
        )
    })?;
    let j = joints.get(*h).ok_or_else(|| {
        TwinError::invalid(
            std::path::Path::new(urdf),
            format!("joint '{name}'"),
            "was not instanced",
        )
    })?;
    Ok(Stroke {
        body1: j.body1(),
        body2: j.body2(),
        frame1: j.data.local_frame1,
        frame2: j.data.local_frame2,
    })
}

fn link(inst: &Instanced, name: &str, urdf: &str) -> Result<RigidBodyHandle, TwinError> {
    inst.links.get(name).copied().ok_or_else(|| {
        TwinError::invalid(
            std::path::Path::new(urdf),
            format!("link '{name}'"),
            "is missing (the face needs it)",
        )
    })
}

/// A joint holding the base where it stands in the floor plane (x, y and yaw locked; heave,
/// roll and pitch free, so the contacts still carry the load).
fn grip_joint(base: &RigidBody) -> GenericJoint {
    GenericJointBuilder::new(JointAxesMask::LIN_X | JointAxesMask::LIN_Y | JointAxesMask::ANG_Z)
        .local_frame1(*base.position())
        .local_frame2(Pose::IDENTITY)
        .contacts_enabled(true)
        .build()
}

/// The legs' prismatic joints in the support's URDF (left, right).
pub const LEG_JOINTS: [&str; 2] = ["leg_left", "leg_right"];

/// The support links that keep their contacts (see [`build`]).
pub const CONTACT_LINKS: [&str; 2] = ["base", "canopy"];

/// The two URDF models of a face and their file names for messages.
struct Models {
    support: crate::twin::UrdfModel,
    pan: crate::twin::UrdfModel,
    support_file: String,
    pan_file: String,
}

/// Build the face with base friction `friction[i]` under support i.
pub fn build(cfg: &FaceScenario, friction: &[f64]) -> Result<FaceWorld, TwinError> {
    let models = Models {
        support: load_model(&cfg.support_urdf)?,
        pan: load_model(&cfg.pan_urdf)?,
        support_file: cfg.support_urdf.display().to_string(),
        pan_file: cfg.pan_urdf.display().to_string(),
    };
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters = integration_parameters(cfg.physics_dt_s, 4);
    let flat = cfg.floor_profile.is_flat();
    // a roof that moves, or follows an uneven floor, is one slab per support
    let slab_roof = cfg.roof_convergence_m_s > 0.0 || cfg.roof_weighting.is_some() || !flat;
    let floor = if flat {
        add_floor_and_roof(&mut world, cfg, !slab_roof)
    } else {
        add_height_field(&mut world, cfg)
    };
    let n = cfg.supports;
    // the ram starts extended by one step plus its reserve (the conveyor was pushed)
    let step = (cfg.advance.step_m + cfg.advance.ram_reserve_m) as f32;
    let supports = (0..n)
        .map(|i| build_support(&mut world, cfg, &models, i, friction[i], step))
        .collect::<Result<Vec<_>, _>>()?;
    let drive_frames = chain_conveyor(&mut world, cfg, &supports, step);
    let soft_floor = match cfg.soft_floor {
        None => None,
        Some(config) => {
            let mut soft = SoftFloor::new(config, vec![floor]);
            for s in &supports {
                let handles = world.bodies[s.base].colliders().to_vec();
                // base i is support i's
                if soft
                    .add_base(&mut world.colliders, s.base, &handles)
                    .is_none()
                {
                    return Err(TwinError::invalid(
                        &cfg.support_urdf,
                        "link 'base'",
                        "has no collision geometry to stand on a soft floor",
                    ));
                }
            }
            Some(soft)
        }
    };
    let roof = if slab_roof {
        supports
            .iter()
            .map(|s| add_roof_slab(&mut world, cfg, s.y_m))
            .collect()
    } else {
        Vec::new()
    };
    Ok(FaceWorld {
        roof,
        floor: cfg.floor_profile.clone(),
        world,
        supports,
        drive_frames,
        support_mass_kg: models.support.total_mass_kg(),
        pan_mass_kg: models.pan.total_mass_kg(),
        leg_static_load_n: super::statics::leg_static_loads_n(&models.support, LEG_JOINTS)?,
        frozen_since_step: false,
        soft_floor,
    })
}

/// The floor (μ = 1; each base's own friction multiplies it) and, for a still roof, the roof
/// half-space; the floor's collider.
fn add_floor_and_roof(
    world: &mut PhysicsWorld,
    cfg: &FaceScenario,
    still_roof: bool,
) -> ColliderHandle {
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let roof = (
        -Vector::Z,
        cfg.roof_height_m as f32,
        cfg.roof_friction as f32,
    );
    let mut floor = None;
    for (normal, z, mu) in [(Vector::Z, 0.0, 1.0), roof]
        .into_iter()
        .take(if still_roof { 2 } else { 1 })
    {
        let h = world.colliders.insert_with_parent(
            ColliderBuilder::new(SharedShape::halfspace(normal))
                .translation(Vector::new(0.0, 0.0, z))
                .friction(mu)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0),
            ground,
            &mut world.bodies,
        );
        floor.get_or_insert(h);
    }
    floor.unwrap_or_else(ColliderHandle::invalid)
}

/// The x range the floor's height field covers [m] (30 cycles of a 0.6 m step and more
/// either way of the face line) and its cell size [m].
const FLOOR_X_RANGE_M: (f64, f64) = (-20.0, 40.0);
const FLOOR_CELL_M: f64 = 0.5;

/// An uneven floor: a rapier height field over the face (μ = 1; each base's own friction
/// multiplies it). Rapier's height field lies in its local x–z plane with heights along y;
/// turned +90° about x, local y is world z and local z is world −y. Its collider.
fn add_height_field(world: &mut PhysicsWorld, cfg: &FaceScenario) -> ColliderHandle {
    let half_face_m = 0.5 * PITCH_M * cfg.supports as f64 + 10.0;
    let (x0, x1) = FLOOR_X_RANGE_M;
    let nx = ((x1 - x0) / FLOOR_CELL_M).ceil() as usize + 1;
    let ny = ((2.0 * half_face_m) / FLOOR_CELL_M).ceil() as usize + 1;
    let (size_x, size_y) = (
        (nx - 1) as f64 * FLOOR_CELL_M,
        (ny - 1) as f64 * FLOOR_CELL_M,
    );
    let (cx, cy) = (x0 + 0.5 * size_x, 0.0);
    // row i runs along local z (world y = cy + size_y/2 − i·cell), column j along x
    let mut heights = rapier3d::parry::utils::Array2::repeat(ny, nx, 0.0f32);
    for i in 0..ny {
        for j in 0..nx {
            let x = cx - 0.5 * size_x + j as f64 * FLOOR_CELL_M;
            let y = cy + 0.5 * size_y - i as f64 * FLOOR_CELL_M;
            heights[(i, j)] = cfg.floor_profile.height_m(x, y) as f32;
        }
    }
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    world.colliders.insert_with_parent(
        // internal edges fixed: a base sliding across the cells' triangle edges otherwise
        // catches on them
        ColliderBuilder::new(SharedShape::heightfield_with_flags(
            heights,
            Vector::new(size_x as f32, 1.0, size_y as f32),
            rapier3d::parry::shape::HeightFieldFlags::FIX_INTERNAL_EDGES,
        ))
        .position(Pose::from_parts(
            Vector::new(cx as f32, cy as f32, 0.0),
            glam::Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
        ))
        .friction(1.0)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .restitution(0.0),
        ground,
        &mut world.bodies,
    )
}

/// Where a support at y is built: its root at the floor under x = 0, turned to the floor's
/// normal there, raised so that no point of its footprint (x in [−1.6, 1.6] m) is below the
/// floor.
fn support_root(f: &FloorProfile, x_m: f64, y_m: f64) -> Pose {
    if f.is_flat() {
        return Pose::from_translation(Vector::new(x_m as f32, y_m as f32, 0.0));
    }
    let n = f.normal(x_m, y_m);
    let (h0, slope_x) = (f.height_m(x_m, y_m), -n[0] / n[2]);
    let lift = [-1.6, -0.8, 0.8, 1.6]
        .iter()
        .map(|dx| f.height_m(x_m + dx, y_m) - (h0 + slope_x * dx))
        .fold(0.0, f64::max);
    Pose::from_parts(
        Vector::new(x_m as f32, y_m as f32, (h0 + lift) as f32),
        glam::Quat::from_rotation_arc(
            Vector::Z,
            Vector::new(n[0] as f32, n[1] as f32, n[2] as f32),
        ),
    )
}

/// The roof above the support at `y_m`: a kinematic slab one pitch wide whose underside is
/// the roof: the seam height (and its variation) above the floor at the support, turned as the
/// floor is there.
fn add_roof_slab(world: &mut PhysicsWorld, cfg: &FaceScenario, y_m: f64) -> RoofSlab {
    let f = &cfg.floor_profile;
    let under = support_root(&cfg.floor_profile, 0.0, y_m);
    let up = under.rotation * Vector::Z;
    let seam_m = cfg.roof_height_m + f.seam_offset_m(y_m);
    let centre = f.height_m(0.0, y_m) as f32 + (seam_m + ROOF_SLAB_HALF_Z_M) as f32 * up.z;
    let z0_m = f64::from(centre);
    let body = world.insert_body(
        RigidBodyBuilder::kinematic_position_based()
            .translation(Vector::new(
                (seam_m + ROOF_SLAB_HALF_Z_M) as f32 * up.x,
                y_m as f32 + (seam_m + ROOF_SLAB_HALF_Z_M) as f32 * up.y,
                z0_m as f32,
            ))
            .rotation(under.rotation.to_scaled_axis()),
    );
    world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(
            ROOF_SLAB_HALF_X_M as f32,
            (0.5 * PITCH_M) as f32,
            ROOF_SLAB_HALF_Z_M as f32,
        )
        .friction(cfg.roof_friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .restitution(0.0),
        body,
        &mut world.bodies,
    );
    RoofSlab {
        body,
        lowered_m: 0.0,
        z0_m,
    }
}

/// Support `i` and its pan at y = pitch·(i − (n − 1)/2), its ram extended by `step` [m].
fn build_support(
    world: &mut PhysicsWorld,
    cfg: &FaceScenario,
    models: &Models,
    i: usize,
    base_friction: f64,
    step: f32,
) -> Result<SupportBodies, TwinError> {
    let (surl, purl) = (&models.support_file, &models.pan_file);
    let n = cfg.supports;
    let y = PITCH_M * (i as f64 - (n as f64 - 1.0) / 2.0);
    // Neighbours collide, a support never with itself or its own pan.
    let member = if i % 2 == 0 {
        Group::GROUP_2
    } else {
        Group::GROUP_3
    };
    let groups = crate::twin::self_excluding_groups(member);
    let root = support_root(&cfg.floor_profile, 0.0, y);
    let inst = instantiate(
        &models.support,
        root,
        groups,
        &mut world.bodies,
        &mut world.colliders,
        &mut world.impulse_joints,
    )?;
    // Start with the ram extended: the rod and what hangs on it move ahead, along the base.
    let ahead = root.rotation * Vector::new(step, 0.0, 0.0);
    for name in ["ram_rod", "push_bar"] {
        let h = link(&inst, name, surl)?;
        let b = &mut world.bodies[h];
        let mut p = *b.position();
        p.translation += ahead;
        b.set_position(p, true);
    }
    let pan_root = support_root(&cfg.floor_profile, PAN_OFFSET_M + f64::from(step), y);
    let pan_inst = instantiate(
        &models.pan,
        pan_root,
        groups,
        &mut world.bodies,
        &mut world.colliders,
        &mut world.impulse_joints,
    )?;
    let base = link(&inst, "base", surl)?;
    set_contacts(world, &inst, &pan_inst, base_friction, cfg.pan_friction);
    let pan = link(&pan_inst, "line_pan", purl)?;
    let push_bar = link(&inst, "push_bar", surl)?;
    let lug = link(&pan_inst, "push_lug", purl)?;
    pin_push_bar(world, push_bar, lug);

    let (all, names) = sorted_links(&inst, &pan_inst);
    let grip = add_grip(world, base);
    Ok(SupportBodies {
        grip,
        all,
        base,
        canopy: link(&inst, "canopy", surl)?,
        pan,
        ram: stroke(&inst, &world.impulse_joints, "ram", surl)?,
        legs: [
            stroke(&inst, &world.impulse_joints, LEG_JOINTS[0], surl)?,
            stroke(&inst, &world.impulse_joints, LEG_JOINTS[1], surl)?,
        ],
        names,
        y_m: y,
    })
}

/// Only the base and the canopy keep their contacts; the base's friction is `base_friction`,
/// the pan's `pan_friction` [-].
fn set_contacts(
    world: &mut PhysicsWorld,
    inst: &Instanced,
    pan_inst: &Instanced,
    base_friction: f64,
    pan_friction: f64,
) {
    // The load path of a shield is base–floor and canopy–roof (and canopy to canopy
    // beside it): only those links keep their contacts. The linkage, legs, rams and push
    // bar carry nothing through contacts in the working face, and their collision pairs
    // with the floor, the roof and the neighbours were the largest cost of a step.
    for (name, handles) in &inst.colliders {
        let mu = if name == "base" {
            base_friction as f32
        } else {
            1.0
        };
        let touches = CONTACT_LINKS.contains(&name.as_str());
        for h in handles {
            let c = &mut world.colliders[*h];
            c.set_friction(mu);
            if !touches {
                c.set_collision_groups(InteractionGroups::none());
                c.set_solver_groups(InteractionGroups::none());
            }
        }
    }
    for handles in pan_inst.colliders.values() {
        for h in handles {
            world.colliders[*h].set_friction(pan_friction as f32);
        }
    }
}

/// The pin between a support's push bar and its pan's lug.
fn pin_push_bar(world: &mut PhysicsWorld, push_bar: RigidBodyHandle, lug: RigidBodyHandle) {
    // Push bar to pan: x, y, roll and pitch locked; heave (z) free, so the pan carries its
    // own weight on its own contacts (bench/SCENE.md explains why); yaw free within
    // ±0.1 rad, the conveyor's articulation as it snakes. (The push bar itself, guided in
    // the base's channel, does not yaw against the base: a second yaw pin at the rod eye
    // would make push bar and pan a zigzag mechanism the chain cannot hold.)
    let pin = GenericJointBuilder::new(
        JointAxesMask::LIN_X | JointAxesMask::LIN_Y | JointAxesMask::ANG_X | JointAxesMask::ANG_Y,
    )
    .local_anchor1(Vector::new(1.25, 0.0, 0.0))
    .local_anchor2(Vector::new(-0.46, 0.0, 0.12))
    .limits(
        JointAxis::AngZ,
        [-PUSH_PIN_YAW_LIMIT_RAD, PUSH_PIN_YAW_LIMIT_RAD],
    )
    .contacts_enabled(false)
    .build();
    world.impulse_joints.insert(push_bar, lug, pin, true);
}

/// Every body of a support, then of its pan ("pan/" names), sorted by name.
fn sorted_links(inst: &Instanced, pan_inst: &Instanced) -> (Vec<RigidBodyHandle>, Vec<String>) {
    let mut all = Vec::new();
    let mut names = Vec::new();
    for (name, h) in &inst.links {
        all.push(*h);
        names.push(name.clone());
    }
    for (name, h) in &pan_inst.links {
        all.push(*h);
        names.push(format!("pan/{name}"));
    }
    // a stable order (HashMap iteration is not)
    let mut order: Vec<usize> = (0..all.len()).collect();
    order.sort_by(|a, b| names[*a].cmp(&names[*b]));
    let all: Vec<RigidBodyHandle> = order.iter().map(|k| all[*k]).collect();
    let names: Vec<String> = order.iter().map(|k| names[*k].clone()).collect();
    (all, names)
}

/// The base's static-friction grip, released (see [`FaceWorld::set_grip`]).
fn add_grip(world: &mut PhysicsWorld, base: RigidBodyHandle) -> ImpulseJointHandle {
    // Each grip hangs on an anchor of its own rather than on the ground body: rapier finds
    // the joints between the two bodies of every contact pair by walking one body's joint
    // list, so N grips on the ground made each floor and roof contact cost O(N) per step.
    let anchor = world.insert_body(RigidBodyBuilder::fixed());
    let grip = world
        .impulse_joints
        .insert(anchor, base, grip_joint(&world.bodies[base]), true);
    if let Some(j) = world.impulse_joints.get_mut(grip, false) {
        j.data.set_enabled(false);
    }
    grip
}

/// The pans chained to each other and to the drive frames at the gate ends; the frames.
fn chain_conveyor(
    world: &mut PhysicsWorld,
    cfg: &FaceScenario,
    supports: &[SupportBodies],
    step: f32,
) -> [DriveFrame; 2] {
    let n = supports.len();
    let chain = || {
        GenericJointBuilder::new(JointAxesMask::LOCKED_SPHERICAL_AXES)
            .local_anchor1(Vector::new(0.0, PAN_HALF_LENGTH_M, PAN_CONNECTOR_Z_M))
            .local_anchor2(Vector::new(0.0, -PAN_HALF_LENGTH_M, PAN_CONNECTOR_Z_M))
            .limits(JointAxis::AngZ, [-PAN_YAW_LIMIT_RAD, PAN_YAW_LIMIT_RAD])
            .limits(JointAxis::AngX, [-PAN_TILT_LIMIT_RAD, PAN_TILT_LIMIT_RAD])
            .limits(JointAxis::AngY, [-PAN_TILT_LIMIT_RAD, PAN_TILT_LIMIT_RAD])
            .contacts_enabled(false)
            .build()
    };
    for i in 1..n {
        world
            .impulse_joints
            .insert(supports[i - 1].pan, supports[i].pan, chain(), true);
    }
    // The drive frames anchor the conveyor's ends, one pan length beyond the end pans: the
    // first pan hangs on the head frame, the last pan carries the tail frame.
    let pan_x = PAN_OFFSET_M + f64::from(step);
    let y_head = supports[0].y_m - PITCH_M;
    let y_tail = supports[n - 1].y_m + PITCH_M;
    let frame = |world: &mut PhysicsWorld, y: f64| {
        let at = support_root(&cfg.floor_profile, pan_x, y);
        world.insert_body(
            RigidBodyBuilder::kinematic_position_based()
                .translation(at.translation)
                .rotation(at.rotation.to_scaled_axis()),
        )
    };
    let head = frame(world, y_head);
    let tail = frame(world, y_tail);
    world
        .impulse_joints
        .insert(head, supports[0].pan, chain(), true);
    world
        .impulse_joints
        .insert(supports[n - 1].pan, tail, chain(), true);
    [
        DriveFrame {
            body: head,
            y_m: y_head,
            x0_m: pan_x,
        },
        DriveFrame {
            body: tail,
            y_m: y_tail,
            x0_m: pan_x,
        },
    ]
}

impl FaceWorld {
    /// Freeze (fixed in place) or release (dynamic) every body of support `i` and its pan.
    /// A set support far from any activity is pinned by its roof load; freezing it takes it out
    /// of the solver, which is what lets a 300-support face cost about what a 30-support one
    /// does when only a few supports move.
    pub fn set_frozen(&mut self, i: usize, frozen: bool) {
        let ty = if frozen {
            RigidBodyType::Fixed
        } else {
            RigidBodyType::Dynamic
        };
        for h in &self.supports[i].all {
            let b = &mut self.world.bodies[*h];
            if b.body_type() != ty {
                b.set_body_type(ty, true);
                if frozen {
                    self.frozen_since_step = true;
                } else {
                    b.set_linvel(Vector::ZERO, true);
                    b.set_angvel(Vector::ZERO, true);
                }
            }
        }
        self.set_colliders_enabled(i, !frozen);
    }

    /// One rapier step, after taking the bodies frozen since the last step out of rapier's
    /// active set.
    ///
    /// Rapier 0.36 keeps every awake body in one active set, and a body turned `Fixed` leaves
    /// its island graph but stays in that set: every support that has once been simulated
    /// leaves its bodies there for good. Each step then walks all of them (force and sleep
    /// update, solver body buffers, pose and AABB write-back), and once more than half the
    /// bodies are "active", the narrow phase and the joint selection fall back to scanning
    /// every contact pair and every joint instead of the neighbourhood of the awake bodies —
    /// per-step work proportional to the whole face rather than to the few simulated supports.
    ///
    /// The only way out of that set is to be disabled during a step. So the stale bodies
    /// (those in the active set that are now fixed) are disabled, a zero-length step applies
    /// that (it integrates nothing: user changes and contact update only), and they are
    /// enabled again; still fixed, they do not re-enter the active set. Their joints are off
    /// only during the zero-length step, so no simulated body ever loses an anchor.
    ///
    /// On a soft floor each base's sinkage is measured from the last step's contacts first
    /// (not after an eviction's zero-length step, which leaves no impulses worth reading), and
    /// the step runs with its hook.
    pub fn step(&mut self) {
        let evicted = std::mem::take(&mut self.frozen_since_step);
        if evicted {
            self.evict_fixed_from_active_set();
        }
        match &mut self.soft_floor {
            None => self.world.step(),
            Some(soft) => {
                if !evicted {
                    soft.measure(&self.world, f64::from(self.world.integration_parameters.dt));
                }
                self.world.step_with_events(&*soft, &());
            }
        }
    }

    fn evict_fixed_from_active_set(&mut self) {
        let w = &mut self.world;
        let stale: Vec<RigidBodyHandle> = w
            .islands
            .active_bodies()
            .filter(|h| w.bodies.get(*h).is_some_and(RigidBody::is_fixed))
            .collect();
        if stale.is_empty() {
            return;
        }
        for h in &stale {
            w.bodies[*h].set_enabled(false);
        }
        let dt = w.integration_parameters.dt;
        w.integration_parameters.dt = 0.0;
        match &self.soft_floor {
            None => w.step(),
            Some(soft) => w.step_with_events(soft, &()),
        }
        w.integration_parameters.dt = dt;
        for h in &stale {
            w.bodies[*h].set_enabled(true);
        }
    }

    /// Put support `i`'s colliders into the collision pipeline or take them out. A frozen
    /// support's contact pairs (fixed against fixed) carry nothing, yet the narrow phase would
    /// visit every one of them each step — for a long face, most of its work.
    pub fn set_colliders_enabled(&mut self, i: usize, enabled: bool) {
        for h in &self.supports[i].all {
            for c in self.world.bodies[*h].colliders() {
                if let Some(c) = self.world.colliders.get_mut(*c) {
                    if c.is_enabled() != enabled {
                        c.set_enabled(enabled);
                    }
                }
            }
        }
    }

    /// Engage (at the base's current pose) or release the static-friction grip of support `i`.
    ///
    /// Rapier's friction is a velocity constraint solved against soft, slightly penetrating
    /// contacts: under a sustained tangential load — the horizontal thrust of the inclined legs
    /// of a set support, ≈ 0.2 of its normal load — a resting 12 t base creeps ≈ 0.1 mm/s even
    /// with friction in the biased pass. A standing base is therefore held by a joint in the
    /// floor plane while the horizontal force it carries stays below μ·N (static friction), and
    /// released — sliding on the contacts' Coulomb friction — when it does not, or while the
    /// support is lowered and pulled.
    pub fn set_grip(&mut self, i: usize, engaged: bool) {
        let base = self.supports[i].base;
        let pose = *self.world.bodies[base].position();
        if let Some(j) = self
            .world
            .impulse_joints
            .get_mut(self.supports[i].grip, true)
        {
            if engaged && !j.data.is_enabled() {
                j.data.local_frame1 = pose;
            }
            j.data.set_enabled(engaged);
        }
    }

    /// Horizontal force the grip of support `i` carried in the last step [N] (0 if released).
    pub fn grip_force_n(&self, i: usize) -> f64 {
        let dt = f64::from(self.world.integration_parameters.dt);
        self.world
            .impulse_joints
            .get(self.supports[i].grip)
            .filter(|j| j.data.is_enabled())
            .map_or(0.0, |j| {
                let imp = j.impulses;
                f64::from((imp[0] * imp[0] + imp[1] * imp[1]).sqrt()) / dt
            })
    }

    /// Lower the roof above support i to `lowering_m(i)` [m] below its height as built, for
    /// the coming step, where it has moved by [`ROOF_STEP_M`] or more since it was last moved
    /// (a still roof: nothing).
    pub fn lower_roof(&mut self, lowering_m: impl Fn(usize) -> f64) {
        for (i, slab) in self.roof.iter_mut().enumerate() {
            let s = lowering_m(i);
            if (s - slab.lowered_m).abs() < ROOF_STEP_M {
                continue;
            }
            let b = &mut self.world.bodies[slab.body];
            let mut p = *b.position();
            p.translation.z = (slab.z0_m - s) as f32;
            b.set_next_kinematic_position(p);
            slab.lowered_m = s;
        }
    }

    /// Move the drive frames to x0 + `advance_m(y)` for the coming step.
    pub fn move_drive_frames(&mut self, advance_m: impl Fn(f64) -> f64) {
        for f in self.drive_frames {
            let b = &mut self.world.bodies[f.body];
            let x_m = f.x0_m + advance_m(f.y_m);
            let p = if self.floor.is_flat() {
                let mut p = *b.position();
                p.translation.x = x_m as f32;
                p
            } else {
                // on an uneven floor the frame rides on it
                support_root(&self.floor, x_m, f.y_m)
            };
            b.set_next_kinematic_position(p);
        }
    }

    /// Clear the user forces of every dynamic body of support `i`.
    pub fn reset_forces(&mut self, i: usize) {
        for h in &self.supports[i].all {
            let b = &mut self.world.bodies[*h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
    }
}
