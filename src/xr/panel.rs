//! The in-headset timeline panel's geometry: a flat quad in the stage, where a hand's pointing
//! ray meets it (in panel pixels), pure glam. Must not touch OpenXR types, egui or the GPU.

#![forbid(unsafe_code)]

use glam::{Quat, Vec2, Vec3};

use super::view::Pose;

/// A quad in stage space: centre and orientation (its +Z faces the viewer), size in metres,
/// resolution in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Panel {
    pub pose: Pose,
    /// Width and height, metres.
    pub size: Vec2,
    /// Width and height, pixels.
    pub pixels: (u32, u32),
}

impl Panel {
    /// Below and to the left of a user standing at the stage origin, tilted up towards the
    /// eyes: reachable by pointing, out of the way of the character in front.
    pub fn beside_user() -> Panel {
        let tilt = Quat::from_rotation_x(-0.5);
        let turn = Quat::from_rotation_y(0.35);
        Panel {
            pose: Pose {
                orientation: turn * tilt,
                position: Vec3::new(-0.35, 1.05, -0.45),
            },
            size: Vec2::new(0.56, 0.2275),
            pixels: (640, 260),
        }
    }

    /// Where the ray from `origin` along `direction` (stage space) meets the panel's face, in
    /// panel pixels from the top-left corner; `None` when it misses, runs parallel, starts
    /// behind the panel or points away.
    pub fn hit(&self, origin: Vec3, direction: Vec3) -> Option<Vec2> {
        let dir = direction.try_normalize()?;
        let normal = self.pose.orientation * Vec3::Z;
        let denom = dir.dot(normal);
        // Only a ray coming at the front face counts.
        if denom > -1e-4 || !origin.is_finite() {
            return None;
        }
        let t = (self.pose.position - origin).dot(normal) / denom;
        if !(0.0..=20.0).contains(&t) {
            return None;
        }
        let local = self.pose.orientation.conjugate() * (origin + dir * t - self.pose.position);
        let u = local.x / self.size.x + 0.5;
        let v = 0.5 - local.y / self.size.y;
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            return None;
        }
        Some(Vec2::new(
            u * self.pixels.0 as f32,
            v * self.pixels.1 as f32,
        ))
    }
}

/// The pointing ray of a hand or controller pose: from its position along its -Z (OpenXR's
/// forward for grip and aim poses, and the direction of the fingers for a palm).
pub fn pointing_ray(p: &Pose) -> (Vec3, Vec3) {
    (p.position, p.orientation * Vec3::NEG_Z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facing_panel() -> Panel {
        Panel {
            pose: Pose {
                orientation: Quat::IDENTITY,
                position: Vec3::new(0.0, 1.0, -1.0),
            },
            size: Vec2::new(0.4, 0.2),
            pixels: (400, 200),
        }
    }

    #[test]
    fn a_ray_at_the_centre_hits_the_middle_pixel() {
        let p = facing_panel();
        let hit = p.hit(Vec3::new(0.0, 1.0, 0.0), Vec3::NEG_Z).unwrap();
        assert!((hit - Vec2::new(200.0, 100.0)).length() < 1e-3, "{hit}");
    }

    #[test]
    fn up_and_right_on_the_panel_are_up_and_right_in_pixels() {
        let p = facing_panel();
        // 0.1 m right and 0.05 m up of the centre: three quarters across, a quarter down.
        let hit = p.hit(Vec3::new(0.1, 1.05, 0.0), Vec3::NEG_Z).unwrap();
        assert!((hit - Vec2::new(300.0, 50.0)).length() < 1e-3, "{hit}");
    }

    #[test]
    fn misses_parallel_rays_backs_and_rays_pointing_away() {
        let p = facing_panel();
        assert_eq!(p.hit(Vec3::new(0.0, 1.0, 0.0), Vec3::X), None);
        assert_eq!(p.hit(Vec3::new(0.0, 1.0, 0.0), Vec3::Z), None);
        // From behind, towards the viewer.
        assert_eq!(p.hit(Vec3::new(0.0, 1.0, -2.0), Vec3::Z), None);
        // Beside the panel.
        assert_eq!(p.hit(Vec3::new(0.5, 1.0, 0.0), Vec3::NEG_Z), None);
        assert_eq!(p.hit(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO), None);
        assert_eq!(p.hit(Vec3::splat(f32::NAN), Vec3::NEG_Z), None);
    }

    #[test]
    fn a_tilted_panel_is_hit_where_the_ray_meets_its_plane() {
        let mut p = facing_panel();
        p.pose.orientation = Quat::from_rotation_x(-0.5);
        // Aim at a point on the panel: centre + 0.05 m along its local up.
        let target = p.pose.position + p.pose.orientation * Vec3::new(0.0, 0.05, 0.0);
        let origin = Vec3::new(0.0, 1.6, 0.0);
        let hit = p.hit(origin, target - origin).unwrap();
        assert!((hit - Vec2::new(200.0, 50.0)).length() < 1e-2, "{hit}");
    }

    #[test]
    fn the_default_panel_is_reachable_by_pointing_from_the_waist() {
        let p = Panel::beside_user();
        let hand = Vec3::new(-0.2, 1.0, -0.1);
        let hit = p.hit(hand, p.pose.position - hand);
        assert!(hit.is_some());
        // The user's eyes see its front.
        let eye = Vec3::new(0.0, 1.6, 0.0);
        assert!(p.hit(eye, p.pose.position - eye).is_some());
    }

    #[test]
    fn pointing_rays_go_along_minus_z() {
        let (o, d) = pointing_ray(&Pose {
            orientation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            position: Vec3::ONE,
        });
        assert_eq!(o, Vec3::ONE);
        assert!((d - Vec3::NEG_X).length() < 1e-6);
    }
}
