//! Inverse kinematics on a posed skeleton: analytic two-bone IK (pole + optional end rotation),
//! head look-at with joint limits, root translate + facing, and FABRIK for generic chains.
//! Every solver takes explicit tolerances, reports `reached`, allocates nothing and never makes NaN.
//! Must not touch: files, clocks, the humanoid map (chains arrive as joint indices).

use std::f32::consts::PI;

use glam::{Affine3A, Quat, Vec3};

use super::skeleton::{rotation_of, Skeleton, Trs};

/// Default distance under which an end joint counts as on its target (metres).
pub const DEFAULT_TOLERANCE: f32 = 1e-4;

/// A pose being solved: local transforms and the world transforms computed from them.
/// Solvers expect `world` to be up to date for the joints they read and leave it up to date
/// along the chain they change (descendants off that chain need [`PoseState::update_all`]).
pub struct PoseState<'a> {
    pub skeleton: &'a Skeleton,
    /// Scene from the skeleton's root joints' parent (root motion).
    pub world_from_model: Affine3A,
    /// Parent from joint, per joint.
    pub locals: &'a mut [Trs],
    /// World from joint, per joint.
    pub world_from_joint: &'a mut [Affine3A],
}

impl PoseState<'_> {
    /// World position of a joint (scene space).
    pub fn position(&self, j: usize) -> Vec3 {
        Vec3::from(self.world_from_joint[j].translation)
    }

    /// World transform of a joint's parent (the model transform for a root).
    pub fn parent_world(&self, j: usize) -> Affine3A {
        match self.skeleton.parent(j) {
            Some(p) => self.world_from_joint[p],
            None => self.world_from_model,
        }
    }

    /// World rotation of a joint (scale removed).
    pub fn world_rotation(&self, j: usize) -> Quat {
        rotation_of(&self.world_from_joint[j])
    }

    /// Recomputes the world transform of one joint from its parent's.
    pub fn update_joint(&mut self, j: usize) {
        self.world_from_joint[j] = self.parent_world(j) * self.locals[j].to_affine();
    }

    /// Recomputes world transforms of every joint on the path `from ..= to` (top first).
    pub fn update_path(&mut self, from: usize, to: usize) {
        // Walk up from `to`, remembering the path in a fixed buffer when short enough.
        let mut stack = [0usize; 64];
        let mut n = 0;
        let mut j = Some(to);
        while let Some(i) = j {
            if n == stack.len() {
                // Very deep limbs: fall back to a full pass (still correct).
                self.update_all();
                return;
            }
            stack[n] = i;
            n += 1;
            if i == from {
                break;
            }
            j = self.skeleton.parent(i);
        }
        for k in (0..n).rev() {
            self.update_joint(stack[k]);
        }
    }

    /// Recomputes every world transform (one forward pass).
    pub fn update_all(&mut self) {
        self.skeleton
            .world_from_locals(self.world_from_model, self.locals, self.world_from_joint);
    }

    /// Sets a joint's world rotation by changing its local rotation (parent unchanged).
    /// Exact for parents with uniform scale.
    pub fn set_world_rotation(&mut self, j: usize, world_rotation: Quat) {
        let parent = rotation_of(&self.parent_world(j));
        self.locals[j].rotation = normalized(parent.inverse() * world_rotation);
    }
}

fn normalized(q: Quat) -> Quat {
    let len = q.length();
    if len.is_finite() && len > 1e-12 {
        q / len
    } else {
        Quat::IDENTITY
    }
}

/// Angle from `a` to `b` measured about `axis` (right hand), in (-π, π]; 0 for degenerate input.
pub fn signed_angle(a: Vec3, b: Vec3, axis: Vec3) -> f32 {
    let y = a.cross(b).dot(axis);
    let x = a.dot(b);
    if y == 0.0 && x == 0.0 {
        0.0
    } else {
        y.atan2(x)
    }
}

/// Any unit vector perpendicular to `v` (which need not be normalised).
pub fn any_perpendicular(v: Vec3) -> Vec3 {
    v.try_normalize()
        .map(|u| u.any_orthonormal_vector())
        .unwrap_or(Vec3::X)
}

