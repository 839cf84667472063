//! Turning a checked [`UrdfModel`] into rapier rigid bodies, colliders and joints.
//!
//! One rigid body per link, placed at the link's reference pose (all joints 0)
//! composed with `world_from_root`. Mass properties come from `<inertial>`,
//! never from collider density (colliders are massless). URDF revolute,
//! continuous, prismatic and fixed joints and the sidecar's loop joints become
//! impulse joints with the URDF limits on their free axis.

use std::collections::HashMap;

use glam::{DQuat, DVec3, Mat3};
use rapier3d::prelude::*;
use urdf_rs::{Geometry, JointType};

use super::error::TwinError;
use super::frame::Frame;
use super::loops::LoopJointType;
use super::urdf_load::{inertia_matrix, UrdfModel};

/// Handles of one instanced model, keyed by URDF link and joint names.
#[derive(Debug, Clone, Default)]
pub struct Instanced {
    /// One body per link.
    pub links: HashMap<String, RigidBodyHandle>,
    /// One impulse joint per URDF joint and per loop joint.
    pub joints: HashMap<String, ImpulseJointHandle>,
    /// The colliders of each link, in `<collision>` order.
    pub colliders: HashMap<String, Vec<ColliderHandle>>,
}

/// Collision groups for one instance that keep its links from colliding with
/// each other while they still collide with everything outside `member`.
///
/// Give neighbouring instances different `member` bits (e.g. alternate
/// `Group::GROUP_2` / `Group::GROUP_3` along the face) so neighbours collide.
pub fn self_excluding_groups(member: Group) -> InteractionGroups {
    InteractionGroups::new(
        member,
        Group::ALL.difference(member),
        InteractionTestMode::And,
    )
}

/// Adds one instance of `model` to the sets.
///
/// `group` is applied to every collider of the instance; use
/// [`self_excluding_groups`] so links of one support do not collide with each
/// other. Contacts between jointed bodies are disabled as well.
///
/// A shield support's closed loops need far more solver iterations than
/// rapier's default 4 to hold still (64 at dt = 1/60 s keeps the canopy within
/// 1.5 mm; see urdf/README.md); this function leaves the world's parameters to
/// the caller.
pub fn instantiate(
    model: &UrdfModel,
    world_from_root: Pose,
    group: InteractionGroups,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    joints: &mut ImpulseJointSet,
) -> Result<Instanced, TwinError> {
    let world_from_root = Frame::from_pose(&world_from_root);
    let frames = model.reference_frames();
    let mut out = Instanced::default();
    for link in &model.robot.links {
        let element = format!("link '{}'", link.name);
        let root_from_link = frames.get(&link.name).ok_or_else(|| {
            TwinError::invalid(&model.urdf_path, &element, "not reachable from the root")
        })?;
        let body = RigidBodyBuilder::dynamic()
            .pose(world_from_root.then(root_from_link).to_pose())
            .additional_mass_properties(mass_properties(&link.inertial))
            .build();
        let handle = bodies.insert(body);
        let mut handles = Vec::with_capacity(link.collision.len());
        for c in &link.collision {
            let (shape, link_from_shape) = collider_shape(&c.geometry).ok_or_else(|| {
                TwinError::invalid(&model.urdf_path, &element, "unsupported collision geometry")
            })?;
            let collider = shape
                .position(
                    Frame::from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0)
                        .then(&link_from_shape)
                        .to_pose(),
                )
                .density(0.0)
                .collision_groups(group)
                .solver_groups(group)
                .build();
            handles.push(colliders.insert_with_parent(collider, handle, bodies));
        }
        // So that `mass()` is right before the first step (rapier would do it then).
        bodies[handle].recompute_mass_properties_from_colliders(colliders);
        out.links.insert(link.name.clone(), handle);
        out.colliders.insert(link.name.clone(), handles);
    }
    insert_tree_joints(model, &mut out, joints)?;
    insert_loop_joints(model, &mut out, joints)?;
    Ok(out)
}

fn insert_tree_joints(
    model: &UrdfModel,
    out: &mut Instanced,
    joints: &mut ImpulseJointSet,
) -> Result<(), TwinError> {
    for j in &model.robot.joints {
        let (b1, b2) = body_pair(
            out,
            &j.parent.link,
            &j.child.link,
            model,
            &format!("joint '{}'", j.name),
        )?;
        let axis_frame = axis_frame(j.axis.xyz.0);
        let frame1 = Frame::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0).then(&axis_frame);
        let builder = |locked: JointAxesMask| {
            GenericJointBuilder::new(locked)
                .local_frame1(frame1.to_pose())
                .local_frame2(axis_frame.to_pose())
                .contacts_enabled(false)
        };
        let limits = [j.limit.lower as Real, j.limit.upper as Real];
        let data = match j.joint_type {
            JointType::Revolute => {
                builder(JointAxesMask::LOCKED_REVOLUTE_AXES).limits(JointAxis::AngX, limits)
            }
            JointType::Continuous => builder(JointAxesMask::LOCKED_REVOLUTE_AXES),
            JointType::Prismatic => {
                builder(JointAxesMask::LOCKED_PRISMATIC_AXES).limits(JointAxis::LinX, limits)
            }
            JointType::Fixed => builder(JointAxesMask::LOCKED_FIXED_AXES),
            ref other => {
                let msg = format!("type {other:?} is not supported");
                return Err(TwinError::invalid(
                    &model.urdf_path,
                    format!("joint '{}'", j.name),
                    msg,
                ));
            }
        };
        let handle = joints.insert(b1, b2, data.build(), true);
        out.joints.insert(j.name.clone(), handle);
    }
    Ok(())
}

