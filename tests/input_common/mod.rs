//! Test helpers: a real WebSocket tracking service on loopback, protocol v6 frames and
//! captures, and the real binary's input commands (`record`, `stream filter`) run on them.
#![allow(dead_code)]

use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::process::{Command, Output};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use tungstenite::Message;

/// A v6 tracking frame at `us` microseconds with one right hand at x = `x` mm.
pub fn frame(us: u64, x: f64) -> String {
    format!(
        concat!(
            r#"{{"currentFrameRate":120.0,"id":{},"timestamp":{},"devices":[],"gestures":[],"#,
            r#""hands":[{{"id":3,"type":"right","palmPosition":[{:.3},250.0,-10.0],"palmNormal":[0.0,-1.0,0.0],"#,
            r#""direction":[0.0,0.0,-1.0],"grabStrength":0.0,"pinchStrength":0.1,"confidence":1.0,"timeVisible":1.5}}],"#,
            r#""pointables":[],"interactionBox":{{"center":[0,200,0],"size":[235,235,147]}}}}"#
        ),
        us / 8333,
        us,
        x
    )
}

/// The greeting the service sends first.
pub const GREETING: &str = r#"{"serviceVersion":"2.3.1+33747","version":6}"#;

/// Messages a test sends that are not usable tracking frames.
pub const MALFORMED: [&str; 4] = [
    r#"{"timestamp":123,"hands":[{"id":3,"type":"ri"#,
    "this is not json",
    r#"{"hands":[]}"#,
    r#"{"timestamp":"soon","hands":[]}"#,
];

/// What the service saw from one connection.
#[derive(Debug)]
pub struct Seen {
    pub first_message: Option<String>,
}

/// How a connection of the test service ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Drop the TCP connection without a WebSocket close (the service died).
    Drop,
    /// A proper close handshake.
    Close,
    /// Keep the connection open until the client goes away.
    Hold,
}

/// Serves one connection per script entry, in order, on `listener`: waits for the client's
/// first message, sends the entry's messages, then ends the connection as told. Reports each
/// connection's first client message on the returned channel.
pub fn serve(
    listener: TcpListener,
    script: Vec<(Vec<String>, End)>,
) -> (JoinHandle<()>, mpsc::Receiver<Seen>) {
    let (tx, rx) = mpsc::channel();
    let h = std::thread::Builder::new()
        .name("test-leap-service".into())
        .spawn(move || {
            for (messages, end) in script {
                let Ok((stream, _)) = listener.accept() else {
                    return;
                };
                serve_one(stream, &messages, end, &tx);
            }
        })
        .unwrap();
    (h, rx)
}

fn serve_one(stream: TcpStream, messages: &[String], end: End, tx: &mpsc::Sender<Seen>) {
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut ws = tungstenite::accept(stream).unwrap();
    let first = match ws.read() {
        Ok(Message::Text(t)) => Some(t.as_str().to_owned()),
        _ => None,
    };
    let _ = tx.send(Seen {
        first_message: first,
    });
    for m in messages {
        ws.send(Message::text(m.clone())).unwrap();
    }
    ws.flush().unwrap();
    match end {
        End::Drop => drop(ws),
        End::Close => {
            let _ = ws.close(None);
            // Let the close handshake finish.
            while ws.read().is_ok() {}
        }
        End::Hold => while ws.read().is_ok() {},
    }
}

/// A listener on a free loopback port.
pub fn listener() -> (TcpListener, u16) {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    (l, port)
}

/// `n` frames from `start_us`, 120 Hz, x moving 1 mm per frame from `x0`.
pub fn frames(start_us: u64, n: usize, x0: f64) -> Vec<String> {
    (0..n)
        .map(|i| frame(start_us + i as u64 * 8333, x0 + i as f64))
        .collect()
}

/// `good` with the malformed messages and a greeting mixed in.
pub fn with_noise(good: &[String]) -> Vec<String> {
    let mut out = vec![GREETING.to_owned()];
    for (i, g) in good.iter().enumerate() {
        out.push(g.clone());
        if i % 5 == 2 {
            out.push(MALFORMED[(i / 5) % MALFORMED.len()].to_owned());
        }
    }
    out
}

/// One hand of a frame written by [`write_hands_capture`]: what a Leap v6 frame says of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapturedHand {
    /// The service's id: a hand lost and found again comes back under a new id.
    pub id: i64,
    pub side: airpuppet::core::hand::Handedness,
    /// `palmPosition`, mm in Leap space (origin on the device, +Y up, +Z towards the user).
    pub palm: [f64; 3],
    /// `palmNormal` and `direction` (unit vectors); by default a flat hand, fingers away.
    pub normal: [f64; 3],
    pub direction: [f64; 3],
    pub grab: f64,
    pub pinch: f64,
}