/// A rotation taking direction `from` to direction `to` (identity when either is zero).
pub fn rotation_arc(from: Vec3, to: Vec3) -> Quat {
    match (from.try_normalize(), to.try_normalize()) {
        (Some(f), Some(t)) => normalized(Quat::from_rotation_arc(f, t)),
        _ => Quat::IDENTITY,
    }
}

/// What a solver achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkReport {
    /// The end joint is within the solver's tolerance of the target (for look-at: the aim is
    /// within the joint limits).
    pub reached: bool,
    /// Remaining distance from the end joint to the target (metres; radians for look-at).
    pub error: f32,
}

/// A two-bone limb: `root` (upper arm / upper leg) -> `mid` (lower arm / lower leg) -> `end`
/// (hand / foot). `end` may sit several joints below `mid` (a wrist or twist joint between them
/// moves rigidly with the lower bone).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneChain {
    pub root: usize,
    pub mid: usize,
    pub end: usize,
    /// Bend (hinge) axis in the mid joint's space: rotating the lower bone about it by a positive
    /// angle bends the limb towards the pole.
    pub mid_axis: Vec3,
    /// Direction the elbow / knee points to, in the space of `root`'s parent.
    pub pole_in_parent: Vec3,
}

/// Analytic two-bone IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneIk {
    /// Distance at which the end joint counts as on target (metres).
    pub tolerance: f32,
}

impl Default for TwoBoneIk {
    fn default() -> Self {
        TwoBoneIk {
            tolerance: DEFAULT_TOLERANCE,
        }
    }
}

impl TwoBoneIk {
    /// Bends `mid` and swings `root` so that `end` lands on `target` (scene space), with the bend
    /// plane turned towards the chain's pole. A target beyond reach stretches the chain straight
    /// towards it; one closer than the bones allow folds it. `end_rotation`, when given, is the
    /// world rotation the end joint takes. Updates `locals` of the chain and `world` along it.
    pub fn solve(
        &self,
        state: &mut PoseState<'_>,
        chain: &TwoBoneChain,
        target: Vec3,
        end_rotation: Option<Quat>,
    ) -> IkReport {
        let (ri, mi, ei) = (chain.root, chain.mid, chain.end);
        let a = state.position(ri);
        let b = state.position(mi);
        let c = state.position(ei);
        let u = b - a;
        let v = c - b;
        let l1 = u.length();
        let l2 = v.length();
        let r_mid = state.world_rotation(mi);
        let r_root = state.world_rotation(ri);
        let r_root_parent = rotation_of(&state.parent_world(ri));
        let r_mid_parent = rotation_of(&state.parent_world(mi));

        let n = (r_mid * chain.mid_axis)
            .try_normalize()
            .or_else(|| u.cross(v).try_normalize())
            .unwrap_or_else(|| any_perpendicular(u));
        let pole = r_root_parent * chain.pole_in_parent;

        let finite_target = target.is_finite();
        let target = if finite_target { target } else { c };
        let d = target - a;
        let dhat = d
            .try_normalize()
            .or_else(|| (c - a).try_normalize())
            .or_else(|| u.try_normalize())
            .unwrap_or(Vec3::Y);
        let reach_max = l1 + l2;
        let reach_min = (l1 - l2).abs();
        let dist = d.length().clamp(reach_min, reach_max);

        // 1. Bend the lower bone about the hinge to the interior angle the distance needs.
        let q_bend = if l1 > 1e-9 && l2 > 1e-9 {
            let cos_interior =
                ((l1 * l1 + l2 * l2 - dist * dist) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
            let bend_target = PI - cos_interior.acos();
            let bend_now = signed_angle(u, v, n);
            Quat::from_axis_angle(n, bend_target - bend_now)
        } else {
            Quat::IDENTITY
        };
        let c_bent = b + q_bend * v;

        // 2. Swing the whole limb about the root so the end points at the target.
        let s1 = rotation_arc(c_bent - a, dhat);
        // 3. Twist about the root-target line so the elbow / knee points to the pole.
        let n1 = s1 * n;
        let elbow_dir = dhat.cross(n1);
        let pole_perp = (pole - pole.dot(dhat) * dhat).try_normalize();
        let s2 = match pole_perp {
            Some(p) if elbow_dir.length_squared() > 1e-12 => {
                Quat::from_axis_angle(dhat, signed_angle(elbow_dir, p, dhat))
            }
            _ => Quat::IDENTITY,
        };
        let swing = normalized(s2 * s1);

        state.locals[ri].rotation = normalized(r_root_parent.inverse() * swing * r_root);
        state.locals[mi].rotation = normalized(r_mid_parent.inverse() * q_bend * r_mid);
        state.update_path(ri, ei);
        if let Some(q) = end_rotation {
            if q.is_finite() && q.length() > 1e-6 {
                state.set_world_rotation(ei, normalized(q));
                state.update_joint(ei);
            }
        }
        let error = if finite_target {
            state.position(ei).distance(target)
        } else {
            f32::MAX
        };
        IkReport {
            reached: error <= self.tolerance,
            error,
        }
    }
}

/// Limits of a look-at, in radians, relative to the rest orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAtLimits {
    /// Largest turn to either side.
    pub yaw: f32,
    /// Largest tilt upwards.
    pub pitch_up: f32,
    /// Largest tilt downwards.
    pub pitch_down: f32,
}

