//! The recording journal (DESIGN §6 crash safety): a header line naming the take, effector,
//! segment and layer of a recording, then one sample per line, appended while recording and
//! flushed by the caller at least every 0.5 s. Reading tolerates a torn last line. Must not
//! touch: GPU, windows, input devices, the editor.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::core::{Effector, Key, LayerMode};

/// Format tag of the header line.
pub const FORMAT: &str = "airpuppet-journal";
/// Version 2 adds the layer a recording goes into (`layer`, `layer_mode`); a version 1
/// header reads as a recording into the base.
pub const VERSION: u32 = 2;
/// File name extension of journals.
pub const EXTENSION: &str = "journal";

/// What a journal belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalHeader {
    pub format: String,
    pub version: u32,
    /// The take file being edited (`None`: a take never saved).
    pub take: Option<PathBuf>,
    /// The take's name (for the recovered file's name).
    pub name: String,
    pub effector: String,
    /// Playhead at the start of the recording, seconds (the segment start when one is set).
    pub start: f64,
    /// Segment end, seconds (`None`: open or no segment).
    pub end: Option<f64>,
    /// Whether a segment was set (the recording overwrites it) or the track is replaced.
    pub segment: bool,
    /// The layer the recording goes into, by name (`None`: the base). Its samples are the
    /// keys as they go into that layer's track: offsets for an additive layer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer: Option<String>,
    /// That layer's mode (`additive` / `override`), so that recovery can make the layer again
    /// when the saved take does not have it yet.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer_mode: Option<String>,
}

impl JournalHeader {
    pub fn new(
        take: Option<PathBuf>,
        name: &str,
        effector: Effector,
        start: f64,
        end: Option<f64>,
        segment: bool,
    ) -> JournalHeader {
        JournalHeader {
            format: FORMAT.into(),
            version: VERSION,
            take,
            name: name.into(),
            effector: effector.name().into(),
            start,
            end,
            segment,
            layer: None,
            layer_mode: None,
        }
    }

    /// The same header for a recording into the layer `name` of mode `mode`.
    pub fn in_layer(mut self, name: &str, mode: LayerMode) -> JournalHeader {
        self.layer = Some(name.into());
        self.layer_mode = Some(mode.name().into());
        self
    }

    pub fn effector(&self) -> Option<Effector> {
        Effector::from_name(&self.effector)
    }

    /// The mode of the layer recorded into (`None` for the base or an unknown name).
    pub fn layer_mode(&self) -> Option<LayerMode> {
        self.layer_mode.as_deref().and_then(LayerMode::from_name)
    }
}

/// The journal directory: `$XDG_STATE_HOME/airpuppet/journal`, else
/// `~/.local/state/airpuppet/journal` (`None` without either variable).
pub fn journal_dir() -> Option<PathBuf> {
    let state = match std::env::var_os("XDG_STATE_HOME").filter(|v| !v.is_empty()) {
        Some(s) => PathBuf::from(s),
        None => PathBuf::from(std::env::var_os("HOME").filter(|v| !v.is_empty())?)
            .join(".local")
            .join("state"),
    };
    Some(state.join("airpuppet").join("journal"))
}

/// `name` made safe as a file name: characters other than letters, digits, `-`, `_` and `.`
/// become `_`, leading dots are dropped, and an empty result is `take`.
pub fn file_safe(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_start_matches('.');
    if s.is_empty() {
        "take".into()
    } else {
        s.chars().take(100).collect()
    }
}

/// Every journal file in `dir`, sorted by name (empty when the folder does not exist).
pub fn list(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == EXTENSION) && p.is_file())
        .collect();
    out.sort();
    out
}

/// How often the journal's data is forced to the disk by its background thread (the
/// caller's [`JournalWriter::flush`] only hands it to the system, which already survives a
/// killed process and never blocks on the disk).
pub const SYNC_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

