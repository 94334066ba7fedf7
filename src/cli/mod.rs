//! Command line: clap commands, and the only place that maps errors to exit codes
//! (0 success, 2 bad usage or bad input, 1 anything else). Must not hold domain logic.

use clap::{Parser, Subcommand};

mod devices;
mod record;
mod render;
mod rig;
mod stream;
mod take;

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
        None => Err(Failure::bad("no command given; try `airpuppet --help`")),
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            eprintln!("airpuppet: {f}");
            f.exit_code()
        }
    }
}
