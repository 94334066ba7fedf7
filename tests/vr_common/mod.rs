//! The harness of the end-to-end VR tests: the project's headless OpenXR runtime built once
//! and found through `XR_RUNTIME_JSON`, and a session of the real binary against it with the
//! Vulkan and OpenXR validation layers on. Must not reach into the runtime's internals or
//! the binary's: everything goes through the process, its environment and its files.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

use airpuppet::core::{Effector, Take};
use airpuppet::io::take_file;

pub const BIN: &str = env!("CARGO_BIN_EXE_airpuppet");

pub fn xr_validation_layer() -> bool {
    std::fs::read_dir("/usr/share/openxr/1/api_layers/explicit.d")
        .map(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().contains("core_validation"))
        })
        .unwrap_or(false)
}

pub fn loader_present() -> bool {
    [
        "/usr/lib/x86_64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
        "/usr/lib",
        "/usr/local/lib",
    ]
    .iter()
    .any(|d| Path::new(d).join("libopenxr_loader.so.1").exists())
}

/// The headless runtime's library, built once (same profile and target dir as this test).
pub fn runtime_library() -> Option<PathBuf> {
    static LIB: OnceLock<Option<PathBuf>> = OnceLock::new();
    LIB.get_or_init(|| {
        let exe = std::env::current_exe().ok()?;
        // target/<profile>/deps/vr-HASH -> target/<profile>
        let profile_dir = exe.parent()?.parent()?.to_path_buf();
        let release = profile_dir.file_name().is_some_and(|n| n == "release");
        let target_dir = profile_dir.parent()?.to_path_buf();
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args(["build", "--locked", "-p", "airpuppet-xr-headless"])
            .env("CARGO_TARGET_DIR", &target_dir)
            .current_dir(env!("CARGO_MANIFEST_DIR"));
        if release {
            cmd.arg("--release");
        }
        let status = cmd.status().ok()?;
        assert!(
            status.success(),
            "building the headless OpenXR runtime failed"
        );
        let lib = profile_dir.join("libairpuppet_xr_headless.so");
        assert!(lib.is_file(), "{} was not built", lib.display());
        Some(lib)
    })
    .clone()
}

macro_rules! need_runtime {
    () => {
        if !loader_present() {
            eprintln!("skipped: no OpenXR loader (apt-get install libopenxr-loader1)");
            return;
        }
    };
}

/// A session against the headless runtime: a temp dir holding the manifest, the dump and
/// whatever the test writes.
pub struct Headless {
    pub dir: tempfile::TempDir,
    pub env: Vec<(String, String)>,
}

impl Headless {
    pub fn new() -> Headless {
        let lib = runtime_library().expect("the headless runtime library");
        let dir = tempfile::tempdir().expect("temp dir");
        let manifest = dir.path().join("runtime.json");
        std::fs::write(
            &manifest,
            serde_json::json!({
                "file_format_version": "1.0.0",
                "runtime": {"name": "airpuppet headless", "library_path": lib}
            })
            .to_string(),
        )
        .expect("manifest");
        let dump = dir.path().join("dump");
        std::fs::create_dir_all(&dump).expect("dump dir");
        let state = dir.path().join("state");
        let mut env: Vec<(String, String)> = Vec::new();
        // The Khronos API validation layer checks every call airpuppet makes, when installed
        // (Debian `openxr-layer-corevalidation`, installed by `make test`).
        if xr_validation_layer() {
            env.push((
                "XR_ENABLE_API_LAYERS".into(),
                "XR_APILAYER_LUNARG_core_validation".into(),
            ));
            env.push(("XR_CORE_VALIDATION_EXPORT_TYPE".into(), "text".into()));
            env.push((
                "XR_CORE_VALIDATION_FILE_NAME".into(),
                dir.path().join("xr-validation.txt").display().to_string(),
            ));
        }
        env.extend([
            ("XR_RUNTIME_JSON".into(), manifest.display().to_string()),
            (
                "AIRPUPPET_XR_HEADLESS_DUMP".into(),
                dump.display().to_string(),
            ),
            ("AIRPUPPET_VALIDATION".into(), "1".into()),
            ("AIRPUPPET_VR_MIRROR".into(), "0".into()),
            ("XDG_STATE_HOME".into(), state.display().to_string()),
        ]);
        Headless { env, dir }
    }

