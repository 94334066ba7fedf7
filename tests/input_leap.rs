//! The Leap client against a real WebSocket service on loopback: reconnection, order,
//! malformed messages, the focused message, a service that starts late.

mod input_common;
use input_common as common;

use std::time::{Duration, Instant};

use airpuppet::core::hand::SceneMapping;
use airpuppet::input::leap::{
    LeapClient, LeapConfig, LeapUrl, LinkState, Received, FOCUSED_MESSAGE,
};
use common::End;

fn client(port: u16) -> LeapClient {
    let url = LeapUrl::parse_explicit(&format!("ws://127.0.0.1:{port}/v6.json")).unwrap();
    let config = LeapConfig {
        url,
        mapping: SceneMapping::default(),
        backoff_min: Duration::from_millis(20),
        backoff_max: Duration::from_millis(200),
        ..LeapConfig::default()
    };
    LeapClient::start(config).unwrap()
}

/// Collects frame timestamps (µs) until `n` arrived or `timeout` passed, noting states seen.
fn collect(c: &LeapClient, n: usize, timeout: Duration) -> (Vec<u64>, Vec<LinkState>) {
    let deadline = Instant::now() + timeout;
    let mut times = Vec::new();
    let mut states = vec![c.state()];
    while times.len() < n && Instant::now() < deadline {
        if let Some(Received { frame: Some(f), .. }) = c.recv_timeout(Duration::from_millis(5)) {
            times.push((f.t * 1e6).round() as u64);
        }
        let s = c.state();
        if states.last() != Some(&s) {
            states.push(s);
        }
    }
    (times, states)
}

fn expected_times(start_us: u64, n: usize) -> Vec<u64> {
    (0..n).map(|i| start_us + i as u64 * 8333).collect()
}

#[test]
fn reconnects_after_the_service_drops_and_keeps_every_frame_in_order() {
    let (l, port) = common::listener();
    let first = common::frames(1_000_000, 40, 0.0);
    let second = common::frames(1_000_000 + 40 * 8333, 40, 40.0);
    let script = vec![
        (common::with_noise(&first), End::Drop),
        (common::with_noise(&second), End::Hold),
    ];
    let (_server, seen) = common::serve(l, script);
    let c = client(port);
    let (times, states) = collect(&c, 80, Duration::from_secs(15));
    let mut want = expected_times(1_000_000, 40);
    want.extend(expected_times(1_000_000 + 40 * 8333, 40));
    assert_eq!(
        times, want,
        "every well-formed frame, in order, across the reconnection"
    );
    assert!(states.contains(&LinkState::Streaming), "{states:?}");
    for _ in 0..2 {
        let s = seen.recv_timeout(Duration::from_secs(5)).unwrap();
        assert_eq!(
            s.first_message.as_deref(),
            Some(FOCUSED_MESSAGE),
            "compact focused message on each connection"
        );
    }
    let st = c.stats();
    assert_eq!(st.connections, 2);
    assert_eq!(st.frames, 80);
    assert_eq!(st.info, 2, "the greetings");
    assert_eq!(st.invalid, 16, "8 malformed messages per connection");
    assert_eq!(c.dropped(), 0);
}

#[test]
fn reports_lost_when_the_service_goes_away_and_streams_again() {
    let (l, port) = common::listener();
    let script = vec![(common::frames(5_000, 5, 0.0), End::Close)];
    let (server, _seen) = common::serve(l, script);
    let c = client(port);
    let (times, _) = collect(&c, 5, Duration::from_secs(10));
    assert_eq!(times.len(), 5);
    server.join().unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    while c.state() != LinkState::Lost && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(c.state(), LinkState::Lost);
    // The service comes back on the same port.
    let l = std::net::TcpListener::bind(("127.0.0.1", port)).unwrap();
    let (_server, _seen) = common::serve(l, vec![(common::frames(9_000_000, 3, 0.0), End::Hold)]);
    let (times, _) = collect(&c, 3, Duration::from_secs(10));
    assert_eq!(times, expected_times(9_000_000, 3));
    assert_eq!(c.state(), LinkState::Streaming);
}

