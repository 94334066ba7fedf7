//! Actions, interaction profiles and hand tracking driven by the motion script, through the
//! loader: action states follow the file at xrSyncActions, action spaces and hand joints
//! follow it at the located time, and the runtime picks the interaction profile the spec's
//! way. It must not call the runtime library directly.

mod common;

use std::ptr;

use common::*;
use openxr as xr;
use xr::sys;

const TOUCH: &str = "/interaction_profiles/oculus/touch_controller";
const INDEX: &str = "/interaction_profiles/valve/index_controller";

const MOTION: &str = r#"{
  "left": [
    {"t": 0.0, "pos": [0.0, 1.0, 0.0], "trigger": 0.0},
    {"t": 10.0, "pos": [10.0, 1.0, 0.0], "trigger": 1.0}
  ],
  "right": [
    {"t": 0.0, "pos": [0.3, 1.1, -0.2], "rot": [0.0, 0.7071068, 0.0, 0.7071068], "trigger": 0.7, "squeeze": 0.2},
    {"t": 0.15, "pos": [0.3, 1.1, -0.2], "rot": [0.0, 0.7071068, 0.0, 0.7071068], "trigger": 0.7, "squeeze": 0.2, "a": true}
  ]
}"#;

struct Actions {
    set: xr::ActionSet,
    trigger: xr::Action<f32>,
    pressed: xr::Action<bool>,
    a: xr::Action<bool>,
    grip: xr::Action<xr::Posef>,
    left: xr::Path,
    right: xr::Path,
}

fn actions(inst: &xr::Instance) -> Actions {
    let left = inst.string_to_path("/user/hand/left").unwrap();
    let right = inst.string_to_path("/user/hand/right").unwrap();
    let set = inst.create_action_set("puppet", "Puppet", 0).unwrap();
    let hands = [left, right];
    let trigger = set
        .create_action::<f32>("trigger", "Trigger", &hands)
        .unwrap();
    let pressed = set
        .create_action::<bool>("pressed", "Pressed", &hands)
        .unwrap();
    let a = set.create_action::<bool>("a", "A button", &hands).unwrap();
    let grip = set
        .create_action::<xr::Posef>("grip", "Grip", &hands)
        .unwrap();
    Actions {
        set,
        trigger,
        pressed,
        a,
        grip,
        left,
        right,
    }
}

/// A session (not begun) and the actions of its instance.
fn with_actions(h: &Harness) -> (Live, Actions, xr::Instance) {
    let live = Live::new(&h.entry, false);
    let acts = actions(&live.instance);
    let inst = live.instance.clone();
    (live, acts, inst)
}

/// The state of `action` without a subaction path (both hands together).
fn both_hands<T: xr::ActionInput>(action: &xr::Action<T>, live: &Live) -> xr::ActionState<T> {
    action
        .state(live.session(), xr::Path::NULL)
        .expect("action state")
}

/// Syncs the action set of `acts` for both hands.
fn sync(live: &Live, acts: &Actions) {
    let active = [xr::ActiveActionSet::new(&acts.set)];
    live.session().sync_actions(&active).expect("xrSyncActions");
}

/// Suggests bindings for `profile` (Touch or Index): `a` is the X button on Touch's left
/// controller and the A button otherwise.
fn suggest(inst: &xr::Instance, acts: &Actions, profile: &str) {
    let p = |s: &str| inst.string_to_path(s).unwrap();
    let a_left = if profile == TOUCH {
        "/user/hand/left/input/x/click"
    } else {
        "/user/hand/left/input/a/click"
    };
    let a_right = "/user/hand/right/input/a/click";
    let bindings = [
        xr::Binding::new(&acts.trigger, p("/user/hand/left/input/trigger/value")),
        xr::Binding::new(&acts.trigger, p("/user/hand/right/input/trigger/value")),
        xr::Binding::new(&acts.pressed, p("/user/hand/left/input/trigger/value")),
        xr::Binding::new(&acts.pressed, p("/user/hand/right/input/trigger")),
        xr::Binding::new(&acts.a, p(a_left)),
        xr::Binding::new(&acts.a, p(a_right)),
        xr::Binding::new(&acts.grip, p("/user/hand/left/input/grip/pose")),
        xr::Binding::new(&acts.grip, p("/user/hand/right/input/grip/pose")),
    ];
    inst.suggest_interaction_profile_bindings(p(profile), &bindings)
        .unwrap();
}

