//! The desktop editor's test harness, shared by the end-to-end test files: a display (an
//! `Xvfb` started once when `DISPLAY` is unset), a session directory running the real binary
//! with a `--script`, the demo take and screenshots read back as pixels.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use airpuppet::core::{Effector, Take, Track};
use airpuppet::io::take_file;

pub const BIN: &str = env!("CARGO_BIN_EXE_airpuppet");

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The display to use: `DISPLAY`, or an `Xvfb` started once for this test binary.
pub fn display() -> Option<String> {
    static XVFB: OnceLock<Option<(Mutex<Xvfb>, String)>> = OnceLock::new();
    if let Ok(d) = std::env::var("DISPLAY") {
        if !d.is_empty() {
            return Some(d);
        }
    }
    XVFB.get_or_init(|| {
        let n = 150 + std::process::id() % 100;
        let child = Command::new("Xvfb")
            .arg(format!(":{n}"))
            .args(["-screen", "0", "1280x720x24", "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let guard = Xvfb(child);
        let socket = format!("/tmp/.X11-unix/X{n}");
        let start = Instant::now();
        while !Path::new(&socket).exists() {
            if start.elapsed() > Duration::from_secs(10) {
                return None;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Some((Mutex::new(guard), format!(":{n}")))
    })
    .as_ref()
    .map(|(_, d)| d.clone())
}

#[macro_export]
macro_rules! need_display {
    () => {
        match $crate::window_common::display() {
            Some(d) => d,
            None => {
                println!(
                    "notice: no DISPLAY and no Xvfb (apt-get install xvfb): editor test skipped"
                );
                return;
            }
        }
    };
}

/// The display and a fresh [`Session`] of an editor test; without a display, the test is
/// skipped as by [`need_display`].
#[macro_export]
macro_rules! need_session {
    () => {
        (
            $crate::need_display!(),
            $crate::window_common::Session::new(),
        )
    };
}

pub struct Session {
    pub dir: tempfile::TempDir,
}

impl Session {
    pub fn new() -> Session {
        Session {
            dir: tempfile::tempdir().expect("tempdir"),
        }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    pub fn command(&self, display: &str) -> Command {
        let mut c = Command::new(BIN);
        c.current_dir(self.dir.path())
            .env("DISPLAY", display)
            .env_remove("WAYLAND_DISPLAY")
            .env("XDG_STATE_HOME", self.path("state"))
            .env("AIRPUPPET_VALIDATION", "1");
        c
    }

    pub fn run(&self, display: &str, args: &[&str], script: &str) -> Output {
        let s = self.path("script.txt");
        std::fs::write(&s, script).expect("script");
        let out = self
            .command(display)
            .arg("edit")
            .args(args)
            .arg("--script")
            .arg(&s)
            .arg("--exit-after")
            .arg("40")
            .output()
            .expect("run the editor");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success(),
            "editor failed ({:?}):\n{stderr}",
            out.status.code()
        );
        out
    }
}

impl Session {
    /// The demo take copied into the session as `NAME.take.json`.
    pub fn demo_copy(&self, name: &str) -> PathBuf {
        let p = self.path(&format!("{name}.take.json"));
        take_file::save(&p, &demo()).expect("copy of the demo take");
        p
    }

    /// `edit TAKE MORE… --source mouse --save-on-exit SAVED` running `script`: its stderr.
    pub fn edit_saving(
        &self,
        display: &str,
        (take, more): (&Path, &[&str]),
        saved: &Path,
        script: &str,
    ) -> String {
        let take = take.to_str().expect("utf-8");
        let saving = [
            "--source",
            "mouse",
            "--save-on-exit",
            saved.to_str().expect("utf-8"),
        ];
        let out = self.run(display, &[&[take], more, &saving].concat(), script);
        String::from_utf8_lossy(&out.stderr).into_owned()
    }
}

pub fn demo() -> Take {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/demo.take.json");
    take_file::load(&p).expect("demo take")
}

pub fn track(take: &Take, e: Effector) -> &Track {
    take.track(e).unwrap_or_else(|| panic!("no {e} track"))
}

/// A screenshot read back: RGB pixels.
pub struct Shot {
    pub w: usize,
    pub h: usize,
    rgb: Vec<u8>,
}

impl Shot {
    pub fn load(p: &Path) -> Shot {
        let file = std::fs::File::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let dec = png::Decoder::new(std::io::BufReader::new(file));
        let mut reader = dec.read_info().expect("png");
        let mut buf = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buf).expect("frame");
        let (w, h) = (info.width as usize, info.height as usize);
        let ch = info.color_type.samples();
        let rgb = buf
            .chunks(ch)
            .take(w * h)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        Shot { w, h, rgb }
    }

    pub fn px(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.w + x) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Whether pixel (x, y) is within 3 of `c` on every channel.
    pub fn is(&self, x: usize, y: usize, c: egui::Color32) -> bool {
        let p = self.px(x, y);
        p.iter()
            .zip([c.r(), c.g(), c.b()])
            .all(|(a, b)| a.abs_diff(b) <= 3)
    }
}
