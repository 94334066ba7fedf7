//! The take file `NAME.take.json`: tagged with a format name and version, read for every
//! version ever written, saved atomically. Converts to and from `core::Take`; no GPU.
//!
//! Version 1 layout:
//! ```json
//! { "format": "airpuppet.take", "version": 1, "name": "demo",
//!   "tracks": { "left_hand": { "keys": [[t, x, y, z, qx, qy, qz, qw], ...] } } }
//! ```
//! Version 2 (written by this build) adds the layers, bottom to top (DESIGN §3.8, §6):
//! ```json
//!   "layers": [ { "name": "reach", "mode": "additive", "weight": 1, "fade": 0.2,
//!                 "muted": false, "solo": false, "tracks": { "left_hand": { "keys": [...] } } } ]
//! ```
//! `name` and `mode` are required; `weight` (1), `fade` (0.2), `muted`, `solo` (false) and
//! `tracks` have defaults. A version 1 file reads as a take without layers (a `layers` field
//! there is ignored, as are unknown fields in every version).
//! An optional `"rig"` object names the body the take was acted on and the proportions that
//! retargeting needs (`core::retarget::Body`; written when the take knows its body).
//! A track longer than [`TEXT_KEYS_MAX`] keys is written as `"keys_f64le": "<base64>"`
//! instead: the same eight numbers per key as little-endian f64, so that an hour-long take
//! loads and saves in well under a second. Readers accept both forms, for base and layer
//! tracks alike.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use glam::{DQuat, DVec3};
use serde::Deserialize;

use crate::core::layer::{Layer, LayerError, LayerMode};
use crate::core::retarget::Body;
use crate::core::{Effector, Key, Take, Track};

/// The format tag every take file carries.
pub const FORMAT: &str = "airpuppet.take";
/// The version this build writes (it reads every version up to this one).
pub const VERSION: u32 = 2;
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

/// Every version, with its header (`format`, `version`), in one pass.
#[derive(Deserialize)]
struct FileV2 {
    format: Option<String>,
    version: Option<serde_json::Value>,
    #[serde(default)]
    name: String,
    #[serde(default)]
    tracks: BTreeMap<String, TrackV1>,
    /// The body the take was acted on (`core::retarget::Body`), optional.
    #[serde(default)]
    rig: Option<BodyFile>,
    /// Version 2.
    #[serde(default)]
    layers: Vec<LayerV2>,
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

/// Version 1 read without its (unknown) `layers` field, for a version 1 file whose
/// `layers` is not a list of layers.
#[derive(Deserialize)]
struct FileV1 {
    #[serde(default)]
    name: String,
    #[serde(default)]
    tracks: BTreeMap<String, TrackV1>,
}

#[derive(Deserialize)]
struct LayerV2 {
    name: Option<String>,
    mode: Option<String>,
    weight: Option<f64>,
    fade: Option<f64>,
    #[serde(default)]
    muted: bool,
    #[serde(default)]
    solo: bool,
    #[serde(default)]
    tracks: BTreeMap<String, TrackV1>,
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
    let field = |field: &str, msg: String| field_error(path, field, msg);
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
                Some(v) if (1..=u64::from(VERSION)).contains(&v) => Ok(()),
                Some(0) => Err(field("version", "0 is not a take version".into())),
                Some(v) => Err(field(
                    "version",
                    format!("version {v} is newer than this build reads (up to {VERSION})"),
                )),
                None => Err(field("version", "missing or not a whole number".into())),
            }
        };
    let file: FileV2 = match serde_json::from_slice(bytes) {
        Ok(f) => f,
        Err(e) => {
            // A wrong tag or a newer version explains the failure better than its syntax error.
            if let Ok(h) = serde_json::from_slice::<Header>(bytes) {
                check_header(h.format.as_deref(), h.version.as_ref())?;
                if h.version.as_ref().and_then(|v| v.as_u64()) == Some(1) {
                    // Version 1 knows no layers: whatever its `layers` holds is ignored.
                    if let Ok(v1) = serde_json::from_slice::<FileV1>(bytes) {
                        let mut take = Take::new(v1.name);
                        read_tracks(v1.tracks, "tracks", path, &mut |e, t| take.set_track(e, t))?;
                        return Ok(take);
                    }
                }
            }
            return Err(syntax(e));
        }
    };
    check_header(file.format.as_deref(), file.version.as_ref())?;
    let version = file.version.as_ref().and_then(|v| v.as_u64());
    let mut take = Take::new(file.name);
    if let Some(b) = file.rig {
        take.body = Some(b.body().map_err(|msg| field("rig", msg))?);
    }
    read_tracks(file.tracks, "tracks", path, &mut |e, t| {
        take.set_track(e, t)
    })?;
    if version == Some(1) {
        return Ok(take);
    }
    for (i, raw) in file.layers.into_iter().enumerate() {
        let at = format!("layers[{i}]");
        let layer = read_layer(raw, &at, path)?;
        take.insert_layer(i, layer).map_err(|err| {
            let sub = match &err {
                LayerError::EmptyName | LayerError::DuplicateName(_) => ".name".to_string(),
                LayerError::Weight { .. } => ".weight".into(),
                LayerError::Fade { .. } => ".fade".into(),
                LayerError::NoBaseTrack { effector, .. } => format!(".tracks.{effector}"),
                _ => String::new(),
            };
            field(&format!("{at}{sub}"), err.to_string())
        })?;
    }
    Ok(take)
}

