//! The original plain-text log, one file per effector: one line per key,
//! `dt, x, y, z, rx, ry, rz` (seconds since the previous line, metres, Euler degrees with
//! rotation = Ry·Rx·Rz). Blank lines and `#` comment lines are allowed. Positions beyond the
//! scene bounds (±10 000 m, DESIGN §2) are refused with the line.

use std::io::Write;
use std::path::Path;

use glam::DVec3;

use crate::core::euler::{euler_deg_from_quat, quat_from_euler_deg};
use crate::core::{Key, Track, POSITION_BOUND};

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {msg}")]
    Line {
        path: String,
        line: usize,
        msg: String,
    },
    #[error("{path}: {msg}")]
    File { path: String, msg: String },
}

impl LogError {
    /// True when the file's content (not the file system) is at fault.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, LogError::Io { source, .. } if source.kind() != std::io::ErrorKind::NotFound)
    }
}

const FIELDS: [&str; 7] = ["dt", "x", "y", "z", "rx", "ry", "rz"];

/// Reads a log file into a track.
pub fn load(path: &Path) -> Result<Track, LogError> {
    let p = path.display().to_string();
    let text = std::fs::read(path).map_err(|source| LogError::Io {
        path: p.clone(),
        source,
    })?;
    let text = String::from_utf8(text).map_err(|e| {
        let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
        LogError::Line {
            path: p.clone(),
            line,
            msg: "not UTF-8 text".into(),
        }
    })?;
    parse(&text, &p)
}

/// Parses log text; `path` names it in errors.
pub fn parse(text: &str, path: &str) -> Result<Track, LogError> {
    let err = |line: usize, msg: String| LogError::Line {
        path: path.to_string(),
        line,
        msg,
    };
    let mut keys = Vec::new();
    let mut lines = Vec::new();
    let mut t = 0.0f64;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let parts: Vec<&str> = line.split(',').map(str::trim).collect();
        if parts.len() != FIELDS.len() {
            return Err(err(
                line_no,
                format!(
                    "expected 7 comma-separated fields (dt, x, y, z, rx, ry, rz), found {}",
                    parts.len()
                ),
            ));
        }
        let mut v = [0.0f64; 7];
        for (j, part) in parts.iter().enumerate() {
            let x: f64 = part.parse().map_err(|_| {
                err(
                    line_no,
                    format!("field {} ({}) is not a number: {part:?}", j + 1, FIELDS[j]),
                )
            })?;
            if !x.is_finite() {
                return Err(err(
                    line_no,
                    format!("field {} ({}) is not finite: {part}", j + 1, FIELDS[j]),
                ));
            }
            if (1..=3).contains(&j) && x.abs() > POSITION_BOUND {
                return Err(err(
                    line_no,
                    format!(
                        "field {} ({}) is beyond ±10 000 m: {part}",
                        j + 1,
                        FIELDS[j]
                    ),
                ));
            }
            v[j] = x;
        }
        if v[0] < 0.0 {
            return Err(err(line_no, format!("dt is negative: {}", v[0])));
        }
        if !keys.is_empty() && v[0] == 0.0 {
            return Err(err(line_no, "dt is 0: two keys at the same time".into()));
        }
        let next = t + v[0];
        if !keys.is_empty() && next <= t {
            return Err(err(
                line_no,
                format!("dt {} is too small to advance the time {t}", v[0]),
            ));
        }
        t = next;
        keys.push(Key::new(
            t,
            DVec3::new(v[1], v[2], v[3]),
            quat_from_euler_deg(v[4], v[5], v[6]),
        ));
        lines.push(line_no);
    }
    Track::new(keys).map_err(|e| match e.index() {
        Some(i) => err(lines[i], e.to_string()),
        None => LogError::File {
            path: path.to_string(),
            msg: "no keys (the log has no data lines)".into(),
        },
    })
}

/// Writes a track as log text.
pub fn write(track: &Track, w: &mut dyn Write) -> std::io::Result<()> {
    let mut prev = 0.0;
    for k in track.keys() {
        let (rx, ry, rz) = euler_deg_from_quat(k.rot);
        writeln!(
            w,
            "{}, {}, {}, {}, {}, {}, {}",
            k.t - prev,
            k.pos.x,
            k.pos.y,
            k.pos.z,
            rx,
            ry,
            rz
        )?;
        prev = k.t;
    }
    Ok(())
}

/// Saves a track as a log file, atomically.
pub fn save(path: &Path, track: &Track) -> Result<(), LogError> {
    super::atomic::write_atomic(path, |w| write(track, w)).map_err(|source| LogError::Io {
        path: path.display().to_string(),
        source,
    })
}
