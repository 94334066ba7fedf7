//! Pixel rectangles that surely cover a skinned mesh, a box or a path on screen (pure maths):
//! the renderer limits the paths it draws over the character to them. Must not record commands.

use glam::{Mat4, Vec2, Vec3};

/// The bind-pose box of the vertices a joint moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointBox {
    pub joint: u16,
    pub min: Vec3,
    pub max: Vec3,
}

impl JointBox {
    pub fn corners(&self) -> [Vec3; 8] {
        box_corners(self.min, self.max)
    }
}

/// The eight corners of the box `[min, max]`.
pub fn box_corners(min: Vec3, max: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    })
}

/// For every joint, the box of the bind-pose vertices it moves (weight > 0). A skinned vertex
/// `sum w_j M_j v` is then a convex combination of points `M_j v` inside the moved boxes
/// `M_j box_j`, so the corners of the moved boxes bound it. `None` when that does not hold:
/// a weight that is negative or not finite, or weights that do not sum to 1.
pub fn joint_boxes(
    positions: &[[f32; 3]],
    joints: &[[u16; 4]],
    weights: &[[f32; 4]],
) -> Option<Vec<JointBox>> {
    let mut boxes: Vec<JointBox> = Vec::new();
    let mut slot: std::collections::HashMap<u16, usize> = std::collections::HashMap::new();
    for ((p, j), w) in positions.iter().zip(joints).zip(weights) {
        if w.iter().any(|x| !(x.is_finite() && *x >= 0.0))
            || (w.iter().sum::<f32>() - 1.0).abs() > 1e-3
        {
            return None;
        }
        let v = Vec3::from_array(*p);
        if !v.is_finite() {
            return None;
        }
        for (&joint, &weight) in j.iter().zip(w) {
            if weight == 0.0 {
                continue;
            }
            let i = *slot.entry(joint).or_insert_with(|| {
                boxes.push(JointBox {
                    joint,
                    min: v,
                    max: v,
                });
                boxes.len() - 1
            });
            boxes[i].min = boxes[i].min.min(v);
            boxes[i].max = boxes[i].max.max(v);
        }
    }
    Some(boxes)
}

/// An axis-aligned rectangle in pixels (y down), `min` inclusive, `max` exclusive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelRect {
    pub min: Vec2,
    pub max: Vec2,
}

