//! The take file `NAME.take.json`: tagged with a format name and version, read for every
//! version ever written, saved atomically. Converts to and from `core::Take`; no GPU.
//!
//! Version 1 layout:
//! ```json
//! { "format": "airpuppet.take", "version": 1, "name": "demo",
//!   "tracks": { "left_hand": { "keys": [[t, x, y, z, qx, qy, qz, qw], ...] } } }
//! ```

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::core::{Effector, Key, Take, Track};

/// The format tag every take file carries.
pub const FORMAT: &str = "airpuppet.take";
/// The version this build writes.
pub const VERSION: u32 = 1;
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

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<serde_json::Value>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileV1 {
    format: String,
    version: u32,
    #[serde(default)]
    name: String,
    #[serde(default)]
    tracks: BTreeMap<String, TrackV1>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackV1 {
    keys: Vec<[f64; 8]>,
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
    let header: Header = serde_json::from_slice(bytes).map_err(syntax)?;
    match header.format.as_deref() {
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
    match header.version.as_ref().and_then(|v| v.as_u64()) {
        Some(1) => {}
        Some(v) => {
            return Err(field(
                "version",
                format!("version {v} is newer than this build reads (up to {VERSION})"),
            ))
        }
        None => return Err(field("version", "missing or not a whole number".into())),
    }
    let file: FileV1 = serde_json::from_slice(bytes).map_err(syntax)?;
    let mut take = Take::new(file.name);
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
        let keys = t
            .keys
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
    write!(w, ",\n  \"tracks\": {{")?;
    let mut buf = ryu::Buffer::new();
    for (n, (e, track)) in take.tracks().enumerate() {
        write!(
            w,
            "{}\n    \"{}\": {{\n      \"keys\": [",
            if n > 0 { "," } else { "" },
            e.name()
        )?;
        for (i, k) in track.keys().iter().enumerate() {
            w.write_all(if i > 0 {
                b",\n        ["
            } else {
                b"\n        ["
            })?;
            let v = [
                k.t, k.pos.x, k.pos.y, k.pos.z, k.rot.x, k.rot.y, k.rot.z, k.rot.w,
            ];
            for (j, x) in v.iter().enumerate() {
                if j > 0 {
                    w.write_all(b", ")?;
                }
                w.write_all(buf.format_finite(*x).as_bytes())?;
            }
            w.write_all(b"]")?;
        }
        write!(w, "\n      ]\n    }}")?;
    }
    writeln!(w, "\n  }}\n}}")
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
