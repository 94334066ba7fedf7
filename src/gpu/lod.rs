//! Level of detail of the trajectory paths: simplified copies of a path at growing tolerances
//! (built once per upload, never per frame) and the per-frame choice of the coarsest copy whose
//! distance to the full path stays under [`MAX_ERROR_PX`] on screen. Pure maths on glam types;
//! must not hold Vulkan objects.

use glam::{Mat4, Vec3, Vec4Swizzles};

use super::scene::{farthest_from_chord, PATH_TOLERANCE};

/// The largest on-screen distance, pixels, between a drawn path and its full-detail polyline.
pub const MAX_ERROR_PX: f32 = 0.5;
/// Tolerance of the first simplified level, metres; each further level is sqrt(2) coarser.
pub const FIRST_TOLERANCE: f32 = PATH_TOLERANCE * std::f32::consts::SQRT_2;
/// Levels stop at this tolerance, metres (or when a level is down to its two end points).
pub const LAST_TOLERANCE: f32 = 0.25;

/// One copy of a path: its points `[x, y, z, t]` and how far (metres) they may stray from the
/// full-detail points (0 for the full path itself).
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub tolerance: f32,
    pub points: Vec<[f32; 4]>,
}

/// The full path (level 0) and its Douglas-Peucker simplifications (`scene::simplify`) at
/// [`FIRST_TOLERANCE`] * sqrt(2)^k, each of the full path directly (so its tolerance is its
/// distance to level 0), up to [`LAST_TOLERANCE`]. A level is kept only when it has at most 7/8
/// of the points of the last kept one, so that all levels together hold at most 8 times the
/// full path's points. One subdivision of the path serves every level ([`split_tolerances`]).
pub fn levels(points: &[[f32; 4]]) -> Vec<Level> {
    let keep = split_tolerances(points, FIRST_TOLERANCE);
    let mut out = vec![Level {
        tolerance: 0.0,
        points: points.to_vec(),
    }];
    let mut tolerance = FIRST_TOLERANCE;
    while tolerance <= LAST_TOLERANCE && out.last().is_some_and(|l| l.points.len() > 2) {
        let tol2 = tolerance * tolerance;
        let simplified: Vec<[f32; 4]> = points
            .iter()
            .zip(&keep)
            .filter(|(_, &k)| k > tol2)
            .map(|(p, _)| *p)
            .collect();
        if out
            .last()
            .is_some_and(|l| simplified.len() * 8 <= l.points.len() * 7)
        {
            out.push(Level {
                tolerance,
                points: simplified,
            });
        }
        tolerance *= std::f32::consts::SQRT_2;
    }
    out
}

/// For every point, the squared tolerance below which `scene::simplify` keeps it (infinite for the
/// end points, 0 for points dropped at every tolerance from `finest` up): Douglas-Peucker
/// splits a span at its farthest point and keeps it when that distance exceeds the tolerance
/// and every split leading to the span did too, so a point's value is the smallest squared
/// distance along its chain of splits. Spans are not split below `finest`.
fn split_tolerances(points: &[[f32; 4]], finest: f32) -> Vec<f32> {
    let n = points.len();
    let mut keep = vec![0.0f32; n];
    if n == 0 {
        return keep;
    }
    keep[0] = f32::INFINITY;
    keep[n - 1] = f32::INFINITY;
    let finest2 = finest * finest;
    let mut stack = vec![(0usize, n - 1, f32::INFINITY)];
    while let Some((a, b, above)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        // The farthest point from the chord, as `scene::simplify` finds it.
        let worst = farthest_from_chord(points, a, b);
        if worst.0 > finest2 {
            let t = worst.0.min(above);
            keep[worst.1] = t;
            stack.push((a, worst.1, t));
            stack.push((worst.1, b, t));
        }
    }
    keep
}

/// Axis-aligned box around a path's points, world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    /// The box around `points` (`None` when empty).
    pub fn of(points: &[[f32; 4]]) -> Option<Bounds> {
        let mut it = points.iter().map(|p| Vec3::new(p[0], p[1], p[2]));
        let first = it.next()?;
        Some(it.fold(
            Bounds {
                min: first,
                max: first,
            },
            |b, p| Bounds {
                min: b.min.min(p),
                max: b.max.max(p),
            },
        ))
    }

    pub fn corners(&self) -> [Vec3; 8] {
        super::cover::box_corners(self.min, self.max)
    }
}

