//! `airpuppet stream capture|filter`: records a tracking service's messages to a capture and
//! runs a capture through the jitter filter into a CSV. Argument checks and exit codes only;
//! the work is in `input` and `core`.

use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};

use super::{CmdResult, Failure};
use crate::core::filter::{FilterMode, FilterParams};
use crate::core::hand::{Handedness, SceneMapping};
use crate::input::capture::{CaptureReader, CaptureWriter};
use crate::input::leap::{LeapClient, LeapConfig};
use crate::input::pipeline::{HandPipeline, Tracking, LOSS_AFTER};
use crate::input::source::SourceSpec;

#[derive(Subcommand, Debug)]
pub enum StreamCmd {
    /// Write every message of the tracking service to a JSON-lines capture, exactly as received.
    Capture(CaptureArgs),
    /// Run one hand of a capture through the jitter filter: CSV `t,x,y,z,fx,fy,fz` (s, mm).
    Filter(FilterArgs),
}

#[derive(Args, Debug)]
pub struct CaptureArgs {
    /// `leap` or `leap:ws://HOST:PORT/PATH`.
    #[arg(long, default_value = "leap")]
    pub source: String,
    /// The capture file to write (JSON lines).
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many seconds (default: at Ctrl-C).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
}

/// `--hand` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HandArg {
    Left,
    Right,
}

impl From<HandArg> for Handedness {
    fn from(h: HandArg) -> Handedness {
        match h {
            HandArg::Left => Handedness::Left,
            HandArg::Right => Handedness::Right,
        }
    }
}

/// `--mode` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    Axis,
    Vector,
}

impl From<ModeArg> for FilterMode {
    fn from(m: ModeArg) -> FilterMode {
        match m {
            ModeArg::Axis => FilterMode::Axis,
            ModeArg::Vector => FilterMode::Vector,
        }
    }
}

/// The filter's parameters on the command line (shared with `record`).
#[derive(Args, Debug, Clone)]
pub struct FilterFlags {
    /// Filter mode.
    #[arg(long, value_enum, default_value = "vector")]
    pub mode: ModeArg,
    /// Cutoff at rest, Hz.
    #[arg(long, allow_negative_numbers = true, default_value_t = FilterParams::DEFAULT_MIN_CUTOFF)]
    pub min_cutoff: f32,
    /// Cutoff increase per mm/s of speed, Hz.
    #[arg(long, allow_negative_numbers = true, default_value_t = FilterParams::DEFAULT_BETA)]
    pub beta: f32,
    /// Cutoff of the speed estimate, Hz.
    #[arg(long, allow_negative_numbers = true, default_value_t = FilterParams::DEFAULT_D_CUTOFF)]
    pub d_cutoff: f32,
}

impl FilterFlags {
    pub fn params(&self) -> Result<FilterParams, Failure> {
        let p = FilterParams {
            min_cutoff: self.min_cutoff,
            beta: self.beta,
            d_cutoff: self.d_cutoff,
            mode: self.mode.into(),
        };
        p.validate()
            .map_err(|e| Failure::bad(format!("--{}", e.replacen('_', "-", 1))))?;
        Ok(p)
    }
}

#[derive(Args, Debug)]
pub struct FilterArgs {
    /// A capture written by `stream capture` (JSON lines).
    pub capture: PathBuf,
    /// The CSV to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Which hand (default: the side of the first hand seen; the other side is never taken).
    #[arg(long, value_enum)]
    pub hand: Option<HandArg>,
    #[command(flatten)]
    pub filter: FilterFlags,
}

pub fn run(cmd: StreamCmd) -> CmdResult {
    init_logging();
    match cmd {
        StreamCmd::Capture(a) => capture(a),
        StreamCmd::Filter(a) => filter(a),
    }
}

/// Logs `warn` and above to stderr unless `RUST_LOG` says otherwise (once per process).
pub(super) fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}

/// Set by Ctrl-C (the handler is installed on first use).
pub(super) fn interrupted() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
            tracing::warn!("Ctrl-C will not stop cleanly: {e}");
        }
    });
    &STOP
}

/// Checks a `--duration` value.
pub(super) fn duration_arg(d: Option<f64>) -> Result<Option<f64>, Failure> {
    match d {
        Some(s) if !(s.is_finite() && s > 0.0) => Err(Failure::bad(format!(
            "--duration {s}: must be a positive number of seconds"
        ))),
        other => Ok(other),
    }
}

