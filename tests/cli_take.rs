//! The `take` command family through the real binary: outputs, round trips, and bad input
//! (exit code 2, one line naming the file and line or field, `--out` untouched).

mod cli_common;
use cli_common::*;

use std::path::Path;

/// `take keys TAKE --effector EFFECTOR`: the rows of its CSV.
fn keys_of(take: &str, effector: &str) -> Vec<[f64; 8]> {
    csv(&ok(&["take", "keys", take, "--effector", effector]))
}

/// `take info TAKE --json`, parsed.
fn info(take: &str) -> serde_json::Value {
    serde_json::from_str(&ok(&["take", "info", take, "--json"])).unwrap()
}

#[test]
fn frozen_version_1_file_still_loads() {
    let out = ok(&["take", "info", &fixture("take_v1.take.json"), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["name"], "frozen-v1");
    assert_eq!(v["duration"], 2.0);
    let tracks = v["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 2);
    assert_eq!(tracks[0]["effector"], "left_hand");
    assert_eq!(tracks[0]["keys"], 4);
    let keys = keys_of(&fixture("take_v1.take.json"), "left_hand");
    assert_eq!(keys.len(), 4);
    let want = [
        1.0,
        0.4,
        1.3,
        0.2,
        0.0,
        0.0,
        0.19866933079506122,
        0.9800665778412416,
    ];
    for (a, b) in keys[2].iter().zip(want) {
        assert!((a - b).abs() < 1e-15, "{:?}", keys[2]);
    }
}

#[test]
fn sample_evaluates_at_times_and_every_dt() {
    let f = fixture("take_v1.take.json");
    let rows = csv(&ok_line(&format!(
        "take sample {f} --effector head --time 0.5 1 -1 9"
    )));
    assert_eq!(rows.len(), 4);
    assert!(
        (rows[0][1] - 0.1).abs() < 1e-12,
        "two keys interpolate linearly: {:?}",
        rows[0]
    );
    assert!((rows[1][1] - 0.2).abs() < 1e-12);
    assert_eq!(rows[2][1], 0.0, "held before the first key");
    assert_eq!(rows[3][1], 0.4, "held after the last key");
    let rows = csv(&ok_line(&format!(
        "take sample {f} --effector left_hand --every 0.25"
    )));
    assert_eq!(rows.len(), 9, "0, 0.25, ..., 2.0");
    assert_eq!(rows[2][0], 0.5);
    assert_eq!(&rows[2][1..4], &[0.35, 1.1, 0.15], "a key is hit exactly");
}

#[test]
fn import_export_log_round_trips_within_1e_6() {
    let d = tmp();
    let log = write(
        d.path(),
        "lh.log",
        "0, 0.1, 1.2, 0.3, 10, 20, 30\n\n0.0083, 0.11, 1.21, 0.31, 11, -21.5, 31\n0.0084, 0.125, 1.19, 0.33, 85, 170, -179\n",
    );
    let head = write(
        d.path(),
        "head.log",
        "0.5, 0, 1.6, 1, 0, 0, 0\n0.5, 0.2, 1.6, 1, 0, 45, 0\n",
    );
    let take = d.path().join("a.take.json");
    ok_line(&format!(
        "take import-log --effector left_hand {} --effector head {} --out {}",
        s(&log),
        s(&head),
        s(&take)
    ));
    let info = info(s(&take));
    assert_eq!(info["tracks"][0]["effector"], "left_hand");
    assert_eq!(
        info["tracks"][1]["start"], 0.5,
        "the first dt counts from the take's start"
    );
    let dir = d.path().join("logs");
    ok(&["take", "export-log", s(&take), "--dir", s(&dir)]);
    let parse = |p: &Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.split(',').map(|x| x.trim().parse().unwrap()).collect())
            .collect()
    };
    let (a, b) = (parse(&log), parse(&dir.join("left_hand.log")));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        for (u, v) in x.iter().zip(y) {
            assert!((u - v).abs() < 1e-6, "{x:?} vs {y:?}");
        }
    }
    // Rotation = Ry * Rx * Rz: a pure ry = 45 turns +Z towards +X.
    let rows = keys_of(s(&take), "head");
    let q = glam::DQuat::from_xyzw(rows[1][4], rows[1][5], rows[1][6], rows[1][7]);
    let v = q * glam::DVec3::Z;
    assert!((v - glam::DVec3::new(0.5f64.sqrt(), 0.0, 0.5f64.sqrt())).length() < 1e-9);
}

