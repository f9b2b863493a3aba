//! The pinhole camera: rays through pixels, projection of points onto the film, and importance.

use super::Bounds;
use glam::{Mat4, Vec3};

/// A pinhole at `position` looking down `forward`, `up` on the image's vertical axis.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Pinhole position, world space.
    pub position: Vec3,
    /// Unit vector along the image's x axis (to the right).
    pub right: Vec3,
    /// Unit vector along the image's vertical axis (upwards), orthogonal to `forward`.
    pub up: Vec3,
    /// Unit viewing direction.
    pub forward: Vec3,
    /// tan(yfov / 2); the horizontal half-extent of the image plane is this × aspect.
    pub tan_half_fov_y: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, 45f32.to_radians(), 1, 1)
    }
}

impl Camera {
    /// A camera at `position` looking at `target`, `up` hinting the vertical, with vertical
    /// field of view `yfov` in radians and an image of `width` × `height` pixels.
    pub fn look_at(
        position: Vec3,
        target: Vec3,
        up: Vec3,
        yfov: f32,
        width: u32,
        height: u32,
    ) -> Self {
        let forward = (target - position).normalize();
        let right = forward.cross(up).normalize();
        Camera {
            position,
            right,
            up: right.cross(forward),
            forward,
            tan_half_fov_y: (0.5 * yfov).tan(),
            width,
            height,
        }
    }

    /// A glTF camera node: it looks down its local -Z with +Y up; scale in the matrix is ignored.
    pub fn from_node_matrix(world: Mat4, yfov: f32, width: u32, height: u32) -> Self {
        let position = world.w_axis.truncate();
        let forward = -world.z_axis.truncate().normalize();
        let up_hint = world.y_axis.truncate();
        let right = forward.cross(up_hint).normalize();
        Camera {
            position,
            right,
            up: right.cross(forward),
            forward,
            tan_half_fov_y: (0.5 * yfov).tan(),
            width,
            height,
        }
    }

    /// Looks at the bounds from +Z (glTF's front), far enough that their bounding sphere fits.
    pub fn framing(bounds: Bounds, width: u32, height: u32) -> Self {
        let yfov = 45f32.to_radians();
        let center = bounds.center();
        let radius = (0.5 * bounds.extent().length()).max(1e-3);
        let aspect = width as f32 / height as f32;
        let half_fov = (0.5 * yfov).min(((0.5 * yfov).tan() * aspect).atan());
        let distance = radius / half_fov.sin().max(1e-3);
        Camera::look_at(
            center + Vec3::Z * distance,
            center,
            Vec3::Y,
            yfov,
            width,
            height,
        )
    }

    /// Image width over height.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// tan(xfov / 2): the horizontal half-extent of the image plane at distance 1.
    pub fn tan_half_fov_x(&self) -> f32 {
        self.tan_half_fov_y * self.aspect()
    }

    /// A = area of the image plane at distance 1 from the pinhole.
    pub fn image_plane_area(&self) -> f32 {
        4.0 * self.tan_half_fov_x() * self.tan_half_fov_y
    }

    /// Unit direction through film position (fx, fy) in pixels (x right, y down from the top).
    pub fn ray_direction(&self, fx: f32, fy: f32) -> Vec3 {
        let x = (2.0 * fx / self.width as f32 - 1.0) * self.tan_half_fov_x();
        let y = (1.0 - 2.0 * fy / self.height as f32) * self.tan_half_fov_y;
        (self.right * x + self.up * y + self.forward).normalize()
    }

    /// The pixel that sees point `p` and cos θ between the camera axis and the direction to `p`.
    pub fn project(&self, p: Vec3) -> Option<(u32, u32, f32)> {
        let d = p - self.position;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let x = d.dot(self.right) / (z * self.tan_half_fov_x());
        let y = d.dot(self.up) / (z * self.tan_half_fov_y);
        let fx = 0.5 * (x + 1.0) * self.width as f32;
        let fy = 0.5 * (1.0 - y) * self.height as f32;
        if !(fx >= 0.0 && fx < self.width as f32 && fy >= 0.0 && fy < self.height as f32) {
            return None;
        }
        Some((fx as u32, fy as u32, z / d.length()))
    }

    /// Pinhole importance over the whole sensor, We = 1 / (A cos⁴θ): it integrates (with cos θ
    /// dω) to 1 over the image. A pixel's importance is this × the number of pixels, restricted to
    /// the directions through that pixel (see the light tracer's splat normalisation).
    pub fn importance(&self, cos_theta: f32) -> f32 {
        let c2 = cos_theta * cos_theta;
        1.0 / (self.image_plane_area() * c2 * c2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_inverts_ray_generation() {
        let cam = Camera::look_at(Vec3::new(0.3, 0.1, 4.0), Vec3::ZERO, Vec3::Y, 0.7, 64, 48);
        for (fx, fy) in [(0.5, 0.5), (10.25, 40.75), (63.9, 0.1), (32.0, 24.0)] {
            let d = cam.ray_direction(fx, fy);
            let (px, py, cos) = cam.project(cam.position + 3.0 * d).unwrap();
            assert_eq!((px, py), (fx as u32, fy as u32));
            assert!((cos - d.dot(cam.forward)).abs() < 1e-5);
        }
        assert!(cam.project(cam.position - cam.forward).is_none());
    }

    #[test]
    fn importance_integrates_to_one_over_the_image() {
        // ∫ We cos θ dω over the image, with dω = cos³θ dA on the plane at distance 1.
        let cam = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 1.0, 32, 16);
        let n = 400;
        let (hx, hy) = (cam.tan_half_fov_x(), cam.tan_half_fov_y);
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let x = (2.0 * (i as f32 + 0.5) / n as f32 - 1.0) * hx;
                let y = (2.0 * (j as f32 + 0.5) / n as f32 - 1.0) * hy;
                let cos = 1.0 / (1.0 + x * x + y * y).sqrt();
                let da = 4.0 * hx * hy / (n * n) as f32;
                sum += (cam.importance(cos) * cos * cos.powi(3) * da) as f64;
            }
        }
        assert!((sum - 1.0).abs() < 1e-4, "{sum}");
    }
}
