//! `--source SPEC`: parsing the spec, and opening the source it names (with `auto` taking the
//! first that answers: leap, spacemouse, then mouse). Must not touch: filters, recording,
//! windows (the mouse source's events come from the editor).

use std::path::PathBuf;
use std::time::Duration;

use super::leap::{self, LeapClient, LeapConfig, LeapUrl, LinkState};
use super::replay::{ReplayPlayer, ReplayState};
use super::spacemouse::{CursorSettings, SpaceMouse};
use crate::core::hand::{HandFrame, SceneMapping};

/// A parsed `--source` value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SourceSpec {
    Auto,
    Leap(LeapUrl),
    SpaceMouse,
    Mouse,
    Replay(PathBuf),
    OpenXr,
}

/// The accepted forms, for error messages.
pub const SPEC_FORMS: &str =
    "auto, leap, leap:ws://HOST:PORT/PATH, spacemouse, mouse, replay:FILE, openxr";

impl SourceSpec {
    pub fn parse(spec: &str) -> Result<SourceSpec, String> {
        match spec {
            "auto" => return Ok(SourceSpec::Auto),
            "leap" => return Ok(SourceSpec::Leap(LeapUrl::default_local())),
            "spacemouse" => return Ok(SourceSpec::SpaceMouse),
            "mouse" => return Ok(SourceSpec::Mouse),
            "openxr" => return Ok(SourceSpec::OpenXr),
            _ => {}
        }
        if let Some(url) = spec.strip_prefix("leap:") {
            return LeapUrl::parse_explicit(url)
                .map(SourceSpec::Leap)
                .map_err(|e| format!("--source {spec}: {e}"));
        }
        if let Some(file) = spec.strip_prefix("replay:") {
            if file.is_empty() {
                return Err(format!(
                    "--source {spec}: replay needs a file, as in replay:take.jsonl"
                ));
            }
            return Ok(SourceSpec::Replay(PathBuf::from(file)));
        }
        Err(format!("--source `{spec}` is not one of: {SPEC_FORMS}"))
    }

    /// The spec as written on the command line.
    pub fn describe(&self) -> String {
        match self {
            SourceSpec::Auto => "auto".into(),
            SourceSpec::Leap(u) => format!("leap:{}", u.url),
            SourceSpec::SpaceMouse => "spacemouse".into(),
            SourceSpec::Mouse => "mouse".into(),
            SourceSpec::Replay(p) => format!("replay:{}", p.display()),
            SourceSpec::OpenXr => "openxr".into(),
        }
    }
}

/// How a live source is doing, for the editor's status line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceState {
    Connecting,
    Streaming,
    Lost,
    /// A replay reached its end.
    Ended,
}

impl SourceState {
    pub fn name(self) -> &'static str {
        match self {
            SourceState::Connecting => "connecting",
            SourceState::Streaming => "streaming",
            SourceState::Lost => "lost",
            SourceState::Ended => "ended",
        }
    }
}

/// An opened source. Stream sources deliver frames from their own threads; `Mouse` has no
/// stream (the editor drives `input::mouse` from its window events).
pub enum LiveSource {
    Leap(LeapClient),
    SpaceMouse(SpaceMouse),
    Replay(ReplayPlayer),
    Mouse,
    /// Samples are handed to the editor by its owner (the VR session's hands): nothing to poll.
    OpenXr,
}

impl LiveSource {
    /// Opens `spec` for live use: replays play in real time. `openxr` only exists inside a
    /// VR session and is refused here.
    pub fn open(spec: &SourceSpec, mapping: SceneMapping) -> Result<LiveSource, String> {
        match spec {
            SourceSpec::Auto => Ok(open_auto(mapping)),
            SourceSpec::Leap(url) => {
                let config = LeapConfig {
                    url: url.clone(),
                    mapping,
                    ..LeapConfig::default()
                };
                LeapClient::start(config)
                    .map(LiveSource::Leap)
                    .map_err(|e| format!("cannot start the leap client: {e}"))
            }
            SourceSpec::SpaceMouse => SpaceMouse::open_first(CursorSettings::default(), mapping)
                .map(LiveSource::SpaceMouse),
            SourceSpec::Mouse => Ok(LiveSource::Mouse),
            SourceSpec::Replay(path) => ReplayPlayer::start(path, mapping, 1.0, 1024)
                .map(LiveSource::Replay)
                .map_err(|e| format!("{}: {e}", path.display())),
            SourceSpec::OpenXr => Err("--source openxr works only inside `airpuppet vr`".into()),
        }
    }

