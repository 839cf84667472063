//! Static collision and visual geometry, described without rapier or rerun types.

use super::pose::Pose;
use glam::{Quat, Vec3};

/// A principal axis of a shape's own frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// x.
    X,
    /// y (rapier's `cylinder` axis).
    Y,
    /// z (URDF's `cylinder` axis, and rerun's).
    Z,
}

impl Axis {
    /// Rotation taking rerun's cylinder axis (+z) onto this axis.
    pub(crate) fn rotation_from_z(self) -> Quat {
        match self {
            Axis::X => Quat::from_rotation_arc(Vec3::Z, Vec3::X),
            Axis::Y => Quat::from_rotation_arc(Vec3::Z, Vec3::Y),
            Axis::Z => Quat::IDENTITY,
        }
    }
}

/// One piece of geometry, centred on its own frame's origin.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A cuboid (rapier's `cuboid`, URDF's `box` halved) [m].
    Box {
        /// Half extents along x, y, z [m].
        half_extents_m: [f32; 3],
    },
    /// A solid cylinder with flat caps [m].
    Cylinder {
        /// Radius [m].
        radius_m: f32,
        /// Half the length along `axis` [m].
        half_length_m: f32,
        /// The cylinder's axis in its own frame.
        axis: Axis,
    },
    /// A triangle mesh, vertices in the shape frame [m].
    Mesh {
        /// Vertex positions [m].
        vertices_m: Vec<[f32; 3]>,
        /// Counter-clockwise triangles as indices into `vertices_m`.
        triangles: Vec<[u32; 3]>,
    },
}

impl Shape {
    /// Why the shape cannot be drawn, if it cannot.
    pub(crate) fn problem(&self) -> Option<String> {
        let finite_positive = |v: f32| v.is_finite() && v > 0.0;
        match self {
            Shape::Box { half_extents_m } => (!half_extents_m.iter().all(|&h| finite_positive(h)))
                .then(|| format!("box half extents {half_extents_m:?} m must be finite and > 0")),
            Shape::Cylinder {
                radius_m,
                half_length_m,
                ..
            } => (!(finite_positive(*radius_m) && finite_positive(*half_length_m))).then(|| {
                format!(
                    "cylinder radius {radius_m} m and half length {half_length_m} m must be \
                     finite and > 0"
                )
            }),
            Shape::Mesh {
                vertices_m,
                triangles,
            } => {
                let n = vertices_m.len() as u64;
                if let Some(t) = triangles
                    .iter()
                    .find(|t| t.iter().any(|&i| u64::from(i) >= n))
                {
                    Some(format!("mesh triangle {t:?} indexes past {n} vertices"))
                } else if vertices_m.iter().flatten().any(|v| !v.is_finite()) {
                    Some("mesh has a non-finite vertex".to_owned())
                } else {
                    None
                }
            }
        }
    }

    /// The mesh's vertices moved into the body frame (rerun's `Mesh3D` has no per-instance pose).
    pub(crate) fn mesh_vertices_in_body_m(
        vertices_m: &[[f32; 3]],
        body_from_shape: &Pose,
    ) -> Vec<[f32; 3]> {
        let r = body_from_shape.rotation().normalize();
        let t = Vec3::from_array(body_from_shape.translation_m);
        vertices_m
            .iter()
            .map(|v| (t + r * Vec3::from_array(*v)).to_array())
            .collect()
    }
}
