//! Leap Motion / Ultraleap tracking service client: protocol v6 JSON parsing into core
//! `HandFrame`s, and a WebSocket reader on its own named thread that reconnects with backoff
//! and delivers through a non-blocking bounded queue. Must not touch: filters, recording,
//! files (capture is done by the caller from the raw messages).

use std::io::ErrorKind;
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use glam::Vec3;
use serde::Deserialize;
use serde_json::Value;
use tungstenite::Message;

use super::channel::{self, Receiver, Sender};
use crate::core::hand::{palm_rotation, HandFrame, HandSample, Handedness, SceneMapping};

/// The tracking service's address when none is given.
pub const DEFAULT_URL: &str = "ws://127.0.0.1:6437/v6.json";
/// The message that asks the service to stream to us although our window may lack focus.
pub const FOCUSED_MESSAGE: &str = r#"{"focused":true}"#;

// ---------------------------------------------------------------------------------------------
// Messages

/// What one service message was.
#[derive(Clone, Debug, PartialEq)]
pub enum LeapMessage {
    /// A tracking frame: its hands (only the well-formed ones).
    Tracking(HandFrame),
    /// Anything else the service says: the version greeting, device events…
    Info(ServiceInfo),
}

/// The non-tracking part of a service message.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ServiceInfo {
    /// `serviceVersion` of the greeting, e.g. `2.3.1+33747`.
    pub service_version: Option<String>,
    /// Protocol `version` of the greeting (6 for v6.json).
    pub version: Option<i64>,
    /// `event.type` of an event message.
    pub event: Option<String>,
}

/// A hand that was skipped because a field is missing or unusable.
#[derive(Clone, Debug, PartialEq)]
pub struct HandProblem {
    /// Index in the message's `hands` array.
    pub index: usize,
    pub field: &'static str,
    pub problem: &'static str,
}

/// One parsed message and the hands it had to skip.
#[derive(Clone, Debug, PartialEq)]
pub struct Parsed {
    pub message: LeapMessage,
    pub skipped: Vec<HandProblem>,
}

/// Why a message could not be used at all.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParseError {
    #[error("not valid JSON: {0}")]
    Json(String),
    #[error("field `{field}`: {problem}")]
    Field {
        field: &'static str,
        problem: &'static str,
    },
}

#[derive(Deserialize)]
struct RawMessage {
    timestamp: Option<Value>,
    hands: Option<Value>,
    #[serde(rename = "serviceVersion")]
    service_version: Option<Value>,
    version: Option<Value>,
    event: Option<Value>,
}

/// Parses one service message (protocol v6). Unknown fields are ignored; hands with missing
/// or unusable fields are skipped and listed; every hand's position is mapped to the scene
/// with `mapping`.
pub fn parse_message(text: &str, mapping: &SceneMapping) -> Result<Parsed, ParseError> {
    let raw: RawMessage =
        serde_json::from_str(text).map_err(|e| ParseError::Json(e.to_string()))?;
    let Some(hands) = raw.hands else {
        if raw.timestamp.is_some() {
            return Err(ParseError::Field {
                field: "hands",
                problem: "missing from a tracking frame",
            });
        }
        let info = ServiceInfo {
            service_version: raw.service_version.map(|v| match v {
                Value::String(s) => s,
                other => other.to_string(),
            }),
            version: raw.version.as_ref().and_then(Value::as_i64),
            event: raw
                .event
                .as_ref()
                .and_then(|e| e.get("type"))
                .and_then(Value::as_str)
                .map(str::to_owned),
        };
        return Ok(Parsed {
            message: LeapMessage::Info(info),
            skipped: Vec::new(),
        });
    };
    let Some(ts) = raw.timestamp else {
        return Err(ParseError::Field {
            field: "timestamp",
            problem: "missing from a tracking frame",
        });
    };
    let t = match ts.as_f64() {
        Some(us) if us.is_finite() && us >= 0.0 => us * 1e-6,
        _ => {
            return Err(ParseError::Field {
                field: "timestamp",
                problem: "not a non-negative number",
            })
        }
    };
    let Value::Array(hands) = hands else {
        return Err(ParseError::Field {
            field: "hands",
            problem: "not an array",
        });
    };
    let mut frame = HandFrame {
        t,
        hands: Vec::with_capacity(hands.len()),
    };
    let mut skipped = Vec::new();
    for (index, h) in hands.iter().enumerate() {
        match parse_hand(h, t, mapping) {
            Ok(s) => frame.hands.push(s),
            Err((field, problem)) => skipped.push(HandProblem {
                index,
                field,
                problem,
            }),
        }
    }
    Ok(Parsed {
        message: LeapMessage::Tracking(frame),
        skipped,
    })
}

