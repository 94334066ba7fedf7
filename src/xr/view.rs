//! XR view maths: eye poses, per-eye asymmetric projections in Vulkan clip space and the
//! placement of the OpenXR stage in the scene. Must not touch: OpenXR handles or types, the
//! GPU, clocks or input (glam + std only; the session code converts `XrFovf` / `XrPosef`).
#![forbid(unsafe_code)]

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

use glam::{Mat4, Quat, Vec3, Vec4};

/// A view's field of view as `XrFovf`: radians from the view axis, left and down usually
/// negative, right and up usually positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fov {
    pub angle_left: f32,
    pub angle_right: f32,
    pub angle_up: f32,
    pub angle_down: f32,
}

/// The smallest accepted `tan(right) - tan(left)` and `tan(up) - tan(down)`.
const MIN_TAN_SPAN: f32 = 1e-3;

impl Fov {
    /// 90 degrees each way, symmetric: what [`projection`] uses in place of a degenerate fov.
    pub const SYMMETRIC_90: Fov = Fov {
        angle_left: -FRAC_PI_4,
        angle_right: FRAC_PI_4,
        angle_up: FRAC_PI_4,
        angle_down: -FRAC_PI_4,
    };

    /// `[tan left, tan right, tan up, tan down]` when the fov is usable: every angle finite
    /// and strictly inside +-90 degrees, right of left and up of down by at least 1e-3 in
    /// tangent. `None` otherwise.
    pub fn tangents(&self) -> Option<[f32; 4]> {
        let angles = [
            self.angle_left,
            self.angle_right,
            self.angle_up,
            self.angle_down,
        ];
        if angles
            .iter()
            .any(|a| !a.is_finite() || a.abs() >= FRAC_PI_2)
        {
            return None;
        }
        let t = angles.map(f32::tan);
        let [left, right, up, down] = t;
        let usable = t.iter().all(|v| v.is_finite())
            && right - left >= MIN_TAN_SPAN
            && up - down >= MIN_TAN_SPAN;
        usable.then_some(t)
    }
}

/// A rigid transform as `XrPosef`: `space_from_local`, the orientation a unit quaternion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub orientation: Quat,
    pub position: Vec3,
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        orientation: Quat::IDENTITY,
        position: Vec3::ZERO,
    };

    /// A pose from the runtime's `orientation` (x, y, z, w) and `position` (metres). `None`
    /// when any value is not finite or the quaternion's length is outside 0.5 ..= 2 (not a
    /// rotation: an invalid location); otherwise the quaternion is normalised.
    pub fn from_xr(orientation: [f32; 4], position: [f32; 3]) -> Option<Pose> {
        if orientation
            .iter()
            .chain(position.iter())
            .any(|v| !v.is_finite())
        {
            return None;
        }
        let q = Quat::from_array(orientation);
        let len = q.length();
        if !(0.5..=2.0).contains(&len) {
            return None;
        }
        Some(Pose {
            orientation: q / len,
            position: Vec3::from_array(position),
        })
    }

    /// `space_from_local` applied to a point.
    pub fn transform_point(&self, local: Vec3) -> Vec3 {
        unit(self.orientation) * local + finite(self.position)
    }
}

impl Default for Pose {
    fn default() -> Pose {
        Pose::IDENTITY
    }
}

/// The orientation normalised, identity when it has no usable length (so hand-built poses
/// never give NaN matrices).
fn unit(q: Quat) -> Quat {
    let len = q.length();
    if len.is_finite() && len > 1e-6 {
        q / len
    } else {
        Quat::IDENTITY
    }
}

/// `v`, or the origin when any component is not finite.
fn finite(v: Vec3) -> Vec3 {
    if v.is_finite() {
        v
    } else {
        Vec3::ZERO
    }
}

/// Depth convention of a projection. Both map into Vulkan's 0..1 depth range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Depth {
    /// Near plane at depth 0, far at 1 (test `LESS_OR_EQUAL`, clear to 1), as `core::camera`.
    Standard,
    /// Near plane at depth 1, far at 0 (test `GREATER_OR_EQUAL`, clear to 0).
    Reversed,
}

/// The near distance [`projection`] uses when the one given is not a positive normal number.
pub const FALLBACK_NEAR: f32 = 0.05;

