//! `--script FILE`: timed input events, one per line (`TIME key NAME`, `TIME keydown NAME`,
//! `TIME keyup NAME`, `TIME mouse-move X Y`, `TIME mouse-down B`, `TIME mouse-up B`,
//! `TIME scroll DY`, `TIME screenshot PNG`, `TIME quit`; TIME in seconds since the window
//! opened; `#` comments and blank lines allowed), parsed into [`AppEvent`]s. Must not dispatch
//! them (the window loop does, through the same function as real events).

use std::path::{Path, PathBuf};

use super::events::{canonical_key, parse_chord, AppEvent, Button, Mods};

/// A parsed script: events in time order (stable for equal times).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Script {
    pub events: Vec<(f64, AppEvent)>,
}

/// Reads and parses a script; errors name `file:line`.
pub fn load(path: &Path) -> Result<Script, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the script: {e}", path.display()))?;
    parse(&text, &path.display().to_string())
}

fn press(key: super::events::KeyName, pressed: bool, mods: Mods) -> AppEvent {
    AppEvent::Key {
        key,
        pressed,
        mods,
        text: None,
    }
}

/// Parses script text; `name` is used in error messages.
pub fn parse(text: &str, name: &str) -> Result<Script, String> {
    let mut events = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let at = |msg: String| format!("{name}:{}: {msg}", i + 1);
        let mut words = line.split_whitespace();
        let (Some(time), Some(verb)) = (words.next(), words.next()) else {
            return Err(at(format!("expected `TIME EVENT ...`, got {line:?}")));
        };
        let t: f64 = time
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| at(format!("time {time:?} is not a number of seconds >= 0")))?;
        let args: Vec<&str> = words.collect();
        let one = |what: &str| -> Result<&str, String> {
            match args[..] {
                [a] => Ok(a),
                _ => Err(at(format!("`{verb}` takes one {what}"))),
            }
        };
        let num = |s: &str, what: &str| -> Result<f32, String> {
            s.parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| at(format!("{what} {s:?} is not a number")))
        };
        match verb {
            "key" => {
                let chord = one("key name")?;
                let (mods, key) =
                    parse_chord(chord).ok_or_else(|| at(format!("unknown key {chord:?}")))?;
                let m = |on: bool, k: &str, p: bool, ev: &mut Vec<(f64, AppEvent)>| {
                    if let (true, Some(k)) = (on, canonical_key(k)) {
                        ev.push((t, press(k, p, Mods::default())));
                    }
                };
                m(mods.ctrl, "ctrl", true, &mut events);
                m(mods.shift, "shift", true, &mut events);
                events.push((t, press(key.clone(), true, mods)));
                events.push((t, press(key, false, mods)));
                m(mods.shift, "shift", false, &mut events);
                m(mods.ctrl, "ctrl", false, &mut events);
            }
            "keydown" | "keyup" => {
                let chord = one("key name")?;
                let (mods, key) =
                    parse_chord(chord).ok_or_else(|| at(format!("unknown key {chord:?}")))?;
                events.push((t, press(key, verb == "keydown", mods)));
            }
            "mouse-move" => match args[..] {
                [x, y] => events.push((
                    t,
                    AppEvent::MouseMove {
                        x: num(x, "x")?,
                        y: num(y, "y")?,
                    },
                )),
                _ => return Err(at("`mouse-move` takes X Y (pixels)".into())),
            },
            "mouse-down" | "mouse-up" => {
                let b = one("button")?;
                let button = Button::parse(b)
                    .ok_or_else(|| at(format!("button {b:?}: expected left, middle or right")))?;
                events.push((
                    t,
                    AppEvent::MouseButton {
                        button,
                        pressed: verb == "mouse-down",
                    },
                ));
            }
            "scroll" => events.push((
                t,
                AppEvent::Scroll {
                    dy: num(one("amount")?, "scroll amount")?,
                },
            )),
            "screenshot" => events.push((t, AppEvent::Screenshot(PathBuf::from(one("PNG path")?)))),
            "quit" => {
                if !args.is_empty() {
                    return Err(at("`quit` takes no argument".into()));
                }
                events.push((t, AppEvent::Quit));
            }
            other => {
                return Err(at(format!(
                    "unknown event {other:?} (key, keydown, keyup, mouse-move, mouse-down, \
                     mouse-up, scroll, screenshot, quit)"
                )))
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Script { events })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_names_bad_lines() {
        let s = parse(
            "# c\n0.5 key shift+S\n\n1 mouse-move 10 20\n1.5 mouse-down left\n2 scroll -1\n3 quit\n0.1 key tab\n",
            "s.txt",
        )
        .expect("script");
        assert_eq!(s.events.first().map(|e| e.0), Some(0.1));
        assert_eq!(s.events.len(), 2 + 4 + 3 + 1);
        assert_eq!(s.events.last(), Some(&(3.0, AppEvent::Quit)));
        for (bad, line) in [
            ("x key r", 1),
            ("1 key", 1),
            ("\n1 key meta+r", 2),
            ("1 mouse-move 1", 1),
            ("1 mouse-down top", 1),
            ("1 jump", 1),
            ("-1 quit", 1),
            ("1 quit now", 1),
        ] {
            let e = parse(bad, "s.txt").expect_err(bad);
            assert!(e.starts_with(&format!("s.txt:{line}:")), "{e}");
        }
    }
}
