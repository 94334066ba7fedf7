//! Layers through the real binary (DESIGN §3.8, §6, §7): the frozen version 2 file, every
//! `take layer` subcommand, `--layer` on the other take commands, `take sample --base`, export
//! of the composition and recovery into a layer. Bad input is in `cli_layer_bad.rs`.

mod cli_common;
use cli_common::layers::{base_take, layered_take};
use cli_common::*;

use glam::{DQuat, DVec3};

const V2: &str = "take_v2.take.json";

fn json(line: &str) -> serde_json::Value {
    serde_json::from_str(&ok_line(line)).unwrap()
}

/// Asserts that `layer` (one of `take layer list --json`) has each field of `want` as given
/// (numbers compared as `f64`).
fn assert_fields(layer: &serde_json::Value, want: serde_json::Value) {
    for (field, v) in want.as_object().expect("fields") {
        match v.as_f64() {
            Some(n) => assert_eq!(layer[field].as_f64(), Some(n), "{field} of {layer}"),
            None => assert_eq!(&layer[field], v, "{field} of {layer}"),
        }
    }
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

/// `take sample` rows for `e` at `times` (the composition, or the base with `base`).
fn sample(take: &str, e: &str, times: &[f64], base: bool) -> Vec<[f64; 8]> {
    let ts: Vec<String> = times.iter().map(|t| t.to_string()).collect();
    let base = if base { "--base" } else { "" };
    csv(&ok_line(&format!(
        "take sample {take} --effector {e} --time {} {base}",
        ts.join(" ")
    )))
}

/// `take keys` rows of `e` in the base or in `layer`.
fn keys(take: &str, e: &str, layer: Option<&str>) -> Vec<[f64; 8]> {
    let layer = layer.map_or(String::new(), |l| format!("--layer {l}"));
    csv(&ok_line(&format!(
        "take keys {take} --effector {e} {layer}"
    )))
}

#[test]
fn frozen_version_2_file_loads_with_its_layers() {
    let f = fixture(V2);
    let v = json(&format!("take info {f} --json"));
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
        json(&format!("take layer list {f} --json")),
        v["layers"],
        "layer list and info agree"
    );
    // The override layer's track is stored in the base64 form.
    let look = keys(&f, "head", Some("look"));
    assert_eq!(look.len(), 3);
    assert_eq!(&look[1][..4], &[1.0, 0.25, 1.75, 1.0]);
    assert_eq!(keys(&f, "head", Some("1")), look, "a layer by index");
    let text = ok_line(&format!("take info {f}"));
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
    // --every runs over the whole take, and nothing evaluates to NaN.
    let every = csv(&ok_line(&format!(
        "take sample {f} --effector left_hand --every 0.01"
    )));
    assert_eq!(every.len(), 201);
    assert!(every.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn add_set_remove_and_import_a_log_into_a_layer() {
    let d = tmp();
    let base = base_take(d.path());
    let [a, b, c, e, f, g] =
        ["a", "b", "c", "e", "f", "g"].map(|n| d.path().join(format!("{n}.take.json")));
    let (base, a, b, c, e, f, g) = (s(&base), s(&a), s(&b), s(&c), s(&e), s(&f), s(&g));
    let o = run(&words(&format!(
        "take layer add {base} --name lift --fade 0 --out {a}"
    )));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 layer"));
    ok_line(&format!(
        "take layer add {a} --name swap --mode override --weight 0.4 --out {b}"
    ));
    let list = json(&format!("take layer list {b} --json"));
    assert_fields(
        &list[0],
        serde_json::json!({"name": "lift", "weight": 1.0, "fade": 0.0}),
    );
    // Added on top, with the default fade.
    assert_fields(
        &list[1],
        serde_json::json!({"name": "swap", "mode": "override", "weight": 0.4, "fade": 0.2}),
    );
    // An offset of +0.1 m in y from t = 0.5 to 1.5, imported at --at 0.5.
    let up = write(
        d.path(),
        "up.log",
        "0, 0, 0.1, 0, 0, 0, 0\n1, 0, 0.1, 0, 0, 0, 0\n",
    );
    ok_line(&format!(
        "take layer import-log {b} --layer lift --effector left_hand {} --at 0.5 --out {c}",
        s(&up)
    ));
    let lk = keys(c, "left_hand", Some("lift"));
    assert_eq!(lk.iter().map(|r| r[0]).collect::<Vec<_>>(), [0.5, 1.5]);
    let times = [0.4, 0.5, 1.0, 1.5, 1.6];
    let comp = sample(c, "left_hand", &times, false);
    let bs = sample(c, "left_hand", &times, true);
    for (i, inside) in [false, true, true, true, false].into_iter().enumerate() {
        let dy = comp[i][2] - bs[i][2];
        let want = if inside { 0.1 } else { 0.0 };
        assert!((dy - want).abs() < 1e-12, "row {i}: dy {dy}");
    }
    assert_eq!(keys(c, "left_hand", None), keys(base, "left_hand", None));
    // set: weight, fade, mute, rename; then solo, unmute.
    ok_line(&format!(
        "take layer set {c} --layer lift --weight 0.5 --fade 0.1 --mute --rename raise --out {e}"
    ));
    let list = json(&format!("take layer list {e} --json"));
    assert_fields(
        &list[0],
        serde_json::json!({"name": "raise", "weight": 0.5, "fade": 0.1, "muted": true,
            "active": false}),
    );
    assert_eq!(
        sample(e, "left_hand", &[1.0], false)[0],
        bs[2],
        "muted adds nothing"
    );
    ok_line(&format!(
        "take layer set {e} --layer 0 --unmute --solo --out {f}"
    ));
    let list = json(&format!("take layer list {f} --json"));
    assert_eq!(list[0]["active"], true);
    assert_eq!(list[1]["active"], false, "silenced by the solo");
    let half = sample(f, "left_hand", &[1.0], false);
    assert!((half[0][2] - bs[2][2] - 0.05).abs() < 1e-12, "weight 0.5");
    ok_line(&format!("take layer remove {f} --layer raise --out {g}"));
    let list = json(&format!("take layer list {g} --json"));
    assert_eq!(list.as_array().unwrap().len(), 1);
    assert_eq!(list[0]["name"], "swap");
    assert_eq!(
        ok_line(&format!("take layer list {base}")).trim(),
        "no layers"
    );
}

#[test]
fn flatten_bakes_the_composition_into_the_base() {
    let d = tmp();
    let take = layered_take(d.path());
    let (t, flat, one) = (
        s(&take),
        d.path().join("flat.take.json"),
        d.path().join("one.take.json"),
    );
    let o = run(&words(&format!(
        "take layer flatten {t} --out {}",
        s(&flat)
    )));
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("flattened lift, swap"));
    let flat = s(&flat);
    assert_eq!(
        json(&format!("take layer list {flat} --json")),
        serde_json::json!([])
    );
    for (e, span) in [("left_hand", (0.5, 1.5)), ("head", (0.8, 1.6))] {
        let every = |take: &str| {
            csv(&ok_line(&format!(
                "take sample {take} --effector {e} --every 0.0037"
            )))
        };
        let (before, after) = (every(t), every(flat));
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
        let new = keys(flat, e, None);
        for k in keys(t, e, None)
            .iter()
            .filter(|k| k[0] < span.0 || k[0] > span.1)
        {
            assert!(new.contains(k), "{e}: key {k:?} changed");
        }
    }
    // Only the layer named: the other stays.
    ok_line(&format!(
        "take layer flatten {t} --layer swap --out {}",
        s(&one)
    ));
    let list = json(&format!("take layer list {} --json", s(&one)));
    assert_eq!(list.as_array().unwrap().len(), 1);
    assert_eq!(list[0]["name"], "lift");
    assert_eq!(keys(s(&one), "left_hand", None), keys(t, "left_hand", None));
}

#[test]
fn layer_option_edits_the_layer_track_and_leaves_the_base() {
    let d = tmp();
    let take = layered_take(d.path());
    let t = s(&take);
    let [tr, ow, op, m0, m1] =
        ["tr", "ow", "op", "m0", "m1"].map(|n| d.path().join(format!("{n}.take.json")));
    let (tr, ow, op, m0, m1) = (s(&tr), s(&ow), s(&op), s(&m0), s(&m1));
    let base_lh = keys(t, "left_hand", None);
    let lift = keys(t, "left_hand", Some("lift"));
    // transform --layer: the offsets move, the base does not.
    ok_line(&format!(
        "take transform {t} --effector all --translate 0,0.1,0 --layer lift --out {tr}"
    ));
    for (a, b) in lift.iter().zip(&keys(tr, "left_hand", Some("lift"))) {
        assert!((b[2] - a[2] - 0.1).abs() < 1e-12 && a[1] == b[1]);
    }
    assert_eq!(keys(tr, "left_hand", None), base_lh);
    assert_eq!(
        keys(tr, "head", Some("swap")),
        keys(t, "head", Some("swap"))
    );
    // overwrite --layer: a segment of the layer's track is re-recorded.
    let with = write(
        d.path(),
        "new.log",
        "0, 0, 0.3, 0, 0, 0, 0\n0.2, 0, 0.3, 0, 0, 0, 0\n",
    );
    ok_line(&format!(
        "take overwrite {t} --effector left_hand --start 0.9 --end 1.1 --with {} --layer lift --out {ow}",
        s(&with)
    ));
    let over = keys(ow, "left_hand", Some("lift"));
    assert!(over.iter().any(|k| k[0] == 0.9 && k[2] == 0.3), "{over:?}");
    assert!(over
        .iter()
        .all(|k| !(k[0] > 0.9 && k[0] < 1.1) || k[2] == 0.3));
    assert_eq!(keys(ow, "left_hand", None), base_lh);
    // optimize --layer: the splice of the layer's track is retimed; the base stays.
    ok_line(&format!(
        "take optimize {ow} --effector left_hand --start 0.9 --end 1.1 --layer lift --out {op}"
    ));
    let opt = keys(op, "left_hand", Some("lift"));
    assert_ne!(opt, over);
    assert_eq!(opt.first().map(|k| k[0]), over.first().map(|k| k[0]));
    assert_eq!(keys(op, "left_hand", None), base_lh);
    // mirror --layer: within the layer, onto an effector with a base track.
    ok_line(&format!(
        "take mirror {t} --from left_hand --to right_hand --out {m0}"
    ));
    ok_line(&format!(
        "take mirror {m0} --from left_hand --to right_hand --layer lift --out {m1}"
    ));
    let mirrored = keys(m1, "right_hand", Some("lift"));
    assert_eq!(mirrored.len(), lift.len());
    for (a, b) in lift.iter().zip(&mirrored) {
        assert_eq!([b[0], b[1], b[2], b[3]], [a[0], -a[1], a[2], a[3]]);
    }
    assert_eq!(keys(m1, "left_hand", None), base_lh);
}

#[test]
fn export_bakes_the_composition() {
    let d = tmp();
    let take = layered_take(d.path());
    let [flat, bare1, bare] =
        ["flat", "bare1", "bare"].map(|n| d.path().join(format!("{n}.take.json")));
    let (t, flat, bare1, bare) = (s(&take), s(&flat), s(&bare1), s(&bare));
    ok_line(&format!("take layer flatten {t} --out {flat}"));
    ok_line(&format!("take layer remove {t} --layer lift --out {bare1}"));
    ok_line(&format!(
        "take layer remove {bare1} --layer swap --out {bare}"
    ));
    let export = |take: &str, name: &str| -> Vec<f64> {
        let out = d.path().join(name);
        ok_line(&format!(
            "take export {take} --format bvh --fps 30 --out {}",
            s(&out)
        ));
        let text = std::fs::read_to_string(&out).unwrap();
        let motion = &text[text.find("Frame Time").unwrap()..];
        motion
            .lines()
            .skip(1)
            .flat_map(|l| l.split_whitespace().map(|x| x.parse::<f64>().unwrap()))
            .collect()
    };
    let (layered, flattened, base) = (
        export(t, "l.bvh"),
        export(flat, "f.bvh"),
        export(bare, "b.bvh"),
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
fn recover_places_a_recording_into_its_layer() {
    use airpuppet::core::{Effector, LayerMode};
    use airpuppet::io::journal::{JournalHeader, JournalWriter};
    let d = tmp();
    let take = layered_take(d.path());
    let state = d.path().join("state");
    let dir = state.join("airpuppet").join("journal");
    // Into the existing layer `lift` (offsets), and into a layer the saved take does not have.
    for (file, layer, mode) in [
        ("a", "lift", LayerMode::Additive),
        ("b", "late", LayerMode::Override),
    ] {
        let header = JournalHeader::new(
            Some(take.clone()),
            file,
            Effector::LeftHand,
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
    let list = json(&format!("take layer list {b} --json"));
    assert_eq!(list[2]["name"], "late", "made again on top");
    assert_eq!(list[2]["mode"], "override");
    assert_eq!(keys(b, "left_hand", Some("late"))[0][0], 0.6);
}
