//! Layers through the real binary (DESIGN §3.8, §6, §7): the frozen version 2 file, every
//! `take layer` subcommand, `--layer` on the other take commands, `take sample --base`, export
//! of the composition, recovery into a layer, and every bad input (exit code 2, one line naming
//! what is wrong, `--out` untouched). Bounds of logs, takes and captures (±10 000 m) too.

mod cli_common;
use cli_common::*;

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};

const V2: &str = "take_v2.take.json";

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok(args)).unwrap()
}

fn smoothstep(r: f64) -> f64 {
    r * r * (3.0 - 2.0 * r)
}

fn quat(row: &[f64; 8]) -> DQuat {
    DQuat::from_xyzw(row[4], row[5], row[6], row[7])
}

fn pos(row: &[f64; 8]) -> DVec3 {
    DVec3::new(row[1], row[2], row[3])
}

/// `take sample` rows for `e` at `times` (composition, or the base with `--base`).
fn sample(take: &str, e: &str, times: &[f64], base: bool) -> Vec<[f64; 8]> {
    let ts: Vec<String> = times.iter().map(|t| t.to_string()).collect();
    let mut args = vec!["take", "sample", take, "--effector", e, "--time"];
    args.extend(ts.iter().map(String::as_str));
    if base {
        args.push("--base");
    }
    csv(&ok(&args))
}

fn keys(take: &str, e: &str, layer: Option<&str>) -> Vec<[f64; 8]> {
    let mut args = vec!["take", "keys", take, "--effector", e];
    if let Some(l) = layer {
        args.extend(["--layer", l]);
    }
    csv(&ok(&args))
}

#[test]
fn frozen_version_2_file_loads_with_its_layers() {
    let f = fixture(V2);
    let v = json(&["take", "info", &f, "--json"]);
    assert_eq!(v["name"], "frozen-v2");
    let layers = v["layers"].as_array().unwrap();
    let names: Vec<&str> = layers.iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["reach", "look", "parked"], "bottom to top");
    assert_eq!(layers[0]["mode"], "additive");
    assert_eq!(layers[0]["weight"], 0.5);
    assert_eq!(layers[0]["fade"], 0.25);
    assert_eq!(layers[1]["mode"], "override");
    assert_eq!(layers[2]["muted"], true);
    assert_eq!(layers[2]["active"], false);
    assert_eq!(layers[1]["tracks"][0]["effector"], "head");
    assert_eq!(layers[1]["tracks"][0]["keys"], 3);
    assert_eq!(
        json(&["take", "layer", "list", &f, "--json"]),
        v["layers"],
        "layer list and info agree"
    );
    // The override layer's track is stored in the base64 form.
    let look = keys(&f, "head", Some("look"));
    assert_eq!(look.len(), 3);
    assert_eq!(&look[1][..4], &[1.0, 0.25, 1.75, 1.0]);
    assert_eq!(keys(&f, "head", Some("1")), look, "a layer by index");
    let text = ok(&["take", "info", &f]);
    assert!(
        text.contains("3 layers") && text.contains("\"parked\""),
        "{text}"
    );
    assert!(text.contains("not playing"), "{text}");
}

