//! The interaction profiles of OpenXR 1.0 as data: each profile's top-level user paths and
//! input/output components, and which scripted motion value feeds each component of the
//! four controllers the runtime can "have". It must not hold state or know about actions.

pub const SIMPLE: &str = "/interaction_profiles/khr/simple_controller";
pub const TOUCH: &str = "/interaction_profiles/oculus/touch_controller";
pub const INDEX: &str = "/interaction_profiles/valve/index_controller";
pub const VIVE: &str = "/interaction_profiles/htc/vive_controller";

/// The runtime's order of preference when the application suggested several.
pub const PREFERENCE: [&str; 4] = [SIMPLE, TOUCH, INDEX, VIVE];

pub const LEFT: &str = "/user/hand/left";
pub const RIGHT: &str = "/user/hand/right";
/// Top-level user paths of the core specification.
pub const TOP_LEVEL: [&str; 5] = [
    LEFT,
    RIGHT,
    "/user/head",
    "/user/gamepad",
    "/user/treadmill",
];

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Kind {
    Bool,
    Float,
    Vec2,
    Pose,
    Haptic,
}

/// Which scripted value a component reports.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Src {
    Trigger,
    TriggerClick,
    TriggerTouch,
    Squeeze,
    SqueezeClick,
    A,
    B,
    Menu,
    /// The thumbstick as a vector, and its axes.
    Thumbstick,
    ThumbstickX,
    ThumbstickY,
    Zero,
    Pose,
    Haptic,
}

