//! `airpuppet take …`: reads, edits and writes take files through `io` and `core`.

use clap::Subcommand;

use super::CmdResult;

#[derive(Subcommand, Debug)]
pub enum TakeCmd {}

pub fn run(cmd: TakeCmd) -> CmdResult {
    match cmd {}
}
