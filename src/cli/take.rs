//! `airpuppet take …`: reads, edits and writes take files through `io` and `core`.
//! Owns argument parsing and messages only; every edit is a `core` function.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};
use glam::DVec3;

use super::{CmdResult, Failure};
use crate::core::edit::{self, Segment, SmoothingMethod};
use crate::core::transform::{self, Range};
use crate::core::{Effector, Take, Track};
use crate::io::{bvh, log, take_file};

#[derive(Subcommand, Debug)]
pub enum TakeCmd {
    /// Summary of a take: its tracks, key counts and time spans.
    Info {
        take: PathBuf,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// The keys of one track as CSV (t,x,y,z,qx,qy,qz,qw).
    Keys {
        take: PathBuf,
        #[arg(long)]
        effector: String,
        /// A layer's stored keys (name or index) instead of the base track's.
        #[arg(long, value_name = "N")]
        layer: Option<String>,
    },
    /// One effector evaluated at given times (the composition of every layer that plays), as
    /// CSV (t,x,y,z,qx,qy,qz,qw).
    Sample {
        take: PathBuf,
        #[arg(long)]
        effector: String,
        /// The base track only, without the layers.
        #[arg(long)]
        base: bool,
        /// Times (seconds) to evaluate at.
        #[arg(long, num_args = 1.., allow_negative_numbers = true, conflicts_with = "every", required_unless_present = "every")]
        time: Vec<f64>,
        /// Evaluate every DT seconds from 0 to the end of the take.
        #[arg(long, value_name = "DT")]
        every: Option<f64>,
    },
    /// Builds a take from plain-text logs, one per effector.
    ImportLog {
        /// An effector and its log file; repeat for more tracks.
        #[arg(long = "effector", num_args = 2, value_names = ["E", "LOG"], required = true)]
        pairs: Vec<String>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Writes one E.log per track into DIR.
    ExportLog {
        take: PathBuf,
        #[arg(long)]
        dir: PathBuf,
    },
    /// Re-records a segment of one track with the keys of a log.
    Overwrite {
        take: PathBuf,
        #[arg(long)]
        effector: String,
        #[arg(long, allow_negative_numbers = true)]
        start: f64,
        /// Segment end, or -1 for an open segment (extension).
        #[arg(long, allow_negative_numbers = true)]
        end: f64,
        /// Log with the new keys, times from 0 at the segment start.
        #[arg(long = "with", value_name = "LOG")]
        with: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value_t = SmoothArg::None)]
        smooth: SmoothArg,
        #[command(flatten)]
        params: SmoothParams,
        /// Act on this layer's track (name or index) instead of the base.
        #[arg(long, value_name = "N")]
        layer: Option<String>,
    },
    /// Smooths the splices of a segment (retime or retime-local).
    Optimize {
        take: PathBuf,
        #[arg(long)]
        effector: String,
        #[arg(long, allow_negative_numbers = true)]
        start: f64,
        #[arg(long, allow_negative_numbers = true)]
        end: f64,
        #[arg(long, value_enum, default_value_t = MethodArg::Retime)]
        method: MethodArg,
        #[command(flatten)]
        params: SmoothParams,
        #[arg(long)]
        out: PathBuf,
        /// Act on this layer's track (name or index) instead of the base.
        #[arg(long, value_name = "N")]
        layer: Option<String>,
    },
    /// Speed, translate, rotate, scale one track or all, over a time range.
    Transform(TransformArgs),
    /// Copies a track onto the opposite effector, reflected in the sagittal plane.
    Mirror {
        take: PathBuf,
        #[arg(long)]
        from: String,
        #[arg(long)]
        to: String,
        #[arg(long)]
        out: PathBuf,
        /// Mirror within this layer (name or index) instead of the base.
        #[arg(long, value_name = "N")]
        layer: Option<String>,
    },
    /// Exports the take posed on a rig: glTF (.glb/.gltf, rig plus baked animation) or BVH.
    Export {
        take: PathBuf,
        #[arg(long, value_enum)]
        format: ExportFormat,
        /// Rigged glTF / GLB file; default the built-in rig.
        #[arg(long)]
        rig: Option<PathBuf>,
        /// Frames per second of the exported animation.
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        fps: f64,
        /// Rescale the take from the body it was acted on to the rig's first (take retarget).
        #[arg(long)]
        retarget: bool,
        #[arg(long)]
        out: PathBuf,
    },
    /// Rescales a take acted on one rig to play on another (leg, arm and torso ratios).
    Retarget(super::retarget::RetargetArgs),
    /// Makes a take from a glTF animation on a humanoid: effector tracks solved per frame.
    ImportGltf {
        file: PathBuf,
        /// The animation to read (by name); default the first.
        #[arg(long)]
        animation: Option<String>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Layers: list, add, set, remove, import a log into one, flatten.
    #[command(subcommand)]
    Layer(super::layer::LayerCmd),
    /// Drags the point of a track at a time by a displacement, the keys around following.
    Drag(super::motion::DragArgs),
    /// Pins the feet during their ground contacts (no sliding, no sinking); prints the contacts.
    Cleanup(super::motion::CleanupArgs),
    /// Makes a time range a loop clip with root motion (or in place), repeated N times.
    Cycle(super::motion::CycleArgs),
    /// Writes the built-in demo take (a few seconds of a simple dance).
    Demo {
        #[arg(long, default_value = "recordings/demo.take.json")]
        out: PathBuf,
    },
}

#[derive(Args, Debug)]
pub struct SmoothParams {
    /// Seconds on each side of a splice (retime-local) or fade length (blend).
    #[arg(long, default_value_t = edit::DEFAULT_WINDOW)]
    window: f64,
    /// Stretch factor of the splice gaps (retime, retime-local).
    #[arg(long, default_value_t = edit::DEFAULT_FACTOR)]
    factor: f64,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SmoothArg {
    None,
    Blend,
    Retime,
    RetimeLocal,
}

impl SmoothArg {
    fn method(self) -> Option<SmoothingMethod> {
        match self {
            SmoothArg::None => None,
            SmoothArg::Blend => Some(SmoothingMethod::Blend),
            SmoothArg::Retime => Some(SmoothingMethod::Retime),
            SmoothArg::RetimeLocal => Some(SmoothingMethod::RetimeLocal),
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum MethodArg {
    Retime,
    RetimeLocal,
}

impl MethodArg {
    fn method(self) -> SmoothingMethod {
        match self {
            MethodArg::Retime => SmoothingMethod::Retime,
            MethodArg::RetimeLocal => SmoothingMethod::RetimeLocal,
        }
    }
}

/// `--start S --end E|-1` as a segment (`-1`, or any negative end, is open).
pub fn segment_arg(start: f64, end: f64) -> Result<Segment, Failure> {
    Segment::new(start, (end >= 0.0 || end.is_nan()).then_some(end))
        .map_err(|err| Failure::bad(format!("--start/--end: {err}")))
}

#[derive(Args, Debug)]
pub struct TransformArgs {
    take: PathBuf,
    /// An effector name or `all`.
    #[arg(long)]
    effector: String,
    /// Time range S:E (E = -1 or empty: to the end). Default: the whole track.
    #[arg(long, allow_hyphen_values = true)]
    range: Option<String>,
    #[arg(long)]
    speed: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    translate: Option<String>,
    #[arg(long, allow_negative_numbers = true, value_name = "DEG")]
    rotate_xoy: Option<f64>,
    #[arg(long)]
    scale: Option<f64>,
    /// Pivot of rotate/scale; default the mean position of the keys in range.
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pivot: Option<String>,
    #[arg(long)]
    out: PathBuf,
    /// Transform this layer's tracks (name or index) instead of the base.
    #[arg(long, value_name = "N")]
    layer: Option<String>,
}

pub fn run(cmd: TakeCmd) -> CmdResult {
    match cmd {
        TakeCmd::Info { take, json } => info(&take, json),
        TakeCmd::Keys {
            take,
            effector,
            layer,
        } => {
            let t = load(&take)?;
            let layer = super::layer::resolve_opt(&t, &take, layer.as_deref())?;
            let track = super::layer::track_in(&t, &take, layer, &effector)?;
            write_csv(track.keys().iter().map(|k| (k.t, k.pos, k.rot)))
        }
        TakeCmd::Sample {
            take,
            effector,
            base,
            time,
            every,
        } => {
            let t = load(&take)?;
            let e = effector_of(&t, &take, &effector)?;
            let times = match every {
                Some(dt) => every_times(dt, t.duration())?,
                None => time,
            };
            if let Some(bad) = times.iter().find(|x| !x.is_finite()) {
                return Err(Failure::bad(format!(
                    "--time: {bad} is not a finite number"
                )));
            }
            let mut at = super::layer::sampler(&t, e, base);
            write_csv(times.iter().map(|&x| {
                let (p, q) = at(x);
                (x, p, q)
            }))
        }
        TakeCmd::ImportLog { pairs, out } => import_log(&pairs, &out),
        TakeCmd::ExportLog { take, dir } => export_log(&take, &dir),
        TakeCmd::Overwrite {
            take,
            effector,
            start,
            end,
            with,
            out,
            smooth,
            params,
            layer,
        } => overwrite(
            &take,
            &effector,
            start,
            end,
            &with,
            &out,
            smooth,
            &params,
            layer.as_deref(),
        ),
        TakeCmd::Optimize {
            take,
            effector,
            start,
            end,
            method,
            params,
            out,
            layer,
        } => {
            let mut t = load(&take)?;
            let layer = super::layer::resolve_opt(&t, &take, layer.as_deref())?;
            let e = super::layer::effector_in(&t, &take, layer, &effector)?;
            let track = super::layer::track_in(&t, &take, layer, &effector)?;
            let seg = segment_arg(start, end)?;
            let splice = edit::splice_from_segment(track, seg)
                .map_err(|err| Failure::bad(format!("{effector}: {err}")))?;
            let how = method.method().with(params.window, params.factor);
            let result = edit::smooth(track.clone(), splice, how, track)
                .map_err(|err| Failure::bad(format!("{effector}: {err}")))?;
            super::layer::set_in(&mut t, layer, e, result)?;
            save(&out, &t)
        }
        TakeCmd::Transform(args) => transform_cmd(args),
        TakeCmd::Drag(args) => super::motion::drag(args),
        TakeCmd::Cleanup(args) => super::motion::cleanup(args),
        TakeCmd::Cycle(args) => super::motion::cycle(args),
        TakeCmd::Mirror {
            take,
            from,
            to,
            out,
            layer,
        } => {
            let mut t = load(&take)?;
            let layer = super::layer::resolve_opt(&t, &take, layer.as_deref())?;
            let to_e = parse_effector(&to, "--to")?;
            let track = super::layer::track_in(&t, &take, layer, &from)?;
            let mirrored = transform::mirror(track);
            super::layer::set_in(&mut t, layer, to_e, mirrored)?;
            save(&out, &t)
        }
        TakeCmd::Layer(cmd) => super::layer::run(cmd),
        TakeCmd::Demo { out } => save(&out, &demo_on_builtin_rig()?),
        TakeCmd::ImportGltf {
            file,
            animation,
            out,
        } => {
            let take = crate::io::gltf_import::import_animation(&file, animation.as_deref())
                .map_err(|e| {
                    if e.is_bad_input() {
                        Failure::bad(e.to_string())
                    } else {
                        Failure::Other(anyhow::Error::new(e))
                    }
                })?;
            save(&out, &take)
        }
        TakeCmd::Export {
            take,
            format,
            rig,
            fps,
            retarget,
            out,
        } => export(&take, format, rig.as_deref(), fps, retarget, &out),
        TakeCmd::Retarget(args) => super::retarget::run(args),
    }
}

/// Interchange formats of `take export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    Gltf,
    Bvh,
}

fn export(
    take_path: &Path,
    format: ExportFormat,
    rig: Option<&Path>,
    fps: f64,
    retarget: bool,
    out: &Path,
) -> CmdResult {
    let take = load(take_path)?;
    let rig_file = super::rig::load(rig, None)?;
    let take = super::retarget::for_rig(take, &rig_file.rig, retarget, take_path)?;
    let options = crate::core::pose::PoseOptions::default();
    // Ctrl+C stops the export between frames; the atomic write then leaves no partial file.
    static CANCEL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let _ = ctrlc::set_handler(|| CANCEL.store(true, std::sync::atomic::Ordering::SeqCst));
    // Drawn on stderr only when it is a terminal.
    let bar = indicatif::ProgressBar::new(0).with_style(
        indicatif::ProgressStyle::with_template("exporting {bar:30} {pos}/{len} frames {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut progress = |done: usize, total: usize| {
        if done == 1 || done % 64 == 0 || done == total {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
        !CANCEL.load(std::sync::atomic::Ordering::SeqCst)
    };
    let fail = |e: bvh::ExportError| {
        if e.is_bad_input() {
            Failure::bad(e.to_string())
        } else {
            Failure::Other(anyhow::Error::new(e))
        }
    };
    match format {
        ExportFormat::Gltf => {
            let s = crate::io::gltf_export::export_gltf(
                out,
                &rig_file.rig,
                &take,
                fps,
                &options,
                &mut progress,
            )
            .map_err(fail);
            bar.finish_and_clear();
            let s = s?;
            eprintln!(
                "wrote {} ({} joints, {} frames at {} fps)",
                out.display(),
                s.joints,
                s.frames,
                fps
            );
        }
        ExportFormat::Bvh => {
            let s = bvh::export_bvh(out, &rig_file.rig, &take, fps, &options, &mut progress)
                .map_err(fail);
            bar.finish_and_clear();
            let s = s?;
            eprintln!(
                "wrote {} ({} joints, {} frames at {} fps)",
                out.display(),
                s.joints,
                s.frames,
                fps
            );
        }
    }
    Ok(())
}

/// The demo dance fitted to the built-in rig's rest pose.
pub fn demo_on_builtin_rig() -> Result<Take, Failure> {
    let rig = crate::io::gltf_rig::builtin_rig().map_err(|e| Failure::Other(e.into()))?;
    let rest = rig.rig.rest_targets().map(|(p, _)| p.as_dvec3());
    Ok(crate::core::demo::demo_take(
        &crate::core::demo::RestTargets(rest),
    ))
}

pub(super) fn load(path: &Path) -> Result<Take, Failure> {
    Ok(take_file::load(path)?)
}

pub(super) fn save(path: &Path, take: &Take) -> CmdResult {
    take_file::save(path, take).map_err(|e| Failure::Other(anyhow::Error::new(e)))?;
    let summary: Vec<String> = take
        .tracks()
        .map(|(e, t)| format!("{e} {}", t.len()))
        .collect();
    let layers = match take.layers().len() {
        0 => String::new(),
        1 => "; 1 layer".into(),
        n => format!("; {n} layers"),
    };
    eprintln!("wrote {} ({}{layers})", path.display(), summary.join(", "));
    Ok(())
}

pub(super) fn parse_effector(name: &str, what: &str) -> Result<Effector, Failure> {
    Effector::from_name(name).ok_or_else(|| {
        Failure::bad(format!(
            "{what}: unknown effector {name:?}; effectors are {}",
            Effector::all_names()
        ))
    })
}

fn missing(take: &Take, path: &Path, name: &str) -> Failure {
    let have: Vec<&str> = take.effectors().iter().map(|e| e.name()).collect();
    let have = if have.is_empty() {
        "none".to_string()
    } else {
        have.join(", ")
    };
    Failure::bad(format!(
        "{}: no track for {name}; the take has: {have}",
        path.display()
    ))
}

/// The effector named `name`, which must have a track in `take`.
pub(super) fn effector_of(take: &Take, path: &Path, name: &str) -> Result<Effector, Failure> {
    match Effector::from_name(name) {
        Some(e) if take.track(e).is_some() => Ok(e),
        _ => Err(missing(take, path, name)),
    }
}

pub(super) fn track_of<'a>(take: &'a Take, path: &Path, name: &str) -> Result<&'a Track, Failure> {
    let e = effector_of(take, path, name)?;
    take.track(e).ok_or_else(|| missing(take, path, name))
}

fn every_times(dt: f64, duration: f64) -> Result<Vec<f64>, Failure> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Failure::bad(format!(
            "--every: {dt} is not a positive number of seconds"
        )));
    }
    let n = (duration / dt + 1e-9).floor();
    if n > 50_000_000.0 {
        return Err(Failure::bad(format!(
            "--every: {dt} s over {duration} s gives too many samples"
        )));
    }
    Ok((0..=n as u64).map(|i| i as f64 * dt).collect())
}

type Row = (f64, DVec3, glam::DQuat);

fn write_csv(rows: impl Iterator<Item = Row>) -> CmdResult {
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    let result = (|| {
        writeln!(w, "t,x,y,z,qx,qy,qz,qw")?;
        for (t, p, q) in rows {
            writeln!(
                w,
                "{t},{},{},{},{},{},{},{}",
                p.x, p.y, p.z, q.x, q.y, q.z, q.w
            )?;
        }
        w.flush()
    })();
    match result {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other.map_err(|e| Failure::Other(e.into())),
    }
}

fn info(path: &Path, json: bool) -> CmdResult {
    let take = load(path)?;
    if json {
        let tracks: Vec<serde_json::Value> = take
            .tracks()
            .map(|(e, t)| {
                serde_json::json!({
                    "effector": e.name(), "keys": t.len(), "start": t.start_time(), "end": t.end_time()
                })
            })
            .collect();
        let v = serde_json::json!({
            "format": take_file::FORMAT, "version": take_file::VERSION, "name": take.name,
            "duration": take.duration(), "tracks": tracks,
            "layers": super::layer::layers_json(&take),
            "rig": take.body.as_ref().map(|b| serde_json::json!({"name": b.name, "leg": b.leg, "arm": b.arm, "torso": b.torso})),
        });
        println!("{v}");
    } else {
        println!(
            "take {:?}: {:.3} s, {} tracks, {} layers",
            take.name,
            take.duration(),
            take.tracks().count(),
            take.layers().len()
        );
        if let Some(b) = &take.body {
            println!(
                "  acted on {}: leg {:.3} m, arm {:.3} m, torso {:.3} m",
                b.name, b.leg, b.arm, b.torso
            );
        }
        for (e, t) in take.tracks() {
            println!(
                "  {:<10} {:>8} keys  {:.3} .. {:.3} s",
                e.name(),
                t.len(),
                t.start_time(),
                t.end_time()
            );
        }
        for line in super::layer::layers_text(&take) {
            println!("{line}");
        }
    }
    Ok(())
}

pub(super) fn load_log(path: &Path) -> Result<Track, Failure> {
    log::load(path).map_err(|e| {
        if e.is_bad_input() {
            Failure::bad(e.to_string())
        } else {
            Failure::Other(e.into())
        }
    })
}

fn import_log(pairs: &[String], out: &Path) -> CmdResult {
    let mut take = Take::new(take_file::take_name(out));
    for pair in pairs.chunks(2) {
        let [name, file] = pair else {
            return Err(Failure::bad(
                "--effector needs an effector name and a log file",
            ));
        };
        let e = parse_effector(name, "--effector")?;
        if take.track(e).is_some() {
            return Err(Failure::bad(format!("--effector {name} is given twice")));
        }
        take.set_track(e, load_log(Path::new(file))?);
    }
    save(out, &take)
}

fn export_log(path: &Path, dir: &Path) -> CmdResult {
    let take = load(path)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Other(anyhow::anyhow!("{}: {e}", dir.display())))?;
    for (e, track) in take.tracks() {
        let file = dir.join(format!("{}.log", e.name()));
        log::save(&file, track).map_err(|err| Failure::Other(err.into()))?;
        eprintln!("wrote {} ({} keys)", file.display(), track.len());
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn overwrite(
    path: &Path,
    effector: &str,
    start: f64,
    end: f64,
    with: &Path,
    out: &Path,
    smooth: SmoothArg,
    params: &SmoothParams,
    layer: Option<&str>,
) -> CmdResult {
    let mut take = load(path)?;
    let layer = super::layer::resolve_opt(&take, path, layer)?;
    let e = super::layer::effector_in(&take, path, layer, effector)?;
    let old = super::layer::track_in(&take, path, layer, effector)?;
    let new = load_log(with)?;
    let seg = segment_arg(start, end)?;
    let (track, splice) = edit::overwrite(old, seg, &new)
        .map_err(|err| Failure::bad(format!("{effector}: {err}")))?;
    let how = smooth
        .method()
        .map(|m| m.with(params.window, params.factor));
    let track = match how {
        Some(how) => edit::smooth(track, splice, how, old)
            .map_err(|err| Failure::bad(format!("{effector}: {err}")))?,
        None => track,
    };
    super::layer::set_in(&mut take, layer, e, track)?;
    save(out, &take)
}

/// `X,Y,Z` as three finite numbers.
pub fn parse_vec3(s: &str, what: &str) -> Result<DVec3, Failure> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Option<Vec<f64>> = parts
        .iter()
        .map(|p| p.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    match nums.as_deref() {
        Some([x, y, z]) => Ok(DVec3::new(*x, *y, *z)),
        _ => Err(Failure::bad(format!(
            "{what}: expected X,Y,Z (three numbers), got {s:?}"
        ))),
    }
}

pub(super) fn parse_range(s: &str) -> Result<Range, Failure> {
    let bad = || {
        Failure::bad(format!(
            "--range: expected S:E in seconds (E = -1 or empty for the end), got {s:?}"
        ))
    };
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let start: f64 = a.trim().parse().map_err(|_| bad())?;
    let end = match b.trim() {
        "" => None,
        b => {
            let e: f64 = b.parse().map_err(|_| bad())?;
            if e < 0.0 {
                None
            } else {
                Some(e)
            }
        }
    };
    if !start.is_finite() || end.is_some_and(|e| !e.is_finite() || e < start) {
        return Err(bad());
    }
    Ok(Range { start, end })
}

fn transform_cmd(a: TransformArgs) -> CmdResult {
    let mut take = load(&a.take)?;
    let layer = super::layer::resolve_opt(&take, &a.take, a.layer.as_deref())?;
    let effectors: Vec<Effector> = if a.effector == "all" {
        super::layer::effectors_in(&take, layer)
    } else {
        vec![super::layer::effector_in(
            &take,
            &a.take,
            layer,
            &a.effector,
        )?]
    };
    if effectors.is_empty() {
        return Err(Failure::bad(format!(
            "{}: the take has no tracks",
            a.take.display()
        )));
    }
    if a.speed.is_none() && a.translate.is_none() && a.rotate_xoy.is_none() && a.scale.is_none() {
        return Err(Failure::bad(
            "nothing to do: give --speed, --translate, --rotate-xoy or --scale",
        ));
    }
    let range = match &a.range {
        Some(r) => parse_range(r)?,
        None => Range::ALL,
    };
    let translate = a
        .translate
        .as_deref()
        .map(|s| parse_vec3(s, "--translate"))
        .transpose()?;
    let pivot = a
        .pivot
        .as_deref()
        .map(|s| parse_vec3(s, "--pivot"))
        .transpose()?;
    let plan = transform::Plan {
        range,
        speed: a.speed,
        scale: a.scale,
        rotate_xoy: a.rotate_xoy,
        translate,
        pivot,
    };
    let tracks: Vec<&Track> = effectors
        .iter()
        .filter_map(|e| take.track_in(layer, *e))
        .collect();
    let results = transform::apply_plan(&tracks, &plan).map_err(|e| Failure::bad(e.to_string()))?;
    for (e, track) in effectors.into_iter().zip(results) {
        super::layer::set_in(&mut take, layer, e, track)?;
    }
    save(&a.out, &take)
}
