//! Leap captures: JSON lines, one service message per line exactly as received, written while
//! streaming and read back line by line. Must not touch: sockets, filters, recording.

use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::core::hand::{HandFrame, SceneMapping};
use crate::core::track::in_bounds;
use crate::input::leap::{LeapMessage, LeapStats};

/// Appends messages to a capture file.
pub struct CaptureWriter {
    out: BufWriter<File>,
    path: PathBuf,
    lines: u64,
    /// Messages that held raw line breaks (JSON whitespace), written with spaces instead.
    pub rejoined: u64,
}

impl CaptureWriter {
    /// Creates (or truncates) `path`.
    pub fn create(path: &Path) -> io::Result<CaptureWriter> {
        let file = File::create(path)?;
        Ok(CaptureWriter {
            out: BufWriter::new(file),
            path: path.to_owned(),
            lines: 0,
            rejoined: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn lines(&self) -> u64 {
        self.lines
    }

    /// Writes one message as one line. A raw CR or LF (which in JSON can only be whitespace
    /// between tokens) becomes a space so that the line stays one message.
    pub fn write_message(&mut self, raw: &str) -> io::Result<()> {
        if raw.contains(['\n', '\r']) {
            self.rejoined += 1;
            self.out
                .write_all(raw.replace(['\n', '\r'], " ").as_bytes())?;
        } else {
            self.out.write_all(raw.as_bytes())?;
        }
        self.out.write_all(b"\n")?;
        self.lines += 1;
        Ok(())
    }

    /// Pushes what is buffered to the file.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flushes and syncs; returns the number of messages written.
    pub fn finish(mut self) -> io::Result<u64> {
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        Ok(self.lines)
    }
}

/// Reads a capture's tracking frames in file order. Lines that are not usable messages are
/// counted in [`CaptureReader::stats`] and logged with their line number; greetings and
/// events are counted and passed over.
pub struct CaptureReader {
    input: Box<dyn BufRead + Send>,
    path: PathBuf,
    line_no: u64,
    buf: Vec<u8>,
    mapping: SceneMapping,
    stats: LeapStats,
}

impl CaptureReader {
    pub fn open(path: &Path, mapping: SceneMapping) -> io::Result<CaptureReader> {
        let file = File::open(path)?;
        Ok(CaptureReader::from_reader(
            Box::new(BufReader::new(file)),
            path,
            mapping,
        ))
    }

    /// Reads from any buffered reader; `path` only names it in messages.
    pub fn from_reader(
        input: Box<dyn BufRead + Send>,
        path: &Path,
        mapping: SceneMapping,
    ) -> CaptureReader {
        CaptureReader {
            input,
            path: path.to_owned(),
            line_no: 0,
            buf: Vec::new(),
            mapping,
            stats: LeapStats::default(),
        }
    }

    pub fn stats(&self) -> &LeapStats {
        &self.stats
    }

    /// The number of the last line read successfully (1-based); a line that fails to read is
    /// `line() + 1`.
    pub fn line(&self) -> u64 {
        self.line_no
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The next tracking frame, `Ok(None)` at the end of the file. A hand whose palm lies
    /// beyond the scene bounds (±10 000 m, DESIGN §2) is bad input: an `InvalidData` error
    /// naming the hand, at line `line() + 1`.
    pub fn next_frame(&mut self) -> io::Result<Option<HandFrame>> {
        loop {
            self.buf.clear();
            if self.input.read_until(b'\n', &mut self.buf)? == 0 {
                return Ok(None);
            }
            self.line_no += 1;
            let line = String::from_utf8_lossy(&self.buf);
            let line = line.trim_end_matches(['\n', '\r']);
            if line.trim().is_empty() {
                continue;
            }
            let (path, n) = (&self.path, self.line_no);
            let where_ = || format!("{} line {n}", path.display());
            if let Some(LeapMessage::Tracking(f)) =
                self.stats.parse_counted(line, &self.mapping, &where_)
            {
                let far = f
                    .hands
                    .iter()
                    .enumerate()
                    .find(|(_, h)| !in_bounds(h.palm_source.as_dvec3() / 1000.0));
                if let Some((i, h)) = far {
                    self.line_no -= 1;
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidData,
                        format!(
                            "hand {i}: palmPosition {:?} mm is beyond ±10 000 m",
                            h.palm_source.to_array()
                        ),
                    ));
                }
                return Ok(Some(f));
            }
        }
    }
}

impl Iterator for CaptureReader {
    type Item = io::Result<HandFrame>;

    fn next(&mut self) -> Option<io::Result<HandFrame>> {
        self.next_frame().transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    #[test]
    fn writes_one_line_per_message_and_reads_frames_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.jsonl");
        let mut w = CaptureWriter::create(&path).unwrap();
        w.write_message(r#"{"serviceVersion":"2.3.1","version":6}"#)
            .unwrap();
        w.write_message("{\"timestamp\":1000,\n\"hands\":[]}")
            .unwrap();
        w.write_message("not json").unwrap();
        w.write_message(r#"{"timestamp":2000,"hands":[]}"#).unwrap();
        assert_eq!(w.rejoined, 1);
        assert_eq!(w.finish().unwrap(), 4);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 4);
        assert_eq!(
            text.lines().nth(3),
            Some(r#"{"timestamp":2000,"hands":[]}"#)
        );
        let mut r = CaptureReader::open(&path, SceneMapping::default()).unwrap();
        let times: Vec<f64> = r.by_ref().map(|f| f.unwrap().t).collect();
        assert_eq!(times, vec![0.001, 0.002]);
        assert_eq!(r.stats().invalid.load(Ordering::Relaxed), 1);
        assert_eq!(r.stats().info.load(Ordering::Relaxed), 1);
    }

    #[test]
    fn a_palm_beyond_the_scene_bounds_is_an_error_at_its_line() {
        let hand = |x: &str| {
            format!(
                r#"{{"timestamp":1000,"hands":[{{"id":1,"type":"left","palmPosition":[{x},0,0],"palmNormal":[0,-1,0],"direction":[0,0,-1],"grabStrength":0,"pinchStrength":0}}]}}"#
            )
        };
        let text = format!("{}\n\n{}\n", hand("9999000"), hand("1e12"));
        let mut r = CaptureReader::from_reader(
            Box::new(io::Cursor::new(text.into_bytes())),
            Path::new("far.jsonl"),
            SceneMapping::default(),
        );
        assert!(r.next_frame().unwrap().is_some());
        let e = r.next_frame().unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("beyond ±10 000 m"), "{e}");
        assert_eq!(r.line() + 1, 3);
    }
}
