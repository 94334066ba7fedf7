//! The desktop application: wires input -> editor -> gpu for `airpuppet edit` and
//! `airpuppet inspect` (winit window, egui overlay, scripted driving, frame log). Owns the drop
//! order (renderer before window). Must not hold motion maths, file formats or Vulkan code.

pub mod dopesheet;
pub mod editor;
pub mod events;
pub mod keymap;
pub mod layer_ui;
pub mod mirror;
pub mod motion_ui;
pub mod path_pick;
pub mod scene;
pub mod script;
pub mod switches;
pub mod ui;
pub mod vr;
pub mod window;

use std::io::Write;
use std::path::{Path, PathBuf};

use winit::event_loop::EventLoop;

use crate::core::demo::{demo_take, RestTargets};
use crate::core::filter::FilterParams;
use crate::core::hand::SceneMapping;
use crate::core::Take;
use crate::editor::document::Document;
use crate::editor::{Input, Session, SessionOptions};
use crate::gpu::take_scene::{take_centre, Posing, RigPosing};
use crate::gpu::{RenderOptions, Validation};
use crate::input::pipeline::HandPipeline;
use crate::input::source::{LiveSource, SourceSpec};
use crate::io::gltf_rig::RigSummary;

/// What `edit` was asked to do.
#[derive(Clone, Debug, Default)]
pub struct EditOptions {
    pub take: Option<PathBuf>,
    pub rig: Option<PathBuf>,
    pub source: Option<SourceSpec>,
    pub inspect: bool,
    pub script: Option<script::Script>,
    pub screenshot: Option<PathBuf>,
    pub exit_after: Option<f64>,
    pub save_on_exit: Option<PathBuf>,
    /// Write a CSV of frame times here at exit.
    pub frame_log: Option<PathBuf>,
    /// Key reduction precision of recordings, metres (default 5 mm).
    pub precision: Option<f64>,
    /// The renderer's switches ([`switches::render_options`]).
    pub render: RenderOptions,
}

/// The key reduction of recordings at `precision` metres (the default when `None`).
pub fn reduction(precision: Option<f64>) -> crate::core::reduce::Reduction {
    use crate::core::reduce::{Reduction, DEFAULT_EPS, DEFAULT_EPS_ROT_DEG};
    Reduction::Bounded {
        eps: precision.unwrap_or(DEFAULT_EPS),
        eps_rot_deg: DEFAULT_EPS_ROT_DEG,
    }
}

/// Why the editor could not run; the CLI maps these to exit codes.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    #[error("{0}")]
    NoDisplay(String),
    #[error("{0}")]
    BadInput(String),
    #[error("{0}")]
    Other(String),
}

/// The message of a machine without a display.
pub fn no_display_message(why: &str) -> String {
    format!(
        "no display ({why}): the editor needs a window; use `airpuppet render TAKE --out FILE.png` \
         to draw a take without one"
    )
}

/// The demo take: `recordings/demo.take.json` here, else beside the crate, else generated.
pub fn find_demo_take(rest: &RestTargets) -> (Take, Option<PathBuf>) {
    let rel = Path::new("recordings").join("demo.take.json");
    let candidates = [
        rel.clone(),
        Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel),
    ];
    for c in candidates {
        if c.is_file() {
            match crate::io::take_file::load(&c) {
                Ok(t) => return (t, Some(c)),
                Err(e) => tracing::warn!("{e}"),
            }
        }
    }
    (demo_take(rest), None)
}

/// The rig to pose (`--rig`, else the built-in one), its rest targets and what the side panel
/// says of it.
fn load_posing(rig: Option<&Path>) -> Result<(Box<dyn Posing>, RestTargets, RigSummary), AppError> {
    let file = match rig {
        Some(p) => crate::io::gltf_rig::load_rig(p, None).map_err(|e| {
            if e.is_bad_input() {
                AppError::BadInput(e.to_string())
            } else {
                AppError::Other(e.to_string())
            }
        })?,
        None => crate::io::gltf_rig::builtin_rig().map_err(|e| AppError::Other(e.to_string()))?,
    };
    let rest = RestTargets(file.rig.rest_targets().map(|(p, _)| p.as_dvec3()));
    let summary = file.summary();
    Ok((Box::new(RigPosing::new(file.rig)), rest, summary))
}