impl PixelRect {
    pub fn union(self, other: PixelRect) -> PixelRect {
        PixelRect {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    pub fn expand(self, by: f32) -> PixelRect {
        PixelRect {
            min: self.min - Vec2::splat(by),
            max: self.max + Vec2::splat(by),
        }
    }

    pub fn intersects(&self, other: &PixelRect) -> bool {
        self.min.x < other.max.x
            && other.min.x < self.max.x
            && self.min.y < other.max.y
            && other.min.y < self.max.y
    }

    /// The whole pixels of the rectangle inside a `width` x `height` target: `(x, y, w, h)`,
    /// `None` when none are.
    pub fn clamped(&self, width: u32, height: u32) -> Option<(u32, u32, u32, u32)> {
        let x0 = self.min.x.floor().max(0.0);
        let y0 = self.min.y.floor().max(0.0);
        let x1 = self.max.x.ceil().min(width as f32);
        let y1 = self.max.y.ceil().min(height as f32);
        (x1 > x0 && y1 > y0).then_some((x0 as u32, y0 as u32, (x1 - x0) as u32, (y1 - y0) as u32))
    }
}

/// The rectangle around the projections of `points` through `clip_from_world` onto a
/// `width` x `height` target: it covers every pixel of any triangle with corners in their
/// convex hull. `None` when a point is not in front of the eye (then it bounds nothing) or
/// there are none.
pub fn pixel_rect(
    clip_from_world: Mat4,
    width: f32,
    height: f32,
    points: impl IntoIterator<Item = Vec3>,
) -> Option<PixelRect> {
    let mut rect: Option<PixelRect> = None;
    for p in points {
        let clip = clip_from_world * p.extend(1.0);
        if !(clip.is_finite() && clip.w > 1e-6) {
            return None;
        }
        let px = Vec2::new(
            (clip.x / clip.w * 0.5 + 0.5) * width,
            (clip.y / clip.w * 0.5 + 0.5) * height,
        );
        let r = PixelRect { min: px, max: px };
        rect = Some(rect.map_or(r, |a| a.union(r)));
    }
    rect
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::camera::{project, OrbitCamera};
    use glam::Quat;

    #[test]
    fn joint_boxes_hold_the_vertices_each_joint_moves() {
        let positions = [[0.0, 0.0, 0.0], [1.0, 2.0, 0.0], [-1.0, 1.0, 3.0]];
        let joints = [[0, 0, 0, 0], [0, 1, 0, 0], [1, 2, 0, 0]];
        let weights = [
            [1.0, 0.0, 0.0, 0.0],
            [0.5, 0.5, 0.0, 0.0],
            [0.25, 0.75, 0.0, 0.0],
        ];
        let boxes = joint_boxes(&positions, &joints, &weights).expect("bounded");
        let find = |j| boxes.iter().find(|b| b.joint == j).copied().expect("joint");
        assert_eq!(find(0).min, Vec3::ZERO);
        assert_eq!(find(0).max, Vec3::new(1.0, 2.0, 0.0));
        assert_eq!(find(1).min, Vec3::new(-1.0, 1.0, 0.0));
        assert_eq!(find(1).max, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(find(2).min, Vec3::new(-1.0, 1.0, 3.0));
        assert_eq!(boxes.len(), 3);
    }

    #[test]
    fn weights_that_are_not_a_convex_combination_give_no_boxes() {
        let p = [[0.0; 3]];
        let j = [[0, 1, 0, 0]];
        assert!(joint_boxes(&p, &j, &[[0.5, 0.4, 0.0, 0.0]]).is_none());
        assert!(joint_boxes(&p, &j, &[[1.5, -0.5, 0.0, 0.0]]).is_none());
        assert!(joint_boxes(&p, &j, &[[f32::NAN, 1.0, 0.0, 0.0]]).is_none());
    }

    /// Skinned vertices under random joint matrices project inside the rectangle of the moved
    /// joint boxes.
    #[test]
    fn the_rectangle_of_moved_joint_boxes_covers_every_skinned_vertex() {
        let mut seed = 12345u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
        };
        let n = 200;
        let positions: Vec<[f32; 3]> = (0..n)
            .map(|_| [rnd() * 0.3, 1.0 + rnd() * 0.8, rnd() * 0.2])
            .collect();
        let joints: Vec<[u16; 4]> = (0..n)
            .map(|i| [(i % 5) as u16, ((i / 5) % 5) as u16, 0, 0])
            .collect();
        let weights: Vec<[f32; 4]> = (0..n)
            .map(|_| {
                let a = 0.5 + 0.5 * rnd();
                [a, 1.0 - a, 0.0, 0.0]
            })
            .collect();
        let boxes = joint_boxes(&positions, &joints, &weights).expect("bounded");
        let camera = OrbitCamera::from_degrees(30.0, 10.0, 3.0);
        let (w, h) = (640u32, 360u32);
        let clip = camera.clip_from_world(w, h);
        for _ in 0..20 {
            let skin: Vec<Mat4> = (0..5)
                .map(|_| {
                    Mat4::from_rotation_translation(
                        Quat::from_euler(glam::EulerRot::XYZ, rnd() * 2.0, rnd() * 2.0, rnd()),
                        Vec3::new(rnd() * 0.3, rnd() * 0.3, rnd() * 0.3),
                    )
                })
                .collect();
            let rect = pixel_rect(
                clip,
                w as f32,
                h as f32,
                boxes.iter().flat_map(|b| {
                    b.corners()
                        .map(|c| skin[b.joint as usize].transform_point3(c))
                }),
            )
            .expect("in front of the eye");
            for i in 0..n {
                let v = Vec3::from_array(positions[i]);
                let m = skin[joints[i][0] as usize] * weights[i][0]
                    + skin[joints[i][1] as usize] * weights[i][1];
                let p = project(clip, m.transform_point3(v), w, h).expect("visible");
                assert!(
                    p.x >= rect.min.x - 1e-3
                        && p.y >= rect.min.y - 1e-3
                        && p.x <= rect.max.x + 1e-3
                        && p.y <= rect.max.y + 1e-3,
                    "{p} outside {rect:?}"
                );
            }
        }
    }

    #[test]
    fn points_behind_the_eye_bound_nothing() {
        let camera = OrbitCamera::from_degrees(0.0, 0.0, 3.0);
        let clip = camera.clip_from_world(100, 100);
        let eye = camera.eye();
        assert!(pixel_rect(clip, 100.0, 100.0, [Vec3::ZERO, eye + camera.back()]).is_none());
        assert!(pixel_rect(clip, 100.0, 100.0, [Vec3::ZERO]).is_some());
        assert!(pixel_rect(clip, 100.0, 100.0, []).is_none());
    }

    #[test]
    fn rectangles_clamp_to_whole_pixels_of_the_target() {
        let r = PixelRect {
            min: Vec2::new(-3.5, 10.2),
            max: Vec2::new(20.1, 500.0),
        };
        assert_eq!(r.clamped(100, 50), Some((0, 10, 21, 40)));
        let outside = PixelRect {
            min: Vec2::new(120.0, 0.0),
            max: Vec2::new(130.0, 10.0),
        };
        assert_eq!(outside.clamped(100, 50), None);
        assert!(r.intersects(&r.expand(1.0)));
        assert!(!r.intersects(&outside));
    }
}
