//! Bad input to the layer commands and out-of-bounds data, through the real binary: exit code
//! 2, one line on stderr naming what is wrong (file, line or field), `--out` untouched.

mod cli_common;
use cli_common::layers::layered_take;
use cli_common::*;

use std::path::Path;

/// `COMMAND LOG --out OUT` for a log of `text` written as `name` in `dir`: refused, naming
/// each of `needles`, with nothing written to `out`.
fn refused_log(
    dir: &Path,
    (name, text): (&str, &str),
    command: &str,
    needles: &[&str],
    out: &Path,
) {
    let log = write(dir, name, text);
    let line = format!("{command} {} --out {}", s(&log), s(out));
    refused(&words(&line), needles, Some(out));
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
    let log = s(&log);
    let no_layer = "no layer \"nope\"";
    let cases: [(String, &[&str]); 21] = [
        (
            format!("layer add {t} --name lift"),
            &["\"lift\"", "already"],
        ),
        (
            format!("layer add {t} --name x --weight 1.5"),
            &["weight 1.5", "[0, 1]"],
        ),
        (
            format!("layer add {t} --name x --weight -0.1"),
            &["weight -0.1"],
        ),
        (format!("layer add {t} --name x --fade -1"), &["fade -1"]),
        (
            format!("layer set {t} --layer swap --rename lift"),
            &["\"lift\"", "already"],
        ),
        (
            format!("layer set {t} --layer swap --weight 2"),
            &["weight 2"],
        ),
        (
            format!("layer set {t} --layer swap --fade -0.5"),
            &["fade -0.5"],
        ),
        (format!("layer set {t} --layer swap"), &["nothing to do"]),
        (
            format!("layer set {t} --layer nope --mute"),
            &[no_layer, "0 \"lift\", 1 \"swap\""],
        ),
        (format!("layer remove {t} --layer 7"), &["no layer \"7\""]),
        (
            format!("layer import-log {t} --layer nope --effector head {log}"),
            &[no_layer],
        ),
        (
            format!("layer import-log {t} --layer lift --effector root {log}"),
            &[
                "\"lift\"",
                "a layer track for root needs a base track for root",
            ],
        ),
        (
            format!("layer import-log {t} --layer lift --effector elbow {log}"),
            &["--effector", "elbow"],
        ),
        (
            format!("layer import-log {t} --layer lift --effector head {log} --at inf"),
            &["--at"],
        ),
        (format!("layer flatten {t} --layer nope"), &[no_layer]),
        (
            format!("overwrite {t} --effector head --start 0 --end -1 --with {log} --layer nope"),
            &[no_layer],
        ),
        (
            format!("optimize {t} --effector left_hand --start 0 --end 1 --layer nope"),
            &[no_layer],
        ),
        (
            format!("transform {t} --effector all --scale 2 --layer nope"),
            &[no_layer],
        ),
        (
            format!("mirror {t} --from left_hand --to right_hand --layer nope"),
            &[no_layer],
        ),
        (
            format!("mirror {t} --from left_hand --to right_hand --layer lift"),
            &["right_hand needs a base track"],
        ),
        (
            format!("overwrite {t} --effector head --start 0 --end -1 --with {log} --layer lift"),
            &["layer \"lift\" has no track for head"],
        ),
    ];
    for (line, needles) in cases {
        let line = format!("take {line} --out {}", s(&out));
        refused(&words(&line), needles, o);
    }
    refused(
        &["take", "layer", "add", t, "--name", "", "--out", s(&out)],
        &["needs a name"],
        o,
    );
    for line in [
        format!("take keys {t} --effector head --layer nope"),
        format!("take keys {t} --effector head --layer lift"),
    ] {
        refused(&words(&line), &["layer"], None);
    }
    // Muted layers do not play: flattening one is refused.
    let muted = d.path().join("muted.take.json");
    ok_line(&format!(
        "take layer set {t} --layer lift --mute --out {}",
        s(&muted)
    ));
    let line = format!(
        "take layer flatten {} --layer lift --out {}",
        s(&muted),
        s(&out)
    );
    refused(&words(&line), &["\"lift\" is muted"], o);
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
        let import = format!("take layer import-log {t} --layer lift --effector left_hand");
        refused_log(d.path(), ("bad.log", text), &import, &[needle], &out);
    }
    // A file whose layers break the rules names the field.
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
        let text =
            format!(r#"{{"format":"airpuppet.take","version":2,{base_row},"layers":{layers}}}"#);
        let bad = write(d.path(), "bad.take.json", &text);
        refused(
            &["take", "layer", "list", s(&bad)],
            &["bad.take.json", needle],
            None,
        );
        let line = format!("take layer flatten {} --out {}", s(&bad), s(&out));
        refused(&words(&line), &[needle], o);
    }
}

