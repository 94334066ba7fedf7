//! `replay:FILE`: plays a Leap capture on its own timestamps. Headless commands read the
//! frames as fast as possible ([`CaptureReader`]); the editor gets them in real time from a
//! thread named `replay`. Must not touch: sockets, filters, recording.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::capture::CaptureReader;
use super::channel::{self, Receiver};
use crate::core::hand::{HandFrame, SceneMapping};

/// Where a real-time replay is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayState {
    Playing = 0,
    /// Every frame has been delivered (or the file could not be read further).
    Ended = 1,
}

/// A capture played in real time: frame `i` is delivered when `(t_i - t_0) / speed` seconds
/// have passed since the start. Dropping it stops and joins the thread.
pub struct ReplayPlayer {
    rx: Receiver<HandFrame>,
    state: Arc<AtomicU8>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ReplayPlayer {
    /// Opens `path` (errors here are the file's) and starts playing at `speed` (1 = real time).
    pub fn start(
        path: &Path,
        mapping: SceneMapping,
        speed: f64,
        capacity: usize,
    ) -> std::io::Result<ReplayPlayer> {
        let mut reader = CaptureReader::open(path, mapping)?;
        let speed = if speed.is_finite() && speed > 0.0 {
            speed
        } else {
            1.0
        };
        let (tx, rx) = channel::bounded(capacity);
        let state = Arc::new(AtomicU8::new(ReplayState::Playing as u8));
        let stop = Arc::new(AtomicBool::new(false));
        let (state2, stop2) = (state.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("replay".into())
            .spawn(move || {
                let start = Instant::now();
                let mut t0 = None;
                while !stop2.load(Ordering::Acquire) {
                    let frame = match reader.next_frame() {
                        Ok(Some(f)) => f,
                        Ok(None) => break,
                        Err(e) => {
                            tracing::warn!(
                                "{} line {}: {e}",
                                reader.path().display(),
                                reader.line() + 1
                            );
                            break;
                        }
                    };
                    let t0 = *t0.get_or_insert(frame.t);
                    let due =
                        start + Duration::from_secs_f64(((frame.t - t0) / speed).clamp(0.0, 1.0e9));
                    loop {
                        let now = Instant::now();
                        if now >= due || stop2.load(Ordering::Acquire) {
                            break;
                        }
                        std::thread::sleep((due - now).min(Duration::from_millis(20)));
                    }
                    tx.push(frame);
                }
                state2.store(ReplayState::Ended as u8, Ordering::Release);
            })?;
        Ok(ReplayPlayer {
            rx,
            state,
            stop,
            thread: Some(thread),
        })
    }

    pub fn state(&self) -> ReplayState {
        if self.state.load(Ordering::Acquire) == ReplayState::Ended as u8 {
            ReplayState::Ended
        } else {
            ReplayState::Playing
        }
    }

    /// Every frame due since the last call; never waits.
    pub fn drain_into(&self, out: &mut Vec<HandFrame>) {
        self.rx.drain_into(out);
    }

    /// Frames dropped because the consumer fell behind.
    pub fn dropped(&self) -> u64 {
        self.rx.dropped()
    }
}

impl Drop for ReplayPlayer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