/// Appends samples to one journal file.
pub struct JournalWriter {
    out: BufWriter<File>,
    path: PathBuf,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl JournalWriter {
    /// Creates `dir/FILE_NAME.journal` (and `dir`) and writes the header, flushed.
    pub fn create(dir: &Path, file_name: &str, header: &JournalHeader) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let path = dir.join(format!("{}.{EXTENSION}", file_safe(file_name)));
        let file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&path)?;
        let mut out = BufWriter::new(file);
        let line = serde_json::to_string(header).map_err(std::io::Error::other)?;
        writeln!(out, "{line}")?;
        out.flush()?;
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        if let Ok(file) = out.get_ref().try_clone() {
            let stop = stop.clone();
            // The disk sync runs here, so a slow disk never stalls the editor's frames.
            let _ = std::thread::Builder::new()
                .name("journal-sync".into())
                .spawn(move || {
                    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                        std::thread::sleep(SYNC_EVERY);
                        let _ = file.sync_data();
                    }
                });
        }
        Ok(JournalWriter { out, path, stop })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One sample: time on the recording's clock (seconds from its first sample), position
    /// (metres, scene space), rotation.
    pub fn push(&mut self, t: f64, pos: DVec3, rot: DQuat) -> std::io::Result<()> {
        writeln!(
            self.out,
            "{} {} {} {} {} {} {} {}",
            t, pos.x, pos.y, pos.z, rot.x, rot.y, rot.z, rot.w
        )
    }

    /// Hands buffered samples to the system (they survive the process being killed); the
    /// background thread forces them to the disk every [`SYNC_EVERY`].
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// The recording ended normally: the journal is no longer needed.
    pub fn remove(self) -> std::io::Result<()> {
        let path = self.path.clone();
        drop(self);
        std::fs::remove_file(path)
    }
}

impl Drop for JournalWriter {
    fn drop(&mut self) {
        let _ = self.out.flush();
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

/// A journal read back: its header and the samples of every complete line.
#[derive(Clone, Debug)]
pub struct Journal {
    pub header: JournalHeader,
    pub samples: Vec<Key>,
}

/// Reads a journal. A missing or foreign header is an error naming the file; sample lines that
/// do not parse (a torn last line after a crash) are skipped.
pub fn read(path: &Path) -> Result<Journal, String> {
    let file = File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = BufReader::new(file).lines();
    let first = match lines.next() {
        Some(Ok(l)) => l,
        _ => return Err(format!("{}:1: no journal header", path.display())),
    };
    let header: JournalHeader = serde_json::from_str(&first)
        .map_err(|e| format!("{}:1: not a journal header: {e}", path.display()))?;
    if header.format != FORMAT || header.version > VERSION {
        return Err(format!(
            "{}:1: not a journal of this version ({} {})",
            path.display(),
            header.format,
            header.version
        ));
    }
    if header.effector().is_none() {
        return Err(format!(
            "{}:1: unknown effector {:?}",
            path.display(),
            header.effector
        ));
    }
    let mut samples = Vec::new();
    for line in lines {
        let Ok(line) = line else { break };
        let v: Vec<f64> = line
            .split_ascii_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        if let [t, x, y, z, qx, qy, qz, qw] = v[..] {
            samples.push(Key::new(
                t,
                DVec3::new(x, y, z),
                DQuat::from_xyzw(qx, qy, qz, qw),
            ));
        }
    }
    Ok(Journal { header, samples })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_a_torn_last_line() {
        let dir = std::env::temp_dir().join(format!("airpuppet-journal-{}", std::process::id()));
        let h = JournalHeader::new(None, "x", Effector::RightHand, 1.5, Some(3.0), true);
        let mut w = JournalWriter::create(&dir, "a", &h).expect("create");
        w.push(0.0, DVec3::ONE, DQuat::IDENTITY).expect("push");
        w.push(0.1, DVec3::X, DQuat::IDENTITY).expect("push");
        w.flush().expect("flush");
        let path = w.path().to_path_buf();
        drop(w);
        let mut f = OpenOptions::new().append(true).open(&path).expect("open");
        write!(f, "0.2 1 2").expect("torn");
        let j = read(&path).expect("read");
        assert_eq!(j.header, h);
        assert_eq!(j.samples.len(), 2);
        assert_eq!(list(&dir), vec![path.clone()]);
        assert_eq!(file_safe("../a b/c"), "_a_b_c");
        // A version 1 header (no layer) reads as a recording into the base.
        let v1 = r#"{"format":"airpuppet-journal","version":1,"take":null,"name":"x","effector":"head","start":0.0,"end":null,"segment":false}"#;
        std::fs::write(&path, format!("{v1}\n0 1 2 3 0 0 0 1\n")).expect("write");
        let j = read(&path).expect("read v1");
        assert_eq!((j.header.layer, j.samples.len()), (None, 1));
        let h = h.in_layer("reach", LayerMode::Override);
        let w = JournalWriter::create(&dir, "b", &h).expect("create");
        let j = read(w.path()).expect("read");
        assert_eq!(j.header.layer.as_deref(), Some("reach"));
        assert_eq!(j.header.layer_mode(), Some(LayerMode::Override));
        assert_eq!(file_safe(".."), "take");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