#[test]
fn sample_composes_the_layers_and_base_reads_the_base_alone() {
    let f = fixture(V2);
    let times = [0.3, 0.6, 1.0, 1.4, 1.7];
    let base = sample(&f, "left_hand", &times, true);
    let comp = sample(&f, "left_hand", &times, false);
    let base_keys = keys(&f, "left_hand", None);
    assert_eq!(
        &base[2][1..],
        &base_keys[2][1..],
        "the base at a key is the key"
    );
    // reach: additive, offset (0, 0.1, 0) and Rx(0.1), over [0.5, 1.5], weight 0.5, fade 0.25.
    // parked is muted and adds nothing.
    for (i, &t) in times.iter().enumerate() {
        let r: f64 = ((t - 0.5) / 0.25).min((1.5 - t) / 0.25).min(1.0);
        let k = if (0.5..=1.5).contains(&t) {
            0.5 * smoothstep(r)
        } else {
            0.0
        };
        let want_p = pos(&base[i]) + DVec3::new(0.0, 0.1, 0.0) * k;
        let want_q = DQuat::from_rotation_x(0.1 * k) * quat(&base[i]);
        assert!(
            pos(&comp[i]).distance(want_p) < 1e-12,
            "t {t}: {:?}",
            comp[i]
        );
        assert!(quat(&comp[i]).angle_between(want_q) < 1e-9, "t {t}");
    }
    // look: override with weight 1 and no fade: the layer inside [0.5, 1.5], the base outside.
    let head = sample(&f, "head", &[0.4, 0.5, 1.0, 1.5, 1.6], false);
    let head_base = sample(&f, "head", &[0.4, 1.6], true);
    assert_eq!(head[0], head_base[0]);
    assert_eq!(&head[1][1..4], &[0.2, 1.7, 1.0]);
    assert_eq!(&head[2][1..4], &[0.25, 1.75, 1.0]);
    assert_eq!(&head[3][1..4], &[0.3, 1.7, 1.0]);
    assert_eq!(head[4], head_base[1]);
    // --every covers the layers' time too, and nothing evaluates to NaN.
    let every = csv(&ok(&[
        "take",
        "sample",
        &f,
        "--effector",
        "left_hand",
        "--every",
        "0.01",
    ]));
    assert_eq!(every.len(), 201);
    assert!(every.iter().flatten().all(|x| x.is_finite()));
}

/// A take with a base `left_hand` and `head`, written from logs.
fn base_take(d: &Path) -> PathBuf {
    let lh = write(
        d,
        "lh.log",
        &(0..=40)
            .map(|i| {
                let t = i as f64 * 0.05;
                format!(
                    "{}, {}, {}, 0.2, 0, {}, 0\n",
                    if i == 0 { 0.0 } else { 0.05 },
                    0.3 + 0.1 * (t * 2.0).sin(),
                    1.0 + 0.05 * t,
                    10.0 * t
                )
            })
            .collect::<String>(),
    );
    let head = write(
        d,
        "head.log",
        "0, 0, 1.6, 1, 0, 0, 0\n2, 0.4, 1.6, 1, 0, 30, 0\n",
    );
    let take = d.join("base.take.json");
    ok(&[
        "take",
        "import-log",
        "--effector",
        "left_hand",
        s(&lh),
        "--effector",
        "head",
        s(&head),
        "--out",
        s(&take),
    ]);
    take
}

