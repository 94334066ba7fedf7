//! `airpuppet record`: headless recording of one effector from a source, through the editor's
//! own pipeline and editing session (source -> selection -> filter -> mapping -> session:
//! the effector bound to the hand, held through tracking loss, recorded, reduced and placed
//! into a base take -> atomic save). Argument checks, messages and exit codes only.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use clap::{Args, ValueEnum};

use super::stream::{duration_arg, interrupted, next_frame, FilterFlags, HandArg};
use super::{CmdResult, Failure};
use crate::core::edit::Segment;
use crate::core::hand::{HandFrame, Handedness, SceneMapping};
use crate::core::reduce::{Reduction, DEFAULT_EPS, DEFAULT_EPS_ROT_DEG};
use crate::core::{Effector, Take};
use crate::editor::document::Document;
use crate::editor::follow::Offset;
use crate::editor::{Command, Effect, Input, Session, SessionOptions};
use crate::input::capture::CaptureReader;
use crate::input::pipeline::HandPipeline;
use crate::input::source::{LiveSource, SourceSpec};
use crate::io::take_file;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReduceArg {
    Bounded,
    Threshold,
}

#[derive(Args, Debug)]
pub struct RecordArgs {
    /// Where the hand comes from: auto, leap[:URL], spacemouse, replay:FILE.
    #[arg(long)]
    pub source: String,
    /// The effector that follows the hand.
    #[arg(long)]
    pub effector: String,
    /// The take to write.
    #[arg(long)]
    pub out: PathBuf,
    /// A take to record into (its other tracks are kept).
    #[arg(long)]
    pub base: Option<PathBuf>,
    /// Start of the segment to overwrite in the base take, seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub start: Option<f64>,
    /// End of the segment, or -1 for an open segment (the track ends with the recording).
    #[arg(long, allow_negative_numbers = true, default_value_t = -1.0)]
    pub end: f64,
    /// Seconds to record: of the capture's own time for a replay, of wall-clock time for a
    /// live source (default: the whole capture, or until Ctrl-C).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Which hand (default: the first hand seen, followed by its id).
    #[arg(long, value_enum)]
    pub hand: Option<HandArg>,
    /// Key reduction precision, metres.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULT_EPS)]
    pub precision: f64,
    /// Key reduction method.
    #[arg(long, value_enum, default_value = "bounded")]
    pub reduce: ReduceArg,
    /// Record the raw positions, without the jitter filter.
    #[arg(long)]
    pub no_filter: bool,
    #[command(flatten)]
    pub filter: FilterFlags,
    /// Scene metres per tracker metre.
    #[arg(long, allow_negative_numbers = true, default_value_t = SceneMapping::DEFAULT_GAIN)]
    pub leap_gain: f32,
    /// Scene position of the tracker's origin, metres: X,Y,Z.
    #[arg(long, allow_negative_numbers = true)]
    pub leap_offset: Option<String>,
}

/// `--precision EPS`: a positive number of metres.
pub fn precision_arg(eps: f64) -> Result<f64, Failure> {
    if eps.is_finite() && eps > 0.0 {
        Ok(eps)
    } else {
        Err(Failure::bad(format!(
            "--precision {eps}: must be a positive number of metres"
        )))
    }
}