fn capture(a: CaptureArgs) -> CmdResult {
    let url = match SourceSpec::parse(&a.source).map_err(Failure::bad)? {
        SourceSpec::Leap(url) => url,
        other => {
            return Err(Failure::bad(format!(
                "--source {}: stream capture records the tracking service (leap or leap:URL)",
                other.describe()
            )))
        }
    };
    let duration = duration_arg(a.duration)?;
    let mut writer = CaptureWriter::create(&a.out)
        .map_err(|e| Failure::bad(format!("{}: cannot create: {e}", a.out.display())))?;
    let config = LeapConfig {
        url: url.clone(),
        keep_raw: true,
        capacity: 1 << 16,
        ..LeapConfig::default()
    };
    let client = LeapClient::start(config).context("cannot start the leap client thread")?;
    let stop = interrupted();
    let start = Instant::now();
    let deadline = duration.map(|d| start + Duration::from_secs_f64(d));
    let mut last_flush = start;
    let write_err = |e: std::io::Error| Failure::Other(anyhow::anyhow!("{}: {e}", a.out.display()));
    loop {
        let now = Instant::now();
        if stop.load(Ordering::SeqCst) || deadline.is_some_and(|d| now >= d) {
            break;
        }
        if let Some(m) = client.recv_timeout(Duration::from_millis(50)) {
            if let Some(raw) = m.raw {
                writer.write_message(&raw).map_err(write_err)?;
            }
        }
        if now.duration_since(last_flush) >= Duration::from_millis(500) {
            writer.flush().map_err(write_err)?;
            last_flush = now;
        }
    }
    let mut rest = Vec::new();
    client.drain_into(&mut rest);
    for raw in rest.iter().filter_map(|m| m.raw.as_deref()) {
        writer.write_message(raw).map_err(write_err)?;
    }
    let stats = client.stats();
    let dropped = client.dropped();
    let state = client.state();
    drop(client);
    let lines = writer.finish().map_err(write_err)?;
    eprintln!(
        "{}: {lines} messages ({} tracking frames, {} other, {} unparsable) from {} over {} connection(s); {dropped} dropped; link {}",
        a.out.display(),
        stats.frames,
        stats.info,
        stats.invalid,
        url.url,
        stats.connections,
        state.name(),
    );
    if stats.connections == 0 {
        return Err(Failure::Other(anyhow::anyhow!(
            "the tracking service at {} never answered",
            url.url
        )));
    }
    Ok(())
}

fn open_capture(path: &Path, mapping: SceneMapping) -> Result<CaptureReader, Failure> {
    CaptureReader::open(path, mapping).map_err(|e| match e.kind() {
        ErrorKind::NotFound | ErrorKind::PermissionDenied | ErrorKind::IsADirectory => {
            Failure::bad(format!("{}: cannot open: {e}", path.display()))
        }
        _ => Failure::Other(anyhow::anyhow!("{}: {e}", path.display())),
    })
}

/// Reads the next frame, naming the file and line on failure.
pub(super) fn next_frame(
    r: &mut CaptureReader,
) -> Result<Option<crate::core::hand::HandFrame>, Failure> {
    r.next_frame().map_err(|e| match e.kind() {
        ErrorKind::InvalidData => {
            Failure::bad(format!("{} line {}: {e}", r.path().display(), r.line() + 1))
        }
        _ => Failure::Other(anyhow::anyhow!(
            "{} line {}: {e}",
            r.path().display(),
            r.line() + 1
        )),
    })
}

fn filter(a: FilterArgs) -> CmdResult {
    let params = a.filter.params()?;
    let mapping = SceneMapping::default();
    let mut reader = open_capture(&a.capture, mapping)?;
    let want = a.hand.map(Handedness::from);
    let mut pipeline = HandPipeline::new(want, Some(params), mapping);
    let mut rows = String::from("t,x,y,z,fx,fy,fz\n");
    let mut t0 = None;
    let mut frames = 0u64;
    let mut samples = 0u64;
    // Losses of the followed hand: (start, length) in seconds since the first frame.
    let mut losses = Vec::new();
    let mut last = None;
    while let Some(frame) = next_frame(&mut reader)? {
        frames += 1;
        let t0 = *t0.get_or_insert(frame.t);
        let Tracking::Hand {
            sample: f,
            returned,
        } = pipeline.track(&frame)
        else {
            continue;
        };
        let Some(raw) = pipeline.raw() else {
            continue;
        };
        if let Some(since) = last.filter(|s| returned && f.t - s > LOSS_AFTER) {
            losses.push((since - t0, f.t - since));
        }
        last = Some(f.t);
        samples += 1;
        let (r, p) = (raw.palm_source, f.palm_source);
        use std::fmt::Write as _;
        let _ = writeln!(
            rows,
            "{:.6},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            raw.t - t0,
            r.x,
            r.y,
            r.z,
            p.x,
            p.y,
            p.z
        );
    }
    let stats = reader.stats().snapshot();
    if samples == 0 {
        let which = want.map_or("any".to_owned(), |h| h.name().to_owned());
        return Err(Failure::bad(format!(
            "{}: no tracking frame with a hand ({which}) in {frames} frames, {} lines",
            a.capture.display(),
            reader.line()
        )));
    }
    write_file(&a.out, rows.as_bytes())?;
    if stats.invalid + stats.bad_hands + pipeline.out_of_order > 0 {
        eprintln!(
            "{}: skipped {} unparsable lines, {} malformed hands, {} out-of-order frames",
            a.capture.display(),
            stats.invalid,
            stats.bad_hands,
            pipeline.out_of_order
        );
    }
    if !losses.is_empty() {
        let side = pipeline.side().map_or("followed", |h| h.name());
        let shown: Vec<String> = losses
            .iter()
            .take(5)
            .map(|(at, len)| format!("at {at:.3} s for {len:.3} s"))
            .collect();
        let more = if losses.len() > 5 { ", ..." } else { "" };
        eprintln!(
            "{}: the {side} hand was lost {} time(s): {}{more}",
            a.capture.display(),
            losses.len(),
            shown.join(", ")
        );
    }
    eprintln!("{}: {samples} samples", a.out.display());
    Ok(())
}

/// Writes `bytes` to `path` atomically.
fn write_file(path: &Path, bytes: &[u8]) -> CmdResult {
    crate::io::atomic::write_atomic(path, |w| w.write_all(bytes)).map_err(|e| match e.kind() {
        ErrorKind::NotFound | ErrorKind::PermissionDenied | ErrorKind::InvalidInput => {
            Failure::bad(format!("{}: cannot write: {e}", path.display()))
        }
        _ => Failure::Other(anyhow::anyhow!("{}: {e}", path.display())),
    })
}