impl Default for LookAtLimits {
    fn default() -> Self {
        LookAtLimits {
            yaw: 75f32.to_radians(),
            pitch_up: 45f32.to_radians(),
            pitch_down: 60f32.to_radians(),
        }
    }
}

/// Aims a joint's forward axis at a point, clamped to joint limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAt {
    pub joint: usize,
    /// The face direction in the joint's space (the rig's forward at rest).
    pub forward_in_joint: Vec3,
    /// The up direction in the joint's space (+Y at rest).
    pub up_in_joint: Vec3,
    pub limits: LookAtLimits,
    /// Angle under which the aim counts as on target (radians).
    pub tolerance: f32,
}

impl LookAt {
    /// Turns the joint (yaw about its up axis, then pitch) so its forward axis points at `target`,
    /// each angle clamped to the limits. Reached when no clamp was needed and the target is not
    /// at the joint itself. Updates the joint's local and world transform.
    pub fn solve(&self, state: &mut PoseState<'_>, target: Vec3) -> IkReport {
        let j = self.joint;
        let head = state.position(j);
        let r = state.world_rotation(j);
        let f0 = (r * self.forward_in_joint)
            .try_normalize()
            .unwrap_or(Vec3::Z);
        let up0 = (r * self.up_in_joint).try_normalize().unwrap_or(Vec3::Y);
        let side0 = up0
            .cross(f0)
            .try_normalize()
            .unwrap_or_else(|| any_perpendicular(f0));
        let up0 = f0.cross(side0);
        let Some(d) = (target - head).try_normalize().filter(|d| d.is_finite()) else {
            return IkReport {
                reached: false,
                error: PI,
            };
        };
        let yaw = d.dot(side0).atan2(d.dot(f0));
        let pitch = d.dot(up0).clamp(-1.0, 1.0).asin();
        let yaw_c = yaw.clamp(-self.limits.yaw, self.limits.yaw);
        let pitch_c = pitch.clamp(-self.limits.pitch_down, self.limits.pitch_up);
        let look =
            normalized(Quat::from_axis_angle(up0, yaw_c) * Quat::from_axis_angle(side0, -pitch_c));
        state.set_world_rotation(j, normalized(look * r));
        state.update_joint(j);
        let aimed = (state.world_rotation(j) * self.forward_in_joint)
            .try_normalize()
            .unwrap_or(f0);
        let error = aimed.dot(d).clamp(-1.0, 1.0).acos();
        IkReport {
            reached: error <= self.tolerance,
            error,
        }
    }
}

/// Root motion: where the body is and which way it faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootMotion {
    /// Rest position of the root effector (the hips), scene space.
    pub rest_position: Vec3,
}

impl RootMotion {
    /// The model transform that moves the rest root to `position` and turns the body about the
    /// vertical through it by the yaw (facing) part of `rotation`; tilt and roll are ignored.
    pub fn world_from_model(&self, position: Vec3, rotation: Quat) -> Affine3A {
        let position = if position.is_finite() {
            position
        } else {
            self.rest_position
        };
        let yaw = facing_yaw(rotation);
        Affine3A::from_translation(position)
            * Affine3A::from_rotation_y(yaw)
            * Affine3A::from_translation(-self.rest_position)
    }
}