pub fn run(a: RecordArgs) -> CmdResult {
    super::stream::init_logging();
    let effector = Effector::from_name(&a.effector).ok_or_else(|| {
        Failure::bad(format!(
            "--effector: unknown effector {:?}; effectors are {}",
            a.effector,
            Effector::all_names()
        ))
    })?;
    let spec = SourceSpec::parse(&a.source).map_err(Failure::bad)?;
    let duration = duration_arg(a.duration)?;
    precision_arg(a.precision)?;
    if !(a.leap_gain.is_finite() && a.leap_gain > 0.0) {
        return Err(Failure::bad(format!(
            "--leap-gain {}: must be a positive number",
            a.leap_gain
        )));
    }
    let offset = match &a.leap_offset {
        Some(s) => super::take::parse_vec3(s, "--leap-offset")?.as_vec3(),
        None => SceneMapping::DEFAULT_OFFSET,
    };
    let mapping = SceneMapping::new(offset, a.leap_gain);
    let filter = if a.no_filter {
        None
    } else {
        Some(a.filter.params()?)
    };
    let reduction = match a.reduce {
        ReduceArg::Bounded => Reduction::Bounded {
            eps: a.precision,
            eps_rot_deg: DEFAULT_EPS_ROT_DEG,
        },
        ReduceArg::Threshold => Reduction::Threshold { eps: a.precision },
    };
    // Check the base take and segment before recording anything.
    let base = match (&a.base, a.start) {
        (Some(path), Some(start)) => {
            let seg = super::take::segment_arg(start, a.end)?;
            Some((take_file::load(path)?, seg))
        }
        (Some(_), None) => {
            return Err(Failure::bad("--base needs --start (and --end, default -1)"))
        }
        (None, Some(_)) => {
            return Err(Failure::bad(
                "--start needs --base, the take to record into",
            ))
        }
        (None, None) => None,
    };
    let want = a.hand.map(Handedness::from);
    let mut pipeline = HandPipeline::new(want, filter, mapping);
    let mut rec = Headless::new(base, &a.out, effector, reduction);
    match &spec {
        SourceSpec::Replay(path) => {
            let mut reader = CaptureReader::open(path, mapping)
                .map_err(|e| Failure::bad(format!("{}: cannot open: {e}", path.display())))?;
            let mut first = None;
            while let Some(frame) = next_frame(&mut reader)? {
                let t0 = *first.get_or_insert(frame.t);
                if duration.is_some_and(|d| frame.t - t0 > d) {
                    break;
                }
                // The capture's own clock is the session's.
                rec.frame(&mut pipeline, &frame, frame.t);
            }
        }
        SourceSpec::Mouse => {
            return Err(Failure::bad(
                "--source mouse: the mouse drives effectors only in the editor",
            ))
        }
        SourceSpec::OpenXr => {
            return Err(Failure::bad(
                "--source openxr works only inside `airpuppet vr`",
            ))
        }
        live => {
            let mut source =
                LiveSource::open(live, mapping).map_err(|e| Failure::Other(anyhow::anyhow!(e)))?;
            if matches!(source, LiveSource::Mouse) {
                return Err(Failure::Other(anyhow::anyhow!(
                    "--source auto: no tracking service or SpaceMouse answered"
                )));
            }
            eprintln!("recording {effector} from {} (Ctrl-C stops)", source.name());
            let stop = interrupted();
            let started = Instant::now();
            let deadline = duration.map(|d| started + Duration::from_secs_f64(d));
            let mut frames = Vec::new();
            loop {
                let last =
                    stop.load(Ordering::SeqCst) || deadline.is_some_and(|d| Instant::now() >= d);
                frames.clear();
                source.poll(&mut frames);
                let now = started.elapsed().as_secs_f64();
                for f in &frames {
                    rec.frame(&mut pipeline, f, now);
                }
                rec.tick(now);
                if last {
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
    let samples = rec.samples();
    if samples == 0 {
        let msg = format!(
            "--source {}: no sample of a {} hand was recorded",
            spec.describe(),
            want.map_or("tracked", |h| h.name())
        );
        return Err(match spec {
            // The capture's content is at fault.
            SourceSpec::Replay(_) => Failure::bad(msg),
            // A device that sent nothing.
            _ => Failure::Other(anyhow::anyhow!(msg)),
        });
    }
    let take = rec.finish()?;
    take_file::save(&a.out, &take).map_err(|e| Failure::Other(anyhow::Error::new(e)))?;
    let keys = take.track(effector).map_or(0, |t| t.len());
    eprintln!(
        "wrote {} ({effector}: {samples} samples -> {keys} keys)",
        a.out.display()
    );
    Ok(())
}

/// The editing session of a headless recording: the effector bound to the hand from the
/// first frame with zero offset, recording from the segment start (or 0).
struct Headless {
    session: Session,
    effector: Effector,
    /// The newest error message of the session.
    last_error: Option<String>,
    /// The recording could not be placed into the take: why.
    failed: Option<String>,
}

impl Headless {
    fn new(
        base: Option<(Take, Segment)>,
        out: &Path,
        effector: Effector,
        reduction: Reduction,
    ) -> Headless {
        let (take, segment) = match base {
            Some((take, seg)) => (take, Some(seg)),
            None => (Take::new(take_file::take_name(out)), None),
        };
        let mut doc = Document::new(take);
        doc.selected = Some(effector);
        if let Some(seg) = segment {
            doc.segment_start = Some(seg.start);
            doc.segment_end = seg.end;
        }
        let session = Session::new(
            doc,
            SessionOptions {
                input: Input::Hand,
                reduction,
                grab_by_strength: false,
                offset: Offset::Zero,
                autosave_every: None,
            },
        );
        let mut h = Headless {
            session,
            effector,
            last_error: None,
            failed: None,
        };
        h.session.command(Command::Record, 0.0);
        h.report();
        h
    }

    /// One frame of the source at caller time `now`.
    fn frame(&mut self, pipeline: &mut HandPipeline, frame: &HandFrame, now: f64) {
        if let Some(s) = pipeline.process(frame) {
            self.session.hand_sample(s, false, now);
        }
        self.tick(now);
    }

    fn tick(&mut self, now: f64) {
        self.session.tick(now);
        self.report();
    }

    /// Samples recorded so far (by the recording in progress or the finished one).
    fn samples(&self) -> usize {
        match self.session.recording() {
            Some(r) => r.samples().len(),
            None => self.session.take().track(self.effector).map_or(0, |_| 1),
        }
    }

    /// Prints the session's messages (a lost hand, its return, the segment end).
    fn report(&mut self) {
        for e in self.session.drain_effects() {
            match e {
                Effect::Message { text, error } => {
                    if text.starts_with("recording ") && !error {
                        continue;
                    }
                    eprintln!("record: {text}");
                    if error {
                        self.last_error = Some(text);
                    }
                }
                Effect::RecordingEnded { keep: true } => {
                    self.failed = Some(
                        self.last_error
                            .take()
                            .unwrap_or_else(|| "the recording could not be placed".into()),
                    );
                }
                _ => {}
            }
        }
    }

    /// Finishes the recording; the take with it placed.
    fn finish(mut self) -> Result<Take, Failure> {
        if self.session.recording().is_some() {
            self.session.command(Command::Finish, 0.0);
            self.report();
        }
        if let Some(why) = self.failed {
            return Err(Failure::bad(format!("{}: {why}", self.effector)));
        }
        Ok(self.session.take().clone())
    }
}