#[test]
fn add_set_remove_and_import_a_log_into_a_layer() {
    let d = tmp();
    let base = base_take(d.path());
    let a = d.path().join("a.take.json");
    let stderr = String::from_utf8(
        run(&[
            "take",
            "layer",
            "add",
            s(&base),
            "--name",
            "lift",
            "--fade",
            "0",
            "--out",
            s(&a),
        ])
        .stderr,
    )
    .unwrap();
    assert!(stderr.contains("1 layer"), "{stderr}");
    let b = d.path().join("b.take.json");
    ok(&[
        "take",
        "layer",
        "add",
        s(&a),
        "--name",
        "swap",
        "--mode",
        "override",
        "--weight",
        "0.4",
        "--out",
        s(&b),
    ]);
    let list = json(&["take", "layer", "list", s(&b), "--json"]);
    assert_eq!(list[0]["name"], "lift");
    assert_eq!(list[0]["weight"], 1.0);
    assert_eq!(list[0]["fade"], 0.0);
    assert_eq!(list[1]["name"], "swap", "added on top");
    assert_eq!(list[1]["mode"], "override");
    assert_eq!(list[1]["weight"], 0.4);
    assert_eq!(list[1]["fade"], 0.2, "the default fade");
    // An offset of +0.1 m in y from t = 0.5 to 1.5, imported at --at 0.5.
    let up = write(
        d.path(),
        "up.log",
        "0, 0, 0.1, 0, 0, 0, 0\n1, 0, 0.1, 0, 0, 0, 0\n",
    );
    let c = d.path().join("c.take.json");
    ok(&[
        "take",
        "layer",
        "import-log",
        s(&b),
        "--layer",
        "lift",
        "--effector",
        "left_hand",
        s(&up),
        "--at",
        "0.5",
        "--out",
        s(&c),
    ]);
    let lk = keys(s(&c), "left_hand", Some("lift"));
    assert_eq!(lk.iter().map(|r| r[0]).collect::<Vec<_>>(), [0.5, 1.5]);
    let comp = sample(s(&c), "left_hand", &[0.4, 0.5, 1.0, 1.5, 1.6], false);
    let bs = sample(s(&c), "left_hand", &[0.4, 0.5, 1.0, 1.5, 1.6], true);
    for (i, inside) in [false, true, true, true, false].into_iter().enumerate() {
        let dy = comp[i][2] - bs[i][2];
        let want = if inside { 0.1 } else { 0.0 };
        assert!((dy - want).abs() < 1e-12, "row {i}: dy {dy}");
    }
    assert_eq!(
        keys(s(&c), "left_hand", None),
        keys(s(&base), "left_hand", None)
    );
    // set: weight, fade, mute, rename; then solo, unmute.
    let e = d.path().join("e.take.json");
    ok(&[
        "take",
        "layer",
        "set",
        s(&c),
        "--layer",
        "lift",
        "--weight",
        "0.5",
        "--fade",
        "0.1",
        "--mute",
        "--rename",
        "raise",
        "--out",
        s(&e),
    ]);
    let list = json(&["take", "layer", "list", s(&e), "--json"]);
    assert_eq!(list[0]["name"], "raise");
    assert_eq!(list[0]["weight"], 0.5);
    assert_eq!(list[0]["fade"], 0.1);
    assert_eq!(list[0]["muted"], true);
    assert_eq!(list[0]["active"], false);
    let muted = sample(s(&e), "left_hand", &[1.0], false);
    assert_eq!(muted[0], bs[2], "a muted layer adds nothing");
    let f = d.path().join("f.take.json");
    ok(&[
        "take",
        "layer",
        "set",
        s(&e),
        "--layer",
        "0",
        "--unmute",
        "--solo",
        "--out",
        s(&f),
    ]);
    let list = json(&["take", "layer", "list", s(&f), "--json"]);
    assert_eq!(list[0]["active"], true);
    assert_eq!(list[1]["active"], false, "silenced by the solo");
    let half = sample(s(&f), "left_hand", &[1.0], false);
    assert!((half[0][2] - bs[2][2] - 0.05).abs() < 1e-12, "weight 0.5");
    // remove
    let g = d.path().join("g.take.json");
    ok(&[
        "take",
        "layer",
        "remove",
        s(&f),
        "--layer",
        "raise",
        "--out",
        s(&g),
    ]);
    let list = json(&["take", "layer", "list", s(&g), "--json"]);
    assert_eq!(list.as_array().unwrap().len(), 1);
    assert_eq!(list[0]["name"], "swap");
    assert_eq!(ok(&["take", "layer", "list", s(&base)]).trim(), "no layers");
}

/// The base take with an additive layer `lift` on `left_hand` over [0.5, 1.5] (fade 0.2) and an
/// override layer `swap` on `head` over [0.8, 1.6].
fn layered_take(d: &Path) -> PathBuf {
    let base = base_take(d);
    let a = d.join("l1.take.json");
    ok(&[
        "take",
        "layer",
        "add",
        s(&base),
        "--name",
        "lift",
        "--out",
        s(&a),
    ]);
    let up = write(
        d,
        "wave.log",
        &(0..=20)
            .map(|i| {
                let dt = if i == 0 { 0.0 } else { 0.05 };
                format!("{dt}, {}, 0.1, 0, 5, 0, 0\n", 0.02 * (i as f64 * 0.7).sin())
            })
            .collect::<String>(),
    );
    let b = d.join("l2.take.json");
    ok(&[
        "take",
        "layer",
        "import-log",
        s(&a),
        "--layer",
        "lift",
        "--effector",
        "left_hand",
        s(&up),
        "--at",
        "0.5",
        "--out",
        s(&b),
    ]);
    let c = d.join("l3.take.json");
    ok(&[
        "take",
        "layer",
        "add",
        s(&b),
        "--name",
        "swap",
        "--mode",
        "override",
        "--weight",
        "0.7",
        "--out",
        s(&c),
    ]);
    let look = write(
        d,
        "look.log",
        "0, -0.3, 1.5, 1, 0, -40, 0\n0.8, -0.2, 1.7, 1, 0, -20, 0\n",
    );
    let take = d.join("layered.take.json");
    ok(&[
        "take",
        "layer",
        "import-log",
        s(&c),
        "--layer",
        "swap",
        "--effector",
        "head",
        s(&look),
        "--at",
        "0.8",
        "--out",
        s(&take),
    ]);
    take
}

