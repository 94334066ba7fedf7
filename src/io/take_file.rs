//! The take file `NAME.take.json`: tagged with a format name and version, read for every
//! version ever written, saved atomically. Converts to and from `core::Take`; no GPU.
//!
//! Version 1 layout:
//! ```json
//! { "format": "airpuppet.take", "version": 1, "name": "demo",
//!   "tracks": { "left_hand": { "keys": [[t, x, y, z, qx, qy, qz, qw], ...] } } }
//! ```
//! An optional `"rig"` object names the body the take was acted on and the proportions that
//! retargeting needs (`core::retarget::Body`; written when the take knows its body).
//! A track longer than [`TEXT_KEYS_MAX`] keys is written as `"keys_f64le": "<base64>"`
//! instead: the same eight numbers per key as little-endian f64, so that an hour-long take
//! loads and saves in well under a second. Readers accept both forms.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use glam::{DQuat, DVec3};
use serde::Deserialize;

use crate::core::retarget::Body;
use crate::core::{Effector, Key, Take, Track};

/// The format tag every take file carries.
pub const FORMAT: &str = "airpuppet.take";
/// The version this build writes.
pub const VERSION: u32 = 1;
/// Longest track written as readable text; longer ones are written as base64 f64s.
pub const TEXT_KEYS_MAX: usize = 50_000;
/// File name suffix of take files.
pub const SUFFIX: &str = ".take.json";

#[derive(Debug, thiserror::Error)]
pub enum TakeFileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}:{line}:{column}: {msg}")]
    Syntax {
        path: String,
        line: usize,
        column: usize,
        msg: String,
    },
    #[error("{path}: {field}: {msg}")]
    Field {
        path: String,
        field: String,
        msg: String,
    },
}

impl TakeFileError {
    /// True when the file's content (not the file system) is at fault.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, TakeFileError::Io { source, .. } if source.kind() != std::io::ErrorKind::NotFound)
    }
}

/// Version 1, and the header of every version (`format`, `version`) in one pass.
#[derive(Deserialize)]
struct FileV1 {
    format: Option<String>,
    version: Option<serde_json::Value>,
    #[serde(default)]
    name: String,
    #[serde(default)]
    tracks: BTreeMap<String, TrackV1>,
    /// The body the take was acted on (`core::retarget::Body`), optional.
    #[serde(default)]
    rig: Option<BodyFile>,
}

/// `"rig": {"name", "leg", "arm", "torso", "hips": [x, y, z], "shoulders": [[…], […]],
/// "hip_joints": [[…], […]]}`: metres, scene space, left then right.
#[derive(Deserialize)]
struct BodyFile {
    #[serde(default)]
    name: String,
    leg: f64,
    arm: f64,
    torso: f64,
    hips: [f64; 3],
    shoulders: [[f64; 3]; 2],
    hip_joints: [[f64; 3]; 2],
}

impl BodyFile {
    fn body(self) -> Result<Body, String> {
        let v = DVec3::from_array;
        let body = Body {
            name: self.name,
            leg: self.leg,
            arm: self.arm,
            torso: self.torso,
            hips: v(self.hips),
            shoulders: self.shoulders.map(v),
            hip_joints: self.hip_joints.map(v),
        };
        body.check()?;
        Ok(body)
    }
}

#[derive(Deserialize)]
struct TrackV1 {
    keys: Option<Vec<[f64; 8]>>,
    keys_f64le: Option<String>,
}

impl TrackV1 {
    /// The keys as rows of eight numbers, from whichever form the file used.
    fn rows(self) -> Result<Vec<[f64; 8]>, String> {
        match (self.keys, self.keys_f64le) {
            (Some(rows), None) => Ok(rows),
            (None, Some(b64)) => {
                use base64::Engine;
                let bytes = base64::engine::general_purpose::STANDARD
                    .decode(b64.as_bytes())
                    .map_err(|e| format!("keys_f64le is not valid base64: {e}"))?;
                if bytes.len() % 64 != 0 {
                    return Err(format!(
                        "keys_f64le: {} bytes is not a whole number of keys (64 bytes each)",
                        bytes.len()
                    ));
                }
                Ok(bytes
                    .chunks_exact(64)
                    .map(|key| {
                        let mut row = [0.0; 8];
                        for (v, b) in row.iter_mut().zip(key.chunks_exact(8)) {
                            let mut le = [0u8; 8];
                            le.copy_from_slice(b);
                            *v = f64::from_le_bytes(le);
                        }
                        row
                    })
                    .collect())
            }
            (Some(_), Some(_)) => Err("has both keys and keys_f64le".into()),
            (None, None) => Err("has no keys".into()),
        }
    }
}

/// Only the header, to explain why a file that is not version 1 did not parse.
#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<serde_json::Value>,
}

