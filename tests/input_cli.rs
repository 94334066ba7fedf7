//! `airpuppet stream capture|filter` and `airpuppet devices` as a user runs them, against a
//! real WebSocket service on loopback.

mod input_common;
use input_common::{self as common, airpuppet, csv_rows, stream_filter, succeeded};

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::End;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `airpuppet stream capture --source SOURCE --out OUT MORE` (`MORE` as for `record`).
fn capture(source: &str, out: &Path, more: &str) -> Output {
    let head = ["stream", "capture", "--source", source, "--out"];
    let more: Vec<&str> = more.split_whitespace().collect();
    airpuppet(&[&head[..], &[out.to_str().unwrap()], &more].concat())
}

#[test]
fn capture_survives_a_service_restart_and_keeps_every_message_in_order() {
    let (l, port) = common::listener();
    let first = common::with_noise(&common::frames(1_000_000, 30, 0.0));
    let second = common::with_noise(&common::frames(1_000_000 + 30 * 8333, 30, 30.0));
    let script = vec![(first.clone(), End::Drop), (second.clone(), End::Hold)];
    let (_server, seen) = common::serve(l, script);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cap.jsonl");
    let src = format!("leap:{}", common::leap_url(port));
    let o = capture(&src, &out, "--duration 2");
    succeeded(&o);
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut want: Vec<&str> = first.iter().map(String::as_str).collect();
    want.extend(second.iter().map(String::as_str));
    assert_eq!(
        lines, want,
        "every message exactly as sent, in order, across the restart"
    );
    for _ in 0..2 {
        let s = seen.recv_timeout(Duration::from_secs(5)).unwrap();
        assert_eq!(s.first_message.as_deref(), Some(r#"{"focused":true}"#));
    }
    assert!(stderr(&o).contains("2 connection(s)"), "{}", stderr(&o));

    // The capture filters into the CSV of its well-formed frames.
    let csv = dir.path().join("f.csv");
    let o = stream_filter(&out, &csv, "--hand right");
    succeeded(&o);
    let csv = std::fs::read_to_string(&csv).unwrap();
    let rows = csv_rows(&csv);
    assert_eq!(csv.lines().next(), Some("t,x,y,z,fx,fy,fz"));
    assert_eq!(rows.len(), 60);
    assert_eq!(
        rows[0],
        vec![0.0, 0.0, 250.0, -10.0, 0.0, 250.0, -10.0],
        "first output = first input"
    );
    for (i, r) in rows.iter().enumerate() {
        assert!(
            (r[0] - i as f64 * 0.008333).abs() < 1e-6,
            "t in seconds from the first frame"
        );
        assert!((r[1] - i as f64).abs() < 1e-3, "raw x in mm");
    }
    assert!(
        rows[59][4] < rows[59][1],
        "the filtered x lags the raw one while moving"
    );
    assert!(stderr(&o).contains("12 unparsable"), "{}", stderr(&o));
}

#[test]
fn capture_without_a_service_fails_after_its_duration() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cap.jsonl");
    let src = format!("leap:{}", common::unanswered_url());
    let start = Instant::now();
    let o = capture(&src, &out, "--duration 0.5");
    assert!(start.elapsed() < Duration::from_secs(5));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("never answered"));
    let o = capture("spacemouse", &out, "");
    assert_eq!(o.status.code(), Some(2));
}

/// A deterministic pseudo-random 64-bit value per input.
fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// Jitter of a still hand, filtered: RMS distance from the true position.
fn rms_of_filtered(csv: &str, truth: [f64; 3], raw: bool) -> f64 {
    let rows = csv_rows(csv);
    let c = if raw { 1 } else { 4 };
    let sum: f64 = rows[60..]
        .iter()
        .map(|r| (0..3).map(|i| (r[c + i] - truth[i]).powi(2)).sum::<f64>())
        .sum();
    (sum / (rows.len() - 60) as f64).sqrt()
}