pub type Comp = (&'static str, Kind, Src);

pub struct Profile {
    pub path: &'static str,
    pub name: &'static str,
    pub users: &'static [(&'static str, &'static [Comp])],
}

use Kind::*;
use Src::*;

const POSES: [Comp; 3] = [
    ("/input/grip/pose", Kind::Pose, Src::Pose),
    ("/input/aim/pose", Kind::Pose, Src::Pose),
    ("/output/haptic", Kind::Haptic, Src::Haptic),
];

macro_rules! comps {
    ($($p:literal $k:ident $s:ident),* $(,)?) => {
        &[$(($p, $k, $s),)* POSES[0], POSES[1], POSES[2]]
    };
}

const SIMPLE_HAND: &[Comp] = comps![
    "/input/select/click" Bool TriggerClick,
    "/input/menu/click" Bool Menu,
];

/// A Oculus Touch controller: the buttons given (which differ between the hands), then
/// what both hands have.
macro_rules! touch {
    ($($p:literal $k:ident $s:ident),* $(,)?) => {
        comps![
            $($p $k $s,)*
            "/input/squeeze/value" Float Squeeze,
            "/input/trigger/value" Float Trigger, "/input/trigger/touch" Bool TriggerTouch,
            "/input/thumbstick" Vec2 Thumbstick, "/input/thumbstick/x" Float ThumbstickX,
            "/input/thumbstick/y" Float ThumbstickY,
            "/input/thumbstick/click" Bool Zero, "/input/thumbstick/touch" Bool Zero,
            "/input/thumbrest/touch" Bool Zero,
        ]
    };
}

const TOUCH_LEFT: &[Comp] = touch![
    "/input/x/click" Bool A, "/input/x/touch" Bool A,
    "/input/y/click" Bool B, "/input/y/touch" Bool B,
    "/input/menu/click" Bool Menu,
];

const TOUCH_RIGHT: &[Comp] = touch![
    "/input/a/click" Bool A, "/input/a/touch" Bool A,
    "/input/b/click" Bool B, "/input/b/touch" Bool B,
    "/input/system/click" Bool Zero,
];

const INDEX_HAND: &[Comp] = comps![
    "/input/system/click" Bool Menu, "/input/system/touch" Bool Zero,
    "/input/a/click" Bool A, "/input/a/touch" Bool A,
    "/input/b/click" Bool B, "/input/b/touch" Bool B,
    "/input/squeeze/value" Float Squeeze, "/input/squeeze/force" Float Squeeze,
    "/input/trigger/click" Bool TriggerClick, "/input/trigger/value" Float Trigger,
    "/input/trigger/touch" Bool TriggerTouch,
    "/input/thumbstick" Vec2 Thumbstick, "/input/thumbstick/x" Float ThumbstickX,
    "/input/thumbstick/y" Float ThumbstickY,
    "/input/thumbstick/click" Bool Zero, "/input/thumbstick/touch" Bool Zero,
    "/input/trackpad" Vec2 Zero, "/input/trackpad/x" Float Zero, "/input/trackpad/y" Float Zero,
    "/input/trackpad/force" Float Zero, "/input/trackpad/touch" Bool Zero,
];

const VIVE_HAND: &[Comp] = comps![
    "/input/system/click" Bool Zero,
    "/input/squeeze/click" Bool SqueezeClick,
    "/input/menu/click" Bool Menu,
    "/input/trigger/click" Bool TriggerClick, "/input/trigger/value" Float Trigger,
    "/input/trackpad" Vec2 Zero, "/input/trackpad/x" Float Zero, "/input/trackpad/y" Float Zero,
    "/input/trackpad/click" Bool A, "/input/trackpad/touch" Bool A,
];

const DAYDREAM_HAND: &[Comp] = comps![
    "/input/select/click" Bool Zero,
    "/input/trackpad" Vec2 Zero, "/input/trackpad/x" Float Zero, "/input/trackpad/y" Float Zero,
    "/input/trackpad/click" Bool Zero, "/input/trackpad/touch" Bool Zero,
];

const GO_HAND: &[Comp] = comps![
    "/input/system/click" Bool Zero, "/input/trigger/click" Bool Zero, "/input/back/click" Bool Zero,
    "/input/trackpad" Vec2 Zero, "/input/trackpad/x" Float Zero, "/input/trackpad/y" Float Zero,
    "/input/trackpad/click" Bool Zero, "/input/trackpad/touch" Bool Zero,
];

const MOTION_HAND: &[Comp] = comps![
    "/input/menu/click" Bool Zero, "/input/squeeze/click" Bool Zero, "/input/trigger/value" Float Zero,
    "/input/thumbstick" Vec2 Zero, "/input/thumbstick/x" Float Zero, "/input/thumbstick/y" Float Zero,
    "/input/thumbstick/click" Bool Zero,
    "/input/trackpad" Vec2 Zero, "/input/trackpad/x" Float Zero, "/input/trackpad/y" Float Zero,
    "/input/trackpad/click" Bool Zero, "/input/trackpad/touch" Bool Zero,
];

const VIVE_PRO_HEAD: &[Comp] = &[
    ("/input/system/click", Bool, Zero),
    ("/input/volume_up/click", Bool, Zero),
    ("/input/volume_down/click", Bool, Zero),
    ("/input/mute_mic/click", Bool, Zero),
];

const XBOX: &[Comp] = &[
    ("/input/menu/click", Bool, Zero),
    ("/input/view/click", Bool, Zero),
    ("/input/a/click", Bool, Zero),
    ("/input/b/click", Bool, Zero),
    ("/input/x/click", Bool, Zero),
    ("/input/y/click", Bool, Zero),
    ("/input/dpad_down/click", Bool, Zero),
    ("/input/dpad_right/click", Bool, Zero),
    ("/input/dpad_up/click", Bool, Zero),
    ("/input/dpad_left/click", Bool, Zero),
    ("/input/shoulder_left/click", Bool, Zero),
    ("/input/shoulder_right/click", Bool, Zero),
    ("/input/thumbstick_left/click", Bool, Zero),
    ("/input/thumbstick_right/click", Bool, Zero),
    ("/input/trigger_left/value", Float, Zero),
    ("/input/trigger_right/value", Float, Zero),
    ("/input/thumbstick_left", Vec2, Zero),
    ("/input/thumbstick_left/x", Float, Zero),
    ("/input/thumbstick_left/y", Float, Zero),
    ("/input/thumbstick_right", Vec2, Zero),
    ("/input/thumbstick_right/x", Float, Zero),
    ("/input/thumbstick_right/y", Float, Zero),
    ("/output/haptic_left", Kind::Haptic, Zero),
    ("/output/haptic_right", Kind::Haptic, Zero),
    ("/output/haptic_left_trigger", Kind::Haptic, Zero),
    ("/output/haptic_right_trigger", Kind::Haptic, Zero),
];

pub const PROFILES: &[Profile] = &[
    Profile {
        path: SIMPLE,
        name: "Khronos Simple Controller",
        users: &[(LEFT, SIMPLE_HAND), (RIGHT, SIMPLE_HAND)],
    },
    Profile {
        path: TOUCH,
        name: "Oculus Touch Controller",
        users: &[(LEFT, TOUCH_LEFT), (RIGHT, TOUCH_RIGHT)],
    },
    Profile {
        path: INDEX,
        name: "Valve Index Controller",
        users: &[(LEFT, INDEX_HAND), (RIGHT, INDEX_HAND)],
    },
    Profile {
        path: VIVE,
        name: "HTC Vive Controller",
        users: &[(LEFT, VIVE_HAND), (RIGHT, VIVE_HAND)],
    },
    Profile {
        path: "/interaction_profiles/google/daydream_controller",
        name: "Google Daydream Controller",
        users: &[(LEFT, DAYDREAM_HAND), (RIGHT, DAYDREAM_HAND)],
    },
    Profile {
        path: "/interaction_profiles/oculus/go_controller",
        name: "Oculus Go Controller",
        users: &[(LEFT, GO_HAND), (RIGHT, GO_HAND)],
    },
    Profile {
        path: "/interaction_profiles/microsoft/motion_controller",
        name: "Microsoft Mixed Reality Motion Controller",
        users: &[(LEFT, MOTION_HAND), (RIGHT, MOTION_HAND)],
    },
    Profile {
        path: "/interaction_profiles/htc/vive_pro",
        name: "HTC Vive Pro",
        users: &[("/user/head", VIVE_PRO_HEAD)],
    },
    Profile {
        path: "/interaction_profiles/microsoft/xbox_controller",
        name: "Microsoft Xbox Controller",
        users: &[("/user/gamepad", XBOX)],
    },
];

pub fn find(path: &str) -> Option<&'static Profile> {
    PROFILES.iter().find(|p| p.path == path)
}