#[test]
fn action_states_follow_the_motion_file() {
    let Some(h) = harness(&[]) else { return };
    h.motion(MOTION);
    h.dump();
    let (mut live, acts, inst) = with_actions(&h);
    suggest(&inst, &acts, INDEX);
    suggest(&inst, &acts, TOUCH);
    let bad = [xr::Binding::new(
        &acts.a,
        inst.string_to_path("/user/hand/left/input/q/click")
            .unwrap(),
    )];
    assert_eq!(
        inst.suggest_interaction_profile_bindings(inst.string_to_path(TOUCH).unwrap(), &bad)
            .unwrap_err(),
        sys::Result::ERROR_PATH_UNSUPPORTED
    );
    let session = live.session.take().unwrap();
    assert_eq!(
        session.current_interaction_profile(acts.left).unwrap_err(),
        sys::Result::ERROR_ACTIONSET_NOT_ATTACHED
    );
    session.attach_action_sets(&[&acts.set]).unwrap();
    assert_eq!(
        inst.suggest_interaction_profile_bindings(inst.string_to_path(TOUCH).unwrap(), &bad)
            .unwrap_err(),
        sys::Result::ERROR_ACTIONSETS_ALREADY_ATTACHED
    );
    // Touch is preferred over Index.
    let profile = session.current_interaction_profile(acts.right).unwrap();
    assert_eq!(inst.path_to_string(profile).unwrap(), TOUCH);
    let head = inst.string_to_path("/user/head").unwrap();
    assert_eq!(
        session.current_interaction_profile(head).unwrap(),
        xr::Path::NULL
    );
    let mut buf = xr::EventDataBuffer::new();
    let mut profile_event = false;
    while let Some(ev) = inst.poll_event(&mut buf).unwrap() {
        profile_event |= matches!(ev, xr::Event::InteractionProfileChanged(_));
    }
    assert!(
        profile_event,
        "XrEventDataInteractionProfileChanged after attach"
    );
    let left_space = acts
        .grip
        .create_space(&session, acts.left, xr::Posef::IDENTITY)
        .unwrap();
    let right_space = acts
        .grip
        .create_space(&session, acts.right, xr::Posef::IDENTITY)
        .unwrap();
    live.session = Some(session);

    // Not focused yet: everything is inactive.
    let before = xr_now(&inst);
    live.begin();
    let after = xr_now(&inst);
    let begin_ns = (before.as_nanos() + after.as_nanos()) / 2;
    let active = [xr::ActiveActionSet::new(&acts.set)];
    live.session().sync_actions(&active).unwrap();
    let st = acts.trigger.state(live.session(), acts.right).unwrap();
    assert!(!st.is_active);
    let loc = right_space.locate(live.stage(), xr_now(&inst)).unwrap();
    assert!(
        loc.location_flags.is_empty(),
        "inactive pose action is not locatable"
    );

    live.until_focused();
    let mut a_changes = 0;
    let mut a_seen_false = false;
    let mut a_now = false;
    let start = std::time::Instant::now();
    while start.elapsed() < std::time::Duration::from_millis(400) {
        live.empty_frame();
        live.session().sync_actions(&active).unwrap();
        let t_secs = (xr_now(&inst).as_nanos() - begin_ns) as f32 / 1e9;
        let s = acts.a.state(live.session(), acts.right).unwrap();
        assert!(s.is_active);
        if s.changed_since_last_sync {
            a_changes += 1;
            assert!(s.current_state, "a goes false → true once");
            assert!(s.last_change_time.as_nanos() > begin_ns);
        }
        a_seen_false |= !s.current_state;
        a_now = s.current_state;
        let lt = acts.trigger.state(live.session(), acts.left).unwrap();
        assert!(lt.is_active);
        assert!(
            (lt.current_state - t_secs / 10.0).abs() < 0.02,
            "left trigger {} at {t_secs}",
            lt.current_state
        );
    }
    assert!(
        a_now && a_changes == 1,
        "a: changes {a_changes}, now {a_now}"
    );
    assert!(a_seen_false || a_changes == 1);
    let rt = acts.trigger.state(live.session(), acts.right).unwrap();
    assert!((rt.current_state - 0.7).abs() < 1e-6);
    let any = both_hands(&acts.trigger, &live);
    assert!(
        (any.current_state - 0.7).abs() < 1e-6,
        "no subaction path: the largest"
    );
    assert!(
        acts.pressed
            .state(live.session(), acts.right)
            .unwrap()
            .current_state,
        "0.7 ≥ 0.5"
    );
    assert!(
        !acts
            .pressed
            .state(live.session(), acts.left)
            .unwrap()
            .current_state
    );
    assert!(both_hands(&acts.pressed, &live).current_state);
    assert!(
        !acts
            .a
            .state(live.session(), acts.left)
            .unwrap()
            .current_state
    );
    assert!(acts.grip.is_active(live.session(), acts.left).unwrap());

    // Poses are evaluated at the time passed to xrLocateSpace.
    let at = |secs: f64| xr::Time::from_nanos(begin_ns + (secs * 1e9) as i64);
    let l = left_space.locate(live.stage(), at(3.0)).unwrap();
    assert!(l
        .location_flags
        .contains(xr::SpaceLocationFlags::POSITION_VALID));
    assert!(
        (l.pose.position.x - 3.0).abs() < 0.01,
        "{:?}",
        l.pose.position
    );
    assert!((l.pose.position.y - 1.0).abs() < 1e-4);
    let l = left_space.locate(live.stage(), at(20.0)).unwrap();
    assert!(
        (l.pose.position.x - 10.0).abs() < 1e-4,
        "holds the last key"
    );
    let r = right_space.locate(&left_space, at(0.0)).unwrap();
    assert!((r.pose.position.x - 0.3).abs() < 0.01 && (r.pose.position.z + 0.2).abs() < 1e-4);
    assert!((r.pose.orientation.y - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-4);

    // Type and subaction checks.
    let fp = *live.fp();
    let get = state_of(acts.a.as_raw());
    let mut fstate = sys::ActionStateFloat {
        ty: sys::ActionStateFloat::TYPE,
        next: ptr::null_mut(),
        current_state: 0.0,
        changed_since_last_sync: false.into(),
        last_change_time: xr::Time::from_nanos(0),
        is_active: false.into(),
    };
    // SAFETY: raw call with valid structures.
    let r = unsafe { (fp.get_action_state_float)(live.raw(), &get, &mut fstate) };
    assert_eq!(r, sys::Result::ERROR_ACTION_TYPE_MISMATCH);
    assert_eq!(
        acts.a.state(live.session(), head).unwrap_err(),
        sys::Result::ERROR_PATH_UNSUPPORTED
    );

    live.exit();
    drop((left_space, right_space));
    let inst = live.close();
    drop(acts);
    drop(inst);
    let json = read_json(&h.path("dump/session.json"));
    assert_eq!(json["profile"], TOUCH);
    // The deliberate mistakes above: two bad suggestions, the profile query before attach,
    // the type mismatch and the undeclared subaction path.
    assert_eq!(json["violations"].as_array().unwrap().len(), 5, "{json}");
}

#[test]
fn profile_override_and_missing_profile() {
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_PROFILE", "valve/index_controller")]) else {
        return;
    };
    let (live, acts, inst) = with_actions(&h);
    suggest(&inst, &acts, TOUCH);
    suggest(&inst, &acts, INDEX);
    live.session().attach_action_sets(&[&acts.set]).unwrap();
    let p = live
        .session()
        .current_interaction_profile(acts.left)
        .unwrap();
    assert_eq!(inst.path_to_string(p).unwrap(), INDEX);
    drop(live.close());
    drop(acts);
    drop(inst);
    drop(h);

    // A runtime that only has an Index controller, for an application that only knows Touch.
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_PROFILE", INDEX)]) else {
        return;
    };
    let (mut live, acts, inst) = with_actions(&h);
    suggest(&inst, &acts, TOUCH);
    live.session().attach_action_sets(&[&acts.set]).unwrap();
    assert_eq!(
        live.session()
            .current_interaction_profile(acts.left)
            .unwrap(),
        xr::Path::NULL
    );
    live.focus();
    sync(&live, &acts);
    assert!(!both_hands(&acts.trigger, &live).is_active);
    live.exit();
    drop(live.close());
}

