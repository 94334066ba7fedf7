//! Test helpers: a real WebSocket tracking service on loopback and protocol v6 frames.
#![allow(dead_code)]

use std::net::{TcpListener, TcpStream};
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