/// `clip_from_view` for one eye, in Vulkan clip space: NDC x right, y down, depth 0..1 (see
/// [`Depth`]); the view looks down its -Z with +Y up. Asymmetric frusta as the OpenXR SDK's
/// `XrMatrix4x4f_CreateProjectionFov` for `GRAPHICS_VULKAN`.
///
/// Fallbacks, so the result is always finite: a fov that [`Fov::tangents`] rejects becomes
/// [`Fov::SYMMETRIC_90`]; a `near` that is not a positive normal number becomes
/// [`FALLBACK_NEAR`]; `far` = `None`, or not finite, or not beyond `near` (the SDK's rule)
/// puts the far plane at infinity.
pub fn projection(fov: &Fov, near: f32, far: Option<f32>, depth: Depth) -> Mat4 {
    let m = projection_unchecked(fov, near, far, depth);
    if m.is_finite() {
        m
    } else {
        projection_unchecked(&Fov::SYMMETRIC_90, FALLBACK_NEAR, None, depth)
    }
}

fn projection_unchecked(fov: &Fov, near: f32, far: Option<f32>, depth: Depth) -> Mat4 {
    let [left, right, up, down] = fov
        .tangents()
        .or_else(|| Fov::SYMMETRIC_90.tangents())
        .unwrap_or([-1.0, 1.0, 1.0, -1.0]);
    let near = if near.is_normal() && near > 0.0 {
        near
    } else {
        FALLBACK_NEAR
    };
    let far = far.filter(|f| f.is_finite() && *f > near);
    let width = right - left;
    // Vulkan: +Y down in clip space, so the height runs from up to down.
    let height = down - up;
    // clip.z = a * z + b with w = -z. Products are formed as n * (f / (f - n)) so that
    // large far planes cannot overflow.
    let (a, b) = match (far, depth) {
        (Some(f), Depth::Standard) => {
            let k = f / (f - near);
            (-k, -near * k)
        }
        (Some(f), Depth::Reversed) => {
            let k = f / (f - near);
            (near / (f - near), near * k)
        }
        (None, Depth::Standard) => (-1.0, -near),
        (None, Depth::Reversed) => (0.0, near),
    };
    Mat4::from_cols(
        Vec4::new(2.0 / width, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 2.0 / height, 0.0, 0.0),
        Vec4::new((right + left) / width, (up + down) / height, a, -1.0),
        Vec4::new(0.0, 0.0, b, 0.0),
    )
}

/// `view_from_stage`: the inverse of the eye's rigid transform (world to eye; the eye looks
/// down its local -Z with +Y up, the OpenXR convention).
pub fn view_from_stage(eye: &Pose) -> Mat4 {
    let inverse = unit(eye.orientation).conjugate();
    Mat4::from_rotation_translation(inverse, inverse * -finite(eye.position))
}

/// `stage_from_pose`: the pose's rigid transform as a matrix.
pub fn stage_from_pose(p: &Pose) -> Mat4 {
    Mat4::from_rotation_translation(unit(p.orientation), finite(p.position))
}

/// Where the OpenXR stage (origin on the floor where the user stands, -Z forward) lies in the
/// scene (the character at the origin facing +Z): `scene = offset + R_y(yaw) * stage`.
/// A positive yaw turns the user to the left (counter-clockwise seen from above). A yaw or
/// offset that is not finite counts as 0 / the scene origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Scene position of the stage origin, metres.
    pub offset: Vec3,
    /// Rotation of the stage about scene +Y, radians.
    pub yaw: f32,
}

impl Placement {
    /// How far in front of the character the default placement puts the user, metres.
    pub const DEFAULT_DISTANCE_M: f32 = 1.6;

    fn rotation(&self) -> Quat {
        Quat::from_rotation_y(if self.yaw.is_finite() { self.yaw } else { 0.0 })
    }

    /// `scene_from_stage`.
    pub fn scene_from_stage(&self) -> Mat4 {
        Mat4::from_rotation_translation(self.rotation(), finite(self.offset))
    }

    /// `stage_from_scene`, the inverse of [`Self::scene_from_stage`].
    pub fn stage_from_scene(&self) -> Mat4 {
        let inverse = self.rotation().conjugate();
        Mat4::from_rotation_translation(inverse, inverse * -finite(self.offset))
    }