#[test]
fn bad_logs_name_the_file_and_line_and_write_nothing() {
    let d = tmp();
    let out = d.path().join("out.take.json");
    let cases = [
        (
            "fields.log",
            "0, 1, 2, 3, 0, 0, 0\n0.1, 1, 2, 3, 0, 0\n",
            ":2:",
        ),
        (
            "nan.log",
            "0, 1, 2, 3, 0, 0, 0\n\n0.1, NaN, 2, 3, 0, 0, 0\n",
            ":3:",
        ),
        ("inf.log", "0, 1, 2, inf, 0, 0, 0\n", ":1:"),
        (
            "word.log",
            "0, 1, 2, 3, 0, 0, 0\n0.1, 1, two, 3, 0, 0, 0\n",
            ":2:",
        ),
        (
            "neg.log",
            "0, 1, 2, 3, 0, 0, 0\n-0.1, 1, 2, 3, 0, 0, 0\n",
            ":2:",
        ),
        (
            "zero.log",
            "0, 1, 2, 3, 0, 0, 0\n0, 1, 2, 3, 0, 0, 0\n",
            ":2:",
        ),
        ("empty.log", "\n\n", "no keys"),
    ];
    for (name, text, needle) in cases {
        let p = write(d.path(), name, text);
        refused(
            &words(&format!(
                "take import-log --effector left_hand {} --out {}",
                s(&p),
                s(&out)
            )),
            &[name, needle],
            Some(&out),
        );
    }
    let bin = d.path().join("bin.log");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x41]).unwrap();
    refused(
        &words(&format!(
            "take import-log --effector left_hand {} --out {}",
            s(&bin),
            s(&out)
        )),
        &["bin.log"],
        Some(&out),
    );
}