impl CapturedHand {
    /// A flat, open hand of `side` with id `id` at `palm` (mm).
    pub fn new(id: i64, side: airpuppet::core::hand::Handedness, palm: [f64; 3]) -> CapturedHand {
        CapturedHand {
            id,
            side,
            palm,
            normal: [0.0, -1.0, 0.0],
            direction: [0.0, 0.0, -1.0],
            grab: 0.0,
            pinch: 0.0,
        }
    }

    pub fn right(id: i64, palm: [f64; 3]) -> CapturedHand {
        CapturedHand::new(id, airpuppet::core::hand::Handedness::Right, palm)
    }

    pub fn left(id: i64, palm: [f64; 3]) -> CapturedHand {
        CapturedHand::new(id, airpuppet::core::hand::Handedness::Left, palm)
    }
}

/// A v6 tracking frame at `t` seconds of the service's clock holding `hands` (none: the
/// hands left the view; the service keeps sending frames), with the fields a real service
/// sends around them.
pub fn hands_frame(t: f64, hands: &[CapturedHand]) -> String {
    let v = |a: [f64; 3]| format!("[{:.4},{:.4},{:.4}]", a[0], a[1], a[2]);
    let hands: Vec<String> = hands
        .iter()
        .map(|h| {
            format!(
                concat!(
                    r#"{{"id":{},"type":"{}","palmPosition":{},"palmNormal":{},"direction":{},"#,
                    r#""palmVelocity":[0.0,0.0,0.0],"grabStrength":{},"pinchStrength":{},"confidence":1.0,"timeVisible":0.5}}"#
                ),
                h.id,
                h.side.name(),
                v(h.palm),
                v(h.normal),
                v(h.direction),
                h.grab,
                h.pinch
            )
        })
        .collect();
    let us = (t * 1e6).round() as u64;
    format!(
        concat!(
            r#"{{"currentFrameRate":110.0,"id":{},"timestamp":{},"devices":[],"gestures":[],"#,
            r#""hands":[{}],"pointables":[],"interactionBox":{{"center":[0,200,0],"size":[235,235,147]}}}}"#
        ),
        us / 8333,
        us,
        hands.join(",")
    )
}

/// Writes a Leap v6 JSON-lines capture (the format `stream capture` writes and `replay:`
/// reads, docs/input.md): the service's greeting, then one tracking frame per `(time in
/// seconds, hands)` entry, in order.
pub fn write_hands_capture(path: &std::path::Path, frames: &[(f64, Vec<CapturedHand>)]) {
    let mut lines = vec![GREETING.to_owned()];
    lines.extend(frames.iter().map(|(t, hands)| hands_frame(*t, hands)));
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// Frame times from `t0` for `secs` seconds at the uneven rate of a real tracker (each gap
/// between 1/113 and 1/74 s, deterministic).
pub fn tracker_times(t0: f64, secs: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let (mut t, mut x) = (t0, 0x2545_f491_4f6c_dd1du64);
    while t < t0 + secs {
        out.push(t);
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let u = (x >> 11) as f64 / (1u64 << 53) as f64;
        t += 1.0 / (74.0 + 39.0 * u);
    }
    out
}

/// `airpuppet ARGS`: the real binary's output.
pub fn airpuppet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_airpuppet"))
        .args(args)
        .output()
        .unwrap()
}

/// Asserts that `out` exited successfully (its status and stderr in the message); its stderr.
pub fn succeeded(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{:?}\n{err}", out.status);
    err
}

/// The `replay:` source of the capture at `path`.
pub fn replay(path: &Path) -> String {
    format!("replay:{}", path.display())
}

/// The URL of the test service listening on `port`.
pub fn leap_url(port: u16) -> String {
    format!("ws://127.0.0.1:{port}/v6.json")
}

/// The URL of a loopback port that no service listens on (bound, then let go).
pub fn unanswered_url() -> String {
    let (l, port) = listener();
    drop(l);
    leap_url(port)
}

/// `airpuppet record --source SOURCE --effector EFFECTOR --out OUT MORE`, `MORE` the words of
/// further arguments (the temporary paths of these tests hold no spaces).
pub fn record(source: &str, effector: &str, out: &Path, more: &str) -> Output {
    let out = out.to_str().unwrap();
    let head = [
        "record",
        "--source",
        source,
        "--effector",
        effector,
        "--out",
        out,
    ];
    airpuppet(&[&head[..], &more.split_whitespace().collect::<Vec<_>>()].concat())
}

/// `airpuppet stream filter CAPTURE --out CSV MORE` (`MORE` as for [`record`]).
pub fn stream_filter(capture: &Path, csv: &Path, more: &str) -> Output {
    let (capture, csv) = (capture.to_str().unwrap(), csv.to_str().unwrap());
    let head = ["stream", "filter", capture, "--out", csv];
    airpuppet(&[&head[..], &more.split_whitespace().collect::<Vec<_>>()].concat())
}

/// The rows of `stream filter`'s CSV after its header, as numbers.
pub fn csv_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}
