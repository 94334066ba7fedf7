//! The plot tool run as a program on the committed measurements (`docs/data/*.csv`) and on a
//! real screenshot-sized picture: the pictures it writes, and its refusals of bad input (exit 2,
//! one line naming file, line and field, `--out` untouched).

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_airpuppet-plots");

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/data")
        .join(name)
}

/// Width, height and RGB bytes of a PNG written by the tool.
fn load(p: &Path) -> (u32, u32, Vec<u8>) {
    let d = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(p).expect("png"),
    ));
    let mut r = d.read_info().expect("png header");
    let mut buf = vec![0; r.output_buffer_size().expect("size")];
    let f = r.next_frame(&mut buf).expect("png frame");
    assert_eq!(f.color_type, png::ColorType::Rgb);
    buf.truncate(f.buffer_size());
    (f.width, f.height, buf)
}

fn count(rgb: &[u8], pred: impl Fn([u8; 3]) -> bool) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| pred([p[0], p[1], p[2]]))
        .count()
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("run airpuppet-plots")
}

#[test]
fn filter_tuning_plot_marks_the_chosen_setting() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("tuning.png");
    let csv = data("filter_tuning.csv");
    let o = run(&[
        "filter-tuning",
        csv.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, rgb) = load(&out);
    assert_eq!((w, h), (1400, 620));
    let red = count(&rgb, |p| p[0] > 180 && p[1] < 80 && p[2] < 80);
    let blue = count(&rgb, |p| p[2] > 150 && p[0] < 120 && p[1] < 150);
    assert!(
        red > 200,
        "the chosen point is circled in red: {red} pixels"
    );
    assert!(blue > 1000, "the sweep's points are drawn: {blue} pixels");
    // Without the chosen row the plot has nothing to mark: refused.
    let text = std::fs::read_to_string(&csv).expect("csv");
    let without: String = text
        .lines()
        .filter(|l| !l.starts_with("chosen,"))
        .map(|l| format!("{l}\n"))
        .collect();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, without).expect("write");
    let out2 = dir.path().join("none.png");
    let o = run(&[
        "filter-tuning",
        bad.to_str().expect("utf-8"),
        "--out",
        out2.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no row of kind chosen"));
    assert!(!out2.exists());
}

#[test]
fn frame_time_plot_draws_every_case_and_the_budget() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("frames.png");
    let csv = data("editor_frames.csv");
    let o = run(&[
        "frame-times",
        csv.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, rgb) = load(&out);
    assert_eq!((w, h), (1000, 620));
    let green = count(&rgb, |p| p == [40, 150, 70]);
    let red = count(&rgb, |p| p[0] > 180 && p[1] < 80 && p[2] < 80);
    assert!(green > 500, "the vkcube bar: {green} pixels");
    assert!(red > 300, "the budget line: {red} pixels");
}

#[test]
fn bad_input_names_file_line_and_field_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out.png");
    std::fs::write(&out, b"keep").expect("write");
    let header = "case,source,median_min_ms,median_max_ms,p95_max_ms\n";
    for (body, want) in [
        (
            "vkcube,vkcube,4.9,4.9,\nx,window,NaN,8,9\n",
            "f.csv:3: field median_min_ms",
        ),
        (
            "vkcube,vkcube,4.9,4.9,\nx,gpu,8,8,9\n",
            "f.csv:3: field source",
        ),
        (
            "vkcube,vkcube,4.9,4.9,\nx,window,8,8\n",
            "f.csv:3: 4 fields",
        ),
        ("x,window,8,8,9\n", "exactly one row with source vkcube"),
        (
            "vkcube,vkcube,4.9,4.9,\nx,window,8,8,7\n",
            "f.csv:3: field p95_max_ms",
        ),
    ] {
        let csv = dir.path().join("f.csv");
        std::fs::write(&csv, format!("{header}{body}")).expect("write");
        let o = run(&[
            "frame-times",
            csv.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{body}: {err}");
        assert!(err.contains(want), "{body}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert_eq!(
            std::fs::read(&out).expect("out"),
            b"keep",
            "--out untouched"
        );
    }
    let o = run(&["frame-times", "--out", out.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn labels_are_drawn_over_the_picture_at_their_points() {
    let dir = tempfile::tempdir().expect("tmp");
    // A dark 640x360 picture, as the editor's background is.
    let shot = dir.path().join("shot.png");
    {
        let f = std::fs::File::create(&shot).expect("create");
        let mut e = png::Encoder::new(f, 640, 360);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        let mut w = e.write_header().expect("header");
        w.write_image_data(&vec![30; 640 * 360 * 3]).expect("data");
    }
    let labels = dir.path().join("l.labels");
    std::fs::write(
        &labels,
        "# callouts\n100 100 viewport\n600 300 status line\n",
    )
    .expect("write");
    let out = dir.path().join("out.png");
    let s = |p: &Path| p.to_str().expect("utf-8").to_string();
    let o = run(&["label", &s(&shot), &s(&labels), "--out", &s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, rgb) = load(&out);
    assert_eq!((w, h), (640, 360));
    let ink = |x: usize, y: usize| {
        let r = 14;
        (y - r..y + r).any(|yy| {
            (x - r..x + r).any(|xx| {
                let i = (yy * 640 + xx) * 3;
                rgb[i] > 200 && rgb[i + 1] > 150 && rgb[i + 2] < 80
            })
        })
    };
    assert!(ink(100, 100) && ink(600, 300), "a ring at each point");
    assert!(!ink(300, 40), "the rest of the picture is left alone");
    std::fs::write(&labels, "100 400 below the picture\n").expect("write");
    let o = run(&[
        "label",
        &s(&shot),
        &s(&labels),
        "--out",
        &s(&dir.path().join("x.png")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("l.labels:1: field Y"));
}
