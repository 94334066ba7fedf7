//! `airpuppet vr`: parses the arguments, runs the VR session and prints its summary line;
//! a missing loader, runtime or headset is one line on stderr and exit code 1. Holds no
//! session logic.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::anyhow;
use clap::Args;

use super::{CmdResult, Failure};
use crate::app::vr::{self, VrOptions};
use crate::app::AppError;

#[derive(Args, Debug)]
pub struct VrArgs {
    /// Take file to open (default: the demo take).
    pub take: Option<PathBuf>,
    /// Rigged glTF character (default: the built-in humanoid).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// End the session cleanly after this many seconds and print a summary.
    #[arg(long)]
    pub exit_after: Option<f64>,
    /// Save the take here (atomically) when leaving.
    #[arg(long)]
    pub save_on_exit: Option<PathBuf>,
    /// Key reduction precision of recordings, metres (default 0.005).
    #[arg(long, allow_negative_numbers = true)]
    pub precision: Option<f64>,
}

pub fn run(a: VrArgs) -> CmdResult {
    super::stream::init_logging();
    if let Some(s) = a.exit_after {
        if !s.is_finite() || s < 0.0 {
            return Err(Failure::bad(format!(
                "--exit-after {s}: expected a number of seconds >= 0"
            )));
        }
    }
    let precision = a.precision.map(super::record::precision_arg).transpose()?;
    // Ctrl+C ends the session the clean way (the runtime sees it end, unsaved work is kept).
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = interrupted.clone();
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)) {
        tracing::warn!("Ctrl+C will not end the session cleanly: {e}");
    }
    let report = vr::run(VrOptions {
        take: a.take,
        rig: a.rig,
        exit_after: a.exit_after,
        save_on_exit: a.save_on_exit,
        precision,
        interrupted: Some(interrupted),
        render: crate::app::switches::render_options(),
    })
    .map_err(|e| match e {
        AppError::BadInput(m) => Failure::bad(m),
        AppError::NoDisplay(m) | AppError::Other(m) => Failure::Other(anyhow!(m)),
    })?;
    println!("{}", report.summary);
    Ok(())
}
