//! Orbit camera maths (Blender-like): yaw / pitch / distance around a target, pan, zoom,
//! numpad views, view and projection matrices in Vulkan clip space (Y down, depth 0..1) and the
//! world -> pixel projection. Pure glam; must not touch input devices, windows or the GPU.

use glam::{Mat4, Vec2, Vec3};

/// The Blender numpad views.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewPreset {
    /// Numpad 1: from +Z looking along -Z at the character, which faces +Z.
    Front,
    /// Numpad 3: from +X looking along -X.
    Right,
    /// Numpad 7: from above looking down -Y, scene -Z up on screen.
    Top,
}

/// A camera orbiting `target`. Angles in radians, distances in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at and orbited, in world space.
    pub target: Vec3,
    /// Rotation about +Y; 0 puts the eye on +Z of the target (front view), +pi/2 on +X.
    pub yaw: f32,
    /// Elevation; 0 level, +pi/2 looking straight down. Clamped to +-pi/2.
    pub pitch: f32,
    /// Eye to target, metres (> 0).
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Near and far clip distances, metres.
    pub near: f32,
    pub far: f32,
}

/// The smallest and largest orbit distances that zoom allows, metres.
pub const MIN_DISTANCE: f32 = 0.05;
pub const MAX_DISTANCE: f32 = 500.0;

impl Default for OrbitCamera {
    /// Looking at a standing character from the front and a little above.
    fn default() -> Self {
        OrbitCamera {
            target: Vec3::new(0.0, 0.9, 0.0),
            yaw: 0.5,
            pitch: 0.25,
            distance: 4.0,
            fov_y: 45f32.to_radians(),
            near: 0.05,
            far: 200.0,
        }
    }
}

impl OrbitCamera {
    /// A camera at `yaw`, `pitch` (degrees) and `distance` around the default target.
    pub fn from_degrees(yaw_deg: f32, pitch_deg: f32, distance: f32) -> OrbitCamera {
        let mut c = OrbitCamera {
            yaw: yaw_deg.to_radians(),
            ..OrbitCamera::default()
        };
        c.set_pitch(pitch_deg.to_radians());
        c.set_distance(distance);
        c
    }

    fn set_pitch(&mut self, pitch: f32) {
        let limit = std::f32::consts::FRAC_PI_2;
        self.pitch = if pitch.is_finite() {
            pitch.clamp(-limit, limit)
        } else {
            0.0
        };
    }

    fn set_distance(&mut self, d: f32) {
        self.distance = if d.is_finite() {
            d.clamp(MIN_DISTANCE, MAX_DISTANCE)
        } else {
            4.0
        };
    }

    /// Unit vector from the target towards the eye.
    pub fn back(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(sy * cp, sp, cy * cp)
    }

    /// Eye position, world space.
    pub fn eye(&self) -> Vec3 {
        self.target + self.back() * self.distance
    }

    /// Screen-right, world space (always horizontal, so straight-down views keep a heading).
    pub fn right(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        Vec3::new(cy, 0.0, -sy)
    }

    /// Screen-up, world space.
    pub fn up(&self) -> Vec3 {
        self.back().cross(self.right())
    }

    /// Orbits by `dyaw`, `dpitch` radians (pitch clamped to +-90 degrees).
    pub fn orbit(&mut self, dyaw: f32, dpitch: f32) {
        if dyaw.is_finite() {
            self.yaw = (self.yaw + dyaw).rem_euclid(std::f32::consts::TAU);
        }
        self.set_pitch(self.pitch + dpitch);
    }

    /// Moves the target (and eye) by `dx`, `dy` in units of the view's height at the target
    /// distance (dragging by the full window height moves by what the window shows).
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let view_height = 2.0 * self.distance * (self.fov_y * 0.5).tan();
        let delta = self.right() * dx * view_height + self.up() * dy * view_height;
        if delta.is_finite() {
            self.target += delta;
        }
    }

    /// Multiplies the distance by `factor` (< 1 zooms in), clamped to the allowed range.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.set_distance(self.distance * factor);
        }
    }

    /// Snaps to a numpad view, keeping target and distance.
    pub fn set_view(&mut self, view: ViewPreset) {
        let (yaw, pitch) = match view {
            ViewPreset::Front => (0.0, 0.0),
            ViewPreset::Right => (std::f32::consts::FRAC_PI_2, 0.0),
            ViewPreset::Top => (0.0, std::f32::consts::FRAC_PI_2),
        };
        self.yaw = yaw;
        self.pitch = pitch;
    }

    /// `view_from_world`: right-handed, camera looking down its -Z.
    pub fn view_from_world(&self) -> Mat4 {
        Mat4::look_to_rh(self.eye(), -self.back(), self.up())
    }

    /// `clip_from_view` for a viewport of `aspect` = width / height: Vulkan clip space with
    /// Y down and depth 0 (near) .. 1 (far).
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let mut m = Mat4::perspective_rh(self.fov_y, aspect, self.near, self.far);
        m.y_axis.y = -m.y_axis.y;
        m
    }

    /// `clip_from_world` for a viewport of `width` x `height` pixels.
    pub fn clip_from_world(&self, width: u32, height: u32) -> Mat4 {
        self.clip_from_view(width as f32 / height.max(1) as f32) * self.view_from_world()
    }

    /// Pixel coordinates (origin top-left, +y down, pixel centres at .5) of a world point, or
    /// `None` when it is behind the near plane.
    pub fn world_to_pixel(&self, point: Vec3, width: u32, height: u32) -> Option<Vec2> {
        project(self.clip_from_world(width, height), point, width, height)
    }
}

