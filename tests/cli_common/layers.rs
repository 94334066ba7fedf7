//! Takes with layers for the command-line tests, made through the real binary from logs.

use std::path::{Path, PathBuf};

use super::{ok_line, s, write};

/// A take with a base `left_hand` and `head`, written from logs.
pub fn base_take(d: &Path) -> PathBuf {
    let lh: String = (0..=40)
        .map(|i| {
            let t = i as f64 * 0.05;
            let dt = if i == 0 { 0.0 } else { 0.05 };
            let (x, y) = (0.3 + 0.1 * (t * 2.0).sin(), 1.0 + 0.05 * t);
            format!("{dt}, {x}, {y}, 0.2, 0, {}, 0\n", 10.0 * t)
        })
        .collect();
    let lh = write(d, "lh.log", &lh);
    let head = write(
        d,
        "head.log",
        "0, 0, 1.6, 1, 0, 0, 0\n2, 0.4, 1.6, 1, 0, 30, 0\n",
    );
    let take = d.join("base.take.json");
    ok_line(&format!(
        "take import-log --effector left_hand {} --effector head {} --out {}",
        s(&lh),
        s(&head),
        s(&take)
    ));
    take
}

/// The base take with an additive layer `lift` on `left_hand` over [0.5, 1.5] (fade 0.2) and an
/// override layer `swap` (weight 0.7) on `head` over [0.8, 1.6].
pub fn layered_take(d: &Path) -> PathBuf {
    let base = base_take(d);
    let [a, b, c, take] = ["l1", "l2", "l3", "layered"].map(|n| d.join(format!("{n}.take.json")));
    let wave: String = (0..=20)
        .map(|i| {
            let dt = if i == 0 { 0.0 } else { 0.05 };
            format!("{dt}, {}, 0.1, 0, 5, 0, 0\n", 0.02 * (i as f64 * 0.7).sin())
        })
        .collect();
    let wave = write(d, "wave.log", &wave);
    let look = write(
        d,
        "look.log",
        "0, -0.3, 1.5, 1, 0, -40, 0\n0.8, -0.2, 1.7, 1, 0, -20, 0\n",
    );
    for line in [
        format!("take layer add {} --name lift --out {}", s(&base), s(&a)),
        format!(
            "take layer import-log {} --layer lift --effector left_hand {} --at 0.5 --out {}",
            s(&a),
            s(&wave),
            s(&b)
        ),
        format!(
            "take layer add {} --name swap --mode override --weight 0.7 --out {}",
            s(&b),
            s(&c)
        ),
        format!(
            "take layer import-log {} --layer swap --effector head {} --at 0.8 --out {}",
            s(&c),
            s(&look),
            s(&take)
        ),
    ] {
        ok_line(&line);
    }
    take
}
