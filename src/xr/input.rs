//! Hands in VR: XR_EXT_hand_tracking (palm pose, thumb/index pinch) when enabled, else
//! controller grip poses, triggers, thumbsticks and buttons through one action set with suggested bindings
//! for the common interaction profiles. Everything is located at the frame's predicted display
//! time and turned into [`HandState`]s and [`VrEvent`]s by the pure mappers of `grab`. Must
//! not touch the editor or the GPU.

use glam::Vec3;
use openxr as xr;

use super::error::{XrError, XrResult};
use super::grab::{
    pinch_strength, ControllerMapper, ControllerSnapshot, HandMapper, VrEvent, HANDS,
};
use super::view::Pose;
use crate::core::hand::Handedness;

/// One hand this frame, in stage space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandState {
    pub hand: Handedness,
    /// Palm (hand tracking) or grip (controller) pose; `None` when not tracked.
    pub pose: Option<Pose>,
    /// The grab is held (pinch or trigger, with hysteresis).
    pub grabbing: bool,
    /// Thumb-index closeness 0..1 (hand tracking), or the trigger value.
    pub pinch: f32,
    /// The pose comes from XR_EXT_hand_tracking.
    pub tracked_hand: bool,
    /// The controller's thumbstick, up positive, -1..1 (0 without one, and for tracked hands).
    pub thumbstick_y: f32,
}

impl HandState {
    /// A hand that is not tracked this frame.
    pub fn untracked(hand: Handedness) -> HandState {
        HandState {
            hand,
            pose: None,
            grabbing: false,
            pinch: 0.0,
            tracked_hand: false,
            thumbstick_y: 0.0,
        }
    }
}

/// (profile, [(action, input path)]): the suggested bindings.
const BINDINGS: &[(&str, &[(&str, &str)])] = &[
    (
        "/interaction_profiles/khr/simple_controller",
        &[
            ("grab", "/user/hand/left/input/select/click"),
            ("grab", "/user/hand/right/input/select/click"),
            ("grip", "/user/hand/left/input/grip/pose"),
            ("grip", "/user/hand/right/input/grip/pose"),
            ("record", "/user/hand/right/input/menu/click"),
            ("panel", "/user/hand/left/input/menu/click"),
        ],
    ),
    (
        "/interaction_profiles/oculus/touch_controller",
        &[
            ("grab", "/user/hand/left/input/trigger/value"),
            ("grab", "/user/hand/right/input/trigger/value"),
            ("grip", "/user/hand/left/input/grip/pose"),
            ("grip", "/user/hand/right/input/grip/pose"),
            ("stick", "/user/hand/left/input/thumbstick/y"),
            ("stick", "/user/hand/right/input/thumbstick/y"),
            ("record", "/user/hand/left/input/x/click"),
            ("record", "/user/hand/right/input/a/click"),
            ("play", "/user/hand/left/input/y/click"),
            ("play", "/user/hand/right/input/b/click"),
            ("panel", "/user/hand/left/input/menu/click"),
        ],
    ),
    (
        "/interaction_profiles/valve/index_controller",
        &[
            ("grab", "/user/hand/left/input/trigger/value"),
            ("grab", "/user/hand/right/input/trigger/value"),
            ("grip", "/user/hand/left/input/grip/pose"),
            ("grip", "/user/hand/right/input/grip/pose"),
            ("stick", "/user/hand/left/input/thumbstick/y"),
            ("stick", "/user/hand/right/input/thumbstick/y"),
            ("record", "/user/hand/left/input/a/click"),
            ("record", "/user/hand/right/input/a/click"),
            ("play", "/user/hand/left/input/b/click"),
            ("play", "/user/hand/right/input/b/click"),
            ("panel", "/user/hand/left/input/thumbstick/click"),
        ],
    ),
    (
        "/interaction_profiles/htc/vive_controller",
        &[
            ("grab", "/user/hand/left/input/trigger/value"),
            ("grab", "/user/hand/right/input/trigger/value"),
            ("grip", "/user/hand/left/input/grip/pose"),
            ("grip", "/user/hand/right/input/grip/pose"),
            ("record", "/user/hand/right/input/menu/click"),
            ("play", "/user/hand/right/input/trackpad/click"),
            ("panel", "/user/hand/left/input/menu/click"),
        ],
    ),
];

