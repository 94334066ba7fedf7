//! `airpuppet-plots`: the documentation's pictures that are not screenshots — the 1€ filter
//! tuning and the editor frame times, drawn from the CSVs the benchmarks write — and the
//! callouts on the labelled screenshot. Owns argument handling and exit codes only; must not
//! measure anything (the benchmarks do) or read the project's take files.
//!
//! ```text
//! airpuppet-plots filter-tuning CSV --out PNG
//! airpuppet-plots frame-times CSV --out PNG
//! airpuppet-plots label PNG LABELS --out PNG
//! ```
//! Exit code 0 on success, 2 on bad usage or bad input (one line naming the file, line and
//! field; nothing written), 1 when the picture cannot be drawn or written.

mod charts;
mod label;
mod picture;
mod table;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Why a command failed: bad input (exit 2) or anything else (exit 1).
#[derive(Debug)]
pub enum Failure {
    Bad(String),
    Other(String),
}

impl Failure {
    pub fn bad(msg: impl Into<String>) -> Failure {
        Failure::Bad(msg.into())
    }
    pub fn other(msg: impl Into<String>) -> Failure {
        Failure::Other(msg.into())
    }
}

const USAGE: &str = "usage: airpuppet-plots filter-tuning CSV --out PNG | frame-times CSV --out PNG | label PNG LABELS --out PNG";

/// The positional arguments and the `--out` path.
fn split_args(args: &[String]) -> Result<(Vec<&str>, PathBuf), Failure> {
    let mut positional = Vec::new();
    let mut out = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--out" {
            let p = it
                .next()
                .ok_or_else(|| Failure::bad("--out needs a PNG path"))?;
            out = Some(PathBuf::from(p));
        } else if a.starts_with("--") {
            return Err(Failure::bad(format!("unknown option {a:?}; {USAGE}")));
        } else {
            positional.push(a.as_str());
        }
    }
    let out = out.ok_or_else(|| Failure::bad(format!("--out PNG is required; {USAGE}")))?;
    Ok((positional, out))
}

fn run(args: &[String]) -> Result<(), Failure> {
    let (cmd, rest) = args
        .split_first()
        .ok_or_else(|| Failure::bad(USAGE.to_string()))?;
    let (pos, out) = split_args(rest)?;
    let image = match (cmd.as_str(), &pos[..]) {
        ("filter-tuning", [csv]) => {
            let rows = table::filter_tuning(Path::new(csv))?;
            charts::filter_tuning(&rows)?
        }
        ("frame-times", [csv]) => {
            let rows = table::frame_times(Path::new(csv))?;
            charts::frame_times(&rows)?
        }
        ("label", [png, labels]) => {
            let shot = picture::read(Path::new(png))?;
            let labels = table::labels(Path::new(labels), shot.width, shot.height)?;
            label::draw(shot, &labels)?
        }
        _ => return Err(Failure::bad(USAGE.to_string())),
    };
    picture::write(&out, &image)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Bad(m)) => {
            eprintln!("{m}");
            ExitCode::from(2)
        }
        Err(Failure::Other(m)) => {
            eprintln!("{m}");
            ExitCode::from(1)
        }
    }
}