#[test]
fn malformed_motion_file_means_hands_at_rest() {
    let Some(h) = harness(&[]) else { return };
    h.motion("{\"left\": [{\"t\": 0, \"pos\": [1, 2]}]}");
    let (mut live, acts, inst) = with_actions(&h);
    suggest(&inst, &acts, TOUCH);
    live.session().attach_action_sets(&[&acts.set]).unwrap();
    let space = acts
        .grip
        .create_space(live.session(), acts.left, xr::Posef::IDENTITY)
        .unwrap();
    live.focus();
    sync(&live, &acts);
    let l = space.locate(live.stage(), xr_now(&inst)).unwrap();
    assert!(l
        .location_flags
        .contains(xr::SpaceLocationFlags::POSITION_TRACKED));
    let p = l.pose.position;
    assert!(
        p.x < 0.0 && p.y > 0.7 && p.y < 1.2,
        "left hand near the hips: {p:?}"
    );
    assert!(!both_hands(&acts.pressed, &live).current_state);
    live.exit();
    drop(space);
    drop(live.close());
}

#[test]
fn hand_joints_follow_the_motion_file() {
    let Some(h) = harness(&[]) else { return };
    h.motion(
        r#"{"right": [
            {"t": 0.0, "pos": [0.2, 1.2, -0.3], "trigger": 0.0},
            {"t": 5.0, "pos": [0.2, 1.2, -0.3], "trigger": 1.0}
        ]}"#,
    );
    h.dump();
    let mut live = Live::new(&h.entry, true);
    let tracker = live.session().create_hand_tracker(xr::Hand::RIGHT).unwrap();
    let inst = live.instance.clone();
    let before = xr_now(&inst);
    live.begin();
    let begin_ns = before.as_nanos();
    assert!(
        live.stage()
            .locate_hand_joints(&tracker, xr_now(&inst))
            .unwrap()
            .is_none(),
        "not focused yet"
    );
    live.until_focused();
    let dist = |j: &[xr::HandJointLocation; 26]| {
        let a = j[xr::HandJoint::THUMB_TIP.into_raw() as usize]
            .pose
            .position;
        let b = j[xr::HandJoint::INDEX_TIP.into_raw() as usize]
            .pose
            .position;
        ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt()
    };
    let j = live
        .stage()
        .locate_hand_joints(&tracker, xr::Time::from_nanos(begin_ns))
        .unwrap()
        .expect("active when focused");
    let palm = j[xr::HandJoint::PALM.into_raw() as usize].pose.position;
    assert!(
        (palm.x - 0.2).abs() < 1e-5 && (palm.y - 1.2).abs() < 1e-5 && (palm.z + 0.3).abs() < 1e-5
    );
    assert!((dist(&j) - 0.08).abs() < 1e-3, "open: {}", dist(&j));
    let j = live
        .stage()
        .locate_hand_joints(&tracker, xr::Time::from_nanos(begin_ns + 10_000_000_000))
        .unwrap()
        .unwrap();
    assert!((dist(&j) - 0.005).abs() < 1e-3, "pinched: {}", dist(&j));
    assert!(j.iter().all(|l| l
        .location_flags
        .contains(xr::SpaceLocationFlags::POSITION_TRACKED)));
    live.exit();
    drop(tracker);
    drop(live.close());
    let json = read_json(&h.path("dump/session.json"));
    assert_eq!(json["hand_tracking"], true);
    assert_eq!(json["violations"].as_array().unwrap().len(), 0, "{json}");
}

