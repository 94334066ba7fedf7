//! `airpuppet take layer list|add|set|remove|import-log|flatten`, and the `--layer N` option the
//! other take commands share (DESIGN §7): argument parsing, layer lookup by name or index, and
//! messages. Every edit is a `core` function; files go through `io`.

use std::path::{Path, PathBuf};

use clap::{Subcommand, ValueEnum};
use glam::{DQuat, DVec3};

use super::take::{load, load_log, parse_effector, save, track_of};
use super::{CmdResult, Failure};
use crate::core::layer::{self, Layer, LayerMode};
use crate::core::take::TakeCursor;
use crate::core::{Effector, Key, Take, Track};

#[derive(Subcommand, Debug)]
pub enum LayerCmd {
    /// The layers, bottom to top: mode, weight, fade, mute, solo, whether they play, tracks.
    List {
        take: PathBuf,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Adds an empty layer on top.
    Add {
        take: PathBuf,
        #[arg(long)]
        name: String,
        #[arg(long, value_enum, default_value_t = ModeArg::Additive)]
        mode: ModeArg,
        /// Strength at full envelope, in [0, 1].
        #[arg(long, allow_negative_numbers = true, default_value_t = layer::DEFAULT_WEIGHT)]
        weight: f64,
        /// Fade in and out at each end of every track of the layer, seconds >= 0.
        #[arg(long, allow_negative_numbers = true, default_value_t = layer::DEFAULT_FADE)]
        fade: f64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Changes a layer's weight, fade, mute, solo or name.
    Set {
        take: PathBuf,
        /// The layer: its name, or its index from the bottom (0).
        #[arg(long)]
        layer: String,
        #[arg(long, allow_negative_numbers = true)]
        weight: Option<f64>,
        #[arg(long, allow_negative_numbers = true)]
        fade: Option<f64>,
        #[arg(long, conflicts_with = "unmute")]
        mute: bool,
        #[arg(long)]
        unmute: bool,
        #[arg(long, conflicts_with = "unsolo")]
        solo: bool,
        #[arg(long)]
        unsolo: bool,
        /// New name.
        #[arg(long, value_name = "M")]
        rename: Option<String>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Removes a layer and its tracks.
    Remove {
        take: PathBuf,
        #[arg(long)]
        layer: String,
        #[arg(long)]
        out: PathBuf,
    },
    /// A plain-text log becomes the layer's track for one effector (offsets for an additive
    /// layer), its times shifted by T.
    ImportLog {
        take: PathBuf,
        #[arg(long)]
        layer: String,
        #[arg(long)]
        effector: String,
        log: PathBuf,
        /// Take time of the log's time 0, seconds.
        #[arg(
            long,
            value_name = "T",
            allow_negative_numbers = true,
            default_value_t = 0.0
        )]
        at: f64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Bakes layers into the base (default: every layer that plays) and removes them.
    Flatten {
        take: PathBuf,
        /// A layer to flatten (repeat for more).
        #[arg(long = "layer", value_name = "N")]
        layers: Vec<String>,
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ModeArg {
    Additive,
    Override,
}

impl From<ModeArg> for LayerMode {
    fn from(m: ModeArg) -> LayerMode {
        match m {
            ModeArg::Additive => LayerMode::Additive,
            ModeArg::Override => LayerMode::Override,
        }
    }
}

pub fn run(cmd: LayerCmd) -> CmdResult {
    match cmd {
        LayerCmd::List { take, json } => list(&take, json),
        LayerCmd::Add {
            take,
            name,
            mode,
            weight,
            fade,
            out,
        } => {
            let mut t = load(&take)?;
            let mut l = Layer::new(name, mode.into());
            l.weight = weight;
            l.fade = fade;
            let top = t.layers().len();
            t.insert_layer(top, l).map_err(bad)?;
            save(&out, &t)
        }
        LayerCmd::Set {
            take,
            layer,
            weight,
            fade,
            mute,
            unmute,
            solo,
            unsolo,
            rename,
            out,
        } => {
            let mut t = load(&take)?;
            let i = resolve(&t, &take, &layer)?;
            let flags = mute || unmute || solo || unsolo;
            if weight.is_none() && fade.is_none() && !flags && rename.is_none() {
                return Err(Failure::bad(
                    "nothing to do: give --weight, --fade, --mute, --unmute, --solo, --unsolo or --rename",
                ));
            }
            if let Some(name) = rename {
                t.rename_layer(i, name).map_err(bad)?;
            }
            let Some(l) = t.layer_mut(i) else {
                return Err(Failure::bad(format!("no layer {layer:?}")));
            };
            if let Some(w) = weight {
                l.set_weight(w).map_err(bad)?;
            }
            if let Some(f) = fade {
                l.set_fade(f).map_err(bad)?;
            }
            if mute || unmute {
                l.muted = mute;
            }
            if solo || unsolo {
                l.solo = solo;
            }
            save(&out, &t)
        }
        LayerCmd::Remove { take, layer, out } => {
            let mut t = load(&take)?;
            let i = resolve(&t, &take, &layer)?;
            t.remove_layer(i);
            save(&out, &t)
        }
        LayerCmd::ImportLog {
            take,
            layer,
            effector,
            log,
            at,
            out,
        } => {
            let mut t = load(&take)?;
            let i = resolve(&t, &take, &layer)?;
            let e = parse_effector(&effector, "--effector")?;
            if !at.is_finite() {
                return Err(Failure::bad(format!("--at: {at} is not a finite number")));
            }
            let keys: Vec<Key> = load_log(&log)?
                .into_keys()
                .into_iter()
                .map(|k| Key { t: k.t + at, ..k })
                .collect();
            let track = Track::new(keys).map_err(|err| {
                Failure::bad(format!("{} shifted by --at {at}: {err}", log.display()))
            })?;
            t.set_track_in(Some(i), e, track).map_err(bad)?;
            save(&out, &t)
        }
        LayerCmd::Flatten { take, layers, out } => {
            let t = load(&take)?;
            let chosen: Vec<usize> = if layers.is_empty() {
                (0..t.layers().len()).filter(|&i| t.is_active(i)).collect()
            } else {
                layers
                    .iter()
                    .map(|n| resolve(&t, &take, n))
                    .collect::<Result<_, _>>()?
            };
            let flat = layer::flatten(&t, &chosen).map_err(bad)?;
            let names: Vec<&str> = chosen
                .iter()
                .map(|&i| t.layers()[i].name.as_str())
                .collect();
            eprintln!(
                "flattened {}",
                if names.is_empty() {
                    "nothing (no layer plays)".to_string()
                } else {
                    names.join(", ")
                }
            );
            save(&out, &flat)
        }
    }
}

fn bad(e: impl std::fmt::Display) -> Failure {
    Failure::bad(e.to_string())
}

/// The layer named `name` in `take` (read from `path`): an exact name first, else an index
/// from the bottom (0). Unknown: bad input listing the layers.
pub(super) fn resolve(take: &Take, path: &Path, name: &str) -> Result<usize, Failure> {
    if let Some(i) = take.layer_index(name) {
        return Ok(i);
    }
    match name.parse::<usize>() {
        Ok(i) if i < take.layers().len() => Ok(i),
        _ => Err(unknown(take, path, name)),
    }
}

fn unknown(take: &Take, path: &Path, name: &str) -> Failure {
    let have: Vec<String> = take
        .layers()
        .iter()
        .enumerate()
        .map(|(i, l)| format!("{i} {:?}", l.name))
        .collect();
    let have = if have.is_empty() {
        "none".to_string()
    } else {
        have.join(", ")
    };
    Failure::bad(format!(
        "{}: no layer {name:?}; the take's layers are: {have}",
        path.display()
    ))
}

/// `--layer` of the take commands resolved: `None` (no option) is the base.
pub(super) fn resolve_opt(
    take: &Take,
    path: &Path,
    layer: Option<&str>,
) -> Result<Option<usize>, Failure> {
    layer.map(|n| resolve(take, path, n)).transpose()
}

/// The effector named `name`, which must have a track in `layer` (`None`: the base).
pub(super) fn effector_in(
    take: &Take,
    path: &Path,
    layer: Option<usize>,
    name: &str,
) -> Result<Effector, Failure> {
    let Some(i) = layer else {
        return super::take::effector_of(take, path, name);
    };
    let l = &take.layers()[i];
    match Effector::from_name(name) {
        Some(e) if l.track(e).is_some() => Ok(e),
        _ => {
            let have: Vec<&str> = l.tracks().map(|(e, _)| e.name()).collect();
            let have = if have.is_empty() {
                "none".to_string()
            } else {
                have.join(", ")
            };
            Err(Failure::bad(format!(
                "{}: layer {:?} has no track for {name}; it has: {have}",
                path.display(),
                l.name
            )))
        }
    }
}

/// The track of `name` in `layer` (`None`: the base), which must exist.
pub(super) fn track_in<'a>(
    take: &'a Take,
    path: &Path,
    layer: Option<usize>,
    name: &str,
) -> Result<&'a Track, Failure> {
    match layer {
        None => track_of(take, path, name),
        Some(_) => {
            let e = effector_in(take, path, layer, name)?;
            take.track_in(layer, e)
                .ok_or_else(|| Failure::bad(format!("no track for {name}")))
        }
    }
}

/// The effectors with a track in `layer` (`None`: the base).
pub(super) fn effectors_in(take: &Take, layer: Option<usize>) -> Vec<Effector> {
    match layer {
        None => take.effectors(),
        Some(i) => take.layers()[i].tracks().map(|(e, _)| e).collect(),
    }
}

/// Sets the track of `e` in `layer` (`None`: the base); a layer track needs a base track.
pub(super) fn set_in(
    take: &mut Take,
    layer: Option<usize>,
    e: Effector,
    track: Track,
) -> CmdResult {
    take.set_track_in(layer, e, track).map_err(bad)
}

/// Forward evaluation of effector `e` (which has a base track): the composition of every
/// layer that plays, or the base alone.
pub(super) fn sampler(
    take: &Take,
    e: Effector,
    base_only: bool,
) -> impl FnMut(f64) -> (DVec3, DQuat) + '_ {
    let mut cursor = TakeCursor::new();
    let mut base = crate::core::TrackCursor::default();
    move |t| match take.track(e) {
        Some(track) if base_only => base.sample(track, t),
        Some(track) => cursor
            .sample_effector(take, e, t)
            .unwrap_or_else(|| track.sample(t)),
        None => (DVec3::ZERO, DQuat::IDENTITY),
    }
}

/// The layers as JSON objects (for `take info --json` and `take layer list --json`).
pub(super) fn layers_json(take: &Take) -> Vec<serde_json::Value> {
    take.layers()
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let tracks: Vec<serde_json::Value> = l
                .tracks()
                .map(|(e, t)| {
                    serde_json::json!({
                        "effector": e.name(), "keys": t.len(), "start": t.start_time(), "end": t.end_time()
                    })
                })
                .collect();
            serde_json::json!({
                "index": i, "name": l.name, "mode": l.mode.name(), "weight": l.weight,
                "fade": l.fade, "muted": l.muted, "solo": l.solo, "active": take.is_active(i),
                "tracks": tracks,
            })
        })
        .collect()
}