#[test]
fn flatten_bakes_the_composition_into_the_base() {
    let d = tmp();
    let take = layered_take(d.path());
    let flat = d.path().join("flat.take.json");
    let o = run(&["take", "layer", "flatten", s(&take), "--out", s(&flat)]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("flattened lift, swap"));
    assert!(json(&["take", "layer", "list", s(&flat), "--json"])
        .as_array()
        .unwrap()
        .is_empty());
    for e in ["left_hand", "head"] {
        let every = ["take", "sample", "--effector", e, "--every", "0.0037"];
        let before = csv(&ok(&[&every[..2], &[s(&take)], &every[2..]].concat()));
        let after = csv(&ok(&[&every[..2], &[s(&flat)], &every[2..]].concat()));
        assert_eq!(before.len(), after.len());
        for (b, a) in before.iter().zip(&after) {
            assert!(
                pos(b).distance(pos(a)) < 1e-3,
                "{e} at {}: {b:?} vs {a:?}",
                b[0]
            );
            assert!(
                quat(b).angle_between(quat(a)).to_degrees() < 0.5,
                "{e} at {}",
                b[0]
            );
        }
        // Base keys outside the layer's span are printed identically.
        let span = if e == "left_hand" {
            (0.5, 1.5)
        } else {
            (0.8, 1.6)
        };
        let old = keys(s(&take), e, None);
        let new = keys(s(&flat), e, None);
        for k in old.iter().filter(|k| k[0] < span.0 || k[0] > span.1) {
            assert!(new.contains(k), "{e}: key {k:?} changed");
        }
    }
    // Only the layer named: the other stays.
    let one = d.path().join("one.take.json");
    ok(&[
        "take",
        "layer",
        "flatten",
        s(&take),
        "--layer",
        "swap",
        "--out",
        s(&one),
    ]);
    let list = json(&["take", "layer", "list", s(&one), "--json"]);
    assert_eq!(list.as_array().unwrap().len(), 1);
    assert_eq!(list[0]["name"], "lift");
    assert_eq!(
        keys(s(&one), "left_hand", None),
        keys(s(&take), "left_hand", None)
    );
}

