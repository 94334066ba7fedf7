//! Test helpers for the command line: the real binary, its outputs, CSV rows, and the check
//! that bad input exits with code 2, one line naming what is wrong, and no `--out` written.
#![allow(dead_code)]

pub mod layers;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_airpuppet"))
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run airpuppet")
}

pub fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

pub fn fixture(name: &str) -> String {
    format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"))
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Parses `take keys`/`take sample` CSV into rows of 8 numbers.
pub fn csv(text: &str) -> Vec<[f64; 8]> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,x,y,z,qx,qy,qz,qw"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            v.try_into().unwrap()
        })
        .collect()
}

/// The words of a command line (the temporary paths of these tests hold no spaces).
pub fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// [`ok`] of a command line given as one string.
pub fn ok_line(line: &str) -> String {
    ok(&words(line))
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Asserts exit code 2, a one-line message containing each of `needles`, and no `out` file.
pub fn refused(args: &[&str], needles: &[&str], out: Option<&Path>) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    if let Some(out) = out {
        assert!(!out.exists(), "{} was created", out.display());
    }
    assert!(!err.contains("panicked"));
}