/// Pixel coordinates of `point` through `clip_from_world` (see [`OrbitCamera::world_to_pixel`]).
pub fn project(clip_from_world: Mat4, point: Vec3, width: u32, height: u32) -> Option<Vec2> {
    let clip = clip_from_world * point.extend(1.0);
    if clip.w <= 1e-6 || clip.z < 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(Vec2::new(
        (ndc.x * 0.5 + 0.5) * width as f32,
        (ndc.y * 0.5 + 0.5) * height as f32,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn front_view_looks_along_minus_z_with_plus_x_to_the_right() {
        let mut c = OrbitCamera::default();
        c.set_view(ViewPreset::Front);
        assert!(close(c.eye(), c.target + Vec3::Z * c.distance));
        let centre = c
            .world_to_pixel(c.target, 200, 100)
            .expect("target is visible");
        assert!((centre - Vec2::new(100.0, 50.0)).length() < 1e-3);
        let right = c
            .world_to_pixel(c.target + Vec3::X * 0.1, 200, 100)
            .expect("visible");
        let up = c
            .world_to_pixel(c.target + Vec3::Y * 0.1, 200, 100)
            .expect("visible");
        assert!(right.x > centre.x + 1.0 && (right.y - centre.y).abs() < 1e-3);
        assert!(
            up.y < centre.y - 1.0,
            "+Y is up on screen (smaller pixel y)"
        );
    }

    #[test]
    fn right_and_top_views() {
        let mut c = OrbitCamera::default();
        c.set_view(ViewPreset::Right);
        assert!(close(c.back(), Vec3::X));
        c.set_view(ViewPreset::Top);
        assert!(close(c.back(), Vec3::Y));
        assert!(
            close(c.up(), -Vec3::Z),
            "top view: scene -Z is up on screen, got {}",
            c.up()
        );
        assert!(c.view_from_world().is_finite());
        let centre = c.world_to_pixel(c.target, 100, 100).expect("visible");
        let back = c
            .world_to_pixel(c.target - Vec3::Z * 0.1, 100, 100)
            .expect("visible");
        assert!(back.y < centre.y);
    }

    #[test]
    fn depth_is_zero_to_one_between_near_and_far() {
        let c = OrbitCamera::default();
        let m = c.clip_from_world(100, 100);
        let near = m * (c.eye() - c.back() * c.near).extend(1.0);
        let far = m * (c.eye() - c.back() * c.far).extend(1.0);
        assert!((near.z / near.w).abs() < 1e-4);
        assert!((far.z / far.w - 1.0).abs() < 1e-4);
        assert!(
            c.world_to_pixel(c.eye() + c.back(), 100, 100).is_none(),
            "behind the eye"
        );
    }

    #[test]
    fn orbit_pan_zoom_keep_invariants() {
        let mut c = OrbitCamera::default();
        c.orbit(0.3, 10.0);
        assert!(
            (c.pitch - std::f32::consts::FRAC_PI_2).abs() < 1e-6,
            "pitch clamps"
        );
        assert!((c.right().dot(c.back())).abs() < 1e-6 && (c.up().length() - 1.0).abs() < 1e-5);
        let before = c.target;
        let d = c.distance;
        c.pan(0.5, 0.0);
        assert!(((c.target - before).length() - d * (c.fov_y * 0.5).tan()).abs() < 1e-4);
        assert!((c.target - before).dot(c.right()) > 0.0);
        c.zoom(0.5);
        assert!((c.distance - d * 0.5).abs() < 1e-6);
        c.zoom(1e-9);
        assert_eq!(c.distance, MIN_DISTANCE);
        c.zoom(f32::NAN);
        assert_eq!(c.distance, MIN_DISTANCE);
        let from = OrbitCamera::from_degrees(90.0, 0.0, 3.0);
        assert!(close(from.eye(), from.target + Vec3::X * 3.0));
    }
}