#[test]
fn waits_for_a_service_that_is_not_running_yet() {
    let (l, port) = common::listener();
    drop(l);
    let c = client(port);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(c.state(), LinkState::Connecting);
    assert_eq!(c.stats().connections, 0);
    let l = std::net::TcpListener::bind(("127.0.0.1", port)).unwrap();
    let (_server, _seen) = common::serve(l, vec![(common::frames(0, 10, 0.0), End::Hold)]);
    let (times, _) = collect(&c, 10, Duration::from_secs(10));
    assert_eq!(times, expected_times(0, 10));
}

#[test]
fn more_than_two_hands_and_bad_hands_are_tolerated() {
    let (l, port) = common::listener();
    let hand = |id: i32, side: &str| {
        format!(
            r#"{{"id":{id},"type":"{side}","palmPosition":[1,2,3],"palmNormal":[0,-1,0],"direction":[0,0,-1],"grabStrength":1,"pinchStrength":0}}"#
        )
    };
    let crowded = format!(
        r#"{{"timestamp":10,"hands":[{},{},{},{{"id":9,"type":"left"}}],"unknown":{{"x":[1,2]}}}}"#,
        hand(1, "left"),
        hand(2, "right"),
        hand(3, "right")
    );
    let (_server, _seen) = common::serve(l, vec![(vec![crowded], End::Hold)]);
    let c = client(port);
    let deadline = Instant::now() + Duration::from_secs(10);
    let frame = loop {
        if let Some(Received { frame: Some(f), .. }) = c.recv_timeout(Duration::from_millis(20)) {
            break f;
        }
        assert!(Instant::now() < deadline, "no frame");
    };
    assert_eq!(
        frame.hands.iter().map(|h| h.id).collect::<Vec<_>>(),
        vec![1, 2, 3]
    );
    let st = c.stats();
    assert_eq!((st.bad_hands, st.crowded_frames), (1, 1));
}

mod parsing {
    use airpuppet::core::hand::SceneMapping;
    use airpuppet::input::leap::{parse_message, LeapMessage};
    use proptest::prelude::*;

    #[test]
    fn every_truncation_of_a_frame_is_an_error_or_a_frame_never_a_panic() {
        let frame = super::common::frame(123_456, 12.5);
        let m = SceneMapping::default();
        for end in 0..frame.len() {
            if let Ok(p) = parse_message(&frame[..end], &m) {
                assert!(matches!(
                    p.message,
                    LeapMessage::Tracking(_) | LeapMessage::Info(_)
                ));
            }
        }
        assert!(matches!(
            parse_message(&frame, &m).map(|p| p.message),
            Ok(LeapMessage::Tracking(_))
        ));
    }

    proptest! {
        #[test]
        fn arbitrary_text_never_panics(s in "\\PC*") {
            let _ = parse_message(&s, &SceneMapping::default());
        }

        #[test]
        fn mutated_frames_never_panic_or_give_non_finite_poses(pos in 0usize..600, byte in any::<u8>()) {
            let mut bytes = super::common::frame(1000, 3.0).into_bytes();
            let i = pos % bytes.len();
            bytes[i] = byte;
            let text = String::from_utf8_lossy(&bytes);
            if let Ok(p) = parse_message(&text, &SceneMapping::default()) {
                if let LeapMessage::Tracking(f) = p.message {
                    for h in f.hands {
                        prop_assert!(h.palm_source.is_finite() && h.palm_scene.is_finite());
                        prop_assert!(h.rot.is_finite() && (h.rot.length() - 1.0).abs() < 1e-4);
                        prop_assert!((0.0..=1.0).contains(&h.grab) && (0.0..=1.0).contains(&h.pinch));
                    }
                }
            }
        }
    }
}
