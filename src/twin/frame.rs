//! Rigid transforms in f64 for forward kinematics at load time.
//!
//! The model is checked in f64 (loop closures to 1e-6 m); only the poses handed
//! to rapier are rounded to its f32.

use glam::{DQuat, DVec3, Quat};
use rapier3d::math::Pose;

/// `parent_from_child`: maps points in the child frame to the parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation, child axes in parent coordinates.
    pub rotation: DQuat,
    /// Child origin in parent coordinates, m.
    pub translation_m: DVec3,
}

impl Frame {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        rotation: DQuat::IDENTITY,
        translation_m: DVec3::ZERO,
    };

    /// From URDF's `xyz` (m) and fixed-axis `rpy` (rad): R = Rz(yaw)·Ry(pitch)·Rx(roll).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rotation = DQuat::from_rotation_z(rpy[2])
            * DQuat::from_rotation_y(rpy[1])
            * DQuat::from_rotation_x(rpy[0]);
        Self {
            rotation,
            translation_m: DVec3::from_array(xyz),
        }
    }

    /// `self · other`.
    pub fn then(&self, other: &Frame) -> Frame {
        Frame {
            rotation: (self.rotation * other.rotation).normalize(),
            translation_m: self.translation_m + self.rotation * other.translation_m,
        }
    }

    /// A point given in the child frame, in the parent frame.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.translation_m + self.rotation * p
    }

    /// Rounded to rapier's f32 pose.
    pub fn to_pose(self) -> Pose {
        Pose::from_parts(self.translation_m.as_vec3(), self.rotation.as_quat())
    }

    /// From rapier's f32 pose.
    pub fn from_pose(pose: &Pose) -> Self {
        let rotation: Quat = pose.rotation;
        Self {
            rotation: rotation.as_dquat(),
            translation_m: pose.translation.as_dvec3(),
        }
    }
}
