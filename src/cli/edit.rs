//! `airpuppet edit`, `airpuppet inspect`, bare `airpuppet`, and `airpuppet recover`: parse the
//! arguments, run the editor window or turn recording journals into takes, and map failures to
//! exit codes through `Failure`. Holds no editor logic.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{CmdResult, Failure};
use crate::app::{self, AppError, EditOptions};
use crate::core::recorder::Recorder;
use crate::core::reduce::Reduction;
use crate::core::{Layer, LayerMode, Take};
use crate::editor::recording;
use crate::input::source::SourceSpec;
use crate::io::{journal, take_file};

#[derive(Args, Debug, Default)]
pub struct EditArgs {
    /// Take file to open (created on save when it does not exist; default: the demo take).
    pub take: Option<PathBuf>,
    /// Rigged glTF character (default: the built-in humanoid).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// Hand input: auto, leap[:URL], spacemouse, mouse, replay:FILE.
    #[arg(long)]
    pub source: Option<String>,
    /// Trajectory inspection mode.
    #[arg(long)]
    pub inspect: bool,
    /// Timed input events to play into the window (see DESIGN §7).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Write a screenshot of the last frame to this PNG at exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Leave after this many seconds.
    #[arg(long)]
    pub exit_after: Option<f64>,
    /// Save the take here (atomically) when leaving.
    #[arg(long)]
    pub save_on_exit: Option<PathBuf>,
    /// Key reduction precision of recordings, metres (default 0.005).
    #[arg(long, allow_negative_numbers = true)]
    pub precision: Option<f64>,
}

#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Take file to inspect.
    pub take: PathBuf,
    #[arg(long)]
    pub rig: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct RecoverArgs {}

pub fn run_edit(a: EditArgs) -> CmdResult {
    let source = a
        .source
        .as_deref()
        .map(SourceSpec::parse)
        .transpose()
        .map_err(|e| Failure::bad(format!("--source: {e}")))?;
    if let Some(s) = a.exit_after {
        if !s.is_finite() || s < 0.0 {
            return Err(Failure::bad(format!(
                "--exit-after {s}: expected a number of seconds >= 0"
            )));
        }
    }
    let script = a
        .script
        .as_deref()
        .map(app::script::load)
        .transpose()
        .map_err(Failure::bad)?;
    let precision = a.precision.map(super::record::precision_arg).transpose()?;
    let opts = EditOptions {
        precision,
        take: a.take,
        rig: a.rig,
        source,
        inspect: a.inspect,
        script,
        screenshot: a.screenshot,
        exit_after: a.exit_after,
        save_on_exit: a.save_on_exit,
        frame_log: std::env::var_os("AIRPUPPET_FRAME_LOG").map(PathBuf::from),
        render: app::switches::render_options(),
    };
    app::run(opts).map_err(|e| match e {
        AppError::BadInput(m) => Failure::bad(m),
        AppError::NoDisplay(m) | AppError::Other(m) => Failure::Other(anyhow::anyhow!(m)),
    })
}

pub fn run_inspect(a: InspectArgs) -> CmdResult {
    if !a.take.exists() {
        return Err(Failure::bad(format!(
            "{}: no such take file",
            a.take.display()
        )));
    }
    run_edit(EditArgs {
        take: Some(a.take),
        rig: a.rig,
        inspect: true,
        ..EditArgs::default()
    })
}

/// The recovered take of one journal; returns the path written. A recording into a layer goes
/// into the layer of that name, made again (on top) when the saved take does not have it.
pub fn recover_one(path: &Path) -> Result<PathBuf, String> {
    let j = journal::read(path)?;
    let e = j
        .header
        .effector()
        .ok_or_else(|| format!("{}: unknown effector", path.display()))?;
    let mut rec = Recorder::new();
    for k in &j.samples {
        rec.push_f64(k.t, k.pos, k.rot);
    }
    let track = rec
        .finish(Reduction::default())
        .ok_or_else(|| format!("{}: the journal holds no sample", path.display()))?;
    let (mut take, dir) = match &j.header.take {
        Some(p) if p.is_file() => (
            take_file::load(p).map_err(|x| x.to_string())?,
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        Some(p) => (
            Take::new(j.header.name.clone()),
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        None => (Take::new(j.header.name.clone()), PathBuf::from(".")),
    };
    let layer = match &j.header.layer {
        None => None,
        Some(name) => Some(match take.layer_index(name) {
            Some(i) => i,
            // Made after the take was last saved: made again, on top, with the journal's mode.
            None => {
                let mode = j.header.layer_mode().unwrap_or(LayerMode::Additive);
                let top = take.layers().len();
                take.insert_layer(top, Layer::new(name.clone(), mode))
                    .map_err(|x| format!("{}: {x}", path.display()))?;
                top
            }
        }),
    };
    let placed = recording::place(
        take.track_in(layer, e),
        track,
        j.header.start,
        j.header.end,
        j.header.segment,
    )
    .map_err(|x| format!("{}: {x}", path.display()))?;
    recording::apply_to_layer(&mut take, layer, e, placed)
        .map_err(|x| format!("{}: {x}", path.display()))?;
    let out = dir.join(format!(
        "{}.recovered.take.json",
        journal::file_safe(&j.header.name)
    ));
    take_file::save(&out, &take).map_err(|x| x.to_string())?;
    Ok(out)
}

pub fn run_recover(_a: RecoverArgs) -> CmdResult {
    let Some(dir) = journal::journal_dir() else {
        return Err(Failure::Other(anyhow::anyhow!(
            "no state directory: set XDG_STATE_HOME or HOME"
        )));
    };
    let journals = journal::list(&dir);
    if journals.is_empty() {
        eprintln!("no recording journal in {}", dir.display());
        return Ok(());
    }
    let mut failed = 0;
    for j in journals {
        match recover_one(&j) {
            Ok(out) => {
                println!("{}", out.display());
                if let Err(e) = std::fs::remove_file(&j) {
                    eprintln!("airpuppet: {}: cannot remove the journal: {e}", j.display());
                }
            }
            Err(e) => {
                eprintln!("airpuppet: {e} (journal kept)");
                failed += 1;
            }
        }
    }
    if failed > 0 {
        return Err(Failure::Other(anyhow::anyhow!(
            "{failed} journal(s) could not be recovered"
        )));
    }
    Ok(())
}