/// Reads a take file of any supported version.
pub fn load(path: &Path) -> Result<Take, TakeFileError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| TakeFileError::Io {
        path: p.clone(),
        source,
    })?;
    parse(&bytes, &p)
}

/// Parses the bytes of a take file; `path` names it in errors.
pub fn parse(bytes: &[u8], path: &str) -> Result<Take, TakeFileError> {
    let syntax = |e: serde_json::Error| TakeFileError::Syntax {
        path: path.to_string(),
        line: e.line(),
        column: e.column(),
        msg: strip_position(&e.to_string()),
    };
    let field = |field: &str, msg: String| TakeFileError::Field {
        path: path.to_string(),
        field: field.to_string(),
        msg,
    };
    let check_header =
        |format: Option<&str>, version: Option<&serde_json::Value>| -> Result<(), TakeFileError> {
            match format {
                Some(FORMAT) => {}
                Some(other) => {
                    return Err(field(
                        "format",
                        format!("expected \"{FORMAT}\", found \"{other}\""),
                    ))
                }
                None => {
                    return Err(field(
                        "format",
                        format!("missing (not an airpuppet take; expected \"{FORMAT}\")"),
                    ))
                }
            }
            match version.and_then(|v| v.as_u64()) {
                Some(1) => Ok(()),
                Some(v) => Err(field(
                    "version",
                    format!("version {v} is newer than this build reads (up to {VERSION})"),
                )),
                None => Err(field("version", "missing or not a whole number".into())),
            }
        };
    let file: FileV1 = match serde_json::from_slice(bytes) {
        Ok(f) => f,
        Err(e) => {
            // A wrong tag or a newer version explains the failure better than its syntax error.
            if let Ok(h) = serde_json::from_slice::<Header>(bytes) {
                check_header(h.format.as_deref(), h.version.as_ref())?;
            }
            return Err(syntax(e));
        }
    };
    check_header(file.format.as_deref(), file.version.as_ref())?;
    let mut take = Take::new(file.name);
    if let Some(b) = file.rig {
        take.body = Some(b.body().map_err(|msg| field("rig", msg))?);
    }
    for (name, t) in file.tracks {
        let e = Effector::from_name(&name).ok_or_else(|| {
            field(
                &format!("tracks.{name}"),
                format!(
                    "unknown effector; expected one of {}",
                    Effector::all_names()
                ),
            )
        })?;
        let rows = t
            .rows()
            .map_err(|msg| field(&format!("tracks.{name}"), msg))?;
        let keys = rows
            .iter()
            .map(|k| {
                Key::new(
                    k[0],
                    DVec3::new(k[1], k[2], k[3]),
                    DQuat::from_xyzw(k[4], k[5], k[6], k[7]),
                )
            })
            .collect();
        let track = Track::new(keys).map_err(|err| {
            let at = err.index().map_or(String::new(), |i| format!("[{i}]"));
            field(&format!("tracks.{name}.keys{at}"), err.to_string())
        })?;
        take.set_track(e, track);
    }
    Ok(take)
}

/// serde_json appends " at line L column C"; the error names the position itself.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Writes the take as the current version.
pub fn write(take: &Take, w: &mut dyn Write) -> std::io::Result<()> {
    // Written by hand (one key per line) so that files diff well and large takes stay fast.
    write!(
        w,
        "{{\n  \"format\": \"{FORMAT}\",\n  \"version\": {VERSION},\n  \"name\": "
    )?;
    serde_json::to_writer(&mut *w, &take.name)?;
    if let Some(body) = &take.body {
        write_body(body, w)?;
    }
    write!(w, ",\n  \"tracks\": {{")?;
    for (n, (e, track)) in take.tracks().enumerate() {
        let sep = if n > 0 { "," } else { "" };
        write!(w, "{sep}\n    \"{}\": {{\n", e.name())?;
        if track.len() > TEXT_KEYS_MAX {
            write_blob(track, w)?;
        } else {
            write_rows(track, w)?;
        }
        write!(w, "\n    }}")?;
    }
    writeln!(w, "\n  }}\n}}")
}

fn write_body(body: &Body, w: &mut dyn Write) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    let mut num = |x: f64| buf.format_finite(x).to_string();
    let mut point = |p: DVec3| format!("[{}, {}, {}]", num(p.x), num(p.y), num(p.z));
    let (hips, s0, s1, h0, h1) = (
        point(body.hips),
        point(body.shoulders[0]),
        point(body.shoulders[1]),
        point(body.hip_joints[0]),
        point(body.hip_joints[1]),
    );
    write!(w, ",\n  \"rig\": {{\"name\": ")?;
    serde_json::to_writer(&mut *w, &body.name)?;
    let mut buf = ryu::Buffer::new();
    write!(w, ", \"leg\": {}", buf.format_finite(body.leg))?;
    write!(w, ", \"arm\": {}", buf.format_finite(body.arm))?;
    write!(w, ", \"torso\": {}", buf.format_finite(body.torso))?;
    write!(
        w,
        ",\n    \"hips\": {hips}, \"shoulders\": [{s0}, {s1}], \"hip_joints\": [{h0}, {h1}]}}"
    )
}