    /// Every frame that arrived since the last call, oldest first; never waits.
    pub fn poll(&mut self, out: &mut Vec<HandFrame>) {
        match self {
            LiveSource::Leap(c) => c.drain_frames_into(out),
            LiveSource::SpaceMouse(s) => s.drain_into(out),
            LiveSource::Replay(r) => r.drain_into(out),
            LiveSource::Mouse | LiveSource::OpenXr => {}
        }
    }

    pub fn state(&self) -> SourceState {
        match self {
            LiveSource::Leap(c) => match c.state() {
                LinkState::Connecting => SourceState::Connecting,
                LinkState::Streaming => SourceState::Streaming,
                LinkState::Lost => SourceState::Lost,
            },
            LiveSource::SpaceMouse(s) if s.is_alive() => SourceState::Streaming,
            LiveSource::SpaceMouse(_) => SourceState::Lost,
            LiveSource::Replay(r) => match r.state() {
                ReplayState::Playing => SourceState::Streaming,
                ReplayState::Ended => SourceState::Ended,
            },
            LiveSource::Mouse | LiveSource::OpenXr => SourceState::Streaming,
        }
    }

    /// What it is, for status lines.
    pub fn name(&self) -> String {
        match self {
            LiveSource::Leap(c) => format!("leap {}", c.url()),
            LiveSource::SpaceMouse(s) => format!("spacemouse {}", s.info.product),
            LiveSource::Replay(_) => "replay".into(),
            LiveSource::Mouse => "mouse".into(),
            LiveSource::OpenXr => "openxr".into(),
        }
    }
}

/// How long `auto` waits for the tracking service to answer.
pub const AUTO_PROBE_TIMEOUT: Duration = Duration::from_millis(300);

/// `auto`: the tracking service on loopback if it answers, else the first SpaceMouse, else
/// the mouse.
pub fn open_auto(mapping: SceneMapping) -> LiveSource {
    let url = LeapUrl::default_local();
    match leap::connect(&url, AUTO_PROBE_TIMEOUT) {
        Ok(ws) => {
            drop(ws);
            let config = LeapConfig {
                url,
                mapping,
                ..LeapConfig::default()
            };
            if let Ok(c) = LeapClient::start(config) {
                return LiveSource::Leap(c);
            }
        }
        Err(e) => tracing::info!("auto: no tracking service ({e})"),
    }
    match SpaceMouse::open_first(CursorSettings::default(), mapping) {
        Ok(s) => return LiveSource::SpaceMouse(s),
        Err(e) => tracing::info!("auto: no SpaceMouse ({e})"),
    }
    LiveSource::Mouse
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_form() {
        assert_eq!(SourceSpec::parse("auto"), Ok(SourceSpec::Auto));
        assert_eq!(
            SourceSpec::parse("leap"),
            Ok(SourceSpec::Leap(LeapUrl::default_local()))
        );
        let SourceSpec::Leap(u) = SourceSpec::parse("leap:ws://10.0.0.2:7000/v6.json").unwrap()
        else {
            panic!()
        };
        assert!(u.explicit);
        assert_eq!(u.port, 7000);
        assert_eq!(SourceSpec::parse("spacemouse"), Ok(SourceSpec::SpaceMouse));
        assert_eq!(SourceSpec::parse("mouse"), Ok(SourceSpec::Mouse));
        assert_eq!(SourceSpec::parse("openxr"), Ok(SourceSpec::OpenXr));
        assert_eq!(
            SourceSpec::parse("replay:a b.jsonl"),
            Ok(SourceSpec::Replay("a b.jsonl".into()))
        );
        for bad in ["", "Leap", "replay:", "leap:", "leap:http://x", "keyboard"] {
            assert!(SourceSpec::parse(bad).is_err(), "{bad}");
        }
        assert!(SourceSpec::parse("kinect")
            .unwrap_err()
            .contains("replay:FILE"));
    }
}