/// An upper bound on how many pixels a displacement of one metre moves a point inside `b` on
/// a `width` x `height` viewport through `clip_from_world` (Vulkan clip space), for points that
/// are on screen; `None` when part of the box is at or behind the eye (no bound).
///
/// With `(x, y, z, w) = M (p, 1)` and a displacement `d` that ends at `q = p + d`, exactly
/// `x_q / w_q - x_p / w_p = (Mx.d - (x_p / w_p) Mw.d) / w_q`, so the pixel offset is
/// `(G d - g (Mw.d)) / w_q` with `G` the rows x, y of `M` scaled by half the viewport and `g`
/// the point's normalised device coordinates scaled the same way. Both `p` and `q` lie in the
/// box when `q` is on a simplification of the points (its vertices are some of the points), so
/// `w_q >= min w` over the box's corners, and `|ndc| <= 1` for a point on screen.
pub fn pixels_per_metre(clip_from_world: Mat4, width: f32, height: f32, b: &Bounds) -> Option<f32> {
    let m = clip_from_world.transpose(); // rows of M as columns
    let (row_x, row_y, row_w) = (m.x_axis, m.y_axis, m.w_axis);
    let mut w_min = f32::INFINITY;
    let (mut ndc_x, mut ndc_y) = (0.0f32, 0.0f32);
    for c in b.corners() {
        let clip = clip_from_world * c.extend(1.0);
        w_min = w_min.min(clip.w);
        if clip.w > 0.0 {
            ndc_x = ndc_x.max((clip.x / clip.w).abs());
            ndc_y = ndc_y.max((clip.y / clip.w).abs());
        }
    }
    if !(w_min.is_finite() && w_min > 1e-6) {
        return None;
    }
    let (hw, hh) = (0.5 * width, 0.5 * height);
    // Spectral norm of G (2x3): the larger eigenvalue of G G^T.
    let a = row_x.xyz() * hw;
    let c = row_y.xyz() * hh;
    let (aa, cc, ac) = (a.dot(a), c.dot(c), a.dot(c));
    let half_trace = 0.5 * (aa + cc);
    let g_norm = (half_trace + (0.25 * (aa - cc) * (aa - cc) + ac * ac).sqrt()).sqrt();
    let ndc = Vec3::new(hw * ndc_x.min(1.0), hh * ndc_y.min(1.0), 0.0).length();
    let bound = (g_norm + ndc * row_w.xyz().length()) / w_min;
    bound.is_finite().then_some(bound)
}

