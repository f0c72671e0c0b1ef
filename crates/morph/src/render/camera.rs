//! The perspective camera the lit pass, the CLI and the viewer share.

use crate::face::Bounds;
use glam::{Mat4, Vec3};

/// A perspective camera (right-handed, glTF's +Y up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: [f32; 3],
    pub fov_y_degrees: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// Front view (looking down −Z, +Y up, the glTF convention for faces) framing `bounds`;
    /// `zoom` > 1 moves closer.
    pub fn front(bounds: &Bounds, zoom: f32) -> Self {
        Self::front_at(bounds, bounds.center(), zoom)
    }

    /// Front view of `bounds` centred on `focus` (e.g. the mouth) with `zoom`.
    pub fn front_at(bounds: &Bounds, focus: [f32; 3], zoom: f32) -> Self {
        let fov: f32 = 30.0;
        let s = bounds.size();
        let half = 0.5 * s[0].max(s[1]).max(1e-6) * 1.1;
        let zoom = if zoom.is_finite() && zoom > 0.0 {
            zoom
        } else {
            1.0
        };
        // Distance from the front of the bounds, so zooming in gets close to the surface
        // rather than to the middle of the head.
        let dist = half / (fov.to_radians() * 0.5).tan() / zoom;
        let eye = [focus[0], focus[1], bounds.max[2] + dist];
        let depth = dist + 2.0 * s[2].max(half);
        Self {
            eye,
            target: focus,
            up: [0.0, 1.0, 0.0],
            fov_y_degrees: fov,
            near: (depth * 1e-3).max(1e-5),
            far: depth * 4.0,
        }
    }

    /// [`Camera::front`] turned around its target: `yaw` radians about +Y (positive moves the
    /// eye towards +X), then `pitch` radians up (clamped short of the poles). `orbit(b, 0, 0, z)`
    /// is `front(b, z)`.
    pub fn orbit(bounds: &Bounds, yaw: f32, pitch: f32, zoom: f32) -> Self {
        let mut c = Self::front(bounds, zoom);
        if yaw == 0.0 && pitch == 0.0 {
            return c;
        }
        let target = Vec3::from(c.target);
        let r = (Vec3::from(c.eye) - target).length();
        let pitch = pitch.clamp(-1.4, 1.4);
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        c.eye = (target + dir * r).to_array();
        c
    }

    /// World → view.
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(
            Vec3::from(self.eye),
            Vec3::from(self.target),
            Vec3::from(self.up),
        )
    }

    /// View → clip (wgpu's 0..1 depth) for an image of `aspect` = width / height.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        Mat4::perspective_rh(
            self.fov_y_degrees.to_radians(),
            aspect.max(1e-3),
            self.near,
            self.far,
        )
    }

    /// World → clip: `projection(aspect) · view()`.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> Bounds {
        Bounds {
            min: [-1.0, -2.0, -0.5],
            max: [1.0, 2.0, 0.5],
        }
    }

    #[test]
    fn orbit_keeps_distance_and_target_and_starts_at_the_front() {
        let b = bounds();
        assert_eq!(Camera::orbit(&b, 0.0, 0.0, 1.3), Camera::front(&b, 1.3));
        let front = Camera::front(&b, 1.0);
        let side = Camera::orbit(&b, std::f32::consts::FRAC_PI_2, 0.0, 1.0);
        let r = |c: &Camera| (Vec3::from(c.eye) - Vec3::from(c.target)).length();
        assert!((r(&front) - r(&side)).abs() < 1e-4);
        assert_eq!(side.target, front.target);
        assert!(side.eye[0] > 0.9 * r(&front) && side.eye[2].abs() < 1e-3);
        let above = Camera::orbit(&b, 0.0, 0.5, 1.0);
        assert!(above.eye[1] > front.eye[1]);
    }

    #[test]
    fn the_target_projects_to_the_centre() {
        let c = Camera::orbit(&bounds(), 0.3, -0.2, 2.0);
        let p = c.view_proj(1.5) * Vec3::from(c.target).extend(1.0);
        assert!((p.x / p.w).abs() < 1e-5 && (p.y / p.w).abs() < 1e-5);
        assert!((0.0..1.0).contains(&(p.z / p.w)));
    }
}