fn field_error(path: &str, field: &str, msg: String) -> TakeFileError {
    TakeFileError::Field {
        path: path.to_string(),
        field: field.to_string(),
        msg,
    }
}

/// Validates the tracks of one map (`at`: `tracks` or `layers[i].tracks`) and hands each to
/// `put`.
fn read_tracks(
    tracks: BTreeMap<String, TrackV1>,
    at: &str,
    path: &str,
    put: &mut dyn FnMut(Effector, Track),
) -> Result<(), TakeFileError> {
    for (name, t) in tracks {
        let e = Effector::from_name(&name).ok_or_else(|| {
            field_error(
                path,
                &format!("{at}.{name}"),
                format!(
                    "unknown effector; expected one of {}",
                    Effector::all_names()
                ),
            )
        })?;
        let rows = t
            .rows()
            .map_err(|msg| field_error(path, &format!("{at}.{name}"), msg))?;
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
            let i = err.index().map_or(String::new(), |i| format!("[{i}]"));
            field_error(path, &format!("{at}.{name}.keys{i}"), err.to_string())
        })?;
        put(e, track);
    }
    Ok(())
}

/// One layer of a version 2 file (`at`: `layers[i]`); its place in the take is checked by
/// [`Take::insert_layer`].
fn read_layer(raw: LayerV2, at: &str, path: &str) -> Result<Layer, TakeFileError> {
    let name = raw
        .name
        .ok_or_else(|| field_error(path, &format!("{at}.name"), "missing".into()))?;
    let mode = match raw.mode.as_deref() {
        Some(m) => LayerMode::from_name(m).ok_or_else(|| {
            field_error(
                path,
                &format!("{at}.mode"),
                format!("{m:?} is neither \"additive\" nor \"override\""),
            )
        })?,
        None => {
            return Err(field_error(
                path,
                &format!("{at}.mode"),
                "missing (\"additive\" or \"override\")".into(),
            ))
        }
    };
    let mut layer = Layer::new(name, mode);
    layer.weight = raw.weight.unwrap_or(layer.weight);
    layer.fade = raw.fade.unwrap_or(layer.fade);
    layer.muted = raw.muted;
    layer.solo = raw.solo;
    read_tracks(raw.tracks, &format!("{at}.tracks"), path, &mut |e, t| {
        layer.set_track(e, t)
    })?;
    Ok(layer)
}