/// A thumbstick's reading as the editor takes it: 0 when inactive or not a number, else
/// within -1..1.
fn thumbstick_value(active: bool, v: f32) -> f32 {
    if active && v.is_finite() {
        v.clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

pub struct XrInput {
    // Spaces and trackers are dropped before the actions and the set they come from.
    trackers: Option<[xr::HandTracker; 2]>,
    grip_spaces: [xr::Space; 2],
    grab: xr::Action<f32>,
    grip: xr::Action<xr::Posef>,
    stick: xr::Action<f32>,
    record: xr::Action<bool>,
    play: xr::Action<bool>,
    panel: xr::Action<bool>,
    set: xr::ActionSet,
    paths: [xr::Path; 2],
    controllers: ControllerMapper,
    hands: HandMapper,
    /// Profiles whose bindings the runtime accepted.
    pub profiles: Vec<&'static str>,
}

fn pose_of(p: xr::Posef) -> Option<Pose> {
    let o = p.orientation;
    let q = p.position;
    Pose::from_xr([o.x, o.y, o.z, o.w], [q.x, q.y, q.z])
}

fn located(flags: xr::SpaceLocationFlags, pose: xr::Posef) -> Option<Pose> {
    let valid = xr::SpaceLocationFlags::POSITION_VALID | xr::SpaceLocationFlags::ORIENTATION_VALID;
    if flags.contains(valid) {
        pose_of(pose)
    } else {
        None
    }
}

impl XrInput {
    /// Creates the action set and its bindings, attaches it to `session` and creates the hand
    /// trackers when `hand_tracking`.
    pub fn new<G: xr::Graphics>(
        instance: &xr::Instance,
        session: &xr::Session<G>,
        hand_tracking: bool,
    ) -> XrResult<XrInput> {
        let path = |s: &str| {
            instance
                .string_to_path(s)
                .map_err(XrError::call(format!("xrStringToPath({s})")))
        };
        let paths = [path("/user/hand/left")?, path("/user/hand/right")?];
        let set = instance
            .create_action_set("airpuppet", "airpuppet", 0)
            .map_err(XrError::call("xrCreateActionSet"))?;
        let grab = set
            .create_action::<f32>("grab", "Grab an effector", &paths)
            .map_err(XrError::call("xrCreateAction(grab)"))?;
        let grip = set
            .create_action::<xr::Posef>("grip", "Hand pose", &paths)
            .map_err(XrError::call("xrCreateAction(grip)"))?;
        let stick = set
            .create_action::<f32>("stick", "Thumbstick up / down", &paths)
            .map_err(XrError::call("xrCreateAction(stick)"))?;
        let record = set
            .create_action::<bool>("record", "Record / finish", &paths)
            .map_err(XrError::call("xrCreateAction(record)"))?;
        let play = set
            .create_action::<bool>("play", "Play / pause", &paths)
            .map_err(XrError::call("xrCreateAction(play)"))?;
        let panel = set
            .create_action::<bool>("panel", "Show the timeline panel", &paths)
            .map_err(XrError::call("xrCreateAction(panel)"))?;
        let mut profiles = Vec::new();
        for (profile, list) in BINDINGS {
            let mut bindings = Vec::with_capacity(list.len());
            for (action, input) in list.iter() {
                let p = path(input)?;
                bindings.push(match *action {
                    "grab" => xr::Binding::new(&grab, p),
                    "grip" => xr::Binding::new(&grip, p),
                    "stick" => xr::Binding::new(&stick, p),
                    "record" => xr::Binding::new(&record, p),
                    "play" => xr::Binding::new(&play, p),
                    _ => xr::Binding::new(&panel, p),
                });
            }
            match instance.suggest_interaction_profile_bindings(path(profile)?, &bindings) {
                Ok(()) => profiles.push(*profile),
                // A runtime that does not know a profile refuses it; the others still apply.
                Err(r) => tracing::warn!("OpenXR bindings for {profile} refused: {r}"),
            }
        }
        session
            .attach_action_sets(&[&set])
            .map_err(XrError::call("xrAttachSessionActionSets"))?;
        let grip_spaces = [
            grip.create_space(session, paths[0], xr::Posef::IDENTITY)
                .map_err(XrError::call("xrCreateActionSpace(left)"))?,
            grip.create_space(session, paths[1], xr::Posef::IDENTITY)
                .map_err(XrError::call("xrCreateActionSpace(right)"))?,
        ];
        let trackers = if hand_tracking {
            Some([
                session
                    .create_hand_tracker(xr::Hand::LEFT)
                    .map_err(XrError::call("xrCreateHandTrackerEXT(left)"))?,
                session
                    .create_hand_tracker(xr::Hand::RIGHT)
                    .map_err(XrError::call("xrCreateHandTrackerEXT(right)"))?,
            ])
        } else {
            None
        };
        Ok(XrInput {
            trackers,
            grip_spaces,
            grab,
            grip,
            stick,
            record,
            play,
            panel,
            set,
            paths,
            controllers: ControllerMapper::new(),
            hands: HandMapper::new(),
            profiles,
        })
    }

    /// Syncs the actions and locates both hands in `base` at `time` (only while the session is
    /// focused do actions report anything; elsewhere they are inactive).
    pub fn sample<G: xr::Graphics>(
        &mut self,
        session: &xr::Session<G>,
        base: &xr::Space,
        time: xr::Time,
    ) -> XrResult<([HandState; 2], Vec<VrEvent>)> {
        session
            .sync_actions(&[xr::ActiveActionSet::new(&self.set)])
            .map_err(XrError::call("xrSyncActions"))?;
        let mut snapshot = ControllerSnapshot::default();
        let mut states = HANDS.map(HandState::untracked);
        let mut events = Vec::new();
        let mut tips: [Option<(Vec3, Vec3)>; 2] = [None, None];
        if let Some(trackers) = &self.trackers {
            for (i, tracker) in trackers.iter().enumerate() {
                let joints = base
                    .locate_hand_joints(tracker, time)
                    .map_err(XrError::call("xrLocateHandJointsEXT"))?;
                let Some(joints) = joints else { continue };
                let joint = |j: xr::HandJoint| {
                    let l = &joints[j.into_raw() as usize];
                    located(l.location_flags, l.pose)
                };
                if let Some(palm) = joint(xr::HandJoint::PALM) {
                    states[i].pose = Some(palm);
                    states[i].tracked_hand = true;
                    if let (Some(t), Some(x)) = (
                        joint(xr::HandJoint::THUMB_TIP),
                        joint(xr::HandJoint::INDEX_TIP),
                    ) {
                        tips[i] = Some((t.position, x.position));
                        states[i].pinch = pinch_strength(t.position.distance(x.position));
                    }
                }
            }
        }
        for (i, hand) in HANDS.into_iter().enumerate() {
            let sub = self.paths[i];
            let grab = self
                .grab
                .state(session, sub)
                .map_err(XrError::call("xrGetActionStateFloat(grab)"))?;
            let button = |a: &xr::Action<bool>, what: &str| {
                a.state(session, sub)
                    .map(|s| s.is_active && s.current_state)
                    .map_err(XrError::call(format!("xrGetActionStateBoolean({what})")))
            };
            // Buttons count on both kinds of side; the trigger only where no hand is tracked.
            snapshot.active[i] = true;
            if states[i].tracked_hand {
                // The tracked hand grabs on this side; a controller trigger is ignored.
                if let Some(e) = self
                    .hands
                    .update(hand, tips[i].map(|t| t.0), tips[i].map(|t| t.1))
                {
                    events.push(e);
                }
                states[i].grabbing = self.hands.grabbing(hand);
            } else {
                if self.trackers.is_some() {
                    if let Some(e) = self.hands.update(hand, None, None) {
                        events.push(e);
                    }
                }
                let pose = self.grip_spaces[i]
                    .locate(base, time)
                    .map_err(XrError::call("xrLocateSpace(grip)"))?;
                let grip_active = self
                    .grip
                    .is_active(session, sub)
                    .map_err(XrError::call("xrGetActionStatePose(grip)"))?;
                states[i].pose = if grip_active {
                    located(pose.location_flags, pose.pose)
                } else {
                    None
                };
                snapshot.trigger[i] = if grab.is_active {
                    grab.current_state
                } else {
                    f32::NAN
                };
                states[i].pinch = grab.current_state.clamp(0.0, 1.0);
                let stick = self
                    .stick
                    .state(session, sub)
                    .map_err(XrError::call("xrGetActionStateFloat(stick)"))?;
                states[i].thumbstick_y = thumbstick_value(stick.is_active, stick.current_state);
            }
            snapshot.primary[i] = button(&self.record, "record")?;
            snapshot.secondary[i] = button(&self.play, "play")?;
            snapshot.menu |= button(&self.panel, "panel")?;
        }
        // The mapper also sees tracked-hand sides as inactive controllers (releasing any
        // trigger grab held when the hand appeared) and reports every button edge.
        for e in self.controllers.update(&snapshot) {
            if !events.contains(&e) {
                events.push(e);
            }
        }
        for (i, hand) in HANDS.into_iter().enumerate() {
            if !states[i].tracked_hand {
                states[i].grabbing = self.controllers.grabbing(hand);
            }
        }
        Ok((states, events))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thumbstick_readings_stay_finite_and_within_one() {
        assert_eq!(thumbstick_value(true, 0.4), 0.4);
        assert_eq!(thumbstick_value(true, -1.7), -1.0);
        assert_eq!(thumbstick_value(false, 0.9), 0.0);
        assert_eq!(thumbstick_value(true, f32::NAN), 0.0);
    }

    #[test]
    fn the_thumbstick_is_bound_where_a_profile_has_one() {
        for (profile, list) in BINDINGS {
            let sticks: Vec<&str> = list
                .iter()
                .filter(|(a, _)| *a == "stick")
                .map(|(_, p)| *p)
                .collect();
            let has_one = profile.contains("touch_controller") || profile.contains("index");
            if has_one {
                assert_eq!(
                    sticks,
                    [
                        "/user/hand/left/input/thumbstick/y",
                        "/user/hand/right/input/thumbstick/y"
                    ],
                    "{profile}"
                );
            } else {
                assert!(sticks.is_empty(), "{profile}");
            }
        }
    }
}
