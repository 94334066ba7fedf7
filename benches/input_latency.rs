//! Source sample -> pose latency (budget p99 < 2 ms): (1) in process, one service message
//! parsed, its hand selected, filtered and mapped; (2) end to end over a loopback WebSocket:
//! from the moment the service sends a frame to the consumer holding the filtered, mapped
//! pose (client thread, queue, wake-up included). IK is not part of this measurement.
//! Run: `cargo bench --bench input_latency`.

use std::net::TcpListener;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use airpuppet::core::filter::FilterParams;
use airpuppet::core::hand::SceneMapping;
use airpuppet::input::leap::{parse_message, LeapClient, LeapConfig, LeapMessage, LeapUrl};
use airpuppet::input::pipeline::HandPipeline;
use tungstenite::Message;

/// A realistic v6 frame: two hands with fingers (pointables), as the service sends them.
fn frame(k: u64) -> String {
    let hand = |id: u64, side: &str, x: f64| {
        format!(
            r#"{{"armBasis":[[1,0,0],[0,1,0],[0,0,1]],"armWidth":60.1,"confidence":0.98,"direction":[0.05,0.1,-0.99],"elbow":[{x},100,200],"grabAngle":0.3,"grabStrength":0.1,"id":{id},"palmNormal":[0.02,-0.99,0.1],"palmPosition":[{x:.3},251.2,-12.5],"palmVelocity":[12.1,-3.2,4.4],"palmWidth":82.3,"pinchDistance":60.2,"pinchStrength":0.05,"sphereCenter":[1,2,3],"sphereRadius":80.1,"stabilizedPalmPosition":[{x:.3},250.9,-12.1],"timeVisible":12.5,"type":"{side}","wrist":[{x},220,40]}}"#
        )
    };
    let pointable = |id: u64| {
        format!(
            r#"{{"bases":[[[1,0,0],[0,1,0],[0,0,1]],[[1,0,0],[0,1,0],[0,0,1]],[[1,0,0],[0,1,0],[0,0,1]],[[1,0,0],[0,1,0],[0,0,1]]],"btipPosition":[1,2,3],"carpPosition":[1,2,3],"dipPosition":[1,2,3],"direction":[0,0,-1],"extended":true,"handId":1,"id":{id},"length":50.2,"mcpPosition":[1,2,3],"pipPosition":[1,2,3],"stabilizedTipPosition":[1,2,3],"timeVisible":3.2,"tipPosition":[1,2,3],"tipVelocity":[0,0,0],"tool":false,"touchDistance":0.3,"touchZone":"none","type":1,"width":18.1}}"#
        )
    };
    let x = (k as f64 * 0.05).sin() * 100.0;
    let pointables: Vec<String> = (0..10).map(pointable).collect();
    format!(
        r#"{{"currentFrameRate":115.2,"devices":[],"gestures":[],"hands":[{},{}],"id":{k},"interactionBox":{{"center":[0,200,0],"size":[235,235,147]}},"pointables":[{}],"r":[[1,0,0],[0,1,0],[0,0,1]],"s":1.0,"t":[0,0,0],"timestamp":{}}}"#,
        hand(1, "left", -x),
        hand(2, "right", x),
        pointables.join(","),
        k * 8333
    )
}

fn percentiles(mut v: Vec<Duration>) -> (Duration, Duration, Duration) {
    v.sort();
    let at = |q: f64| v[((v.len() as f64 * q) as usize).min(v.len() - 1)];
    (at(0.5), at(0.99), *v.last().unwrap_or(&Duration::ZERO))
}

fn in_process(n: u64) {
    let mapping = SceneMapping::default();
    let mut pipeline = HandPipeline::new(None, Some(FilterParams::default()), mapping);
    let messages: Vec<String> = (0..n).map(frame).collect();
    let mut times = Vec::with_capacity(n as usize);
    let mut sink = 0.0f32;
    for m in &messages {
        let start = Instant::now();
        if let Ok(p) = parse_message(m, &mapping) {
            if let LeapMessage::Tracking(f) = p.message {
                if let Some(s) = pipeline.process(&f) {
                    sink += s.palm_scene.x;
                }
            }
        }
        times.push(start.elapsed());
    }
    let (p50, p99, max) = percentiles(times);
    println!(
        "in process ({} bytes per message): p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs  [{sink:.1}]",
        messages[0].len(),
        p50.as_secs_f64() * 1e6,
        p99.as_secs_f64() * 1e6,
        max.as_secs_f64() * 1e6
    );
}

fn end_to_end(n: u64) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port();
    let sent: Arc<Mutex<Vec<Option<Instant>>>> = Arc::new(Mutex::new(vec![None; n as usize]));
    let sent2 = sent.clone();
    let server = std::thread::Builder::new()
        .name("bench-service".into())
        .spawn(move || {
            let (stream, _) = listener.accept().expect("accept");
            // Send each frame at once (no Nagle delay on the service's side).
            stream.set_nodelay(true).expect("nodelay");
            let mut ws = tungstenite::accept(stream).expect("handshake");
            let _ = ws.read(); // {"focused":true}
            for k in 0..n {
                let msg = frame(k);
                sent2.lock().expect("lock")[k as usize] = Some(Instant::now());
                ws.send(Message::text(msg)).expect("send");
                // The service's pace: about 120 frames per second.
                std::thread::sleep(Duration::from_micros(8333));
            }
            std::thread::sleep(Duration::from_millis(200));
        })
        .expect("spawn");
    let url = LeapUrl::parse_explicit(&format!("ws://127.0.0.1:{port}/v6.json")).expect("url");
    let mapping = SceneMapping::default();
    let client = LeapClient::start(LeapConfig {
        url,
        mapping,
        ..LeapConfig::default()
    })
    .expect("client");
    let mut pipeline = HandPipeline::new(None, Some(FilterParams::default()), mapping);
    let mut times = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(n / 100 + 10);
    while (times.len() as u64) < n && Instant::now() < deadline {
        let Some(r) = client.recv_timeout(Duration::from_millis(100)) else {
            continue;
        };
        let Some(f) = r.frame else { continue };
        let k = (f.t * 1e6 / 8333.0).round() as usize;
        if pipeline.process(&f).is_some() {
            if let Some(Some(t0)) = sent.lock().expect("lock").get(k) {
                times.push(t0.elapsed());
            }
        }
    }
    let _ = server.join();
    let got = times.len();
    let (p50, p99, max) = percentiles(times);
    println!(
        "end to end over loopback WebSocket ({got} frames at 120 Hz): p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        p50.as_secs_f64() * 1e6,
        p99.as_secs_f64() * 1e6,
        max.as_secs_f64() * 1e6
    );
}

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench");
    in_process(if quick { 200 } else { 20_000 });
    end_to_end(if quick { 50 } else { 2_400 });
}