type FieldProblem = (&'static str, &'static str);

fn parse_hand(h: &Value, t: f64, mapping: &SceneMapping) -> Result<HandSample, FieldProblem> {
    let id = match h.get("id") {
        Some(v) => v
            .as_i64()
            .or_else(|| {
                v.as_f64()
                    .filter(|f| f.fract() == 0.0 && f.abs() < 9.0e15)
                    .map(|f| f as i64)
            })
            .ok_or(("id", "not an integer"))?,
        None => return Err(("id", "missing")),
    };
    let handedness = match h.get("type").map(Value::as_str) {
        Some(Some(name)) => {
            Handedness::from_name(name).ok_or(("type", "neither left nor right"))?
        }
        Some(None) => return Err(("type", "not a string")),
        None => return Err(("type", "missing")),
    };
    let palm = vec3(h, "palmPosition")?;
    let normal = vec3(h, "palmNormal")?;
    let direction = vec3(h, "direction")?;
    let rot =
        palm_rotation(normal, direction).ok_or(("palmNormal", "zero or parallel to direction"))?;
    let grab = unit(h, "grabStrength")?;
    let pinch = unit(h, "pinchStrength")?;
    Ok(HandSample {
        t,
        id,
        handedness,
        palm_source: palm,
        palm_scene: mapping.to_scene(palm),
        rot,
        grab,
        pinch,
    })
}

fn vec3(h: &Value, field: &'static str) -> Result<Vec3, FieldProblem> {
    let arr = h
        .get(field)
        .ok_or((field, "missing"))?
        .as_array()
        .ok_or((field, "not an array"))?;
    if arr.len() != 3 {
        return Err((field, "not three numbers"));
    }
    let mut out = [0.0f32; 3];
    for (o, v) in out.iter_mut().zip(arr) {
        let f = v.as_f64().ok_or((field, "not three numbers"))? as f32;
        if !f.is_finite() {
            return Err((field, "not finite"));
        }
        *o = f;
    }
    Ok(Vec3::from_array(out))
}

fn unit(h: &Value, field: &'static str) -> Result<f32, FieldProblem> {
    let f = h
        .get(field)
        .ok_or((field, "missing"))?
        .as_f64()
        .ok_or((field, "not a number"))?;
    if !f.is_finite() {
        return Err((field, "not finite"));
    }
    Ok((f as f32).clamp(0.0, 1.0))
}

/// Counts of what a stream held (shared between the reader thread and its owner).
#[derive(Debug, Default)]
pub struct LeapStats {
    /// Messages received (every kind).
    pub messages: AtomicU64,
    /// Tracking frames delivered.
    pub frames: AtomicU64,
    /// Greetings, events and other non-tracking messages.
    pub info: AtomicU64,
    /// Messages that were not JSON, or lacked a frame's `timestamp`/`hands`.
    pub invalid: AtomicU64,
    /// Hands skipped for a missing or unusable field.
    pub bad_hands: AtomicU64,
    /// Frames with more than two hands.
    pub crowded_frames: AtomicU64,
    /// Successful connections.
    pub connections: AtomicU64,
}

/// A plain copy of [`LeapStats`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StatsSnapshot {
    pub messages: u64,
    pub frames: u64,
    pub info: u64,
    pub invalid: u64,
    pub bad_hands: u64,
    pub crowded_frames: u64,
    pub connections: u64,
}