/// serde_json appends " at line L column C"; the error names the position itself.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Writes the take as the current version. A take whose layers break the take's invariants
/// (possible only through [`Take::layer_mut`]) is refused, so no unreadable file is written.
pub fn write(take: &Take, w: &mut dyn Write) -> std::io::Result<()> {
    if let Err((i, e)) = take.check_layers() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("layers[{i}]: {e}"),
        ));
    }
    // Written by hand (one key per line) so that files diff well and large takes stay fast.
    write!(
        w,
        "{{\n  \"format\": \"{FORMAT}\",\n  \"version\": {VERSION},\n  \"name\": "
    )?;
    serde_json::to_writer(&mut *w, &take.name)?;
    if let Some(body) = &take.body {
        write_body(body, w)?;
    }
    write!(w, ",\n  \"tracks\": ")?;
    write_tracks(take.tracks(), "  ", w)?;
    write!(w, ",\n  \"layers\": [")?;
    let mut buf = ryu::Buffer::new();
    for (n, l) in take.layers().iter().enumerate() {
        let sep = if n > 0 { "," } else { "" };
        write!(w, "{sep}\n    {{\n      \"name\": ")?;
        serde_json::to_writer(&mut *w, &l.name)?;
        write!(w, ",\n      \"mode\": \"{}\",", l.mode.name())?;
        write!(
            w,
            "\n      \"weight\": {},",
            buf.format_finite(l.effective_weight())
        )?;
        write!(
            w,
            "\n      \"fade\": {},",
            buf.format_finite(l.effective_fade())
        )?;
        write!(w, "\n      \"muted\": {},", l.muted)?;
        write!(w, "\n      \"solo\": {},", l.solo)?;
        write!(w, "\n      \"tracks\": ")?;
        write_tracks(l.tracks(), "      ", w)?;
        write!(w, "\n    }}")?;
    }
    let end = if take.layers().is_empty() { "" } else { "\n  " };
    writeln!(w, "{end}]\n}}")
}

/// A map of tracks `{ "left_hand": { "keys": ... }, ... }`; `indent` is the map's own.
fn write_tracks<'a>(
    tracks: impl Iterator<Item = (Effector, &'a Track)>,
    indent: &str,
    w: &mut dyn Write,
) -> std::io::Result<()> {
    write!(w, "{{")?;
    let mut any = false;
    for (n, (e, track)) in tracks.enumerate() {
        let sep = if n > 0 { "," } else { "" };
        write!(w, "{sep}\n{indent}  \"{}\": {{\n", e.name())?;
        if track.len() > TEXT_KEYS_MAX {
            write_blob(track, indent, w)?;
        } else {
            write_rows(track, indent, w)?;
        }
        write!(w, "\n{indent}  }}")?;
        any = true;
    }
    if any {
        write!(w, "\n{indent}}}")
    } else {
        write!(w, "}}")
    }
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

fn write_rows(track: &Track, indent: &str, w: &mut dyn Write) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    let row_start = format!(",\n{indent}      [");
    write!(w, "{indent}    \"keys\": [")?;
    for (i, k) in track.keys().iter().enumerate() {
        let start = row_start.as_bytes();
        w.write_all(if i > 0 { start } else { &start[1..] })?;
        for (j, x) in key_row(k).iter().enumerate() {
            if j > 0 {
                w.write_all(b", ")?;
            }
            w.write_all(buf.format_finite(*x).as_bytes())?;
        }
        w.write_all(b"]")?;
    }
    write!(w, "\n{indent}    ]")
}