#[test]
fn layer_option_edits_the_layer_track_and_leaves_the_base() {
    let d = tmp();
    let take = layered_take(d.path());
    let t = s(&take);
    let base_lh = keys(t, "left_hand", None);
    let lift = keys(t, "left_hand", Some("lift"));
    // transform --layer: the offsets move, the base does not.
    let tr = d.path().join("tr.take.json");
    ok(&[
        "take",
        "transform",
        t,
        "--effector",
        "all",
        "--translate",
        "0,0.1,0",
        "--layer",
        "lift",
        "--out",
        s(&tr),
    ]);
    let moved = keys(s(&tr), "left_hand", Some("lift"));
    for (a, b) in lift.iter().zip(&moved) {
        assert!((b[2] - a[2] - 0.1).abs() < 1e-12 && a[1] == b[1]);
    }
    assert_eq!(keys(s(&tr), "left_hand", None), base_lh);
    assert_eq!(
        keys(s(&tr), "head", Some("swap")),
        keys(t, "head", Some("swap"))
    );
    // overwrite --layer: a segment of the layer's track is re-recorded.
    let with = write(
        d.path(),
        "new.log",
        "0, 0, 0.3, 0, 0, 0, 0\n0.2, 0, 0.3, 0, 0, 0, 0\n",
    );
    let ow = d.path().join("ow.take.json");
    ok(&[
        "take",
        "overwrite",
        t,
        "--effector",
        "left_hand",
        "--start",
        "0.9",
        "--end",
        "1.1",
        "--with",
        s(&with),
        "--layer",
        "lift",
        "--out",
        s(&ow),
    ]);
    let over = keys(s(&ow), "left_hand", Some("lift"));
    assert!(over.iter().any(|k| k[0] == 0.9 && k[2] == 0.3), "{over:?}");
    assert!(over
        .iter()
        .all(|k| !(k[0] > 0.9 && k[0] < 1.1) || k[2] == 0.3));
    assert_eq!(keys(s(&ow), "left_hand", None), base_lh);
    // optimize --layer: the splice of the layer's track is retimed; the base stays.
    let op = d.path().join("op.take.json");
    ok(&[
        "take",
        "optimize",
        s(&ow),
        "--effector",
        "left_hand",
        "--start",
        "0.9",
        "--end",
        "1.1",
        "--layer",
        "lift",
        "--out",
        s(&op),
    ]);
    let opt = keys(s(&op), "left_hand", Some("lift"));
    assert_ne!(opt, over);
    assert_eq!(opt.first().map(|k| k[0]), over.first().map(|k| k[0]));
    assert_eq!(keys(s(&op), "left_hand", None), base_lh);
    // mirror --layer: within the layer, onto an effector with a base track.
    let m0 = d.path().join("m0.take.json");
    ok(&[
        "take",
        "mirror",
        t,
        "--from",
        "left_hand",
        "--to",
        "right_hand",
        "--out",
        s(&m0),
    ]);
    let m1 = d.path().join("m1.take.json");
    ok(&[
        "take",
        "mirror",
        s(&m0),
        "--from",
        "left_hand",
        "--to",
        "right_hand",
        "--layer",
        "lift",
        "--out",
        s(&m1),
    ]);
    let mirrored = keys(s(&m1), "right_hand", Some("lift"));
    assert_eq!(mirrored.len(), lift.len());
    for (a, b) in lift.iter().zip(&mirrored) {
        assert_eq!([b[0], b[1], b[2], b[3]], [a[0], -a[1], a[2], a[3]]);
    }
    assert_eq!(keys(s(&m1), "left_hand", None), base_lh);
}

#[test]
fn export_bakes_the_composition() {
    let d = tmp();
    let take = layered_take(d.path());
    let flat = d.path().join("flat.take.json");
    ok(&["take", "layer", "flatten", s(&take), "--out", s(&flat)]);
    let bare = d.path().join("bare.take.json");
    let bare1 = d.path().join("bare1.take.json");
    ok(&[
        "take",
        "layer",
        "remove",
        s(&take),
        "--layer",
        "lift",
        "--out",
        s(&bare1),
    ]);
    ok(&[
        "take",
        "layer",
        "remove",
        s(&bare1),
        "--layer",
        "swap",
        "--out",
        s(&bare),
    ]);
    let export = |t: &Path, name: &str| -> Vec<f64> {
        let out = d.path().join(name);
        ok(&[
            "take",
            "export",
            s(t),
            "--format",
            "bvh",
            "--fps",
            "30",
            "--out",
            s(&out),
        ]);
        let text = std::fs::read_to_string(&out).unwrap();
        let motion = &text[text.find("Frame Time").unwrap()..];
        motion
            .lines()
            .skip(1)
            .flat_map(|l| l.split_whitespace().map(|x| x.parse::<f64>().unwrap()))
            .collect()
    };
    let (layered, flattened, base) = (
        export(&take, "l.bvh"),
        export(&flat, "f.bvh"),
        export(&bare, "b.bvh"),
    );
    assert_eq!(layered.len(), flattened.len());
    let max_diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        max_diff(&layered, &flattened) < 0.5,
        "degrees / cm of the baked pose"
    );
    assert!(
        max_diff(&layered, &base) > 2.0,
        "the layers change the exported pose"
    );
}