/// The coarsest of `tolerances` (metres, increasing, the first one 0) that keeps the error
/// under [`MAX_ERROR_PX`] at `pixels_per_metre`; level 0 without a bound.
pub fn choose(tolerances: &[f32], pixels_per_metre: Option<f32>) -> usize {
    let Some(ppm) = pixels_per_metre else {
        return 0;
    };
    tolerances
        .iter()
        .rposition(|&t| t * ppm <= MAX_ERROR_PX)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::super::scene::simplify;
    use super::*;
    use crate::core::camera::{project, OrbitCamera};
    use glam::Vec2;

    /// A dense wavy loop around the default camera's target.
    fn curve(n: usize) -> Vec<[f32; 4]> {
        (0..n)
            .map(|i| {
                let a = i as f32 * 0.004;
                [
                    0.5 * a.cos(),
                    1.0 + 0.4 * (1.3 * a).sin(),
                    0.4 * a.sin(),
                    i as f32 / 120.0,
                ]
            })
            .collect()
    }

    fn v(p: &[f32; 4]) -> Vec3 {
        Vec3::new(p[0], p[1], p[2])
    }

    fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
        let ab = b - a;
        let h = if ab.length_squared() > 0.0 {
            ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - a - ab * h).length()
    }

    /// The largest pixel distance from a projected point of `full` to the projected `drawn`.
    fn screen_error(full: &[[f32; 4]], drawn: &[[f32; 4]], m: Mat4, w: u32, h: u32) -> f32 {
        let drawn: Vec<Vec2> = drawn
            .iter()
            .map(|p| project(m, v(p), w, h).expect("in front"))
            .collect();
        full.iter()
            .filter_map(|p| project(m, v(p), w, h))
            .filter(|p| p.x >= 0.0 && p.y >= 0.0 && p.x <= w as f32 && p.y <= h as f32)
            .map(|p| {
                drawn
                    .windows(2)
                    .map(|s| segment_distance(p, s[0], s[1]))
                    .fold(f32::INFINITY, f32::min)
            })
            .fold(0.0, f32::max)
    }

    /// Pixels moved per metre, numerically, at the on-screen points of `pts`.
    fn largest_pixels_per_metre(pts: &[[f32; 4]], m: Mat4, w: u32, h: u32) -> f32 {
        let step = 1e-3;
        let dirs = [
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            Vec3::new(1.0, 1.0, 0.0).normalize(),
            Vec3::new(1.0, 0.0, 1.0).normalize(),
            Vec3::new(0.0, 1.0, 1.0).normalize(),
            Vec3::new(1.0, -1.0, 1.0).normalize(),
        ];
        let mut best = 0.0f32;
        for p in pts.iter().step_by(7) {
            let Some(a) = project(m, v(p), w, h) else {
                continue;
            };
            if a.x < 0.0 || a.y < 0.0 || a.x > w as f32 || a.y > h as f32 {
                continue;
            }
            for d in dirs {
                for s in [step, -step] {
                    if let Some(b) = project(m, v(p) + d * s, w, h) {
                        best = best.max((b - a).length() / step);
                    }
                }
            }
        }
        best
    }

    #[test]
    fn levels_are_the_simplifications_at_their_tolerances() {
        let pts = curve(3000);
        let lv = levels(&pts);
        assert!(lv.len() > 3);
        for l in &lv[1..] {
            assert_eq!(l.points, simplify(&pts, l.tolerance), "at {}", l.tolerance);
        }
    }

    #[test]
    fn levels_get_coarser_and_keep_the_ends() {
        let pts = curve(6000);
        let lv = levels(&pts);
        assert!(lv.len() >= 6, "{} levels", lv.len());
        assert_eq!(lv[0].points, pts);
        assert_eq!(lv[0].tolerance, 0.0);
        for w in lv.windows(2) {
            assert!(w[1].tolerance > w[0].tolerance);
            assert!(w[1].points.len() * 8 <= w[0].points.len() * 7);
        }
        for l in &lv {
            assert_eq!(l.points.first(), pts.first());
            assert_eq!(l.points.last(), pts.last());
            assert!(l.points.windows(2).all(|w| w[0][3] < w[1][3]));
        }
        assert_eq!(levels(&pts[..2]).len(), 1);
        // Noise a few millimetres high: the finest levels barely shrink and are left out.
        let noisy: Vec<[f32; 4]> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                [
                    p[0] + 0.003 * ((i * 7919) % 13) as f32 / 13.0,
                    p[1],
                    p[2],
                    p[3],
                ]
            })
            .collect();
        let lv = levels(&noisy);
        let total: usize = lv.iter().map(|l| l.points.len()).sum();
        assert!(total <= 8 * noisy.len(), "{total} points in all levels");
    }

    #[test]
    fn the_chosen_level_stays_within_the_pixel_error() {
        let pts = curve(6000);
        let lv = levels(&pts);
        let tolerances: Vec<f32> = lv.iter().map(|l| l.tolerance).collect();
        let bounds = Bounds::of(&pts).expect("points");
        let (w, h) = (1280, 720);
        let mut coarse = 0;
        for (yaw, pitch, dist) in [
            (30.0, 15.0, 4.0),
            (-60.0, 40.0, 2.5),
            (170.0, -10.0, 8.0),
            (0.0, 89.0, 30.0),
            (90.0, 0.0, 1.2),
        ] {
            let cam = OrbitCamera::from_degrees(yaw, pitch, dist);
            let m = cam.clip_from_world(w, h);
            let ppm = pixels_per_metre(m, w as f32, h as f32, &bounds);
            let k = choose(&tolerances, ppm);
            if k > 0 {
                coarse += 1;
            }
            let err = screen_error(&pts, &lv[k].points, m, w, h);
            assert!(
                err <= MAX_ERROR_PX,
                "camera {yaw},{pitch},{dist}: level {k} is {err} px off"
            );
            // The bound holds, and is not so loose that the levels go unused.
            if let Some(ppm) = ppm {
                let actual = largest_pixels_per_metre(&pts, m, w, h);
                assert!(actual <= ppm * 1.001, "{actual} > bound {ppm}");
                assert!(ppm <= 2.0 * actual, "bound {ppm} vs {actual}");
            }
        }
        assert!(coarse >= 3, "simplified levels are used ({coarse} cameras)");
    }

    #[test]
    fn boxes_reaching_behind_the_eye_get_the_full_path() {
        let cam = OrbitCamera::from_degrees(0.0, 0.0, 1.0);
        let m = cam.clip_from_world(640, 480);
        let around_eye = Bounds {
            min: cam.eye() - Vec3::splat(0.5),
            max: cam.eye() + Vec3::splat(0.5),
        };
        assert_eq!(pixels_per_metre(m, 640.0, 480.0, &around_eye), None);
        assert_eq!(choose(&[0.0, 0.001, 0.002], None), 0);
        // Farther away, fewer pixels per metre.
        let near = Bounds {
            min: Vec3::new(-0.1, 0.8, -0.1),
            max: Vec3::new(0.1, 1.0, 0.1),
        };
        let far = Bounds {
            min: near.min - Vec3::Z * 5.0,
            max: near.max - Vec3::Z * 5.0,
        };
        let a = pixels_per_metre(m, 640.0, 480.0, &near).expect("in front");
        let b = pixels_per_metre(m, 640.0, 480.0, &far).expect("in front");
        assert!(b < a, "{b} < {a}");
        assert_eq!(choose(&[0.0, 0.001, 0.002], Some(f32::INFINITY)), 0);
    }
}
