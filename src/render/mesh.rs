//! Triangle meshes of the scene's prototypes (boxes, cylinders), built once on the CPU.

use std::f32::consts::TAU;

use super::scene::ShapeKind;

/// Segments around a cylinder: smooth enough at face scale, cheap for 300 supports.
const CYLINDER_SEGMENTS: u32 = 14;

/// One mesh vertex: position and outward unit normal in the shape's frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position, m.
    pub position_m: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
}

/// Indexed triangles, counter-clockwise seen from outside.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// The mesh of `kind`.
    pub fn of(kind: &ShapeKind) -> Self {
        match *kind {
            ShapeKind::Box { half_extents_m } => Self::cuboid(half_extents_m),
            ShapeKind::Cylinder {
                radius_m,
                half_length_m,
            } => Self::cylinder(radius_m, half_length_m),
        }
    }

    fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) {
        let base = self.vertices.len() as u32;
        self.vertices
            .extend(corners.map(|position_m| Vertex { position_m, normal }));
        self.indices
            .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    fn cuboid(h: [f32; 3]) -> Self {
        let mut m = Self::default();
        let [x, y, z] = h;
        m.quad(
            [[x, -y, -z], [x, y, -z], [x, y, z], [x, -y, z]],
            [1.0, 0.0, 0.0],
        );
        m.quad(
            [[-x, y, -z], [-x, -y, -z], [-x, -y, z], [-x, y, z]],
            [-1.0, 0.0, 0.0],
        );
        m.quad(
            [[x, y, -z], [-x, y, -z], [-x, y, z], [x, y, z]],
            [0.0, 1.0, 0.0],
        );
        m.quad(
            [[-x, -y, -z], [x, -y, -z], [x, -y, z], [-x, -y, z]],
            [0.0, -1.0, 0.0],
        );
        m.quad(
            [[-x, -y, z], [x, -y, z], [x, y, z], [-x, y, z]],
            [0.0, 0.0, 1.0],
        );
        m.quad(
            [[-x, y, -z], [x, y, -z], [x, -y, -z], [-x, -y, -z]],
            [0.0, 0.0, -1.0],
        );
        m
    }

    fn cylinder(r: f32, hl: f32) -> Self {
        let mut m = Self::default();
        let n = CYLINDER_SEGMENTS;
        let ring = |k: u32| {
            let a = TAU * k as f32 / n as f32;
            (a.cos(), a.sin())
        };
        // Side: two vertices per ring step, smooth normals.
        for k in 0..=n {
            let (c, s) = ring(k);
            for z in [-hl, hl] {
                m.vertices.push(Vertex {
                    position_m: [r * c, r * s, z],
                    normal: [c, s, 0.0],
                });
            }
        }
        for k in 0..n {
            let (b0, t0, b1, t1) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
            m.indices.extend([b0, b1, t1, b0, t1, t0]);
        }
        // Caps: a fan around a centre vertex each.
        for (z, nz) in [(hl, 1.0_f32), (-hl, -1.0)] {
            let centre = m.vertices.len() as u32;
            m.vertices.push(Vertex {
                position_m: [0.0, 0.0, z],
                normal: [0.0, 0.0, nz],
            });
            for k in 0..n {
                let (c, s) = ring(k);
                m.vertices.push(Vertex {
                    position_m: [r * c, r * s, z],
                    normal: [0.0, 0.0, nz],
                });
            }
            for k in 0..n {
                let (a, b) = (centre + 1 + k, centre + 1 + (k + 1) % n);
                if nz > 0.0 {
                    m.indices.extend([centre, a, b]);
                } else {
                    m.indices.extend([centre, b, a]);
                }
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// Every triangle's winding agrees with its vertices' normals (so back-face culling keeps it).
    fn assert_outward(m: &Mesh) {
        for t in m.indices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize]);
            let pa = Vec3::from(a.position_m);
            let n = (Vec3::from(b.position_m) - pa).cross(Vec3::from(c.position_m) - pa);
            let avg = Vec3::from(a.normal) + Vec3::from(b.normal) + Vec3::from(c.normal);
            assert!(n.dot(avg) > 0.0, "inward triangle {t:?}");
        }
    }

    #[test]
    fn box_and_cylinder_meshes_face_outwards() {
        let b = Mesh::of(&ShapeKind::Box {
            half_extents_m: [1.0, 2.0, 3.0],
        });
        assert_eq!((b.vertices.len(), b.indices.len()), (24, 36));
        assert_outward(&b);
        let c = Mesh::of(&ShapeKind::Cylinder {
            radius_m: 0.1,
            half_length_m: 0.5,
        });
        assert_outward(&c);
        assert!(c
            .vertices
            .iter()
            .all(|v| v.position_m[2].abs() <= 0.5 + 1e-6));
    }
}