#[test]
fn bad_layer_input_is_refused_with_one_line() {
    let d = tmp();
    let take = layered_take(d.path());
    let t = s(&take);
    let out = d.path().join("out.take.json");
    let o = Some(out.as_path());
    let log = write(
        d.path(),
        "ok.log",
        "0, 0, 0.1, 0, 0, 0, 0\n1, 0, 0.1, 0, 0, 0, 0\n",
    );
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["take", "layer", "add", t, "--name", "lift"],
            vec!["\"lift\"", "already"],
        ),
        (
            vec!["take", "layer", "add", t, "--name", "x", "--weight", "1.5"],
            vec!["weight 1.5", "[0, 1]"],
        ),
        (
            vec!["take", "layer", "add", t, "--name", "x", "--weight", "-0.1"],
            vec!["weight -0.1"],
        ),
        (
            vec!["take", "layer", "add", t, "--name", "x", "--fade", "-1"],
            vec!["fade -1"],
        ),
        (
            vec!["take", "layer", "add", t, "--name", ""],
            vec!["needs a name"],
        ),
        (
            vec![
                "take", "layer", "set", t, "--layer", "swap", "--rename", "lift",
            ],
            vec!["\"lift\"", "already"],
        ),
        (
            vec![
                "take", "layer", "set", t, "--layer", "swap", "--weight", "2",
            ],
            vec!["weight 2"],
        ),
        (
            vec![
                "take", "layer", "set", t, "--layer", "swap", "--fade", "-0.5",
            ],
            vec!["fade -0.5"],
        ),
        (
            vec!["take", "layer", "set", t, "--layer", "swap"],
            vec!["nothing to do"],
        ),
        (
            vec!["take", "layer", "set", t, "--layer", "nope", "--mute"],
            vec!["no layer \"nope\"", "lift"],
        ),
        (
            vec!["take", "layer", "remove", t, "--layer", "7"],
            vec!["no layer \"7\""],
        ),
        (
            vec![
                "take",
                "layer",
                "import-log",
                t,
                "--layer",
                "nope",
                "--effector",
                "head",
                s(&log),
            ],
            vec!["no layer \"nope\""],
        ),
        (
            vec![
                "take",
                "layer",
                "import-log",
                t,
                "--layer",
                "lift",
                "--effector",
                "root",
                s(&log),
            ],
            vec!["lift", "root needs a base track"],
        ),
        (
            vec![
                "take",
                "layer",
                "import-log",
                t,
                "--layer",
                "lift",
                "--effector",
                "elbow",
                s(&log),
            ],
            vec!["--effector", "elbow"],
        ),
        (
            vec!["take", "layer", "flatten", t, "--layer", "nope"],
            vec!["no layer \"nope\""],
        ),
        (
            vec!["take", "keys", t, "--effector", "head", "--layer", "nope"],
            vec!["no layer \"nope\""],
        ),
        (
            vec!["take", "keys", t, "--effector", "head", "--layer", "lift"],
            vec!["layer \"lift\" has no track for head"],
        ),
        (
            vec![
                "take",
                "overwrite",
                t,
                "--effector",
                "head",
                "--start",
                "0",
                "--end",
                "-1",
                "--with",
                s(&log),
                "--layer",
                "nope",
            ],
            vec!["no layer \"nope\""],
        ),
        (
            vec![
                "take",
                "optimize",
                t,
                "--effector",
                "left_hand",
                "--start",
                "0",
                "--end",
                "1",
                "--layer",
                "nope",
            ],
            vec!["no layer \"nope\""],
        ),
        (
            vec![
                "take",
                "transform",
                t,
                "--effector",
                "all",
                "--scale",
                "2",
                "--layer",
                "nope",
            ],
            vec!["no layer \"nope\""],
        ),
        (
            vec![
                "take",
                "mirror",
                t,
                "--from",
                "left_hand",
                "--to",
                "right_hand",
                "--layer",
                "nope",
            ],
            vec!["no layer \"nope\""],
        ),
        (
            vec![
                "take",
                "mirror",
                t,
                "--from",
                "left_hand",
                "--to",
                "right_hand",
                "--layer",
                "lift",
            ],
            vec!["right_hand needs a base track"],
        ),
    ];
    for (mut args, needles) in cases {
        if args[1] != "keys" {
            args.extend(["--out", s(&out)]);
        }
        refused(&args, &needles, o);
    }
    // Muted layers do not play: flattening one is refused.
    let muted = d.path().join("muted.take.json");
    ok(&[
        "take",
        "layer",
        "set",
        t,
        "--layer",
        "lift",
        "--mute",
        "--out",
        s(&muted),
    ]);
    refused(
        &[
            "take",
            "layer",
            "flatten",
            s(&muted),
            "--layer",
            "lift",
            "--out",
            s(&out),
        ],
        &["\"lift\" is muted"],
        o,
    );
    // A malformed log names its file and line.
    for (text, needle) in [
        (
            "0, 0, 0.1, 0, 0, 0, 0\n1, 0, zero, 0, 0, 0, 0\n",
            "bad.log:2",
        ),
        ("0, 0, 0.1, 0, 0, 0\n", "bad.log:1"),
        (
            "0, 0, 1e308, 0, 0, 0, 0\n",
            "bad.log:1: field 3 (y) is beyond ±10 000 m",
        ),
    ] {
        let bad = write(d.path(), "bad.log", text);
        refused(
            &[
                "take",
                "layer",
                "import-log",
                t,
                "--layer",
                "lift",
                "--effector",
                "left_hand",
                s(&bad),
                "--out",
                s(&out),
            ],
            &[needle],
            o,
        );
    }
    refused(
        &[
            "take",
            "layer",
            "import-log",
            t,
            "--layer",
            "lift",
            "--effector",
            "left_hand",
            s(&log),
            "--at",
            "inf",
            "--out",
            s(&out),
        ],
        &["--at"],
        o,
    );
    // A file whose layer track has no base track, or a duplicate layer name.
    let base_row = r#""tracks":{"head":{"keys":[[0,0,1.6,1,0,0,0,1]]}}"#;
    for (layers, needle) in [
        (
            r#"[{"name":"a","mode":"additive","tracks":{"root":{"keys":[[0,0,0,0,0,0,0,1]]}}}]"#,
            "layers[0].tracks.root",
        ),
        (
            r#"[{"name":"a","mode":"additive"},{"name":"a","mode":"override"}]"#,
            "layers[1].name",
        ),
        (
            r#"[{"name":"a","mode":"additive","weight":-1}]"#,
            "layers[0].weight",
        ),
        (
            r#"[{"name":"a","mode":"additive","fade":-1}]"#,
            "layers[0].fade",
        ),
    ] {
        let bad = write(
            d.path(),
            "bad.take.json",
            &format!(r#"{{"format":"airpuppet.take","version":2,{base_row},"layers":{layers}}}"#),
        );
        refused(
            &["take", "layer", "list", s(&bad)],
            &["bad.take.json", needle],
            None,
        );
        refused(
            &["take", "layer", "flatten", s(&bad), "--out", s(&out)],
            &[needle],
            o,
        );
    }
}