/// Names the rig in the side panel; each of its load warnings (a missing texture) goes to the
/// status line.
fn show_rig(ed: &mut editor::Editor, summary: RigSummary) {
    for w in &summary.warnings {
        ed.info(format!("warning: {w}"));
    }
    ed.session.set_rig_body(Some(summary.body.clone()));
    if let Some(o) = ed.session.retarget_offer() {
        ed.info(format!(
            "this take was {o} (Retarget to this rig, in the side panel)"
        ));
    }
    ed.rig = Some(summary);
}

/// The take to open: the file (a new take named after it when it does not exist yet), else
/// the demo motion (generated for another rig's proportions).
fn open_take(
    take: Option<&Path>,
    other_rig: bool,
    rest: &RestTargets,
) -> Result<(Take, Option<PathBuf>), AppError> {
    Ok(match take {
        Some(p) if p.exists() => (
            crate::io::take_file::load(p).map_err(|e| {
                if e.is_bad_input() {
                    AppError::BadInput(e.to_string())
                } else {
                    AppError::Other(e.to_string())
                }
            })?,
            Some(p.to_path_buf()),
        ),
        // A new take: saved to this path on Shift+S.
        Some(p) => (
            Take::new(crate::io::take_file::take_name(p)),
            Some(p.to_path_buf()),
        ),
        None if other_rig => (demo_take(rest), None),
        None => (find_demo_take(rest).0, None),
    })
}

/// Runs the editor window until it is closed.
pub fn run(opts: EditOptions) -> Result<(), AppError> {
    let no_env = std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty())
        && std::env::var_os("WAYLAND_DISPLAY").is_none_or(|d| d.is_empty());
    if no_env {
        return Err(AppError::NoDisplay(no_display_message(
            "neither DISPLAY nor WAYLAND_DISPLAY is set",
        )));
    }
    let (posing, rest, rig) = load_posing(opts.rig.as_deref())?;
    let (take, take_path) = open_take(opts.take.as_deref(), opts.rig.is_some(), &rest)?;
    let mapping = SceneMapping::default();
    let spec = opts.source.clone().unwrap_or(SourceSpec::Auto);
    let source = LiveSource::open(&spec, mapping).map_err(|e| match spec {
        SourceSpec::Replay(_) | SourceSpec::OpenXr => AppError::BadInput(format!("--source: {e}")),
        _ => AppError::Other(format!("--source: {e}")),
    })?;
    let pipeline = HandPipeline::new(None, Some(FilterParams::default()), mapping);
    let event_loop =
        EventLoop::new().map_err(|e| AppError::NoDisplay(no_display_message(&e.to_string())))?;
    let mut doc = Document::new(take);
    doc.mark_saved();
    let input = if matches!(source, LiveSource::Mouse) {
        Input::Pointer
    } else {
        Input::Hand
    };
    let session = Session::new(
        doc,
        SessionOptions {
            input,
            reduction: reduction(opts.precision),
            ..SessionOptions::default()
        },
    );
    let mut ed = editor::Editor::new(session, take_path.clone(), source, pipeline, opts.inspect);
    show_rig(&mut ed, rig);
    if let Some(c) = take_centre(ed.take()) {
        ed.camera.target = glam::Vec3::new(c.x, c.y.max(0.5), c.z);
    }
    if let Some(dir) = &ed.journal_dir {
        let n = crate::io::journal::list(dir).len();
        if n > 0 {
            ed.error(format!(
                "{n} interrupted recording(s) in {}: run `airpuppet recover` to restore them",
                dir.display()
            ));
        }
    }
    let title = format!(
        "airpuppet — {}{}",
        take_path
            .as_ref()
            .map_or("demo".to_string(), |p| p.display().to_string()),
        if opts.inspect { " (inspect)" } else { "" }
    );
    let mut app = window::WindowApp::new(ed, posing, opts.script.unwrap_or_default(), title);
    app.exit_after = opts.exit_after;
    app.screenshot_at_exit = opts.screenshot.clone();
    app.log_frames = opts.frame_log.is_some();
    app.render = opts.render.clone();
    run_window(
        app,
        event_loop,
        opts.save_on_exit.as_deref(),
        opts.frame_log.as_deref(),
    )
}

