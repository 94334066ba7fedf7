//! Command line: clap commands, and the only place that maps errors to exit codes
//! (0 success, 2 bad usage or bad input, 1 anything else). Must not hold domain logic.

use clap::{Parser, Subcommand};

mod devices;
mod edit;
mod layer;
mod motion;
mod record;
mod render;
mod retarget;
mod rig;
mod stream;
mod take;
mod vr;

/// A command's failure, mapped to an exit code exactly once, here.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// Bad usage or bad input (a file, line or field is named in the message): exit code 2.
    #[error("{0}")]
    BadInput(String),
    /// Anything else (missing device, I/O failure…): exit code 1.
    #[error("{0:#}")]
    Other(#[from] anyhow::Error),
}

impl Failure {
    pub fn bad(msg: impl Into<String>) -> Failure {
        Failure::BadInput(msg.into())
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::BadInput(_) => 2,
            Failure::Other(_) => 1,
        }
    }
}

impl From<crate::io::take_file::TakeFileError> for Failure {
    /// A take file's content at fault is bad input (2); the file system failing is not (1).
    fn from(e: crate::io::take_file::TakeFileError) -> Failure {
        if e.is_bad_input() {
            Failure::bad(e.to_string())
        } else {
            Failure::Other(anyhow::Error::new(e))
        }
    }
}

pub type CmdResult = Result<(), Failure>;

#[derive(Parser, Debug)]
#[command(
    name = "airpuppet",
    version,
    about = "Performance-animation editor: act effector motion with a tracked hand"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the editor window (the default with no command).
    Edit(edit::EditArgs),
    /// Open the editor in trajectory inspection mode.
    Inspect(edit::InspectArgs),
    /// Turn recording journals left by a crash into `NAME.recovered.take.json` files.
    Recover(edit::RecoverArgs),
    /// Read and edit take files.
    #[command(subcommand)]
    Take(take::TakeCmd),
    /// Capture a tracking service's stream, or filter a capture into a CSV.
    #[command(subcommand)]
    Stream(stream::StreamCmd),
    /// Which input devices, tracking service and XR runtime are present.
    Devices(devices::DevicesArgs),
    /// Record one effector from a source without a window (bound to the hand from the first frame).
    Record(record::RecordArgs),
    /// Draw a take offscreen to a PNG (no display needed).
    Render(render::RenderArgs),
    /// Run the editor in an OpenXR headset (hand tracking or controllers).
    Vr(vr::VrArgs),
    /// Inspect rigs, solve IK poses, generate the built-in rig.
    #[command(subcommand)]
    Rig(rig::RigCmd),
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Some(Command::Take(cmd)) => take::run(cmd),
        Some(Command::Stream(cmd)) => stream::run(cmd),
        Some(Command::Devices(args)) => devices::run(args),
        Some(Command::Record(args)) => record::run(args),
        Some(Command::Render(args)) => render::run(args),
        Some(Command::Rig(cmd)) => rig::run(cmd),
        Some(Command::Vr(args)) => vr::run(args),
        Some(Command::Edit(args)) => edit::run_edit(args),
        Some(Command::Inspect(args)) => edit::run_inspect(args),
        Some(Command::Recover(args)) => edit::run_recover(args),
        None => edit::run_edit(edit::EditArgs::default()),
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            eprintln!("airpuppet: {f}");
            f.exit_code()
        }
    }
}