#[test]
fn positions_beyond_the_scene_bounds_are_bad_input() {
    let d = tmp();
    let out = d.path().join("o.take.json");
    let o = Some(out.as_path());
    let log = write(
        d.path(),
        "far.log",
        "0, 0, 1, 0, 0, 0, 0\n0.1, 1e308, 1e308, 1e308, 0, 0, 0\n",
    );
    refused(
        &[
            "take",
            "import-log",
            "--effector",
            "head",
            s(&log),
            "--out",
            s(&out),
        ],
        &["far.log:2", "beyond ±10 000 m"],
        o,
    );
    let far = write(
        d.path(),
        "far.take.json",
        r#"{"format":"airpuppet.take","version":1,"tracks":{"head":{"keys":[[0,0,0,0,0,0,0,1],[1,0,-10000.001,0,0,0,0,1]]}}}"#,
    );
    refused(
        &[
            "take",
            "sample",
            s(&far),
            "--effector",
            "head",
            "--time",
            "0.5",
        ],
        &["far.take.json", "tracks.head.keys[1]", "beyond ±10 000 m"],
        None,
    );
    // Times beyond ±1e9 s, or keys closer than 1e-290 s, could overflow the curve's slopes.
    for (text, needle) in [
        (
            "0, 0, 0, 0, 0, 0, 0\n2e9, 0, 0, 0, 0, 0, 0\n",
            "far.log:2: key 1: time 2e9 s is beyond",
        ),
        (
            "0, 0, 0, 0, 0, 0, 0\n1e-300, 1, 0, 0, 0, 0, 0\n",
            "far.log:2: key 1: 1e-300 s after",
        ),
    ] {
        let log = write(d.path(), "far.log", text);
        refused(
            &[
                "take",
                "import-log",
                "--effector",
                "head",
                s(&log),
                "--out",
                s(&out),
            ],
            &[needle],
            o,
        );
    }
    // Just inside the bounds: accepted, and sampling anywhere gives finite numbers.
    let edge = write(
        d.path(),
        "edge.log",
        "0, -10000, 10000, -10000, 0, 0, 0\n1e-280, 10000, -10000, 10000, 0, 0, 0\n999999999, 0, 0, 0, 1e300, -1e300, 7\n",
    );
    ok(&[
        "take",
        "import-log",
        "--effector",
        "head",
        s(&edge),
        "--out",
        s(&out),
    ]);
    let rows = csv(&ok(&[
        "take",
        "sample",
        s(&out),
        "--effector",
        "head",
        "--time",
        "-1e308",
        "0",
        "1e-290",
        "5e-281",
        "1e8",
        "1e308",
    ]));
    assert!(rows.iter().flatten().all(|x| x.is_finite()), "{rows:?}");
    assert!(
        rows.iter()
            .all(|r| r[1..4].iter().all(|x| x.abs() <= 10_000.0)),
        "{rows:?}"
    );
    // A capture whose palm lies beyond 10 km: the file and line are named.
    let cap = write(
        d.path(),
        "far.jsonl",
        &[100.0, 1e12]
            .iter()
            .enumerate()
            .map(|(i, x)| {
                format!(
                    r#"{{"timestamp":{},"hands":[{{"id":1,"type":"right","palmPosition":[{x},200,0],"palmNormal":[0,-1,0],"direction":[0,0,-1],"grabStrength":1,"pinchStrength":0}}]}}"#,
                    1000 + i * 8333
                ) + "\n"
            })
            .collect::<String>(),
    );
    let csv_out = d.path().join("f.csv");
    refused(
        &["stream", "filter", s(&cap), "--out", s(&csv_out)],
        &["far.jsonl line 2", "beyond ±10 000 m"],
        Some(&csv_out),
    );
    refused(
        &[
            "record",
            "--source",
            &format!("replay:{}", s(&cap)),
            "--effector",
            "right_hand",
            "--out",
            s(&out),
        ],
        &["far.jsonl line 2", "beyond ±10 000 m"],
        None,
    );
}