/// The layers as text lines, bottom to top (for `take info` and `take layer list`).
pub(super) fn layers_text(take: &Take) -> Vec<String> {
    let mut out = Vec::new();
    for (i, l) in take.layers().iter().enumerate() {
        let mut flags = Vec::new();
        if l.muted {
            flags.push("muted");
        }
        if l.solo {
            flags.push("solo");
        }
        if !take.is_active(i) {
            flags.push("not playing");
        }
        let flags = if flags.is_empty() {
            String::new()
        } else {
            format!("  ({})", flags.join(", "))
        };
        out.push(format!(
            "  layer {i} {:?}: {}, weight {}, fade {} s{flags}",
            l.name, l.mode, l.weight, l.fade
        ));
        for (e, t) in l.tracks() {
            out.push(format!(
                "    {:<10} {:>8} keys  {:.3} .. {:.3} s",
                e.name(),
                t.len(),
                t.start_time(),
                t.end_time()
            ));
        }
    }
    out
}

fn list(path: &Path, json: bool) -> CmdResult {
    let take = load(path)?;
    if json {
        println!("{}", serde_json::Value::Array(layers_json(&take)));
    } else if take.layers().is_empty() {
        println!("no layers");
    } else {
        for line in layers_text(&take) {
            println!("{}", &line[2..]);
        }
    }
    Ok(())
}