fn write_blob(track: &Track, indent: &str, w: &mut dyn Write) -> std::io::Result<()> {
    use base64::Engine;
    let mut bytes = Vec::with_capacity(track.len() * 64);
    for k in track.keys() {
        for x in key_row(k) {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    write!(w, "{indent}    \"keys_f64le\": \"")?;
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

    fn layered(n: usize) -> Take {
        let mut take = take_with(n);
        let base = take.track(Effector::Root).cloned().expect("root");
        let mut add = Layer::new("reach \"up\"", LayerMode::Additive);
        add.weight = 0.25;
        add.fade = 0.0;
        add.muted = true;
        add.set_track(Effector::Root, base.clone());
        take.insert_layer(0, add).expect("layer");
        let mut over = Layer::new("over", LayerMode::Override);
        over.solo = true;
        over.set_track(Effector::Root, base);
        take.insert_layer(1, over).expect("layer");
        take.insert_layer(2, Layer::new("empty", LayerMode::Additive))
            .expect("layer");
        take
    }

    #[test]
    fn layers_round_trip_in_both_track_forms() {
        for n in [3, TEXT_KEYS_MAX + 1] {
            let take = layered(n);
            let mut bytes = Vec::new();
            write(&take, &mut bytes).unwrap();
            let text = String::from_utf8(bytes.clone()).unwrap();
            assert!(text.contains("\"version\": 2"));
            assert_eq!(
                text.matches("keys_f64le").count(),
                if n > 3 { 3 } else { 0 }
            );
            let back = parse(&bytes, "x").unwrap();
            assert_eq!(back, take);
            assert_eq!(back.layers()[0].name, "reach \"up\"");
            let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            assert_eq!(v["layers"][1]["mode"], "override");
        }
    }

    #[test]
    fn a_take_whose_layers_break_the_rules_is_not_written() {
        let mut take = layered(3);
        take.layer_mut(2).unwrap().name = "over".into();
        let mut bytes = Vec::new();
        let e = write(&take, &mut bytes).unwrap_err().to_string();
        assert!(e.contains("layers[2]") && e.contains("over"), "{e}");
    }

    #[test]
    fn bad_layers_name_their_field() {
        let base = r#""tracks":{"root":{"keys":[[0,0,0,0,0,0,0,1]]}}"#;
        let cases = [
            (r#"[{"mode":"additive"}]"#, "layers[0].name: missing"),
            (r#"[{"name":"a"}]"#, "layers[0].mode: missing"),
            (
                r#"[{"name":"a","mode":"blend"}]"#,
                "layers[0].mode: \"blend\"",
            ),
            (
                r#"[{"name":"a","mode":"additive"},{"name":"a","mode":"override"}]"#,
                "layers[1].name: layer \"a\": the take already has",
            ),
            (
                r#"[{"name":"a","mode":"additive","weight":1.5}]"#,
                "layers[0].weight",
            ),
            (
                r#"[{"name":"a","mode":"additive","fade":-1}]"#,
                "layers[0].fade",
            ),
            (
                r#"[{"name":"a","mode":"additive","tracks":{"head":{"keys":[[0,0,0,0,0,0,0,1]]}}}]"#,
                "layers[0].tracks.head: layer \"a\": a layer track for head needs a base track",
            ),
            (
                r#"[{"name":"a","mode":"additive","tracks":{"root":{"keys":[[0,1e5,0,0,0,0,0,1]]}}}]"#,
                "layers[0].tracks.root.keys[0]: key 0: position 100000 m is beyond",
            ),
            (
                r#"[{"name":"a","mode":"additive","tracks":{"elbow":{"keys":[]}}}]"#,
                "layers[0].tracks.elbow: unknown effector",
            ),
        ];
        for (layers, want) in cases {
            let text =
                format!(r#"{{"format":"airpuppet.take","version":2,{base},"layers":{layers}}}"#);
            let e = parse(text.as_bytes(), "l.take.json")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("l.take.json: {want}")), "{e}");
        }
        // Version 1 knows no layers: whatever its `layers` holds is ignored.
        for layers in [r#"[{"name":"a","mode":"additive"}]"#, "7"] {
            let text =
                format!(r#"{{"format":"airpuppet.take","version":1,{base},"layers":{layers}}}"#);
            let take = parse(text.as_bytes(), "v1").unwrap();
            assert!(take.layers().is_empty() && take.track(Effector::Root).is_some());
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