#[test]
fn positions_beyond_the_scene_bounds_are_bad_input() {
    let d = tmp();
    let out = d.path().join("o.take.json");
    let import = "take import-log --effector head";
    refused_log(
        d.path(),
        (
            "far.log",
            "0, 0, 1, 0, 0, 0, 0\n0.1, 1e308, 1e308, 1e308, 0, 0, 0\n",
        ),
        import,
        &["far.log:2", "beyond ±10 000 m"],
        &out,
    );
    let far = write(
        d.path(),
        "far.take.json",
        r#"{"format":"airpuppet.take","version":1,"tracks":{"head":{"keys":[[0,0,0,0,0,0,0,1],[1,0,-10000.001,0,0,0,0,1]]}}}"#,
    );
    refused(
        &words(&format!(
            "take sample {} --effector head --time 0.5",
            s(&far)
        )),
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
        refused_log(d.path(), ("far.log", text), import, &[needle], &out);
    }
    // Just inside the bounds: accepted, and sampling anywhere gives finite numbers within them.
    let edge = write(
        d.path(),
        "edge.log",
        "0, -10000, 10000, -10000, 0, 0, 0\n1e-280, 10000, -10000, 10000, 0, 0, 0\n999999999, 0, 0, 0, 1e300, -1e300, 7\n",
    );
    ok_line(&format!(
        "take import-log --effector head {} --out {}",
        s(&edge),
        s(&out)
    ));
    let rows = csv(&ok_line(&format!(
        "take sample {} --effector head --time -1e308 0 1e-290 5e-281 1e8 1e308",
        s(&out)
    )));
    assert!(rows.iter().flatten().all(|x| x.is_finite()), "{rows:?}");
    assert!(
        rows.iter()
            .all(|r| r[1..4].iter().all(|x| x.abs() <= 10_000.0)),
        "{rows:?}"
    );
    // A capture whose palm lies beyond 10 km: the file and line are named.
    let cap: String = [100.0, 1e12]
        .iter()
        .enumerate()
        .map(|(i, x)| {
            format!(
                r#"{{"timestamp":{},"hands":[{{"id":1,"type":"right","palmPosition":[{x},200,0],"palmNormal":[0,-1,0],"direction":[0,0,-1],"grabStrength":1,"pinchStrength":0}}]}}"#,
                1000 + i * 8333
            ) + "\n"
        })
        .collect();
    let cap = write(d.path(), "far.jsonl", &cap);
    let csv_out = d.path().join("f.csv");
    let line = format!("stream filter {} --out {}", s(&cap), s(&csv_out));
    refused(
        &words(&line),
        &["far.jsonl line 2", "beyond ±10 000 m"],
        Some(&csv_out),
    );
    let rec = d.path().join("rec.take.json");
    let line = format!(
        "record --source replay:{} --effector right_hand --out {}",
        s(&cap),
        s(&rec)
    );
    refused(
        &words(&line),
        &["far.jsonl line 2", "beyond ±10 000 m"],
        Some(&rec),
    );
}
