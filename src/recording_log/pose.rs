//! A rigid pose in the plain-array form the logger takes.

use glam::{Quat, Vec3};

/// `parent_from_child` rigid transform: maps points in the child frame to the parent frame.
///
/// Plain arrays, so callers hand over rapier's `glam` 0.33 values (`Vec3::to_array`,
/// `Quat::to_array`) without the logger depending on rapier, and rerun (which has its own glam)
/// gets arrays too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Child origin in parent coordinates [m].
    pub translation_m: [f32; 3],
    /// Rotation as a unit quaternion, `[x, y, z, w]`.
    pub rotation_xyzw: [f32; 4],
}

impl Pose {
    /// The identity pose.
    pub const IDENTITY: Self = Self {
        translation_m: [0.0; 3],
        rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
    };

    /// A pure translation [m].
    pub fn from_translation_m(translation_m: [f32; 3]) -> Self {
        Self {
            translation_m,
            ..Self::IDENTITY
        }
    }

    /// From a translation [m] and a `glam` rotation (rapier's `Pose3` parts).
    pub fn from_parts(translation_m: Vec3, rotation: Quat) -> Self {
        Self {
            translation_m: translation_m.to_array(),
            rotation_xyzw: rotation.to_array(),
        }
    }

    /// True when every component is finite and the quaternion is not degenerate.
    pub fn is_valid(&self) -> bool {
        let finite = self
            .translation_m
            .iter()
            .chain(self.rotation_xyzw.iter())
            .all(|v| v.is_finite());
        finite && self.rotation().length_squared() > 1e-12
    }

    /// The rotation as a normalised `glam` quaternion.
    pub(crate) fn rotation(&self) -> Quat {
        Quat::from_array(self.rotation_xyzw)
    }

    /// The rotation, normalised, as rerun's quaternion.
    pub(crate) fn rerun_quaternion(&self) -> re_sdk_types::datatypes::Quaternion {
        re_sdk_types::datatypes::Quaternion::from_xyzw(self.rotation().normalize().to_array())
    }

    /// `self · other` (apply `other` first).
    pub(crate) fn then(&self, other: &Pose) -> Pose {
        let r = self.rotation().normalize();
        let t = Vec3::from_array(self.translation_m) + r * Vec3::from_array(other.translation_m);
        Pose::from_parts(t, (r * other.rotation().normalize()).normalize())
    }
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}
