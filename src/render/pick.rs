//! Clicking a solid: which support lies under a pixel, by ray casting on the CPU.
//!
//! Each instance is tested as its shape's bounding box in the shape's frame (a
//! cylinder as the box around it); the nearest hit with a support `pick_id` wins.

use glam::Vec3;

use super::camera::OrbitCamera;
use super::scene::{RenderScene, NO_PICK};

/// Distance along the unit ray (`origin`, `dir`) to the box of half extents `h`
/// centred on the origin, `None` if missed or behind.
fn ray_box(origin: Vec3, dir: Vec3, h: Vec3) -> Option<f32> {
    let mut t_near = f32::NEG_INFINITY;
    let mut t_far = f32::INFINITY;
    for k in 0..3 {
        if dir[k].abs() < 1e-9 {
            if origin[k].abs() > h[k] {
                return None;
            }
            continue;
        }
        let t0 = (-h[k] - origin[k]) / dir[k];
        let t1 = (h[k] - origin[k]) / dir[k];
        t_near = t_near.max(t0.min(t1));
        t_far = t_far.min(t0.max(t1));
    }
    (t_near <= t_far && t_far >= 0.0).then_some(t_near.max(0.0))
}

/// The `pick_id` of the nearest support solid along the world ray, if any.
pub fn pick_ray(scene: &RenderScene, origin_m: Vec3, dir: Vec3) -> Option<u32> {
    let mut best: Option<(f32, u32)> = None;
    for inst in scene.instances.iter().filter(|i| i.pick_id != NO_PICK) {
        let Some(shape) = scene.shapes.get(inst.shape) else {
            continue;
        };
        let shape_from_world = inst.world_from_shape.inverse();
        let o = shape_from_world.transform_point3(origin_m);
        let d = shape_from_world.transform_vector3(dir);
        let Some(t) = ray_box(o, d, Vec3::from(shape.kind.half_extents_m())) else {
            continue;
        };
        if best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, inst.pick_id));
        }
    }
    best.map(|(_, id)| id)
}

/// The support under pixel (`x_px`, `y_px`) of a `size_px` viewport seen by `camera`.
pub fn pick_pixel(
    scene: &RenderScene,
    camera: &OrbitCamera,
    x_px: f32,
    y_px: f32,
    size_px: (u32, u32),
) -> Option<u32> {
    let (o, d) = camera.ray_through(x_px, y_px, size_px.0 as f32, size_px.1 as f32);
    pick_ray(scene, o, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{CameraSpec, DemoFace, SceneSource};

    #[test]
    fn clicking_a_projected_canopy_picks_its_support() {
        let mut face = DemoFace::new(10);
        let spec = CameraSpec::overview(10, 1.5);
        let cam = OrbitCamera::from_spec(&spec);
        let size = (800, 600);
        for i in [0usize, 4, 9] {
            let canopy_top = Vec3::new(1.2, DemoFace::support_y_m(i), 1.45);
            let [x, y] = cam
                .project(canopy_top, size.0 as f32, size.1 as f32)
                .expect("in view");
            assert_eq!(pick_pixel(face.scene(), &cam, x, y, size), Some(i as u32));
        }
        // Straight up into the sky hits nothing.
        assert_eq!(
            pick_ray(face.scene(), Vec3::new(0.0, 0.0, 5.0), Vec3::Z),
            None
        );
    }
}