#[test]
fn recover_places_a_recording_into_its_layer() {
    use airpuppet::io::journal::{JournalHeader, JournalWriter};
    let d = tmp();
    let take = layered_take(d.path());
    let state = d.path().join("state");
    let dir = state.join("airpuppet").join("journal");
    // Into the existing layer `lift` (offsets), and into a layer the saved take does not have.
    for (file, layer, mode) in [
        ("a", "lift", airpuppet::core::LayerMode::Additive),
        ("b", "late", airpuppet::core::LayerMode::Override),
    ] {
        let header = JournalHeader::new(
            Some(take.clone()),
            file,
            airpuppet::core::Effector::LeftHand,
            0.6,
            None,
            false,
        )
        .in_layer(layer, mode);
        let mut w = JournalWriter::create(&dir, file, &header).unwrap();
        for i in 0..=30 {
            let t = i as f64 / 60.0;
            w.push(t, DVec3::new(0.0, 0.2 + t * 0.01, 0.0), DQuat::IDENTITY)
                .unwrap();
        }
        w.flush().unwrap();
    }
    let o = bin()
        .arg("recover")
        .env("XDG_STATE_HOME", &state)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let paths: Vec<String> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(paths.len(), 2, "{paths:?}");
    let a = &paths[0];
    assert!(a.ends_with("a.recovered.take.json"), "{a}");
    assert_eq!(
        keys(a, "left_hand", None),
        keys(s(&take), "left_hand", None)
    );
    let lift = keys(a, "left_hand", Some("lift"));
    let at = lift
        .iter()
        .position(|k| k[0] == 0.6)
        .expect("a key at the start");
    assert!((lift[at][2] - 0.2).abs() < 1e-9, "{:?}", lift[at]);
    let end = lift.last().map_or(0.0, |k| k[0]);
    assert!(
        (end - 1.1).abs() < 1e-9,
        "an open overwrite from 0.6 ends at {end}"
    );
    let b = &paths[1];
    let list = json(&["take", "layer", "list", b, "--json"]);
    assert_eq!(list[2]["name"], "late", "made again on top");
    assert_eq!(list[2]["mode"], "override");
    assert_eq!(keys(b, "left_hand", Some("late"))[0][0], 0.6);
}