    pub fn set(mut self, k: &str, v: impl Into<String>) -> Headless {
        self.env.retain(|(key, _)| key != k);
        self.env.push((k.into(), v.into()));
        self
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// `airpuppet ARGS` in the crate's directory with this runtime's environment.
    pub fn command(&self, args: &[&str]) -> Command {
        let mut cmd = Command::new(BIN);
        cmd.args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdin(Stdio::null())
            .env_remove("XR_ENABLE_API_LAYERS")
            .env_remove("XR_LOADER_DEBUG");
        for (k, v) in &self.env {
            cmd.env(k, v);
        }
        cmd
    }

    pub fn run(&self, args: &[&str]) -> Output {
        let mut cmd = self.command(&["vr"]);
        cmd.args(args);
        cmd.output().expect("running airpuppet vr")
    }

    /// The API validation layer reported nothing (on stdout, stderr or in its file).
    pub fn assert_xr_valid(&self, out: &Output) {
        let file = std::fs::read_to_string(self.path("xr-validation.txt")).unwrap_or_default();
        for (what, t) in [
            ("stdout", text(&out.stdout)),
            ("stderr", text(&out.stderr)),
            ("the validation file", file),
        ] {
            for bad in [
                "VALID_ERROR",
                "VALID_WARNING",
                "Error Message",
                "Warning Message",
            ] {
                assert!(!t.contains(bad), "OpenXR validation in {what}: {t}");
            }
        }
    }

    pub fn session(&self) -> serde_json::Value {
        let text = std::fs::read_to_string(self.path("dump/session.json"))
            .expect("the runtime wrote session.json");
        serde_json::from_str(&text).expect("session.json parses")
    }

    /// The runtime's record of the session holds no violation of the specification.
    pub fn assert_no_violations(&self) {
        let s = self.session();
        assert_eq!(s["violations"].as_array().map(Vec::len), Some(0), "{s}");
    }

    /// `airpuppet vr ARGS --save-on-exit FILE` (a file of this session's), asserted to exit 0.
    pub fn run_saving(&self, args: &[&str]) -> Saved {
        let file = self.path("saved.take.json");
        let out = self.run(
            &[
                args,
                &["--save-on-exit", file.to_str().expect("utf-8 path")],
            ]
            .concat(),
        );
        let (stdout, stderr) = succeeded(&out);
        let take = take_file::load(&file)
            .unwrap_or_else(|e| panic!("the take saved at exit: {e}\nstderr {stderr}"));
        Saved {
            out,
            stdout,
            stderr,
            take,
        }
    }

    /// Touch controllers, with hand tracking on or off, the right one moving along the motion
    /// keys `right` (`{"t", "pos", …}`, stage space) and the left one still.
    pub fn with_right_motion(self, hand_tracking: bool, right: Vec<serde_json::Value>) -> Headless {
        let h = self
            .set(
                "AIRPUPPET_XR_HEADLESS_HANDS",
                if hand_tracking { "1" } else { "0" },
            )
            .set(
                "AIRPUPPET_XR_HEADLESS_PROFILE",
                "/interaction_profiles/oculus/touch_controller",
            );
        let motion = h.path("motion.json");
        std::fs::write(
            &motion,
            serde_json::json!({"left": [], "right": right}).to_string(),
        )
        .expect("motion file");
        h.set("AIRPUPPET_XR_HEADLESS_MOTION", motion.display().to_string())
    }
}

/// A run of [`Headless::run_saving`]: the process's output, its stdout and stderr as text,
/// and the take it saved at exit.
pub struct Saved {
    pub out: Output,
    pub stdout: String,
    pub stderr: String,
    pub take: Take,
}

/// Asserts that `out` exited with code 0; its stdout and stderr.
pub fn succeeded(out: &Output) -> (String, String) {
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout {stdout}\nstderr {stderr}"
    );
    (stdout, stderr)
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// What airpuppet itself wrote on stderr (the headless runtime adds its own `xr-headless:`
/// lines, the API validation layer a banner).
pub fn ours(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| !l.starts_with("xr-headless:") && !l.starts_with("Core Validation output"))
        .collect()
}

/// Where the demo take's right hand is at t = 0, in the headless runtime's stage space (the
/// default placement: the user 1.6 m in front of the character).
pub fn right_hand_in_stage() -> [f32; 3] {
    let (p, _) = demo().sample(0.0)[Effector::RightHand.index()].expect("a right-hand track");
    let stage = airpuppet::xr::view::Placement::default().stage_from_scene() * p.extend(1.0);
    [stage.x, stage.y, stage.z]
}

/// The project's demo take (`recordings/demo.take.json`).
pub fn demo_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/demo.take.json")
}

pub fn demo() -> Take {
    take_file::load(&demo_path()).expect("demo take")
}