/// The rotation about +Y (radians) that turns +Z the way `rotation` turns it (0 when it points
/// straight up or down, or is not finite).
pub fn facing_yaw(rotation: Quat) -> f32 {
    if !rotation.is_finite() {
        return 0.0;
    }
    let f = normalized(rotation) * Vec3::Z;
    if f.x == 0.0 && f.z == 0.0 {
        0.0
    } else {
        f.x.atan2(f.z)
    }
}

/// Longest chain FABRIK solves (joints); longer chains are left as they are, not reached.
pub const MAX_FABRIK_POINTS: usize = 64;

/// FABRIK (forward and backward reaching IK) for generic chains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fabrik {
    /// Distance at which the end counts as on target (metres).
    pub tolerance: f32,
    /// Most forward+backward passes before giving up.
    pub max_iterations: u32,
}

impl Default for Fabrik {
    fn default() -> Self {
        Fabrik {
            tolerance: DEFAULT_TOLERANCE,
            max_iterations: 32,
        }
    }
}

/// What FABRIK achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FabrikReport {
    pub reached: bool,
    /// Passes used.
    pub iterations: u32,
    /// Remaining distance from the end to the target.
    pub error: f32,
}

impl Fabrik {
    /// Moves `points` (a chain, root first; the root stays) so the last lands on `target`,
    /// keeping every segment length. Beyond reach: a straight chain towards the target.
    pub fn solve_points(&self, points: &mut [Vec3], target: Vec3) -> FabrikReport {
        let n = points.len();
        if !(2..=MAX_FABRIK_POINTS).contains(&n)
            || !target.is_finite()
            || points.iter().any(|p| !p.is_finite())
        {
            let error = points.last().map_or(0.0, |p| p.distance(target));
            let error = if error.is_finite() { error } else { f32::MAX };
            return FabrikReport {
                reached: error <= self.tolerance,
                iterations: 0,
                error,
            };
        }
        let mut lengths = [0f32; MAX_FABRIK_POINTS];
        let mut total = 0.0;
        for i in 0..n - 1 {
            lengths[i] = points[i].distance(points[i + 1]);
            total += lengths[i];
        }
        let root = points[0];
        let to_target = target - root;
        if to_target.length() >= total {
            let dir = to_target
                .try_normalize()
                .or_else(|| (points[n - 1] - root).try_normalize())
                .unwrap_or(Vec3::Y);
            for i in 1..n {
                points[i] = points[i - 1] + dir * lengths[i - 1];
            }
            let error = points[n - 1].distance(target);
            return FabrikReport {
                reached: error <= self.tolerance,
                iterations: 0,
                error,
            };
        }
        let mut iterations = 0;
        let mut error = points[n - 1].distance(target);
        while error > self.tolerance && iterations < self.max_iterations {
            iterations += 1;
            // Backward: from the target to the root.
            points[n - 1] = target;
            for i in (0..n - 1).rev() {
                let dir = (points[i] - points[i + 1])
                    .try_normalize()
                    .unwrap_or(-Vec3::Y);
                points[i] = points[i + 1] + dir * lengths[i];
            }
            // Forward: from the root to the end.
            points[0] = root;
            for i in 0..n - 1 {
                let dir = (points[i + 1] - points[i])
                    .try_normalize()
                    .unwrap_or(Vec3::Y);
                points[i + 1] = points[i] + dir * lengths[i];
            }
            error = points[n - 1].distance(target);
        }
        FabrikReport {
            reached: error <= self.tolerance,
            iterations,
            error,
        }
    }

