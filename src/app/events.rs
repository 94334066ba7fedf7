//! The editor's own input events. Real window events and `--script` lines are both turned into
//! [`AppEvent`] values and go through the one dispatch function of the editor, so a script
//! drives exactly the code path of a user. Must not touch: rendering, the document.

use winit::event::{ElementState, MouseButton as WinitButton, MouseScrollDelta, WindowEvent};
use winit::keyboard::{KeyCode, ModifiersState, PhysicalKey};

/// Modifier keys held with a key or button.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Mods {
    pub shift: bool,
    pub ctrl: bool,
    pub alt: bool,
}

/// A key, by the name used in scripts (`r`, `1`, `tab`, `space`, `f1`, `numpad7`, `shift`…).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyName(pub String);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Button {
    Left,
    Middle,
    Right,
}

impl Button {
    pub fn parse(s: &str) -> Option<Button> {
        match s.to_ascii_lowercase().as_str() {
            "left" => Some(Button::Left),
            "middle" => Some(Button::Middle),
            "right" => Some(Button::Right),
            _ => None,
        }
    }
}

/// One input event, from the window or from a script.
#[derive(Clone, Debug, PartialEq)]
pub enum AppEvent {
    Key {
        key: KeyName,
        pressed: bool,
        mods: Mods,
        /// Text typed by the key (for text fields), if any.
        text: Option<String>,
    },
    /// Cursor position in physical pixels from the window's top left.
    MouseMove {
        x: f32,
        y: f32,
    },
    MouseButton {
        button: Button,
        pressed: bool,
    },
    /// Wheel: positive away from the user, in notches (lines).
    Scroll {
        dy: f32,
    },
    /// Take a screenshot of the next presented frame into this PNG.
    Screenshot(std::path::PathBuf),
    /// Leave now (no unsaved-changes prompt: an explicit request).
    Quit,
    /// The window's close button (asks about unsaved changes).
    CloseRequested,
}

/// Every key name a script may use.
pub const KEY_NAMES: &[&str] = &[
    "a..z",
    "0..9",
    "tab",
    "space",
    "escape",
    "enter",
    "backspace",
    "delete",
    "left",
    "right",
    "up",
    "down",
    "home",
    "end",
    "[ ]",
    "f1..f12",
    "numpad0..numpad9",
    "shift",
    "ctrl",
    "alt",
];

/// Checks a key name (case-insensitive) and returns its canonical lower-case form.
pub fn canonical_key(name: &str) -> Option<KeyName> {
    let n = name.to_ascii_lowercase();
    let ok = match n.as_str() {
        "tab" | "space" | "escape" | "enter" | "backspace" | "delete" | "left" | "right" | "up"
        | "down" | "home" | "end" | "shift" | "ctrl" | "alt" | "[" | "]" => true,
        s if s.len() == 1 => s.chars().all(|c| c.is_ascii_alphanumeric()),
        s if s.starts_with("numpad") => s.len() == 7 && s[6..].chars().all(|c| c.is_ascii_digit()),
        s if s.starts_with('f') => s[1..].parse::<u8>().is_ok_and(|k| (1..=12).contains(&k)),
        _ => false,
    };
    ok.then_some(KeyName(n))
}

/// Parses `shift+S`, `ctrl+shift+z`, `tab`: modifiers and a key.
pub fn parse_chord(s: &str) -> Option<(Mods, KeyName)> {
    let mut mods = Mods::default();
    let parts: Vec<&str> = s.split('+').collect();
    let (key, prefix) = parts.split_last()?;
    for m in prefix {
        match m.to_ascii_lowercase().as_str() {
            "shift" => mods.shift = true,
            "ctrl" | "control" => mods.ctrl = true,
            "alt" => mods.alt = true,
            _ => return None,
        }
    }
    Some((mods, canonical_key(key)?))
}

