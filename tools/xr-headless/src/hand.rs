//! XR_EXT_hand_tracking: hand trackers and the 26-joint default hand, posed from the
//! motion script (palm at the hand's position; thumb and index tips lerp(0.08 m, 0.005 m,
//! pinch) apart, pinch being the script's trigger). It must not touch actions or frames.

use openxr_sys as xr;
use xr::Handle as _;

use crate::dispatch::args::{CreateHandTrackerEXT, DestroyHandTrackerEXT, LocateHandJointsEXT};
use crate::motion::Hand;
use crate::space::{all_location_flags, check_space, pose_in_stage, NO_VELOCITY};
use crate::state::Runtime;
use crate::util::{
    add, bail, check_time, compose, find_in_out_chain, hand_out, invert, lerp, output, quiet,
    typed_input, typed_output, v3, Res, IDENTITY,
};

#[derive(Clone, Copy)]
pub struct HandTracker {
    pub session: u64,
    pub hand: Hand,
}

pub const JOINTS: usize = xr::HAND_JOINT_COUNT_EXT;
pub const PINCH_OPEN: f32 = 0.08;
pub const PINCH_CLOSED: f32 = 0.005;

/// Joint positions of a right hand in the palm's frame (+Y back of the hand, -Z towards
/// the fingers, thumb on -X); the left hand mirrors X.
fn joint_offsets(pinch: f32) -> [xr::Vector3f; JOINTS] {
    let mut j = [v3(0.0, 0.0, 0.0); JOINTS];
    j[xr::HandJointEXT::WRIST.into_raw() as usize] = v3(0.0, 0.0, 0.06);
    // Thumb: metacarpal, proximal, distal; the tip is placed for the pinch.
    j[xr::HandJointEXT::THUMB_METACARPAL.into_raw() as usize] = v3(-0.025, -0.01, 0.035);
    j[xr::HandJointEXT::THUMB_PROXIMAL.into_raw() as usize] = v3(-0.045, -0.015, 0.0);
    // Fingers: (first joint index, x, length scale).
    let fingers = [
        (
            xr::HandJointEXT::INDEX_METACARPAL.into_raw() as usize,
            -0.022,
            1.0,
        ),
        (
            xr::HandJointEXT::MIDDLE_METACARPAL.into_raw() as usize,
            -0.004,
            1.08,
        ),
        (
            xr::HandJointEXT::RING_METACARPAL.into_raw() as usize,
            0.014,
            1.0,
        ),
        (
            xr::HandJointEXT::LITTLE_METACARPAL.into_raw() as usize,
            0.03,
            0.82,
        ),
    ];
    for (first, x, s) in fingers {
        let zs = [0.045, -0.035, -0.075, -0.1, -0.12];
        for (k, z) in zs.iter().enumerate() {
            let z = if k == 0 { *z } else { -0.035 + (z + 0.035) * s };
            j[first + k] = v3(x, 0.0, z);
        }
    }
    let index_tip = j[xr::HandJointEXT::INDEX_TIP.into_raw() as usize];
    // The thumb tip sits on a fixed direction from the index tip (down and towards the
    // thumb side), `d` away.
    let d = lerp(PINCH_OPEN, PINCH_CLOSED, pinch.clamp(0.0, 1.0));
    let dir = {
        let v = v3(-0.6, -0.3, 0.74);
        let n = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
        v3(v.x / n, v.y / n, v.z / n)
    };
    let thumb_tip = v3(
        index_tip.x + dir.x * d,
        index_tip.y + dir.y * d,
        index_tip.z + dir.z * d,
    );
    j[xr::HandJointEXT::THUMB_TIP.into_raw() as usize] = thumb_tip;
    let prox = j[xr::HandJointEXT::THUMB_PROXIMAL.into_raw() as usize];
    j[xr::HandJointEXT::THUMB_DISTAL.into_raw() as usize] = v3(
        (prox.x + thumb_tip.x) / 2.0,
        (prox.y + thumb_tip.y) / 2.0,
        (prox.z + thumb_tip.z) / 2.0,
    );
    j
}

fn radius(joint: usize) -> f32 {
    use xr::HandJointEXT as J;
    match J::from_raw(joint as i32) {
        J::PALM | J::WRIST => 0.02,
        J::THUMB_TIP | J::INDEX_TIP | J::MIDDLE_TIP | J::RING_TIP | J::LITTLE_TIP => 0.007,
        _ => 0.009,
    }
}

/// The tracking noise of one hand at time `t` (nanoseconds): the same offset for every joint
/// of the hand (its shape, and so the pinch, stays steady), uniform in ±`amplitude` metres
/// on each axis, and the same for the same time and hand on every run.
fn noise(t: i64, hand: Hand, amplitude: f32) -> [f32; 3] {
    if amplitude == 0.0 {
        return [0.0; 3];
    }
    let seed = (t as u64) ^ if hand == Hand::Left { 0x9e37_79b9 } else { 0 };
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15u64.wrapping_mul(k as u64 + 1));
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        let u = (z >> 11) as f64 / (1u64 << 53) as f64;
        *o = ((u * 2.0 - 1.0) as f32) * amplitude;
    }
    out
}

/// xrCreateHandTrackerEXT.
pub unsafe fn create_hand_tracker(rt: &mut Runtime, a: CreateHandTrackerEXT) -> Res {
    let s = rt.live_session(a.session)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "handTracker")?;
    let hand = match info.hand {
        xr::HandEXT::LEFT => Hand::Left,
        xr::HandEXT::RIGHT => Hand::Right,
        h => bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{} is not a valid XrHandEXT",
            h.into_raw()
        ),
    };
    if info.hand_joint_set != xr::HandJointSetEXT::DEFAULT {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "handJointSet {} is not XR_HAND_JOINT_SET_DEFAULT_EXT",
            info.hand_joint_set.into_raw()
        );
    }
    s.hand_trackers_created += 1;
    let h = rt.new_handle();
    let session = a.session.into_raw();
    rt.hand_trackers.insert(h, HandTracker { session, hand });
    hand_out(out, h)
}