    /// A stage-space pose (head, hand, controller) in scene space.
    pub fn pose_to_scene(&self, p: &Pose) -> Pose {
        let r = self.rotation();
        Pose {
            orientation: r * unit(p.orientation),
            position: finite(self.offset) + r * finite(p.position),
        }
    }

    /// `clip_from_scene` for one eye located in the stage:
    /// `projection * view_from_stage(eye) * stage_from_scene`.
    pub fn clip_from_scene(
        &self,
        eye: &Pose,
        fov: &Fov,
        near: f32,
        far: Option<f32>,
        depth: Depth,
    ) -> Mat4 {
        projection(fov, near, far, depth) * view_from_stage(eye) * self.stage_from_scene()
    }

    /// The eye's position in scene space.
    pub fn eye_in_scene(&self, eye: &Pose) -> Vec3 {
        self.pose_to_scene(eye).position
    }
}

impl Default for Placement {
    /// The user 1.6 m in front of the character, facing it: stage -Z (OpenXR forward) is
    /// scene -Z, towards the character, which faces the user.
    fn default() -> Placement {
        Placement {
            offset: Vec3::new(0.0, 0.0, Self::DEFAULT_DISTANCE_M),
            yaw: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NEAR: f32 = 0.05;
    const FAR: f32 = 100.0;

    /// A headset-like asymmetric fov (left eye: more to the outside, more below).
    const ASYM: Fov = Fov {
        angle_left: -0.95,
        angle_right: 0.72,
        angle_up: 0.80,
        angle_down: -0.93,
    };

    fn ndc(m: Mat4, p: Vec3) -> Vec3 {
        let c = m * p.extend(1.0);
        assert!(c.w > 0.0, "{p} is behind the eye");
        c.truncate() / c.w
    }

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    /// Deterministic pseudo-random numbers in 0..1 (no dependency, same every run).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    #[test]
    fn frustum_edges_map_to_the_ndc_square_with_vulkan_signs() {
        for depth in [Depth::Standard, Depth::Reversed] {
            for far in [Some(FAR), None] {
                let m = projection(&ASYM, NEAR, far, depth);
                let d = 3.0;
                let point = |tx: f32, ty: f32| Vec3::new(tx * d, ty * d, -d);
                let l = ndc(m, point(ASYM.angle_left.tan(), 0.0));
                let r = ndc(m, point(ASYM.angle_right.tan(), 0.0));
                let u = ndc(m, point(0.0, ASYM.angle_up.tan()));
                let dn = ndc(m, point(0.0, ASYM.angle_down.tan()));
                assert!(close(l.x, -1.0, 1e-5), "left edge {l}");
                assert!(close(r.x, 1.0, 1e-5), "right edge {r}");
                assert!(close(u.y, -1.0, 1e-5), "up is y = -1 in Vulkan, got {u}");
                assert!(close(dn.y, 1.0, 1e-5), "down is y = +1, got {dn}");
                // Corners too: x and y are independent.
                let c = ndc(m, point(ASYM.angle_right.tan(), ASYM.angle_down.tan()));
                assert!(close(c.x, 1.0, 1e-5) && close(c.y, 1.0, 1e-5), "{c}");
                // +X is right and +Y is up on screen.
                let centre = ndc(m, Vec3::new(0.0, 0.0, -d));
                let right = ndc(m, Vec3::new(0.1, 0.0, -d));
                let above = ndc(m, Vec3::new(0.0, 0.1, -d));
                assert!(right.x > centre.x && above.y < centre.y);
            }
        }
    }

    #[test]
    fn near_and_far_depths_for_both_conventions() {
        let std_m = projection(&ASYM, NEAR, Some(FAR), Depth::Standard);
        let rev_m = projection(&ASYM, NEAR, Some(FAR), Depth::Reversed);
        let at = |d: f32| Vec3::new(0.01 * d, -0.02 * d, -d);
        assert!(close(ndc(std_m, at(NEAR)).z, 0.0, 1e-5));
        assert!(close(ndc(std_m, at(FAR)).z, 1.0, 1e-5));
        assert!(close(ndc(rev_m, at(NEAR)).z, 1.0, 1e-5));
        assert!(close(ndc(rev_m, at(FAR)).z, 0.0, 1e-5));
        // Monotonic in the right direction between the planes.
        let (a, b) = (at(1.0), at(10.0));
        assert!(ndc(std_m, a).z < ndc(std_m, b).z);
        assert!(ndc(rev_m, a).z > ndc(rev_m, b).z);
        // Behind the near plane is outside 0..1.
        assert!(ndc(std_m, at(NEAR * 0.5)).z < 0.0);
        assert!(ndc(rev_m, at(NEAR * 0.5)).z > 1.0);
    }

    #[test]
    fn infinite_far_plane_tends_to_the_far_depth() {
        let std_m = projection(&ASYM, NEAR, None, Depth::Standard);
        let rev_m = projection(&ASYM, NEAR, None, Depth::Reversed);
        let at = |d: f32| Vec3::new(0.0, 0.0, -d);
        assert!(close(ndc(std_m, at(NEAR)).z, 0.0, 1e-6));
        assert!(close(ndc(rev_m, at(NEAR)).z, 1.0, 1e-6));
        for d in [1.0, 1e3, 1e6] {
            let s = ndc(std_m, at(d)).z;
            let r = ndc(rev_m, at(d)).z;
            assert!(s < 1.0 && close(s, 1.0 - NEAR / d, 1e-5), "{d}: {s}");
            assert!(r > 0.0 && close(r, NEAR / d, 1e-6), "{d}: {r}");
        }
        // A far plane at or before the near one, or an infinite one, means infinity (SDK rule).
        for far in [
            Some(NEAR),
            Some(NEAR * 0.5),
            Some(f32::INFINITY),
            Some(f32::NAN),
        ] {
            assert_eq!(projection(&ASYM, NEAR, far, Depth::Standard), std_m);
            assert_eq!(projection(&ASYM, NEAR, far, Depth::Reversed), rev_m);
        }
    }

    #[test]
    fn asymmetric_fov_matches_a_tangent_formula() {
        // Independent reference: where the point's slopes fall between the edge tangents,
        // and the depth from the distance along the view axis.
        let (tl, tr) = (ASYM.angle_left.tan(), ASYM.angle_right.tan());
        let (tu, td) = (ASYM.angle_up.tan(), ASYM.angle_down.tan());
        let reference = |p: Vec3, depth: Depth| {
            let dist = -p.z;
            let sx = p.x / dist;
            let sy = p.y / dist;
            let x = (sx - tl) / (tr - tl) * 2.0 - 1.0;
            let y = (sy - tu) / (td - tu) * 2.0 - 1.0;
            let z = match depth {
                Depth::Standard => FAR / (FAR - NEAR) * (1.0 - NEAR / dist),
                Depth::Reversed => NEAR / dist * (FAR - dist) / (FAR - NEAR),
            };
            Vec3::new(x, y, z)
        };
        let mut rng = Lcg(0x5eed);
        for depth in [Depth::Standard, Depth::Reversed] {
            let m = projection(&ASYM, NEAR, Some(FAR), depth);
            for _ in 0..50 {
                let dist = NEAR + rng.next() * 20.0;
                // Inside and somewhat outside the frustum.
                let sx = tl * 1.3 + (tr - tl) * 1.3 * rng.next();
                let sy = td * 1.3 + (tu - td) * 1.3 * rng.next();
                let p = Vec3::new(sx * dist, sy * dist, -dist);
                let got = ndc(m, p);
                let want = reference(p, depth);
                assert!(
                    (got - want).abs().max_element() < 1e-4,
                    "{p}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn symmetric_fov_agrees_with_the_desktop_camera_convention() {
        // core::camera flips glam's perspective_rh in Y; a symmetric fov must give the same.
        let half = 0.6f32;
        let fov = Fov {
            angle_left: -half,
            angle_right: half,
            angle_up: half,
            angle_down: -half,
        };
        let mut want = Mat4::perspective_rh(2.0 * half, 1.0, NEAR, FAR);
        want.y_axis.y = -want.y_axis.y;
        let got = projection(&fov, NEAR, Some(FAR), Depth::Standard);
        assert!(got.abs_diff_eq(want, 1e-5), "{got} vs {want}");
    }

    #[test]
    fn view_undoes_the_pose() {
        let mut rng = Lcg(7);
        for _ in 0..20 {
            let axis = Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
            let q = Quat::from_axis_angle(axis.normalize(), rng.next() * 6.0);
            let p = Pose {
                orientation: q,
                position: Vec3::new(rng.next(), rng.next() + 1.0, rng.next()) * 2.0,
            };
            let both = view_from_stage(&p) * stage_from_pose(&p);
            assert!(both.abs_diff_eq(Mat4::IDENTITY, 1e-5), "{both}");
            let local = Vec3::new(0.3, -0.2, -1.0);
            let world = p.transform_point(local);
            assert!((stage_from_pose(&p).transform_point3(local) - world).length() < 1e-5);
            assert!((view_from_stage(&p).transform_point3(world) - local).length() < 1e-5);
        }
    }

    #[test]
    fn a_point_straight_ahead_of_a_rotated_eye_is_at_the_centre() {
        let fov = Fov::SYMMETRIC_90;
        let eye = Pose {
            orientation: Quat::from_euler(glam::EulerRot::YXZ, 1.1, -0.4, 0.3),
            position: Vec3::new(0.4, 1.7, -0.8),
        };
        let ahead = eye.position + eye.orientation * Vec3::NEG_Z * 2.5;
        let m = projection(&fov, NEAR, Some(FAR), Depth::Standard) * view_from_stage(&eye);
        let c = ndc(m, ahead);
        assert!(c.x.abs() < 1e-5 && c.y.abs() < 1e-5, "{c}");
        assert!(c.z > 0.0 && c.z < 1.0);
        // The eye's own up shows as NDC -y (Vulkan), whatever the roll.
        let up = ndc(m, ahead + eye.orientation * Vec3::Y * 0.1);
        assert!(up.y < -1e-3 && up.x.abs() < 1e-5, "{up}");
        // Behind the eye: w <= 0.
        let behind = m * (eye.position - eye.orientation * Vec3::NEG_Z).extend(1.0);
        assert!(behind.w < 0.0);
    }

    #[test]
    fn default_placement_shows_the_character_in_front_of_the_user() {
        let placement = Placement::default();
        let head = Pose {
            orientation: Quat::IDENTITY,
            position: Vec3::new(0.0, 1.6, 0.0),
        };
        let eye = placement.eye_in_scene(&head);
        assert!((eye - Vec3::new(0.0, 1.6, Placement::DEFAULT_DISTANCE_M)).length() < 1e-6);
        let chest = Vec3::new(0.0, 1.0, 0.0);
        for depth in [Depth::Standard, Depth::Reversed] {
            let m = placement.clip_from_scene(&head, &ASYM, NEAR, Some(FAR), depth);
            let c = ndc(m, chest);
            assert!(c.x.abs() < 1.0 && c.y.abs() < 1.0, "{c}");
            assert!(
                c.y > 0.0,
                "below eye height shows below the centre (Vulkan +y down)"
            );
            assert!(c.z > 0.0 && c.z < 1.0);
        }
        // The character's face (+Z of the scene) points at the user.
        let forward = placement.pose_to_scene(&head).orientation * Vec3::NEG_Z;
        assert!((forward - Vec3::NEG_Z).length() < 1e-6);
    }

    #[test]
    fn placement_matrices_and_poses_agree() {
        let placement = Placement {
            offset: Vec3::new(1.2, 0.1, -0.5),
            yaw: 0.9,
        };
        let inv = placement.scene_from_stage() * placement.stage_from_scene();
        assert!(inv.abs_diff_eq(Mat4::IDENTITY, 1e-5));
        let p = Pose {
            orientation: Quat::from_rotation_x(0.3) * Quat::from_rotation_y(-0.7),
            position: Vec3::new(0.2, 1.5, 0.4),
        };
        let via_matrix = placement.scene_from_stage() * stage_from_pose(&p);
        let via_pose = stage_from_pose(&placement.pose_to_scene(&p));
        assert!(via_matrix.abs_diff_eq(via_pose, 1e-5));
        let a = placement.clip_from_scene(&p, &ASYM, NEAR, None, Depth::Reversed);
        let b = projection(&ASYM, NEAR, None, Depth::Reversed)
            * view_from_stage(&placement.pose_to_scene(&p));
        assert!(a.abs_diff_eq(b, 1e-5));
        // Positive yaw turns forward towards -X: a user placed on +X facing the character.
        let side = Placement {
            offset: Vec3::new(2.0, 0.0, 0.0),
            yaw: FRAC_PI_2,
        };
        let head = Pose {
            orientation: Quat::IDENTITY,
            position: Vec3::new(0.0, 1.0, 0.0),
        };
        let m = side.clip_from_scene(&head, &Fov::SYMMETRIC_90, NEAR, None, Depth::Standard);
        let c = ndc(m, Vec3::new(0.0, 1.0, 0.0));
        assert!(c.x.abs() < 1e-5 && c.y.abs() < 1e-5, "{c}");
    }

    #[test]
    fn from_xr_normalises_and_rejects_invalid_locations() {
        let q = Quat::from_rotation_z(0.5);
        let scaled = (q * 1.3).to_array();
        let p = Pose::from_xr(scaled, [0.1, 1.6, -0.2]).expect("near unit is accepted");
        assert!((p.orientation.length() - 1.0).abs() < 1e-6);
        assert!(p.orientation.angle_between(q) < 1e-5);
        assert_eq!(p.position, Vec3::new(0.1, 1.6, -0.2));
        assert_eq!(Pose::from_xr([0.0; 4], [0.0; 3]), None);
        assert_eq!(Pose::from_xr((q * 0.4).to_array(), [0.0; 3]), None);
        assert_eq!(Pose::from_xr((q * 2.1).to_array(), [0.0; 3]), None);
        assert_eq!(Pose::from_xr([f32::NAN, 0.0, 0.0, 1.0], [0.0; 3]), None);
        assert_eq!(
            Pose::from_xr([0.0, 0.0, 0.0, 1.0], [0.0, f32::INFINITY, 0.0]),
            None
        );
        assert_eq!(Pose::default(), Pose::IDENTITY);
    }

    #[test]
    fn degenerate_inputs_give_finite_matrices() {
        let fallback = projection(&Fov::SYMMETRIC_90, NEAR, Some(FAR), Depth::Standard);
        let bad_fovs = [
            Fov {
                angle_left: 0.5,
                angle_right: -0.5,
                ..ASYM
            },
            Fov {
                angle_up: -0.3,
                angle_down: -0.3,
                ..ASYM
            },
            Fov {
                angle_left: f32::NAN,
                ..ASYM
            },
            Fov {
                angle_right: FRAC_PI_2,
                ..ASYM
            },
            Fov {
                angle_up: f32::INFINITY,
                ..ASYM
            },
            Fov {
                angle_left: 0.0,
                angle_right: 0.0,
                angle_up: 0.0,
                angle_down: 0.0,
            },
        ];
        for fov in bad_fovs {
            assert_eq!(fov.tangents(), None, "{fov:?}");
            assert_eq!(projection(&fov, NEAR, Some(FAR), Depth::Standard), fallback);
        }
        let default_near = projection(&ASYM, FALLBACK_NEAR, Some(FAR), Depth::Reversed);
        for near in [0.0, -1.0, f32::NAN, f32::INFINITY, 1e-42] {
            assert_eq!(
                projection(&ASYM, near, Some(FAR), Depth::Reversed),
                default_near
            );
        }
        for (near, far) in [
            (1e30, Some(f32::MAX)),
            (1e-30, Some(1e30)),
            (1.0, Some(1.0)),
        ] {
            for depth in [Depth::Standard, Depth::Reversed] {
                assert!(projection(&ASYM, near, far, depth).is_finite());
            }
        }
        let nan_pose = Pose {
            orientation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 0.0),
            position: Vec3::new(f32::NAN, 1.0, 0.0),
        };
        assert!(view_from_stage(&nan_pose).is_finite());
        assert!(stage_from_pose(&nan_pose).is_finite());
        let bad = Placement {
            offset: Vec3::splat(f32::NAN),
            yaw: f32::INFINITY,
        };
        let m = bad.clip_from_scene(
            &nan_pose,
            &bad_fovs[0],
            f32::NAN,
            Some(-1.0),
            Depth::Standard,
        );
        assert!(m.is_finite());
        assert!(bad.eye_in_scene(&nan_pose).is_finite());
    }
}