#[test]
fn bad_takes_name_the_field_and_leave_out_untouched() {
    let d = tmp();
    let out = write(d.path(), "keep.take.json", "precious");
    // A version 1 take file with `tracks` (JSON) as its tracks.
    let v1 =
        |tracks: &str| format!(r#"{{"format":"airpuppet.take","version":1,"tracks":{tracks}}}"#);
    let unordered = write(
        d.path(),
        "unordered.take.json",
        &v1(r#"{"head":{"keys":[[0,0,0,0,0,0,0,1],[1,0,0,0,0,0,0,1],[0.5,0,0,0,0,0,0,1]]}}"#),
    );
    let line = format!(
        "take mirror {} --from head --to head --out {}",
        s(&unordered),
        s(&out)
    );
    refused(
        &words(&line),
        &["unordered.take.json", "tracks.head.keys[2]"],
        None,
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");
    // Each file is refused, naming it and `needle`.
    let refuses = |stem: &str, text: &str, needle: &str| {
        let name = format!("{stem}.take.json");
        let p = write(d.path(), &name, text);
        refused(&["take", "info", s(&p)], &[&name, needle], None);
    };
    // (file stem, text, what the message names)
    for (stem, text, needle) in [
        (
            "syntax",
            r#"{"format": "airpuppet.take", "version": 1, "tracks": {"#,
            ":1:",
        ),
        ("other", r#"{"format":"something","version":1}"#, "format"),
        (
            "future",
            r#"{"format":"airpuppet.take","version":99}"#,
            "version",
        ),
    ] {
        refuses(stem, text, needle);
    }
    // (file stem, the tracks of a version 1 take, what the message names)
    for (stem, tracks, needle) in [
        ("elbow", r#"{"elbow":{"keys":[]}}"#, "tracks.elbow"),
        ("short", r#"{"head":{"keys":[[0,1,2]]}}"#, ":1:"),
        (
            "quat",
            r#"{"head":{"keys":[[0,1,2,3,0,0,0,3]]}}"#,
            "keys[0]",
        ),
        ("empty", r#"{"head":{"keys":[]}}"#, "tracks.head"),
    ] {
        refuses(stem, &v1(tracks), needle);
    }
}

#[test]
fn missing_effector_lists_the_ones_that_exist() {
    let f = fixture("take_v1.take.json");
    for effector in ["right_foot", "elbow"] {
        refused(
            &["take", "keys", &f, "--effector", effector],
            &[effector, "left_hand, head"],
            None,
        );
    }
    let d = tmp();
    let out = d.path().join("o.take.json");
    refused(
        &words(&format!(
            "take mirror {f} --from left_hand --to knee --out {}",
            s(&out)
        )),
        &["knee", "left_hand, right_hand"],
        Some(&out),
    );
}

#[test]
fn overwrite_optimize_transform_and_mirror_write_what_they_say() {
    let d = tmp();
    let f = fixture("take_v1.take.json");
    let new = write(
        d.path(),
        "new.log",
        "0, 1, 1, 1, 0, 0, 0\n0.2, 1.1, 1, 1, 0, 0, 0\n",
    );
    // `take overwrite` of the left hand over `span` with the new log and `more`, to `name`:
    // the keys written.
    let overwrite = |span: &str, more: &str, name: &str| {
        let out = d.path().join(name);
        ok_line(&format!(
            "take overwrite {f} --effector left_hand {span} --with {} {more} --out {}",
            s(&new),
            s(&out)
        ));
        keys_of(s(&out), "left_hand")
    };
    let out = d.path().join("o.take.json");
    let keys = overwrite("--start 0.4 --end 1.2", "", "o.take.json");
    let times: Vec<f64> = keys.iter().map(|k| k[0]).collect();
    assert_eq!(times, vec![0.0, 0.4, 0.6000000000000001, 1.5]);
    // Open end: the track ends where the new recording ends.
    let keys = overwrite("--start 0.75 --end -1", "", "ext.take.json");
    assert_eq!(keys.len(), 4);
    assert!((keys[3][0] - 0.95).abs() < 1e-12);
    // Blend: the seam meets the old motion; keys before it are untouched.
    let keys = overwrite(
        "--start 0.4 --end 1.2",
        "--smooth blend --window 0.1",
        "bl.take.json",
    );
    let old_at = csv(&ok_line(&format!(
        "take sample {f} --effector left_hand --time 0.4"
    )));
    assert!((keys[1][1] - old_at[0][1]).abs() < 1e-9);
    assert_eq!(keys[0][1], 0.3);
    // Optimize: eleven keys 0.1 s apart, splice keys at 0.4 and 0.6.
    let even: String = (0..11)
        .map(|i| {
            format!(
                "{}, {}, 1, 0, 0, 0, 0\n",
                if i == 0 { 0.0 } else { 0.1 },
                i as f64 * 0.1
            )
        })
        .collect();
    let (even, ev_file) = (
        write(d.path(), "even.log", &even),
        d.path().join("ev.take.json"),
    );
    let ev = s(&ev_file);
    ok_line(&format!(
        "take import-log --effector right_hand {} --out {ev}",
        s(&even)
    ));
    // `take optimize` of the right hand over [0.35, 0.65] with `more`, to `name`: the keys.
    let optimize = |more: &str, name: &str| {
        let out = d.path().join(name);
        ok_line(&format!(
            "take optimize {ev} --effector right_hand --start 0.35 --end 0.65 --factor 2 {more} \
             --out {}",
            s(&out)
        ));
        keys_of(s(&out), "right_hand")
    };
    let op = d.path().join("op.take.json");
    let keys = optimize("", "op.take.json");
    let gaps: Vec<f64> = keys.windows(2).map(|w| w[1][0] - w[0][0]).collect();
    for (i, g) in gaps.iter().enumerate() {
        // The splice gaps (before key 4, after key 6) double; the other 8 share the rest.
        let want = if i == 3 || i == 6 { 0.2 } else { 0.75 * 0.1 };
        assert!((g - want).abs() < 1e-9, "gap {i}: {gaps:?}");
    }
    assert!(
        (keys.last().unwrap()[0] - 1.0).abs() < 1e-12,
        "duration kept"
    );
    let keys = optimize("--method retime-local --window 0.25", "lo.take.json");
    let base = keys_of(ev, "right_hand");
    assert_eq!(keys[0][0], base[0][0]);
    assert_eq!(keys[10][0], base[10][0]);
    assert!((keys[4][0] - keys[3][0] - 0.2).abs() < 1e-9);
    let o = run(&words(&format!(
        "take optimize {} --effector left_hand --start 0.4 --end 1.2 --factor 10 --out {}",
        s(&out),
        s(&op)
    )));
    assert_eq!(o.status.code(), Some(2), "impossible retime is refused");
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot retime"));
    // Transform: translate one track over a range.
    let tr = d.path().join("tr.take.json");
    ok_line(&format!(
        "take transform {f} --effector left_hand --range 0.4:1.2 --translate 0,-1,0.5 --out {}",
        s(&tr)
    ));
    let keys = keys_of(s(&tr), "left_hand");
    assert_eq!(keys[0][2], 1.0);
    assert!((keys[1][2] - 0.1).abs() < 1e-12 && (keys[2][3] - 0.7).abs() < 1e-12);
    assert_eq!(keys[3][2], 1.25);
    // Speed on all tracks doubles the pace.
    let sp = d.path().join("sp.take.json");
    ok_line(&format!(
        "take transform {f} --effector all --speed 2 --out {}",
        s(&sp)
    ));
    let info = info(s(&sp));
    assert_eq!(info["duration"], 1.0);
    // Mirror: left hand to right hand.
    let mi = d.path().join("mi.take.json");
    ok_line(&format!(
        "take mirror {f} --from left_hand --to right_hand --out {}",
        s(&mi)
    ));
    let l = keys_of(&f, "left_hand");
    let r = keys_of(s(&mi), "right_hand");
    for (a, b) in l.iter().zip(&r) {
        assert_eq!(
            [b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]],
            [a[0], -a[1], a[2], a[3], a[4], -a[5], -a[6], a[7]]
        );
    }
}

#[test]
fn bad_arguments_are_usage_errors() {
    let f = fixture("take_v1.take.json");
    let d = tmp();
    let out = d.path().join("o.take.json");
    for (more, needle) in [
        ("--translate 1,2", "--translate"),
        ("--range 3:1 --speed 2", "--range"),
        ("--speed 0", "speed"),
    ] {
        let line = format!("take transform {f} --effector all {more} --out {}", s(&out));
        refused(&words(&line), &[needle], Some(&out));
    }
    refused(
        &["take", "sample", &f, "--effector", "head", "--every", "0"],
        &["--every"],
        None,
    );
    let o = run(&["take", "frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["take", "info", "/nonexistent/x.take.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/x.take.json"));
}

#[test]
fn demo_take_regenerates_identically() {
    let d = tmp();
    let out = d.path().join("demo.take.json");
    ok(&["take", "demo", "--out", s(&out)]);
    let committed = std::fs::read(format!(
        "{}/recordings/demo.take.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    assert_eq!(
        std::fs::read(&out).unwrap(),
        committed,
        "recordings/demo.take.json is stale: run `make demo`"
    );
    let info = info(s(&out));
    assert_eq!(info["tracks"].as_array().unwrap().len(), 6);
}
