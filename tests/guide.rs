//! Keeps the user guide true: every key chord in `docs/guide.md`'s key table is one the editor's
//! keymap maps to an action and one the F1 help names, every row of its mouse table is an entry
//! of the F1 help, and every picture it shows is committed and made by `make screenshots`.
//! Must not edit the guide, the keymap or the pictures.

use std::collections::HashSet;

use airpuppet::app::editor::Editor;
use airpuppet::app::events::{parse_chord, AppEvent, Mods};
use airpuppet::app::keymap::{shortcut, SHORTCUTS};
use airpuppet::core::demo::{demo_take, RestTargets};
use airpuppet::core::hand::SceneMapping;
use airpuppet::editor::document::Document;
use airpuppet::editor::{Input, Session, SessionOptions};
use airpuppet::input::pipeline::HandPipeline;
use airpuppet::input::source::LiveSource;

const GUIDE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/guide.md");

/// A chord as the keymap sees it: ctrl, shift, alt and the canonical key name.
type Chord = (bool, bool, bool, String);

fn chord(text: &str) -> Option<Chord> {
    let (m, k) = parse_chord(text)?;
    Some((m.ctrl, m.shift, m.alt, k.0))
}

/// The rows of the markdown table whose header's first cell is `header`: (line, first cell).
fn table_rows(text: &str, header: &str) -> Vec<(usize, String)> {
    let mut rows = Vec::new();
    let mut inside = false;
    for (i, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').collect();
        if !line.trim_start().starts_with('|') {
            inside = false;
            continue;
        }
        let first = cells.first().map(|c| c.trim()).unwrap_or("");
        if first == header {
            inside = true;
        } else if inside && !first.starts_with("---") {
            rows.push((i + 1, first.to_string()));
        }
    }
    rows
}

/// The `code spans` of a table cell.
fn code_spans(cell: &str) -> Vec<String> {
    cell.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s.to_string())
        .collect()
}

/// Every key chord the F1 help names (its entries such as `1 / 2`, `Left / Right (Shift)`,
/// `numpad 1 / 3 / 7`, `D (hold)`), read the way a user reads them.
fn f1_chords() -> HashSet<Chord> {
    let mut out = HashSet::new();
    for (keys, _) in SHORTCUTS {
        let keys = keys.trim_end_matches(" (hold)");
        let (keys, with_shift) = match keys.strip_suffix(" (Shift)") {
            Some(k) => (k, true),
            None => (keys, false),
        };
        let mut numpad = false;
        for item in keys.split(" / ").map(str::trim) {
            let item = if let Some(n) = item.strip_prefix("numpad ") {
                numpad = true;
                format!("numpad{n}")
            } else if numpad && item.chars().all(|c| c.is_ascii_digit()) {
                format!("numpad{item}")
            } else {
                item.to_string()
            };
            if let Some(c) = chord(&item) {
                if with_shift {
                    out.insert((c.0, true, c.2, c.3.clone()));
                }
                out.insert(c);
            }
        }
    }
    out
}

/// A hold key is not a shortcut: the editor's dispatch handles its press and release itself.
/// Pressing it in a real editor with hand input and no hand in view must say so.
fn editor_answers_hold(key: &str) -> bool {
    let session = Session::new(
        Document::new(demo_take(&RestTargets::default())),
        SessionOptions {
            input: Input::Hand,
            ..SessionOptions::default()
        },
    );
    let mut ed = Editor::new(
        session,
        None,
        LiveSource::Mouse,
        HandPipeline::new(None, None, SceneMapping::default()),
        false,
    );
    ed.journal_dir = None;
    ed.autosave_dir = None;
    let Some((mods, k)) = parse_chord(key) else {
        return false;
    };
    for pressed in [true, false] {
        ed.dispatch(&AppEvent::Key {
            key: k.clone(),
            pressed,
            mods,
            text: None,
        });
    }
    ed.messages.iter().any(|m| m.error)
}

/// What is wrong with the guide text's key and mouse tables, one line per problem.
fn problems(text: &str, name: &str) -> Vec<String> {
    let f1 = f1_chords();
    let mut out = Vec::new();
    for (line, cell) in table_rows(text, "keys") {
        let spans = code_spans(&cell);
        if spans.is_empty() {
            out.push(format!("{name}:{line}: no `key` in the row"));
        }
        let hold = cell.contains("(hold)");
        for s in spans {
            let Some(c) = chord(&s) else {
                out.push(format!("{name}:{line}: `{s}` is not a key chord"));
                continue;
            };
            let mods = Mods {
                ctrl: c.0,
                shift: c.1,
                alt: c.2,
            };
            let mapped = if hold {
                editor_answers_hold(&s)
            } else {
                shortcut(&c.3, mods).is_some()
            };
            if !mapped {
                out.push(format!("{name}:{line}: `{s}` does nothing in the editor"));
            }
            if !f1.contains(&c) {
                out.push(format!("{name}:{line}: `{s}` is not in the F1 help"));
            }
        }
    }
    let f1_entries: HashSet<&str> = SHORTCUTS.iter().map(|(k, _)| *k).collect();
    for (line, cell) in table_rows(text, "mouse") {
        let spans = code_spans(&cell);
        if spans.is_empty() {
            out.push(format!("{name}:{line}: no `gesture` in the row"));
        }
        for s in spans {
            if !f1_entries.contains(s.as_str()) {
                out.push(format!(
                    "{name}:{line}: `{s}` is not an entry of the F1 help"
                ));
            }
        }
    }
    out
}

