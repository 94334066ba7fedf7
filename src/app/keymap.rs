//! The desktop editor's keyboard scheme (DESIGN §5): key chords to [`Action`]s, and the table
//! of every shortcut shown by F1 and the user guide. Must not touch: the session's state.

use super::editor::Action;
use super::events::Mods;
use super::motion_ui::MotionAction;
use crate::core::camera::ViewPreset;
use crate::core::layer::LayerMode;
use crate::editor::Command;

/// The action of a key chord, if it has one.
pub fn shortcut(key: &str, m: Mods) -> Option<Action> {
    let edit = Action::Edit;
    Some(match (key, m.ctrl, m.shift) {
        ("z", true, false) => edit(Command::Undo),
        ("z", true, true) | ("y", true, false) => edit(Command::Redo),
        ("s", false, true) => Action::Save,
        ("r", false, _) => edit(Command::Record),
        ("f", false, _) => edit(Command::Finish),
        ("1", false, _) => edit(Command::SegmentStart),
        ("2", false, _) => edit(Command::SegmentEnd),
        ("o", false, _) => Action::Smooth,
        ("c", false, _) => edit(Command::Copy),
        ("v", false, _) => edit(Command::PasteMirrored),
        ("tab", false, _) => edit(Command::NextEffector),
        ("space", false, _) => edit(Command::TogglePlay),
        ("home", false, _) => edit(Command::Rewind),
        ("left", false, false) => edit(Command::Step(-0.1)),
        ("right", false, false) => edit(Command::Step(0.1)),
        ("left", false, true) => edit(Command::Step(-1.0)),
        ("right", false, true) => edit(Command::Step(1.0)),
        ("m", false, _) => Action::NextSmoothing,
        ("i", false, _) => Action::ToggleInspect,
        ("f1", _, _) => Action::ToggleHelp,
        ("numpad1", _, _) => Action::View(ViewPreset::Front),
        ("numpad3", _, _) => Action::View(ViewPreset::Right),
        ("numpad7", _, _) => Action::View(ViewPreset::Top),
        ("escape", _, _) => Action::CancelClose,
        ("delete", false, _) => Action::DeleteKeys,
        ("l", false, false) => edit(Command::NewLayer(LayerMode::Additive)),
        ("l", false, true) => edit(Command::NewLayer(LayerMode::Override)),
        ("[", false, _) => edit(Command::LayerStep(-1)),
        ("]", false, _) => edit(Command::LayerStep(1)),
        ("h", false, _) => edit(Command::ToggleMute),
        ("b", true, _) => edit(Command::FlattenLayer),
        ("k", false, false) => edit(Command::CleanFeet { flatten: false }),
        ("y", false, false) => Action::Motion(MotionAction::OpenCycle),
        _ => return None,
    })
}

/// Every shortcut, for the F1 help and the docs.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("D (hold)", "grab the effector the hand cursor touches"),
    (
        "R",
        "record the selected effector while the others play (no selection: replay)",
    ),
    ("F", "finish the recording and build its track"),
    (
        "1 / 2",
        "segment start / end at the playhead (no end = open, an extension)",
    ),
    (
        "O",
        "smooth the splices of the last overwrite (method in the panel)",
    ),
    ("Shift+S", "save the take"),
    (
        "C / V",
        "copy the selected track / paste it mirrored onto the selected effector",
    ),
    ("Ctrl+Z / Ctrl+Shift+Z", "undo / redo"),
    (
        "Tab",
        "next effector (left_hand, right_hand, left_foot, right_foot, head, root)",
    ),
    ("Space", "play / pause"),
    ("Home", "playhead to the start"),
    (
        "Left / Right (Shift)",
        "playhead back / forward 0.1 s (1 s)",
    ),
    ("M", "next smoothing method (blend, retime, retime-local)"),
    ("I", "inspection mode (every path, ghosts, key dots)"),
    ("F1", "this help"),
    ("middle-drag / right-drag", "orbit the camera"),
    ("Shift+middle-drag", "pan"),
    (
        "wheel",
        "zoom (while dragging an effector: push it in depth)",
    ),
    ("numpad 1 / 3 / 7", "front / side / top view"),
    (
        "left click",
        "select and drag an effector (mouse); on a path: jump to its time",
    ),
    (
        "left-drag on a path",
        "drag that point of the path in the camera plane (the falloff follows; Esc cancels)",
    ),
    (
        "wheel while dragging a path",
        "widen / narrow the falloff (shown in the status line and the highlight)",
    ),
    (
        "timeline: click / Shift+click / drag a box",
        "select keys (a click on an empty lane selects its effector)",
    ),
    ("timeline: drag selected keys", "move them in time"),
    ("Delete", "delete the selected keys"),
    (
        "L / Shift+L",
        "new additive / override layer above the selected one (recordings go to the selected layer)",
    ),
    ("[ / ]", "select the layer below / above (the base is the bottom)"),
    ("H", "mute / unmute the selected layer"),
    ("Ctrl+B", "flatten (bake) the selected layer into the base"),
    (
        "K",
        "clean foot contacts (pinned, never below the ground) over the segment, or the whole take",
    ),
    (
        "Y",
        "make the segment a cycle: dialog for the repeat count and in place (Up / Down, I, Enter)",
    ),
    ("Loop (toolbar)", "playback wraps at the end of the take (on after Y)"),
    (
        "timeline: Ctrl+wheel / wheel / middle-drag",
        "zoom around the pointer / pan / pan (Fit shows the whole take)",
    ),
    (
        "timeline: drag the playhead or a segment marker",
        "scrub / move the segment's start or end",
    ),
];