/// Whether a component of kind `comp` can drive an action of kind `action`.
pub fn compatible(action: Kind, comp: Kind) -> bool {
    match action {
        Bool | Float => matches!(comp, Bool | Float),
        k => k == comp,
    }
}

/// Resolves a binding path of `profile` to (top-level user path, component). `Err(())`
/// when the path is not one of the profile's; `Ok(None)` when it is, but no component
/// fits an action of kind `action`. Identifier-only paths (`…/input/trigger`) resolve to
/// the component that suits the action (value for floats, click for booleans).
pub fn resolve(
    profile: &Profile,
    path: &str,
    action: Kind,
) -> Result<Option<(&'static str, &'static Comp)>, ()> {
    for (user, comps) in profile.users {
        let Some(rest) = path.strip_prefix(user) else {
            continue;
        };
        if !rest.starts_with('/') {
            continue;
        }
        if let Some(c) = comps.iter().find(|c| c.0 == rest) {
            return Ok(compatible(action, c.1).then_some((*user, c)));
        }
        let prefix = format!("{rest}/");
        let children: Vec<&Comp> = comps.iter().filter(|c| c.0.starts_with(&prefix)).collect();
        if children.is_empty() {
            return Err(());
        }
        let order: &[&str] = match action {
            Bool => &["click", "value", "touch", "force"],
            Float => &["value", "force", "click", "touch"],
            Kind::Pose => &["pose"],
            _ => &[],
        };
        for want in order {
            if let Some(c) = children
                .iter()
                .find(|c| c.0.ends_with(want) && compatible(action, c.1))
            {
                return Ok(Some((*user, c)));
            }
        }
        return Ok(None);
    }
    Err(())
}

/// A readable name of a component path ("/input/trigger/value" → "Trigger Value").
pub fn component_name(rest: &str) -> String {
    rest.split('/')
        .filter(|p| !p.is_empty() && *p != "input" && *p != "output")
        .map(|p| {
            p.split('_')
                .map(|w| {
                    let mut c = w.chars();
                    match c.next() {
                        Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                        None => String::new(),
                    }
                })
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_paths() {
        let touch = find(TOUCH).unwrap();
        let (u, c) = resolve(touch, "/user/hand/left/input/trigger/value", Bool)
            .unwrap()
            .unwrap();
        assert_eq!((u, c.0), (LEFT, "/input/trigger/value"));
        let (_, c) = resolve(touch, "/user/hand/right/input/trigger", Float)
            .unwrap()
            .unwrap();
        assert_eq!(c.0, "/input/trigger/value");
        let (_, c) = resolve(touch, "/user/hand/right/input/a", Bool)
            .unwrap()
            .unwrap();
        assert_eq!(c.0, "/input/a/click");
        let (_, c) = resolve(touch, "/user/hand/left/input/grip", Kind::Pose)
            .unwrap()
            .unwrap();
        assert_eq!(c.0, "/input/grip/pose");
        assert!(resolve(touch, "/user/hand/left/input/a/click", Bool).is_err());
        assert!(resolve(touch, "/user/hand/left/input/grip/pose", Bool)
            .unwrap()
            .is_none());
        assert!(resolve(touch, "/user/head/input/x/click", Bool).is_err());
        assert!(resolve(
            find(SIMPLE).unwrap(),
            "/user/hand/left/input/squeeze/value",
            Float
        )
        .is_err());
    }

    #[test]
    fn names() {
        assert_eq!(component_name("/input/trigger/value"), "Trigger Value");
        assert_eq!(
            component_name("/input/thumbstick_left/x"),
            "Thumbstick Left X"
        );
    }
}
