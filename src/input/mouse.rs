//! The desktop mouse fallback's maths: picking an effector cube with a ray, dragging it in the
//! camera-facing plane and pushing it in depth with the wheel. The caller supplies rays in
//! scene space (from its camera); no window or event types here. Must not touch: devices,
//! windows, rendering.

use glam::Vec3;

/// A ray in scene space. `dir` need not be unit length but must not be zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray { origin, dir }
    }

    pub fn at(&self, s: f32) -> Vec3 {
        self.origin + self.dir * s
    }
}

/// The nearest cube hit by `ray` among cubes centred at `centers` with half-size `half`
/// (axis-aligned), as (index, ray parameter). Cubes behind the origin are not hit.
pub fn pick(ray: &Ray, centers: &[Vec3], half: f32) -> Option<(usize, f32)> {
    let inv = ray.dir.recip();
    let mut best: Option<(usize, f32)> = None;
    for (i, c) in centers.iter().enumerate() {
        let t0 = (*c - Vec3::splat(half) - ray.origin) * inv;
        let t1 = (*c + Vec3::splat(half) - ray.origin) * inv;
        let near = t0.min(t1).max_element();
        let far = t0.max(t1).min_element();
        // NaN (a zero direction component on a slab's edge) compares false: no hit.
        if near <= far && far >= 0.0 {
            let s = near.max(0.0);
            if best.is_none_or(|(_, b)| s < b) {
                best = Some((i, s));
            }
        }
    }
    best
}

/// One drag of an effector: the plane through the effector facing the camera, and the
/// offset between the point grabbed on it and the effector (kept for the whole drag, so the
/// effector does not jump to the cursor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MouseDrag {
    /// Unit normal of the drag plane: the camera's viewing direction.
    pub normal: Vec3,
    /// A point of the plane (the effector's position, moved by the wheel).
    pub point: Vec3,
    /// Effector position minus the grabbed point.
    pub offset: Vec3,
}

impl MouseDrag {
    /// Starts dragging the effector at `target` with the cursor's `ray`; `camera_forward`
    /// is the viewing direction. `None` when the forward vector is zero or the ray is parallel
    /// to the plane.
    pub fn begin(ray: &Ray, target: Vec3, camera_forward: Vec3) -> Option<MouseDrag> {
        let normal = camera_forward.try_normalize()?;
        let mut d = MouseDrag {
            normal,
            point: target,
            offset: Vec3::ZERO,
        };
        let hit = d.hit(ray)?;
        d.offset = target - hit;
        Some(d)
    }

    fn hit(&self, ray: &Ray) -> Option<Vec3> {
        let denom = ray.dir.dot(self.normal);
        if denom.abs() < 1e-6 || !denom.is_finite() {
            return None;
        }
        let s = (self.point - ray.origin).dot(self.normal) / denom;
        (s.is_finite() && s >= 0.0).then(|| ray.at(s))
    }

    /// The effector's position for the cursor's current `ray`; `None` (keep the last target)
    /// when the ray misses the plane.
    pub fn update(&self, ray: &Ray) -> Option<Vec3> {
        self.hit(ray).map(|p| p + self.offset)
    }

    /// Pushes the drag plane away from the camera by `notches * step` metres (negative pulls
    /// it closer) and returns the effector's position for `ray`.
    pub fn wheel(&mut self, notches: f32, step: f32, ray: &Ray) -> Option<Vec3> {
        if notches.is_finite() && step.is_finite() {
            self.point += self.normal * (notches * step);
        }
        self.update(ray)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_nearest_cube_in_front() {
        let ray = Ray::new(Vec3::new(0.0, 1.0, 5.0), Vec3::NEG_Z);
        let centers = [
            Vec3::new(0.0, 1.0, -1.0),
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::new(3.0, 1.0, 2.0),
            Vec3::new(0.0, 1.0, 9.0),
        ];
        let (i, s) = pick(&ray, &centers, 0.05).unwrap();
        assert_eq!(i, 1);
        assert!((s - 3.95).abs() < 1e-5);
        assert_eq!(pick(&Ray::new(Vec3::ZERO, Vec3::Y), &centers, 0.05), None);
        assert_eq!(pick(&ray, &[], 0.05), None);
    }

    #[test]
    fn drag_moves_in_the_camera_plane_keeping_the_grab_offset() {
        let eye = Vec3::new(0.0, 1.0, 5.0);
        let target = Vec3::new(0.0, 1.0, 0.0);
        // Grab 2 cm to the right of the cube's centre.
        let ray0 = Ray::new(eye, Vec3::new(0.02, 0.0, -5.0));
        let d = MouseDrag::begin(&ray0, target, Vec3::NEG_Z).unwrap();
        assert!(
            (d.update(&ray0).unwrap() - target).length() < 1e-6,
            "no jump on grab"
        );
        let ray1 = Ray::new(eye, Vec3::new(0.52, 0.5, -5.0));
        let p = d.update(&ray1).unwrap();
        assert!((p - Vec3::new(0.5, 1.5, 0.0)).length() < 1e-5, "{p}");
        assert_eq!(p.z, 0.0, "stays in the plane facing the camera");
        assert_eq!(d.update(&Ray::new(eye, Vec3::X)), None, "parallel ray");
        assert_eq!(
            d.update(&Ray::new(eye, Vec3::Z)),
            None,
            "plane behind the camera"
        );
    }

    #[test]
    fn wheel_pushes_in_depth() {
        let eye = Vec3::new(0.0, 1.0, 5.0);
        let ray = Ray::new(eye, Vec3::new(0.0, 0.0, -1.0));
        let mut d = MouseDrag::begin(&ray, Vec3::new(0.0, 1.0, 0.0), Vec3::NEG_Z).unwrap();
        let p = d.wheel(2.0, 0.1, &ray).unwrap();
        assert!((p - Vec3::new(0.0, 1.0, -0.2)).length() < 1e-6, "{p}");
        let p = d.wheel(-4.0, 0.1, &ray).unwrap();
        assert!((p - Vec3::new(0.0, 1.0, 0.2)).length() < 1e-6, "{p}");
        assert_eq!(MouseDrag::begin(&ray, Vec3::ZERO, Vec3::ZERO), None);
    }
}