fn insert_loop_joints(
    model: &UrdfModel,
    out: &mut Instanced,
    joints: &mut ImpulseJointSet,
) -> Result<(), TwinError> {
    for lj in &model.loops {
        let (b1, b2) = body_pair(
            out,
            &lj.parent,
            &lj.child,
            model,
            &format!("loop joint '{}'", lj.name),
        )?;
        let axis_frame = axis_frame(lj.axis);
        let frame1 =
            Frame::from_xyz_rpy(lj.parent_origin.xyz, lj.parent_origin.rpy).then(&axis_frame);
        let frame2 =
            Frame::from_xyz_rpy(lj.child_origin.xyz, lj.child_origin.rpy).then(&axis_frame);
        let locked = match lj.joint_type {
            LoopJointType::Revolute => JointAxesMask::LOCKED_REVOLUTE_AXES,
            LoopJointType::Fixed => JointAxesMask::LOCKED_FIXED_AXES,
            LoopJointType::Spherical => JointAxesMask::LOCKED_SPHERICAL_AXES,
        };
        let data = GenericJointBuilder::new(locked)
            .local_frame1(frame1.to_pose())
            .local_frame2(frame2.to_pose())
            .contacts_enabled(false)
            .build();
        let handle = joints.insert(b1, b2, data, true);
        out.joints.insert(lj.name.clone(), handle);
    }
    Ok(())
}

fn body_pair(
    out: &Instanced,
    parent: &str,
    child: &str,
    model: &UrdfModel,
    element: &str,
) -> Result<(RigidBodyHandle, RigidBodyHandle), TwinError> {
    let get = |name: &str| {
        out.links.get(name).copied().ok_or_else(|| {
            TwinError::invalid(
                &model.urdf_path,
                element,
                format!("link '{name}' does not exist"),
            )
        })
    };
    Ok((get(parent)?, get(child)?))
}

/// The joint-axis frame: rapier's joint X axis along `axis` (the minimal rotation,
/// as rapier itself completes frames, so both bodies' frames agree on the twist).
fn axis_frame(axis: [f64; 3]) -> Frame {
    let axis = DVec3::from_array(axis).normalize_or(DVec3::X);
    Frame {
        rotation: DQuat::from_rotation_arc(DVec3::X, axis),
        translation_m: DVec3::ZERO,
    }
}

/// `<inertial>` as rapier mass properties in the link frame.
fn mass_properties(inertial: &urdf_rs::Inertial) -> MassProperties {
    let origin = Frame::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0);
    let r = glam::DMat3::from_quat(origin.rotation);
    let inertia_link = r * inertia_matrix(&inertial.inertia) * r.transpose();
    let inertia: Mat3 = inertia_link.as_mat3();
    MassProperties::with_inertia_matrix(
        origin.translation_m.as_vec3(),
        inertial.mass.value as Real,
        inertia,
    )
}

/// The collider for a URDF geometry and the rotation from the URDF shape frame to rapier's
/// (URDF cylinders run along their z axis, rapier's along y: a quarter turn about x maps one onto
/// the other).
fn collider_shape(geometry: &Geometry) -> Option<(ColliderBuilder, Frame)> {
    let quarter_turn_x = Frame {
        rotation: DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
        translation_m: DVec3::ZERO,
    };
    let along_z = |b: ColliderBuilder| (b, quarter_turn_x);
    let as_is = |b: ColliderBuilder| (b, Frame::IDENTITY);
    Some(match geometry {
        Geometry::Box { size } => {
            let [x, y, z] = size.0;
            as_is(ColliderBuilder::cuboid(
                (x / 2.0) as Real,
                (y / 2.0) as Real,
                (z / 2.0) as Real,
            ))
        }
        Geometry::Cylinder { radius, length } => along_z(ColliderBuilder::cylinder(
            (length / 2.0) as Real,
            *radius as Real,
        )),
        Geometry::Capsule { radius, length } => as_is(ColliderBuilder::capsule_z(
            (length / 2.0) as Real,
            *radius as Real,
        )),
        Geometry::Sphere { radius } => as_is(ColliderBuilder::ball(*radius as Real)),
        Geometry::Mesh { .. } => return None,
    })
}