#[test]
fn every_key_and_gesture_in_the_guide_exists() {
    let text = std::fs::read_to_string(GUIDE).expect("docs/guide.md");
    let keys = table_rows(&text, "keys");
    let mouse = table_rows(&text, "mouse");
    assert!(keys.len() >= 20, "the key table is there: {keys:?}");
    assert!(mouse.len() >= 4, "the mouse table is there: {mouse:?}");
    let p = problems(&text, "docs/guide.md");
    assert!(
        p.is_empty(),
        "the guide names keys that are not so:\n{}",
        p.join("\n")
    );
}

#[test]
fn every_keyboard_shortcut_of_the_f1_help_is_in_the_guide() {
    let text = std::fs::read_to_string(GUIDE).expect("docs/guide.md");
    let guide: HashSet<Chord> = table_rows(&text, "keys")
        .iter()
        .flat_map(|(_, cell)| code_spans(cell))
        .filter_map(|s| chord(&s))
        .collect();
    let mut missing: Vec<Chord> = f1_chords()
        .into_iter()
        .filter(|c| !guide.contains(c))
        .collect();
    missing.sort();
    assert!(
        missing.is_empty(),
        "F1 keys the guide's table lacks: {missing:?}"
    );
}

#[test]
fn bogus_renamed_and_unlisted_keys_are_refused() {
    let table =
        |rows: &str| format!("intro\n\n| keys | what it does |\n|---|---|\n{rows}\nafter\n");
    let good =
        table("| `R` | record |\n| `Shift+Left` / `Numpad7` | step, top |\n| `D` (hold) | grab |");
    assert_eq!(problems(&good, "t.md"), Vec::<String>::new());
    for (row, why) in [
        ("| `Q` | quit |", "does nothing"),
        ("| `Hyper+R` | record |", "not a key chord"),
        ("| `Record` | record |", "not a key chord"),
        ("| `Ctrl+R` | record |", "does nothing"),
        ("| `Ctrl+Y` | redo |", "not in the F1 help"),
        ("| `Escape` | cancel |", "not in the F1 help"),
        ("| `X` (hold) | grab |", "does nothing"),
        ("| record | no key |", "no `key`"),
    ] {
        let p = problems(&table(row), "t.md");
        assert!(!p.is_empty(), "{row} is refused");
        assert!(p.iter().all(|l| l.starts_with("t.md:5: ")), "{row}: {p:?}");
        assert!(p.iter().any(|l| l.contains(why)), "{row}: {p:?}");
    }
    let mouse =
        "| mouse | what it does |\n|---|---|\n| `wheel` | zoom |\n| `left-triple-click` | ? |\n";
    let p = problems(mouse, "m.md");
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(
        p[0].starts_with("m.md:4: ") && p[0].contains("left-triple-click"),
        "{p:?}"
    );
}

/// The file names `make screenshots` writes: every script's `screenshot` lines, the first word
/// of each `render.list` line, and the `--out "$OUT/NAME"` outputs of `tools/screenshots.sh`.
fn made_by_the_target() -> HashSet<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("tools/screenshots");
    let mut made = HashSet::new();
    for entry in std::fs::read_dir(&dir).expect("tools/screenshots") {
        let p = entry.expect("entry").path();
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        match p.extension().and_then(|e| e.to_str()) {
            Some("script") => {
                for line in text.lines().map(|l| l.split('#').next().unwrap_or("")) {
                    let w: Vec<&str> = line.split_whitespace().collect();
                    if let [_, "screenshot", name] = w[..] {
                        made.insert(name.to_string());
                    }
                }
            }
            Some("list") => {
                for line in text.lines().filter(|l| !l.starts_with('#')) {
                    if let Some(name) = line.split_whitespace().next() {
                        made.insert(name.to_string());
                    }
                }
            }
            _ => {}
        }
    }
    let sh = std::fs::read_to_string(root.join("tools/screenshots.sh")).expect("screenshots.sh");
    for part in sh.split("--out \"$OUT/").skip(1) {
        if let Some(name) = part.split('"').next() {
            made.insert(name.to_string());
        }
    }
    made
}

#[test]
fn every_picture_of_the_guide_is_committed_and_made_by_make_screenshots() {
    let text = std::fs::read_to_string(GUIDE).expect("docs/guide.md");
    let shown: Vec<String> = text
        .split("](images/")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .map(str::to_string)
        .collect();
    assert!(shown.len() >= 10, "the guide shows its pictures: {shown:?}");
    let made = made_by_the_target();
    let images = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/images");
    for name in &shown {
        assert!(
            made.contains(name),
            "docs/guide.md shows {name}, which make screenshots does not make"
        );
        assert!(
            images.join(name).is_file(),
            "docs/images/{name} is not committed"
        );
    }
    for entry in std::fs::read_dir(&images).expect("docs/images") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        assert!(
            made.contains(&name),
            "docs/images/{name} is not made by make screenshots (stale?)"
        );
    }
}