/// xrDestroyHandTrackerEXT.
pub unsafe fn destroy_hand_tracker(rt: &mut Runtime, a: DestroyHandTrackerEXT) -> Res {
    rt.hand_tracker(a.tracker)?;
    rt.hand_trackers.remove(&a.tracker.into_raw());
    Ok(xr::Result::SUCCESS)
}

/// Checks the output of xrLocateHandJointsEXT (and its chained velocities) has room for
/// every joint; returns the chained velocities (null when there are none).
fn check_locations(loc: &xr::HandJointLocationsEXT) -> Res<*mut xr::HandJointVelocitiesEXT> {
    if loc.joint_count as usize != JOINTS || loc.joint_locations.is_null() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "locations.jointCount is {}, must be {JOINTS} with a jointLocations array",
            loc.joint_count
        );
    }
    // SAFETY: walking the application's output chain.
    let vel = unsafe { find_in_out_chain(loc.next, xr::StructureType::HAND_JOINT_VELOCITIES_EXT) };
    let vel = vel as *mut xr::HandJointVelocitiesEXT;
    // SAFETY: the chained structure has this type, as its `type` says.
    if let Some(v) = unsafe { vel.as_ref() } {
        if v.joint_count as usize != JOINTS || v.joint_velocities.is_null() {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "XrHandJointVelocitiesEXT.jointCount is {}, must be {JOINTS} with an array",
                v.joint_count
            );
        }
    }
    Ok(vel)
}

/// The located joints of `hand` (`sample`) relative to `base`, with tracking noise `jitter`.
fn place_joints(
    joints: &mut [xr::HandJointLocationEXT],
    hand: Hand,
    sample: &crate::motion::HandSample,
    base: xr::Posef,
    jitter: [f32; 3],
) {
    let to_base = invert(base);
    let mirror = if hand == Hand::Left { -1.0 } else { 1.0 };
    let offsets = joint_offsets(sample.trigger);
    for (i, (j, off)) in joints.iter_mut().zip(offsets).enumerate() {
        let local = xr::Posef {
            orientation: IDENTITY.orientation,
            position: v3(off.x * mirror, off.y, off.z),
        };
        let mut pose = compose(sample.pose, local);
        pose.position = add(pose.position, v3(jitter[0], jitter[1], jitter[2]));
        j.location_flags = all_location_flags();
        j.pose = compose(to_base, pose);
        j.radius = radius(i);
    }
}

/// xrLocateHandJointsEXT.
pub unsafe fn locate_hand_joints(rt: &mut Runtime, a: LocateHandJointsEXT) -> Res {
    let HandTracker { session, hand } = *rt.hand_tracker(a.tracker)?;
    if rt.sessions.get(&session).is_some_and(|s| s.lost) {
        return Err(quiet(xr::Result::ERROR_SESSION_LOST));
    }
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "locateInfo")? };
    let base = check_space(rt, info.base_space, session, "locateInfo.baseSpace")?;
    let t = check_time(info.time, "time")?;
    // SAFETY: the application's structure.
    let loc = unsafe { typed_output(a.locations, "locations")? };
    let vel = check_locations(loc)?;
    let s = rt.sessions.get(&session);
    let noise_mm = s
        .and_then(|s| rt.instances.get(&s.instance))
        .map_or(0.0, |i| i.cfg.hand_noise_mm);
    let located = match (
        s.is_some_and(|s| s.focused()),
        crate::space::motion_pose(rt, session, hand, t),
        pose_in_stage(rt, &rt.spaces[&base], t),
    ) {
        (true, Some(sample), Some(base)) => Some((sample, base)),
        _ => None,
    };
    loc.is_active = located.is_some().into();
    // SAFETY: jointLocations has jointCount (26) entries.
    let joints = unsafe { std::slice::from_raw_parts_mut(loc.joint_locations, JOINTS) };
    match located {
        Some((sample, base)) => {
            let jitter = noise(t, hand, noise_mm / 1000.0);
            place_joints(joints, hand, &sample, base, jitter);
        }
        None => {
            for j in joints.iter_mut() {
                j.location_flags = xr::SpaceLocationFlags::EMPTY;
                j.pose = IDENTITY;
                j.radius = 0.0;
            }
        }
    }
    // SAFETY: the chained structure checked above.
    if let Some(v) = unsafe { vel.as_mut() } {
        // SAFETY: checked above that the velocity array has 26 entries.
        let vels = unsafe { std::slice::from_raw_parts_mut(v.joint_velocities, JOINTS) };
        for jv in vels {
            (jv.velocity_flags, jv.linear_velocity, jv.angular_velocity) = NO_VELOCITY;
        }
    }
    Ok(xr::Result::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: xr::Vector3f, b: xr::Vector3f) -> f32 {
        ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt()
    }

    #[test]
    fn pinch_distance() {
        let thumb = xr::HandJointEXT::THUMB_TIP.into_raw() as usize;
        let index = xr::HandJointEXT::INDEX_TIP.into_raw() as usize;
        for (p, d) in [(0.0, 0.08), (1.0, 0.005), (0.5, 0.0425)] {
            let j = joint_offsets(p);
            assert!((dist(j[thumb], j[index]) - d).abs() < 1e-5, "pinch {p}");
        }
        assert_eq!(
            joint_offsets(0.0)[xr::HandJointEXT::PALM.into_raw() as usize].x,
            0.0
        );
    }
}