/// Runs the window app until it closes, then saves (`--save-on-exit`), writes the frame log
/// and reports the loop's failure or any validation message (when validation is required).
fn run_window(
    mut app: window::WindowApp,
    event_loop: EventLoop<()>,
    save_on_exit: Option<&Path>,
    frame_log: Option<&Path>,
) -> Result<(), AppError> {
    let run = event_loop.run_app(&mut app);
    if let Some(p) = save_on_exit {
        app.editor
            .save_to(p)
            .map_err(|e| AppError::Other(format!("--save-on-exit: {e}")))?;
    }
    if let Some(p) = frame_log {
        write_frame_log(p, &app.editor.timings)
            .map_err(|e| AppError::Other(format!("{}: {e}", p.display())))?;
        if let Some(s) = app.ui_stats() {
            eprintln!(
                "airpuppet: UI panels: {} drawn, {} copied from the cache; {} frames without it",
                s.panels_drawn, s.panels_copied, s.live_frames
            );
        }
    }
    if let Some(e) = app.error.take() {
        return Err(match e {
            window::LoopError::NoDisplay(m) => AppError::NoDisplay(no_display_message(&m)),
            window::LoopError::Other(m) => AppError::Other(m),
        });
    }
    run.map_err(|e| AppError::Other(format!("event loop: {e}")))?;
    let messages = app.validation_messages();
    if !messages.is_empty() && app.render.validation == Validation::Required {
        return Err(AppError::Other(format!(
            "{} Vulkan validation message(s), first: {}",
            messages.len(),
            messages[0]
        )));
    }
    Ok(())
}

/// The desktop editor on a window and event loop that already exist (the VR mirror's, after
/// the session was lost), with the editor as VR left it: same document, same undo history.
fn continue_on_desktop(
    mut ed: editor::Editor,
    posing: Box<dyn Posing>,
    event_loop: EventLoop<()>,
    window: winit::window::Window,
    exit_after: Option<f64>,
    save_on_exit: Option<&Path>,
    render: &RenderOptions,
) -> Result<(), AppError> {
    ed.source = LiveSource::Mouse;
    ed.session.options.input = Input::Pointer;
    ed.command(crate::editor::Command::GrabRelease);
    let title = format!(
        "airpuppet — {}",
        ed.take_path
            .as_ref()
            .map_or("demo".to_string(), |p| p.display().to_string())
    );
    let mut app = window::WindowApp::new(ed, posing, script::Script::default(), title);
    app.adopt_window(window);
    app.exit_after = exit_after;
    app.render = render.clone();
    run_window(app, event_loop, save_on_exit, None)
}

fn write_frame_log(path: &Path, t: &[editor::FrameTiming]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        out,
        "t,interval_ms,cpu_ms,ui_ms,scene_ms,recording,latency_ms"
    )?;
    for f in t {
        writeln!(
            out,
            "{:.4},{:.3},{:.3},{:.3},{:.3},{},{}",
            f.at,
            f.interval_ms,
            f.cpu_ms,
            f.ui_ms,
            f.scene_ms,
            u8::from(f.recording),
            f.latency_ms.map_or(String::new(), |l| format!("{l:.3}"))
        )?;
    }
    out.flush()
}