#[test]
fn thumbsticks_follow_the_motion_file() {
    let Some(h) = harness(&[]) else { return };
    // The left stick held down and left; the right one pushed from rest to full up over 4 s.
    h.motion(
        r#"{"left": [{"t": 0.0, "pos": [-0.2, 1.0, 0.0], "thumbstick": [-0.5, -0.75]}],
            "right": [{"t": 0.0, "pos": [0.2, 1.0, 0.0]},
                      {"t": 4.0, "pos": [0.2, 1.0, 0.0], "thumbstick": [0.25, 1.0]}]}"#,
    );
    let mut live = Live::new(&h.entry, false);
    let inst = live.instance.clone();
    let left = inst.string_to_path("/user/hand/left").unwrap();
    let right = inst.string_to_path("/user/hand/right").unwrap();
    let set = inst.create_action_set("sticks", "Sticks", 0).unwrap();
    let stick = set
        .create_action::<xr::Vector2f>("stick", "Stick", &[left, right])
        .unwrap();
    let up = set
        .create_action::<f32>("up", "Stick up", &[left, right])
        .unwrap();
    let pushed = set
        .create_action::<bool>("pushed", "Stick pushed up", &[left, right])
        .unwrap();
    let p = |s: &str| inst.string_to_path(s).unwrap();
    let mut bindings = Vec::new();
    for hand in ["left", "right"] {
        bindings.push(xr::Binding::new(
            &stick,
            p(&format!("/user/hand/{hand}/input/thumbstick")),
        ));
        bindings.push(xr::Binding::new(
            &up,
            p(&format!("/user/hand/{hand}/input/thumbstick/y")),
        ));
        bindings.push(xr::Binding::new(
            &pushed,
            p(&format!("/user/hand/{hand}/input/thumbstick/y")),
        ));
    }
    inst.suggest_interaction_profile_bindings(p(INDEX), &bindings)
        .unwrap();
    live.session().attach_action_sets(&[&set]).unwrap();
    let before = xr_now(&inst);
    live.begin();
    let after = xr_now(&inst);
    let begin_ns = (before.as_nanos() + after.as_nanos()) / 2;
    live.until_focused();
    let active = [xr::ActiveActionSet::new(&set)];
    let start = std::time::Instant::now();
    let mut samples = 0;
    let mut changes = 0;
    while start.elapsed() < std::time::Duration::from_millis(300) {
        live.empty_frame();
        let t0 = (xr_now(&inst).as_nanos() - begin_ns) as f32 / 1e9;
        live.session().sync_actions(&active).unwrap();
        let t1 = (xr_now(&inst).as_nanos() - begin_ns) as f32 / 1e9;
        let l = stick.state(live.session(), left).unwrap();
        assert!(l.is_active);
        assert_eq!(
            (l.current_state.x, l.current_state.y),
            (-0.5, -0.75),
            "left stick"
        );
        assert_eq!(up.state(live.session(), left).unwrap().current_state, -0.75);
        let r = stick.state(live.session(), right).unwrap();
        let ry = up.state(live.session(), right).unwrap().current_state;
        changes += usize::from(r.changed_since_last_sync);
        // Sampled at xrSyncActions, between t0 and t1 on the 4 s ramp.
        let (lo, hi) = (t0 / 4.0 - 0.01, t1 / 4.0 + 0.01);
        assert!(
            (lo..=hi).contains(&r.current_state.y) && (lo..=hi).contains(&ry),
            "right stick y {} / {ry} at {t0}..{t1} s",
            r.current_state.y
        );
        assert!((r.current_state.x - r.current_state.y / 4.0).abs() < 1e-5);
        // Without a subaction path, the hand pushed the furthest.
        let any = both_hands(&stick, &live);
        assert_eq!((any.current_state.x, any.current_state.y), (-0.5, -0.75));
        assert!(
            !pushed.state(live.session(), right).unwrap().current_state,
            "under half way"
        );
        samples += 1;
    }
    assert!(
        samples > 3 && changes > 0,
        "{samples} samples, {changes} changes"
    );
    live.exit();
    drop((stick, up, pushed, set));
    drop(live.close());
}