#[test]
fn filter_reduces_jitter_at_rest_and_takes_its_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("still.jsonl");
    // A still hand at (20, 250, -10) mm with ±0.5 mm of deterministic noise.
    let mut lines = Vec::new();
    for i in 0..600u64 {
        let n = |k: u64| (splitmix(i * 4 + k) >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let f = common::frame(i * 8333, 20.0 + n(1)).replace(
            "250.0,-10.0",
            &format!("{:.3},{:.3}", 250.0 + n(2), -10.0 + n(3)),
        );
        lines.push(f);
    }
    std::fs::write(&cap, lines.join("\n")).unwrap();
    let csv = dir.path().join("f.csv");
    for mode in ["axis", "vector"] {
        succeeded(&stream_filter(&cap, &csv, &format!("--mode {mode}")));
        let text = std::fs::read_to_string(&csv).unwrap();
        let raw = rms_of_filtered(&text, [20.0, 250.0, -10.0], true);
        let filtered = rms_of_filtered(&text, [20.0, 250.0, -10.0], false);
        assert!(filtered < raw / 3.0, "{mode}: {filtered} vs raw {raw}");
    }
    // A higher cutoff at rest smooths less.
    succeeded(&stream_filter(&cap, &csv, "--min-cutoff 20"));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        rms_of_filtered(&text, [20.0, 250.0, -10.0], false)
            > rms_of_filtered(&text, [20.0, 250.0, -10.0], true) / 2.0
    );
}

#[test]
fn filter_refuses_bad_input_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("c.jsonl");
    std::fs::write(
        &cap,
        format!("{}\n{}\n", common::GREETING, common::frame(0, 1.0)),
    )
    .unwrap();
    let empty = dir.path().join("empty.jsonl");
    std::fs::write(&empty, "garbage\n\n{\"timestamp\":1,\"hands\":[]}\n").unwrap();
    let csv = dir.path().join("o.csv");
    let (c, e, o) = (
        cap.to_str().unwrap(),
        empty.to_str().unwrap(),
        csv.to_str().unwrap(),
    );
    let missing = dir.path().join("missing.jsonl");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![c, "--out", o, "--min-cutoff", "0"], "--min-cutoff"),
        (vec![c, "--out", o, "--beta", "-0.5"], "--beta"),
        (vec![c, "--out", o, "--d-cutoff", "inf"], "--d-cutoff"),
        (vec![c, "--out", o, "--hand", "left"], "left"),
        (vec![e, "--out", o], "empty.jsonl"),
        (vec![missing.to_str().unwrap(), "--out", o], "missing.jsonl"),
        (vec![c, "--out", o, "--mode", "diagonal"], "diagonal"),
    ];
    for (args, needle) in cases {
        let mut full = vec!["stream", "filter"];
        full.extend(args.iter());
        let r = airpuppet(&full);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!csv.exists());
}

#[test]
fn devices_reports_the_service_and_never_hangs() {
    let (l, port) = common::listener();
    let (_server, _seen) = common::serve(l, vec![(vec![common::GREETING.to_owned()], End::Hold)]);
    let url = common::leap_url(port);
    let o = airpuppet(&["devices", "--leap-url", &url]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains(&format!("leap: {url} answers: {}", common::GREETING)),
        "{out}"
    );
    assert!(out.lines().any(|l| l.starts_with("spacemouse: ")), "{out}");
    assert!(out.lines().any(|l| l.starts_with("openxr: ")), "{out}");

    let (l, port) = common::listener();
    drop(l);
    let start = Instant::now();
    let o = airpuppet(&["devices", "--leap-url", &format!("ws://127.0.0.1:{port}")]);
    assert!(start.elapsed() < Duration::from_secs(5));
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("not reachable"));
    let o = airpuppet(&["devices", "--leap-url", "http://x"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn devices_finds_an_openxr_runtime_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("active_runtime.json");
    std::fs::write(&m, r#"{"file_format_version":"1.0.0","runtime":{"name":"Monado","library_path":"libopenxr_monado.so"}}"#).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_airpuppet"))
        .args(["devices", "--leap-url", "ws://127.0.0.1:1"])
        .env("XR_RUNTIME_JSON", &m)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("openxr: runtime Monado"), "{out}");
    assert!(out.contains("libopenxr_monado.so"), "{out}");
}