    /// Solves a joint chain (`chain[0]` the top, each the parent of the next) and turns the joints
    /// to match. `scratch` is reused between calls (no allocation once it has grown).
    pub fn solve_chain(
        &self,
        state: &mut PoseState<'_>,
        chain: &[usize],
        target: Vec3,
        scratch: &mut Vec<Vec3>,
    ) -> FabrikReport {
        scratch.clear();
        scratch.extend(chain.iter().map(|&j| state.position(j)));
        let report = self.solve_points(scratch, target);
        for k in 0..chain.len().saturating_sub(1) {
            let (j, child) = (chain[k], chain[k + 1]);
            let now = state.position(child) - state.position(j);
            let want = scratch[k + 1] - scratch[k];
            let r = state.world_rotation(j);
            state.set_world_rotation(j, normalized(rotation_arc(now, want) * r));
            if let Some(&last) = chain.last() {
                state.update_path(j, last);
            }
        }
        let error = chain
            .last()
            .map_or(0.0, |&e| state.position(e).distance(target));
        FabrikReport {
            reached: error <= self.tolerance,
            iterations: report.iterations,
            error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::skeleton::Joint;
    use glam::Mat4;
    use proptest::prelude::*;

    /// shoulder(0) -> upper(1) -> lower(2) -> hand(3); arm along +X with a slight backward elbow.
    fn arm() -> (Skeleton, TwoBoneChain) {
        let j = |name: &str, parent, t: Vec3| Joint {
            name: name.into(),
            parent,
            rest: Trs::new(t, Quat::IDENTITY, Vec3::ONE),
        };
        let joints = vec![
            j("shoulder", None, Vec3::new(0.0, 1.4, 0.0)),
            j("upper", Some(0), Vec3::new(0.1, 0.0, 0.0)),
            j("lower", Some(1), Vec3::new(0.3, 0.0, -0.02)),
            j("hand", Some(2), Vec3::new(0.25, 0.0, 0.02)),
        ];
        let s = Skeleton::new(joints, vec![0, 1, 2, 3], vec![Mat4::IDENTITY; 4]).unwrap();
        let w = s.rest_world();
        let p = |i: usize| Vec3::from(w[i].translation);
        let (a, b, c) = (p(1), p(2), p(3));
        let n = (b - a).cross(c - b).normalize_or_zero();
        let pole = {
            let ac = (c - a).normalize_or_zero();
            let ab = b - a;
            (ab - ab.dot(ac) * ac).normalize_or_zero()
        };
        (
            s,
            TwoBoneChain {
                root: 1,
                mid: 2,
                end: 3,
                mid_axis: n,
                pole_in_parent: pole,
            },
        )
    }

    fn posed(s: &Skeleton) -> (Vec<Trs>, Vec<Affine3A>) {
        let locals = s.rest_locals();
        let mut world = vec![Affine3A::IDENTITY; s.len()];
        s.world_from_locals(Affine3A::IDENTITY, &locals, &mut world);
        (locals, world)
    }

    fn lengths(world: &[Affine3A], s: &Skeleton) -> Vec<f32> {
        (0..s.len())
            .map(|i| {
                s.parent(i).map_or(0.0, |p| {
                    Vec3::from(world[i].translation).distance(Vec3::from(world[p].translation))
                })
            })
            .collect()
    }

    #[test]
    fn rest_target_keeps_the_rest_pose() {
        let (s, chain) = arm();
        let (mut locals, mut world) = posed(&s);
        let rest = world.clone();
        let target = Vec3::from(world[3].translation);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        let r = TwoBoneIk::default().solve(&mut st, &chain, target, None);
        assert!(r.reached, "{r:?}");
        for i in 0..4 {
            assert!((world[i].translation - rest[i].translation).length() < 1e-5);
        }
    }

    #[test]
    fn unreachable_targets_stretch_straight_and_report_it() {
        let (s, chain) = arm();
        for target in [
            Vec3::new(3.0, 1.0, 2.0),
            Vec3::new(-5.0, 1.4, 0.0),
            Vec3::new(0.1, -9.0, 0.0),
        ] {
            let (mut locals, mut world) = posed(&s);
            let mut st = PoseState {
                skeleton: &s,
                world_from_model: Affine3A::IDENTITY,
                locals: &mut locals,
                world_from_joint: &mut world,
            };
            let r = TwoBoneIk::default().solve(&mut st, &chain, target, None);
            assert!(!r.reached);
            let p = |i: usize| Vec3::from(world[i].translation);
            let dir = (target - p(1)).normalize();
            assert!((p(2) - p(1)).normalize().dot(dir) > 1.0 - 1e-5);
            assert!((p(3) - p(2)).normalize().dot(dir) > 1.0 - 1e-5);
        }
    }

    #[test]
    fn degenerate_targets_make_no_nan() {
        let (s, chain) = arm();
        let (mut locals, mut world) = posed(&s);
        let shoulder = Vec3::from(world[1].translation);
        for target in [
            shoulder,
            Vec3::splat(f32::NAN),
            Vec3::splat(f32::INFINITY),
            Vec3::splat(1e30),
            shoulder + Vec3::new(1e-9, 0.0, 0.0),
        ] {
            let mut st = PoseState {
                skeleton: &s,
                world_from_model: Affine3A::IDENTITY,
                locals: &mut locals,
                world_from_joint: &mut world,
            };
            let r = TwoBoneIk::default().solve(
                &mut st,
                &chain,
                target,
                Some(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
            );
            assert!(!r.reached || target == shoulder);
            for w in world.iter() {
                assert!(w.is_finite(), "{target:?}");
            }
        }
    }

    #[test]
    fn zero_length_bones_make_no_nan() {
        let j = |name: &str, parent, t: Vec3| Joint {
            name: name.into(),
            parent,
            rest: Trs::new(t, Quat::IDENTITY, Vec3::ONE),
        };
        let s = Skeleton::new(
            vec![
                j("a", None, Vec3::ZERO),
                j("b", Some(0), Vec3::ZERO),
                j("c", Some(1), Vec3::ZERO),
            ],
            vec![],
            vec![],
        )
        .unwrap();
        let chain = TwoBoneChain {
            root: 0,
            mid: 1,
            end: 2,
            mid_axis: Vec3::ZERO,
            pole_in_parent: Vec3::ZERO,
        };
        let (mut locals, mut world) = posed(&s);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        let r = TwoBoneIk::default().solve(&mut st, &chain, Vec3::ONE, None);
        assert!(!r.reached && r.error.is_finite());
        assert!(world.iter().all(|w| w.is_finite()));
        let mut pts = [Vec3::ZERO; 3];
        let f = Fabrik::default().solve_points(&mut pts, Vec3::ONE);
        assert!(!f.reached && pts.iter().all(|p| p.is_finite()));
    }

    #[test]
    fn end_rotation_goal_is_taken() {
        let (s, chain) = arm();
        let (mut locals, mut world) = posed(&s);
        let goal = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.3);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        let r = TwoBoneIk::default().solve(&mut st, &chain, Vec3::new(0.4, 1.1, 0.3), Some(goal));
        assert!(r.reached, "{r:?}");
        assert!(rotation_of(&world[3]).angle_between(goal) < 1e-4);
    }

    #[test]
    fn elbow_turns_towards_the_pole() {
        let (s, mut chain) = arm();
        chain.pole_in_parent = Vec3::new(0.0, -1.0, 0.0);
        let (mut locals, mut world) = posed(&s);
        let target = Vec3::new(0.45, 1.4, 0.0);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        assert!(
            TwoBoneIk::default()
                .solve(&mut st, &chain, target, None)
                .reached
        );
        let p = |i: usize| Vec3::from(world[i].translation);
        assert!(p(2).y < 1.4 - 0.1, "elbow {:?} should point down", p(2));
    }

    #[test]
    fn look_at_aims_and_clamps() {
        let j = |name: &str, parent, t: Vec3| Joint {
            name: name.into(),
            parent,
            rest: Trs::new(t, Quat::IDENTITY, Vec3::ONE),
        };
        let s = Skeleton::new(
            vec![
                j("neck", None, Vec3::new(0.0, 1.5, 0.0)),
                j("head", Some(0), Vec3::new(0.0, 0.1, 0.0)),
            ],
            vec![],
            vec![],
        )
        .unwrap();
        let look = LookAt {
            joint: 1,
            forward_in_joint: Vec3::Z,
            up_in_joint: Vec3::Y,
            limits: LookAtLimits::default(),
            tolerance: 1e-3,
        };
        let (mut locals, mut world) = posed(&s);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        let target = Vec3::new(0.5, 1.8, 1.0);
        let r = look.solve(&mut st, target);
        assert!(r.reached, "{r:?}");
        let fwd = rotation_of(&world[1]) * Vec3::Z;
        assert!(fwd.dot((target - Vec3::new(0.0, 1.6, 0.0)).normalize()) > 0.9999);
        // Behind the head: clamped to the yaw limit.
        let (mut locals, mut world) = posed(&s);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        let r = look.solve(&mut st, Vec3::new(0.3, 1.6, -1.0));
        assert!(!r.reached);
        let fwd = rotation_of(&world[1]) * Vec3::Z;
        let yaw = fwd.x.atan2(fwd.z);
        assert!((yaw - 75f32.to_radians()).abs() < 1e-3, "{yaw}");
        // At the head: no direction, no NaN.
        let (mut locals, mut world) = posed(&s);
        let mut st = PoseState {
            skeleton: &s,
            world_from_model: Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        assert!(!look.solve(&mut st, Vec3::new(0.0, 1.6, 0.0)).reached);
        assert!(world.iter().all(|w| w.is_finite()));
    }

    #[test]
    fn root_motion_moves_and_turns() {
        let root = RootMotion {
            rest_position: Vec3::new(0.0, 1.0, 0.0),
        };
        let m = root.world_from_model(
            Vec3::new(1.0, 1.0, 2.0),
            Quat::from_rotation_y(PI / 2.0) * Quat::from_rotation_x(0.4),
        );
        assert!(
            (m.transform_point3(Vec3::new(0.0, 1.0, 0.0)) - Vec3::new(1.0, 1.0, 2.0)).length()
                < 1e-6
        );
        // +Z turns to +X; the tilt is ignored.
        assert!((m.transform_vector3(Vec3::Z) - Vec3::X).length() < 1e-6);
        assert_eq!(facing_yaw(Quat::from_rotation_x(PI / 2.0)), 0.0);
    }

    proptest! {
        #[test]
        fn two_bone_reaches_every_reachable_target(x in -1f32..1.0, y in -1f32..1.0, z in -1f32..1.0, frac in 0.05f32..0.999) {
            let (s, chain) = arm();
            let (mut locals, mut world) = posed(&s);
            let rest_len = lengths(&world, &s);
            let a = Vec3::from(world[1].translation);
            let l1 = 0.3f32.hypot(0.02);
            let l2 = 0.25f32.hypot(0.02);
            let dir = Vec3::new(x, y, z);
            prop_assume!(dir.length() > 1e-3);
            let (lo, hi) = ((l1 - l2).abs(), l1 + l2);
            let target = a + dir.normalize() * (lo + (hi - lo) * frac);
            let mut st = PoseState { skeleton: &s, world_from_model: Affine3A::IDENTITY, locals: &mut locals, world_from_joint: &mut world };
            let r = TwoBoneIk::default().solve(&mut st, &chain, target, None);
            prop_assert!(r.reached, "{:?}", r);
            prop_assert!(Vec3::from(world[3].translation).distance(target) < 1e-3);
            for (got, want) in lengths(&world, &s).iter().zip(&rest_len) {
                prop_assert!((got - want).abs() <= 1e-5 * want.max(1e-6));
            }
        }

        #[test]
        fn fabrik_keeps_lengths_and_reaches(x in -1f32..1.0, y in -1f32..1.0, z in -1f32..1.0, r in 0.1f32..1.5) {
            let mut pts: Vec<Vec3> = (0..6).map(|i| Vec3::new(0.0, 0.2 * i as f32, 0.0)).collect();
            let dir = Vec3::new(x, y, z);
            prop_assume!(dir.length() > 1e-3);
            let target = dir.normalize() * r;
            let f = Fabrik { tolerance: 1e-4, max_iterations: 200 };
            let rep = f.solve_points(&mut pts, target);
            for w in pts.windows(2) {
                prop_assert!((w[0].distance(w[1]) - 0.2).abs() < 1e-4);
            }
            // FABRIK converges slowly right at full extension; require it a little inside.
            if r < 0.98 {
                prop_assert!(rep.reached, "{:?}", rep);
            } else if r > 1.0 + 1e-3 {
                prop_assert!(!rep.reached);
                let d = target.normalize();
                prop_assert!(pts.iter().all(|p| (p.cross(d)).length() < 1e-3));
            }
        }
    }
}