fn key_name(code: KeyCode) -> Option<&'static str> {
    use KeyCode::*;
    Some(match code {
        KeyA => "a",
        KeyB => "b",
        KeyC => "c",
        KeyD => "d",
        KeyE => "e",
        KeyF => "f",
        KeyG => "g",
        KeyH => "h",
        KeyI => "i",
        KeyJ => "j",
        KeyK => "k",
        KeyL => "l",
        KeyM => "m",
        KeyN => "n",
        KeyO => "o",
        KeyP => "p",
        KeyQ => "q",
        KeyR => "r",
        KeyS => "s",
        KeyT => "t",
        KeyU => "u",
        KeyV => "v",
        KeyW => "w",
        KeyX => "x",
        KeyY => "y",
        KeyZ => "z",
        Digit0 => "0",
        Digit1 => "1",
        Digit2 => "2",
        Digit3 => "3",
        Digit4 => "4",
        Digit5 => "5",
        Digit6 => "6",
        Digit7 => "7",
        Digit8 => "8",
        Digit9 => "9",
        Numpad0 => "numpad0",
        Numpad1 => "numpad1",
        Numpad2 => "numpad2",
        Numpad3 => "numpad3",
        Numpad4 => "numpad4",
        Numpad5 => "numpad5",
        Numpad6 => "numpad6",
        Numpad7 => "numpad7",
        Numpad8 => "numpad8",
        Numpad9 => "numpad9",
        Tab => "tab",
        Space => "space",
        Escape => "escape",
        Enter | NumpadEnter => "enter",
        Backspace => "backspace",
        Delete => "delete",
        BracketLeft => "[",
        BracketRight => "]",
        ArrowLeft => "left",
        ArrowRight => "right",
        ArrowUp => "up",
        ArrowDown => "down",
        Home => "home",
        End => "end",
        F1 => "f1",
        F2 => "f2",
        F3 => "f3",
        F4 => "f4",
        F5 => "f5",
        F6 => "f6",
        F7 => "f7",
        F8 => "f8",
        F9 => "f9",
        F10 => "f10",
        F11 => "f11",
        F12 => "f12",
        ShiftLeft | ShiftRight => "shift",
        ControlLeft | ControlRight => "ctrl",
        AltLeft | AltRight => "alt",
        _ => return None,
    })
}

/// Turns a window event into the editor's event (`None`: not an input the editor uses).
/// `mods` is the window's current modifier state.
pub fn from_window_event(event: &WindowEvent, mods: ModifiersState) -> Option<AppEvent> {
    let mods = Mods {
        shift: mods.shift_key(),
        ctrl: mods.control_key(),
        alt: mods.alt_key(),
    };
    match event {
        WindowEvent::KeyboardInput { event, .. } => {
            let PhysicalKey::Code(code) = event.physical_key else {
                return None;
            };
            let name = key_name(code)?;
            Some(AppEvent::Key {
                key: KeyName(name.into()),
                pressed: event.state == ElementState::Pressed,
                mods,
                text: event
                    .text
                    .as_ref()
                    .map(|t| t.to_string())
                    .filter(|t| t.chars().all(|c| !c.is_control())),
            })
        }
        WindowEvent::CursorMoved { position, .. } => Some(AppEvent::MouseMove {
            x: position.x as f32,
            y: position.y as f32,
        }),
        WindowEvent::MouseInput { state, button, .. } => {
            let button = match button {
                WinitButton::Left => Button::Left,
                WinitButton::Middle => Button::Middle,
                WinitButton::Right => Button::Right,
                _ => return None,
            };
            Some(AppEvent::MouseButton {
                button,
                pressed: *state == ElementState::Pressed,
            })
        }
        WindowEvent::MouseWheel { delta, .. } => Some(AppEvent::Scroll {
            dy: match delta {
                MouseScrollDelta::LineDelta(_, y) => *y,
                MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
            },
        }),
        WindowEvent::CloseRequested => Some(AppEvent::CloseRequested),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chords() {
        let (m, k) = parse_chord("shift+S").expect("chord");
        assert!(m.shift && !m.ctrl && k.0 == "s");
        let (m, k) = parse_chord("ctrl+shift+z").expect("chord");
        assert!(m.shift && m.ctrl && k.0 == "z");
        assert_eq!(parse_chord("Tab").map(|c| c.1 .0), Some("tab".to_string()));
        assert_eq!(
            parse_chord("numpad7").map(|c| c.1 .0),
            Some("numpad7".into())
        );
        for bad in ["", "meta+s", "shift+", "numpad77", "f13", "xx"] {
            assert!(parse_chord(bad).is_none(), "{bad}");
        }
    }
}