fn key_row(k: &Key) -> [f64; 8] {
    [
        k.t, k.pos.x, k.pos.y, k.pos.z, k.rot.x, k.rot.y, k.rot.z, k.rot.w,
    ]
}

fn write_rows(track: &Track, w: &mut dyn Write) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    write!(w, "      \"keys\": [")?;
    for (i, k) in track.keys().iter().enumerate() {
        w.write_all(if i > 0 {
            b",\n        ["
        } else {
            b"\n        ["
        })?;
        for (j, x) in key_row(k).iter().enumerate() {
            if j > 0 {
                w.write_all(b", ")?;
            }
            w.write_all(buf.format_finite(*x).as_bytes())?;
        }
        w.write_all(b"]")?;
    }
    write!(w, "\n      ]")
}

fn write_blob(track: &Track, w: &mut dyn Write) -> std::io::Result<()> {
    use base64::Engine;
    let mut bytes = Vec::with_capacity(track.len() * 64);
    for k in track.keys() {
        for x in key_row(k) {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    write!(w, "      \"keys_f64le\": \"")?;
    w.write_all(
        base64::engine::general_purpose::STANDARD
            .encode(&bytes)
            .as_bytes(),
    )?;
    write!(w, "\"")
}

/// Saves atomically: a temporary file, flushed and synced, renamed over `path`.
pub fn save(path: &Path, take: &Take) -> Result<(), TakeFileError> {
    super::atomic::write_atomic(path, |w| write(take, w)).map_err(|source| TakeFileError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// `NAME` of `NAME.take.json` (or the file stem).
pub fn take_name(path: &Path) -> String {
    let file = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    match file.strip_suffix(SUFFIX) {
        Some(stem) => stem.to_string(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn take_with(n: usize) -> Take {
        let keys = (0..n)
            .map(|i| {
                let t = i as f64 / 120.0;
                Key::new(
                    t,
                    DVec3::new(t.sin(), 1.0 + t.cos() / 3.0, -t),
                    DQuat::from_rotation_y(t).normalize(),
                )
            })
            .collect();
        let mut take = Take::new("long");
        take.set_track(
            Effector::Root,
            Track::new(keys).unwrap_or_else(|e| panic!("{e}")),
        );
        take
    }

    #[test]
    fn long_tracks_use_the_binary_form_and_load_back_exactly() {
        for n in [3, TEXT_KEYS_MAX + 1] {
            let take = take_with(n);
            let mut bytes = Vec::new();
            write(&take, &mut bytes).unwrap();
            let text = String::from_utf8(bytes.clone()).unwrap();
            assert_eq!(text.contains("keys_f64le"), n > TEXT_KEYS_MAX);
            assert_eq!(parse(&bytes, "x").unwrap(), take);
        }
    }

    #[test]
    fn the_body_a_take_was_acted_on_round_trips_and_is_checked() {
        let mut take = take_with(3);
        let rig = crate::io::gltf_rig::builtin_rig().unwrap().rig;
        take.body = Some(crate::core::retarget::body_of(&rig));
        let mut bytes = Vec::new();
        write(&take, &mut bytes).unwrap();
        let back = parse(&bytes, "x").unwrap();
        assert_eq!(back, take);
        assert_eq!(
            back.body.as_ref().map(|b| b.name.as_str()),
            Some("humanoid")
        );
        let text = String::from_utf8(bytes)
            .unwrap()
            .replace("\"leg\": ", "\"leg\": -");
        let e = parse(text.as_bytes(), "b.take.json")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("b.take.json: rig: leg"), "{e}");
        let mut plain = Vec::new();
        write(&take_with(3), &mut plain).unwrap();
        assert!(!String::from_utf8_lossy(&plain).contains("\"rig\""));
        assert_eq!(parse(&plain, "x").unwrap().body, None);
    }

    #[test]
    fn a_broken_binary_track_names_its_field() {
        let text =
            r#"{"format":"airpuppet.take","version":1,"tracks":{"root":{"keys_f64le":"AAAA"}}}"#;
        let e = parse(text.as_bytes(), "b.take.json")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("b.take.json: tracks.root: keys_f64le"), "{e}");
        let text =
            r#"{"format":"airpuppet.take","version":1,"tracks":{"root":{"keys_f64le":"%%"}}}"#;
        assert!(parse(text.as_bytes(), "b")
            .unwrap_err()
            .to_string()
            .contains("base64"));
        let text = r#"{"format":"airpuppet.take","version":1,"tracks":{"root":{}}}"#;
        assert!(parse(text.as_bytes(), "b")
            .unwrap_err()
            .to_string()
            .contains("has no keys"));
    }
}
