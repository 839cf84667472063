//! The orbit camera (z up) and the fixed camera of a snapshot.

use glam::{Mat4, Vec3};

/// Closest the near plane gets, m.
const NEAR_M: f32 = 0.1;
/// Steepest the camera may look, rad (just short of straight down/up).
const PITCH_LIMIT_RAD: f32 = 1.55;

/// A camera given by where it stands and what it looks at (world metres), as on the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSpec {
    /// Eye position.
    pub eye_m: [f32; 3],
    /// Point looked at.
    pub target_m: [f32; 3],
    /// Vertical field of view, degrees.
    pub fov_y_deg: f32,
}

impl CameraSpec {
    /// Parses `eye_x,eye_y,eye_z,target_x,target_y,target_z` (metres); 45° field of view.
    pub fn parse(s: &str) -> Result<Self, String> {
        let v: Vec<f32> = s
            .split(',')
            .map(|p| p.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("camera '{s}': {e}"))?;
        let [ex, ey, ez, tx, ty, tz] = v[..] else {
            return Err(format!(
                "camera '{s}': expected 6 numbers eye_x,eye_y,eye_z,target_x,target_y,target_z, got {}",
                v.len()
            ));
        };
        if !v.iter().all(|x| x.is_finite()) || [ex, ey, ez] == [tx, ty, tz] {
            return Err(format!(
                "camera '{s}': the six numbers must be finite, the eye apart from the target"
            ));
        }
        Ok(Self {
            eye_m: [ex, ey, ez],
            target_m: [tx, ty, tz],
            fov_y_deg: 45.0,
        })
    }

    /// A three-quarter view from the goaf side and above that shows supports `0..n`
    /// laid along y at `pitch_m`.
    pub fn overview(n_supports: usize, pitch_m: f32) -> Self {
        let length_m = n_supports.saturating_sub(1) as f32 * pitch_m;
        let target = glam::Vec3::new(0.5, length_m / 2.0, 0.6);
        // From behind the supports (goaf side), raised, a little towards the first support,
        // far enough that the whole face fits a 16:9 frame.
        let dir = glam::Vec3::new(-0.8, -0.12, 0.6).normalize();
        let eye = target + dir * (0.85 * length_m).max(12.0);
        Self {
            eye_m: eye.to_array(),
            target_m: target.to_array(),
            fov_y_deg: 45.0,
        }
    }
}

/// An orbit camera: a target point, a distance and two angles; z is up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Point orbited and looked at, m.
    pub target_m: Vec3,
    /// Eye distance from the target, m.
    pub distance_m: f32,
    /// Azimuth of the eye about z, from +x, rad.
    pub yaw_rad: f32,
    /// Elevation of the eye above the target's horizontal plane, rad.
    pub pitch_rad: f32,
    /// Vertical field of view, rad.
    pub fov_y_rad: f32,
}

impl OrbitCamera {
    /// The orbit camera that sees what `spec` sees.
    pub fn from_spec(spec: &CameraSpec) -> Self {
        let target = Vec3::from(spec.target_m);
        let offset = Vec3::from(spec.eye_m) - target;
        let distance_m = offset.length().max(NEAR_M * 2.0);
        Self {
            target_m: target,
            distance_m,
            yaw_rad: offset.y.atan2(offset.x),
            pitch_rad: (offset.z / distance_m)
                .clamp(-1.0, 1.0)
                .asin()
                .clamp(-PITCH_LIMIT_RAD, PITCH_LIMIT_RAD),
            fov_y_rad: spec.fov_y_deg.to_radians(),
        }
    }

    /// Eye position, m.
    pub fn eye_m(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target_m + self.distance_m * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// Turns the eye about the target by the given angles, rad.
    pub fn orbit(&mut self, d_yaw_rad: f32, d_pitch_rad: f32) {
        self.yaw_rad += d_yaw_rad;
        self.pitch_rad = (self.pitch_rad + d_pitch_rad).clamp(-PITCH_LIMIT_RAD, PITCH_LIMIT_RAD);
    }

    /// Moves target and eye together in the view plane by fractions of the view height.
    pub fn pan(&mut self, right_frac: f32, up_frac: f32) {
        let forward = (self.target_m - self.eye_m()).normalize();
        let right = forward.cross(Vec3::Z).normalize_or_zero();
        let up = right.cross(forward);
        let view_height_m = 2.0 * self.distance_m * (self.fov_y_rad / 2.0).tan();
        self.target_m += (right * right_frac + up * up_frac) * view_height_m;
    }

    /// Multiplies the distance by `factor` (< 1 zooms in).
    pub fn zoom(&mut self, factor: f32) {
        self.distance_m = (self.distance_m * factor).clamp(NEAR_M * 5.0, 1.0e4);
    }

    /// World to view.
    pub fn view_from_world(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye_m(), self.target_m, Vec3::Z)
    }

    /// World to clip space for a viewport of `aspect` = width / height (wgpu depth 0..1).
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        let far_m = (self.distance_m * 20.0).max(500.0);
        glam::camera::rh::proj::directx::perspective(
            self.fov_y_rad,
            aspect.max(1e-3),
            NEAR_M,
            far_m,
        ) * self.view_from_world()
    }

    /// The world ray `(origin, unit direction)` through pixel (`x_px`, `y_px`) of a
    /// `width_px` × `height_px` viewport (origin top left).
    pub fn ray_through(&self, x_px: f32, y_px: f32, width_px: f32, height_px: f32) -> (Vec3, Vec3) {
        let world_from_clip = self.clip_from_world(width_px / height_px).inverse();
        let ndc_x = 2.0 * x_px / width_px - 1.0;
        let ndc_y = 1.0 - 2.0 * y_px / height_px;
        let near = world_from_clip.project_point3(Vec3::new(ndc_x, ndc_y, 0.0));
        let far = world_from_clip.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
        (near, (far - near).normalize())
    }

    /// Pixel coordinates (origin top left) of world point `p_m`, `None` behind the eye.
    pub fn project(&self, p_m: Vec3, width_px: f32, height_px: f32) -> Option<[f32; 2]> {
        let clip = self.clip_from_world(width_px / height_px) * p_m.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some([
            (ndc.x + 1.0) / 2.0 * width_px,
            (1.0 - ndc.y) / 2.0 * height_px,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_round_trips_and_centre_ray_hits_target() {
        let spec = CameraSpec::parse("-10,5,6, 1,2,0.5").expect("parses");
        let cam = OrbitCamera::from_spec(&spec);
        assert!((cam.eye_m() - Vec3::new(-10.0, 5.0, 6.0)).length() < 1e-4);
        let centre = cam.project(Vec3::new(1.0, 2.0, 0.5), 800.0, 600.0);
        let [x, y] = centre.expect("in front");
        assert!((x - 400.0).abs() < 0.01 && (y - 300.0).abs() < 0.01);
        let (o, d) = cam.ray_through(400.0, 300.0, 800.0, 600.0);
        let to_target = Vec3::new(1.0, 2.0, 0.5) - o;
        assert!(to_target.normalize().dot(d) > 0.99999);
        assert!(CameraSpec::parse("1,2,3").is_err());
    }
}