/// Log the first few problems of each kind at `warn`, the rest at `debug`.
const LOUD_PROBLEMS: u64 = 5;

impl LeapStats {
    pub fn snapshot(&self) -> StatsSnapshot {
        let l = |a: &AtomicU64| a.load(Ordering::Relaxed);
        StatsSnapshot {
            messages: l(&self.messages),
            frames: l(&self.frames),
            info: l(&self.info),
            invalid: l(&self.invalid),
            bad_hands: l(&self.bad_hands),
            crowded_frames: l(&self.crowded_frames),
            connections: l(&self.connections),
        }
    }

    /// Parses `text`, counts what it was and logs problems; `where_` names the message
    /// (a URL and message number, or a file and line) in the log.
    pub fn parse_counted(
        &self,
        text: &str,
        mapping: &SceneMapping,
        where_: &dyn Fn() -> String,
    ) -> Option<LeapMessage> {
        self.messages.fetch_add(1, Ordering::Relaxed);
        match parse_message(text, mapping) {
            Ok(parsed) => {
                for p in &parsed.skipped {
                    let n = self.bad_hands.fetch_add(1, Ordering::Relaxed);
                    if n < LOUD_PROBLEMS {
                        tracing::warn!(
                            "{}: hand {} skipped: `{}` {}",
                            where_(),
                            p.index,
                            p.field,
                            p.problem
                        );
                    } else {
                        tracing::debug!(
                            "{}: hand {} skipped: `{}` {}",
                            where_(),
                            p.index,
                            p.field,
                            p.problem
                        );
                    }
                }
                match &parsed.message {
                    LeapMessage::Tracking(f) => {
                        self.frames.fetch_add(1, Ordering::Relaxed);
                        if f.hands.len() + parsed.skipped.len() > 2 {
                            self.crowded_frames.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    LeapMessage::Info(info) => {
                        self.info.fetch_add(1, Ordering::Relaxed);
                        tracing::debug!("{}: service message {info:?}", where_());
                    }
                }
                Some(parsed.message)
            }
            Err(e) => {
                let n = self.invalid.fetch_add(1, Ordering::Relaxed);
                if n < LOUD_PROBLEMS {
                    tracing::warn!("{}: message skipped: {e}", where_());
                } else {
                    tracing::debug!("{}: message skipped: {e}", where_());
                }
                None
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Addresses

/// A `ws://` address of the tracking service.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LeapUrl {
    /// The whole URL, as used in the handshake.
    pub url: String,
    pub host: String,
    pub port: u16,
    /// Given by the user: any host is allowed. Otherwise only loopback addresses are used.
    pub explicit: bool,
}

impl LeapUrl {
    /// [`DEFAULT_URL`], loopback only.
    pub fn default_local() -> LeapUrl {
        LeapUrl {
            url: DEFAULT_URL.to_owned(),
            host: "127.0.0.1".to_owned(),
            port: 6437,
            explicit: false,
        }
    }

    /// Parses a URL the user gave: `ws://HOST[:PORT][/PATH]` (port 6437 and path `/v6.json`
    /// when left out; IPv6 hosts in brackets).
    pub fn parse_explicit(url: &str) -> Result<LeapUrl, String> {
        let rest = if let Some(r) = url.strip_prefix("ws://") {
            r
        } else if url.starts_with("wss://") {
            return Err(format!("{url}: wss:// is not supported; use ws://"));
        } else {
            return Err(format!("{url}: a leap URL starts with ws://"));
        };
        let (authority, path) = match rest.find('/') {
            Some(i) => (&rest[..i], &rest[i..]),
            None => (rest, "/v6.json"),
        };
        if authority.contains('@') {
            return Err(format!("{url}: user names are not supported"));
        }
        let (host, port) = if let Some(v6) = authority.strip_prefix('[') {
            let end = v6
                .find(']')
                .ok_or_else(|| format!("{url}: missing `]` after an IPv6 host"))?;
            let after = &v6[end + 1..];
            let port = match after.strip_prefix(':') {
                Some(p) => Some(p),
                None if after.is_empty() => None,
                None => return Err(format!("{url}: unexpected `{after}` after the host")),
            };
            (&v6[..end], port)
        } else {
            match authority.rsplit_once(':') {
                Some((h, p)) => (h, Some(p)),
                None => (authority, None),
            }
        };
        if host.is_empty() {
            return Err(format!("{url}: no host"));
        }
        let port = match port {
            Some(p) => p
                .parse::<u16>()
                .map_err(|_| format!("{url}: `{p}` is not a port number"))?,
            None => 6437,
        };
        let bracketed = if host.contains(':') {
            format!("[{host}]")
        } else {
            host.to_owned()
        };
        Ok(LeapUrl {
            url: format!("ws://{bracketed}:{port}{path}"),
            host: host.to_owned(),
            port,
            explicit: true,
        })
    }

    /// The socket addresses to try. Without an explicit URL only loopback ones.
    pub fn resolve(&self) -> Result<Vec<SocketAddr>, String> {
        let addrs: Vec<SocketAddr> = (self.host.as_str(), self.port)
            .to_socket_addrs()
            .map_err(|e| format!("{}: cannot resolve host: {e}", self.url))?
            .filter(|a| self.explicit || a.ip().is_loopback())
            .collect();
        if addrs.is_empty() {
            return Err(format!(
                "{}: no loopback address (give the URL explicitly to use another host)",
                self.url
            ));
        }
        Ok(addrs)
    }
}

// ---------------------------------------------------------------------------------------------
// Connection

type Socket = tungstenite::WebSocket<TcpStream>;

/// Connects and performs the WebSocket handshake within about `timeout`, then sends
/// [`FOCUSED_MESSAGE`].
pub fn connect(url: &LeapUrl, timeout: Duration) -> Result<Socket, String> {
    let mut last = String::from("no address");
    for addr in url.resolve()? {
        let stream = match TcpStream::connect_timeout(&addr, timeout) {
            Ok(s) => s,
            Err(e) => {
                last = format!("{addr}: {e}");
                continue;
            }
        };
        let _ = stream.set_nodelay(true);
        stream
            .set_read_timeout(Some(timeout))
            .map_err(|e| e.to_string())?;
        stream
            .set_write_timeout(Some(timeout))
            .map_err(|e| e.to_string())?;
        let mut ws = match tungstenite::client(url.url.as_str(), stream) {
            Ok((ws, _response)) => ws,
            Err(tungstenite::HandshakeError::Interrupted(_)) => {
                last = format!("{addr}: handshake timed out");
                continue;
            }
            Err(tungstenite::HandshakeError::Failure(e)) => {
                last = format!("{addr}: handshake failed: {e}");
                continue;
            }
        };
        if let Err(e) = ws.send(Message::text(FOCUSED_MESSAGE)) {
            last = format!("{addr}: {e}");
            continue;
        }
        return Ok(ws);
    }
    Err(last)
}

/// Connects once and waits up to `timeout` for the service's first message, returned as
/// text (its version greeting). For `airpuppet devices` and `--source auto`.
pub fn probe(url: &LeapUrl, timeout: Duration) -> Result<Option<String>, String> {
    let mut ws = connect(url, timeout)?;
    let deadline = Instant::now() + timeout;
    let _ = ws
        .get_ref()
        .set_read_timeout(Some(Duration::from_millis(50)));
    while Instant::now() < deadline {
        match ws.read() {
            Ok(Message::Text(t)) => return Ok(Some(t.as_str().to_owned())),
            Ok(Message::Binary(b)) => return Ok(Some(String::from_utf8_lossy(&b).into_owned())),
            Ok(_) => {}
            Err(tungstenite::Error::Io(e)) if is_timeout(&e) => {}
            Err(_) => break,
        }
    }
    let _ = ws.close(None);
    Ok(None)
}

fn is_timeout(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut)
}

/// The link to the service as the caller sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkState {
    /// Not connected yet (the service may not be running).
    Connecting = 0,
    /// Connected; frames arrive as the service sends them.
    Streaming = 1,
    /// The connection was lost; reconnecting with backoff.
    Lost = 2,
}

impl LinkState {
    fn from_u8(v: u8) -> LinkState {
        match v {
            1 => LinkState::Streaming,
            2 => LinkState::Lost,
            _ => LinkState::Connecting,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            LinkState::Connecting => "connecting",
            LinkState::Streaming => "streaming",
            LinkState::Lost => "lost",
        }
    }
}

/// How the client connects and delivers.
#[derive(Clone, Debug)]
pub struct LeapConfig {
    pub url: LeapUrl,
    pub mapping: SceneMapping,
    /// Queue length (messages); the oldest is dropped when the consumer falls behind.
    pub capacity: usize,
    /// Deliver every message with its raw text (for capture), not only tracking frames.
    pub keep_raw: bool,
    /// First wait before reconnecting; doubles up to `backoff_max`.
    pub backoff_min: Duration,
    pub backoff_max: Duration,
}

impl Default for LeapConfig {
    fn default() -> LeapConfig {
        LeapConfig {
            url: LeapUrl::default_local(),
            mapping: SceneMapping::default(),
            capacity: 256,
            keep_raw: false,
            backoff_min: Duration::from_millis(100),
            backoff_max: Duration::from_secs(2),
        }
    }
}

/// One delivered message.
#[derive(Clone, Debug)]
pub struct Received {
    /// The message exactly as received (only with `keep_raw`).
    pub raw: Option<String>,
    /// The tracking frame it held, if it was one.
    pub frame: Option<HandFrame>,
}

/// A running client: a thread named `leap-ws` that owns the socket. Dropping it stops and
/// joins the thread (within about a second: the connect and handshake timeout).
pub struct LeapClient {
    rx: Receiver<Received>,
    stats: Arc<LeapStats>,
    state: Arc<AtomicU8>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    url: String,
}

/// How long a blocked read waits before the thread checks for a stop request.
const POLL: Duration = Duration::from_millis(50);

impl LeapClient {
    /// Starts the thread; it keeps trying to connect until dropped.
    pub fn start(config: LeapConfig) -> std::io::Result<LeapClient> {
        let (tx, rx) = channel::bounded(config.capacity);
        let stats = Arc::new(LeapStats::default());
        let state = Arc::new(AtomicU8::new(LinkState::Connecting as u8));
        let stop = Arc::new(AtomicBool::new(false));
        let url = config.url.url.clone();
        let worker = Worker {
            config,
            tx,
            stats: stats.clone(),
            state: state.clone(),
            stop: stop.clone(),
        };
        let thread = std::thread::Builder::new()
            .name("leap-ws".into())
            .spawn(move || worker.run())?;
        Ok(LeapClient {
            rx,
            stats,
            state,
            stop,
            thread: Some(thread),
            url,
        })
    }

    pub fn state(&self) -> LinkState {
        LinkState::from_u8(self.state.load(Ordering::Acquire))
    }

    pub fn url(&self) -> &str {
        &self.url
    }

    pub fn stats(&self) -> StatsSnapshot {
        self.stats.snapshot()
    }

    /// Messages dropped because the consumer fell behind.
    pub fn dropped(&self) -> u64 {
        self.rx.dropped()
    }

    /// Every message received since the last call; never waits.
    pub fn drain_into(&self, out: &mut Vec<Received>) {
        self.rx.drain_into(out);
    }

    /// The tracking frames received since the last call; never waits.
    pub fn drain_frames_into(&self, out: &mut Vec<HandFrame>) {
        self.rx.drain_map_into(out, |r| r.frame);
    }

    /// The next message, waiting at most `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Received> {
        self.rx.recv_timeout(timeout)
    }
}

impl Drop for LeapClient {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Worker {
    config: LeapConfig,
    tx: Sender<Received>,
    stats: Arc<LeapStats>,
    state: Arc<AtomicU8>,
    stop: Arc<AtomicBool>,
}

impl Worker {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Acquire)
    }

    fn run(self) {
        let mut backoff = self.config.backoff_min;
        let mut message_no = 0u64;
        while !self.stopped() {
            match connect(&self.config.url, Duration::from_secs(1)) {
                Ok(mut ws) => {
                    self.stats.connections.fetch_add(1, Ordering::Relaxed);
                    self.state
                        .store(LinkState::Streaming as u8, Ordering::Release);
                    tracing::info!("{}: connected", self.config.url.url);
                    backoff = self.config.backoff_min;
                    let why = self.stream(&mut ws, &mut message_no);
                    let _ = ws.close(None);
                    let _ = ws.flush();
                    if self.stopped() {
                        break;
                    }
                    tracing::warn!(
                        "{}: connection lost ({why}); reconnecting",
                        self.config.url.url
                    );
                    self.state.store(LinkState::Lost as u8, Ordering::Release);
                }
                Err(e) => tracing::debug!("{}: not reachable: {e}", self.config.url.url),
            }
            let until = Instant::now() + backoff;
            while !self.stopped() && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(10).min(backoff));
            }
            backoff = (backoff * 2).min(self.config.backoff_max);
        }
    }

    /// Reads until the connection ends or a stop is requested; returns why it ended.
    fn stream(&self, ws: &mut Socket, message_no: &mut u64) -> String {
        if let Err(e) = ws.get_ref().set_read_timeout(Some(POLL)) {
            return e.to_string();
        }
        while !self.stopped() {
            let text = match ws.read() {
                Ok(Message::Text(t)) => t.as_str().to_owned(),
                Ok(Message::Binary(b)) => String::from_utf8_lossy(&b).into_owned(),
                Ok(Message::Close(_)) => return "closed by the service".into(),
                Ok(_) => continue,
                Err(tungstenite::Error::Io(e)) if is_timeout(&e) => continue,
                Err(e) => return e.to_string(),
            };
            *message_no += 1;
            let n = *message_no;
            let where_ = || format!("{} message {n}", self.config.url.url);
            let parsed = self
                .stats
                .parse_counted(&text, &self.config.mapping, &where_);
            let frame = match parsed {
                Some(LeapMessage::Tracking(f)) => Some(f),
                _ => None,
            };
            if self.config.keep_raw {
                self.tx.push(Received {
                    raw: Some(text),
                    frame,
                });
            } else if frame.is_some() {
                self.tx.push(Received { raw: None, frame });
            }
        }
        "stopped".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: &str = r#"{"currentFrameRate":110.5,"id":42,"timestamp":1500000,"gestures":[],
        "hands":[{"id":7,"type":"right","palmPosition":[10.0,200.0,-30.0],"palmNormal":[0,-1,0],
        "direction":[0,0,-1],"grabStrength":0.25,"pinchStrength":1.5,"confidence":0.9,"extra":{"a":1}}],
        "pointables":[{"id":70,"tipPosition":[1,2,3]}],"interactionBox":{"center":[0,200,0]}}"#;

    #[test]
    fn parses_a_v6_frame_and_ignores_unknown_fields() {
        let p = parse_message(FRAME, &SceneMapping::default()).unwrap();
        assert!(p.skipped.is_empty());
        let LeapMessage::Tracking(f) = p.message else {
            panic!("not a frame")
        };
        assert_eq!(f.t, 1.5);
        assert_eq!(f.hands.len(), 1);
        let h = f.hands[0];
        assert_eq!((h.id, h.handedness, h.t), (7, Handedness::Right, 1.5));
        assert_eq!(h.palm_source, Vec3::new(10.0, 200.0, -30.0));
        assert_eq!(
            h.palm_scene,
            SceneMapping::default().to_scene(h.palm_source)
        );
        assert_eq!((h.grab, h.pinch), (0.25, 1.0));
    }

    #[test]
    fn greetings_and_events_are_info() {
        let p = parse_message(
            r#"{"serviceVersion":"2.3.1+33747","version":6}"#,
            &SceneMapping::default(),
        )
        .unwrap();
        assert_eq!(
            p.message,
            LeapMessage::Info(ServiceInfo {
                service_version: Some("2.3.1+33747".into()),
                version: Some(6),
                event: None
            })
        );
        let p = parse_message(
            r#"{"event":{"state":{"attached":true},"type":"deviceEvent"}}"#,
            &SceneMapping::default(),
        )
        .unwrap();
        let LeapMessage::Info(i) = p.message else {
            panic!()
        };
        assert_eq!(i.event.as_deref(), Some("deviceEvent"));
    }

    #[test]
    fn broken_messages_are_errors_and_broken_hands_are_skipped() {
        let m = SceneMapping::default();
        for bad in [
            "",
            "{",
            r#"{"timestamp":1,"hands":[{"id":1"#,
            "[1,2]",
            "null",
            "\u{0}",
            r#"{"timestamp":1}"#,
            r#"{"hands":[]}"#,
            r#"{"timestamp":-5,"hands":[]}"#,
            r#"{"timestamp":"x","hands":[]}"#,
            r#"{"timestamp":1,"hands":{}}"#,
        ] {
            assert!(parse_message(bad, &m).is_err(), "{bad:?}");
        }
        let hand = |extra: &str| {
            format!(
                r#"{{"id":1,"type":"left","palmPosition":[1,2,3],"palmNormal":[0,-1,0],"direction":[0,0,-1],"grabStrength":0,"pinchStrength":0{extra}}}"#
            )
        };
        let good = hand("");
        let no_pos = good.replace(r#""palmPosition":[1,2,3],"#, "");
        let short = good.replace("[1,2,3]", "[1,2]");
        let text = good.replace("[1,2,3]", r#"[1,"2",3]"#);
        let parallel = good.replace("[0,-1,0]", "[0,0,1]");
        let side = good.replace("left", "middle");
        let msg = format!(
            r#"{{"timestamp":5,"hands":[{good},{no_pos},{short},{text},{parallel},{side},{good},3]}}"#
        );
        let p = parse_message(&msg, &m).unwrap();
        let LeapMessage::Tracking(f) = &p.message else {
            panic!()
        };
        assert_eq!(f.hands.len(), 2, "the two well-formed hands of eight");
        let fields: Vec<_> = p.skipped.iter().map(|s| (s.index, s.field)).collect();
        assert_eq!(
            fields,
            vec![
                (1, "palmPosition"),
                (2, "palmPosition"),
                (3, "palmPosition"),
                (4, "palmNormal"),
                (5, "type"),
                (7, "id")
            ]
        );
    }

    #[test]
    fn urls_parse_with_defaults_and_reject_other_schemes() {
        let u = LeapUrl::parse_explicit("ws://127.0.0.1:7000/v6.json").unwrap();
        assert_eq!(
            (u.host.as_str(), u.port, u.explicit),
            ("127.0.0.1", 7000, true)
        );
        let u = LeapUrl::parse_explicit("ws://localhost").unwrap();
        assert_eq!(u.url, "ws://localhost:6437/v6.json");
        let u = LeapUrl::parse_explicit("ws://[::1]:9/x").unwrap();
        assert_eq!(
            (u.host.as_str(), u.port, u.url.as_str()),
            ("::1", 9, "ws://[::1]:9/x")
        );
        for bad in [
            "http://x",
            "wss://x",
            "ws://",
            "ws://:80",
            "ws://a:b",
            "ws://a:99999",
            "ws://u@h",
            "ws://[::1",
        ] {
            assert!(LeapUrl::parse_explicit(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn implicit_urls_only_use_loopback_addresses() {
        let mut u = LeapUrl::parse_explicit("ws://192.0.2.1:6437/v6.json").unwrap();
        assert_eq!(u.resolve().unwrap().len(), 1);
        u.explicit = false;
        assert!(u.resolve().unwrap_err().contains("loopback"));
        assert!(LeapUrl::default_local()
            .resolve()
            .unwrap()
            .iter()
            .all(|a| a.ip().is_loopback()));
    }
}
