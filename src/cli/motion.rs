//! `airpuppet take drag | cleanup | cycle`: path drags, foot contact cleanup and cycles on
//! take files. Owns argument parsing and messages only; every edit is a `core` function
//! (`core::drag`, `core::cleanup`, `core::cycle`).

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use super::layer;
use super::take::{effector_of, load, parse_range, parse_vec3, save};
use super::{CmdResult, Failure};
use crate::core::cleanup::{self, CleanupError, CleanupParams};
use crate::core::cycle::{self, CycleError, CycleParams};
use crate::core::drag::{self, DragError, Profile};
use crate::core::Take;

/// `take drag`: moves the point of a track at a time, the neighbouring keys following.
#[derive(Args, Debug)]
pub struct DragArgs {
    take: PathBuf,
    #[arg(long)]
    effector: String,
    /// The time of the point dragged (seconds, within the track's keys).
    #[arg(long, allow_negative_numbers = true)]
    time: f64,
    /// The displacement of that point, metres.
    #[arg(long, allow_hyphen_values = true, value_name = "DX,DY,DZ")]
    by: String,
    /// Keys within this many seconds of the time follow, fading with the profile.
    #[arg(long, default_value_t = drag::DEFAULT_FALLOFF, allow_negative_numbers = true, value_name = "W")]
    falloff: f64,
    /// How the displacement fades along time: smooth, linear or constant.
    #[arg(long, default_value = "smooth")]
    profile: String,
    /// Drag this layer's track (name or index) instead of the base (offsets, on an additive
    /// layer).
    #[arg(long, value_name = "N")]
    layer: Option<String>,
    #[arg(long)]
    out: PathBuf,
}

/// `take cleanup`: pins the feet during their contacts with the ground.
#[derive(Args, Debug)]
pub struct CleanupArgs {
    take: PathBuf,
    /// Clean the left_foot and right_foot tracks (the contacts found are printed).
    #[arg(long, required = true)]
    feet: bool,
    /// Ground height, metres; default the lowest y of both foot tracks' keys.
    #[arg(long, allow_negative_numbers = true, value_name = "Y")]
    ground: Option<f64>,
    /// Speed below which a foot may be planted, m/s.
    #[arg(long, default_value_t = cleanup::DEFAULT_SPEED, allow_negative_numbers = true, value_name = "V")]
    speed: f64,
    /// Height above the ground below which a foot may be planted, metres.
    #[arg(long, default_value_t = cleanup::DEFAULT_HEIGHT, allow_negative_numbers = true, value_name = "H")]
    height: f64,
    /// Shortest contact, seconds.
    #[arg(long, default_value_t = cleanup::DEFAULT_MIN_CONTACT, allow_negative_numbers = true, value_name = "D")]
    min_contact: f64,
    /// Fade of the correction on each side of a contact, seconds.
    #[arg(long, default_value_t = cleanup::DEFAULT_BLEND, allow_negative_numbers = true, value_name = "B")]
    blend: f64,
    /// Clean only the contacts in S:E (E = -1 or empty: to the end). Default: the whole take.
    #[arg(long, allow_hyphen_values = true, value_name = "S:E")]
    range: Option<String>,
    /// Bake the layers that play on the feet into the base first (else they are refused).
    #[arg(long)]
    flatten: bool,
    #[arg(long)]
    out: PathBuf,
}

/// `take cycle`: makes a time range a loop clip.
#[derive(Args, Debug)]
pub struct CycleArgs {
    take: PathBuf,
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    start: f64,
    #[arg(long, allow_negative_numbers = true, value_name = "E")]
    end: f64,
    /// The wrap correction acts over the last B seconds of the range (at most E - S).
    #[arg(long, default_value_t = cycle::DEFAULT_BLEND, allow_negative_numbers = true, value_name = "B")]
    blend: f64,
    /// Repetitions in the output.
    #[arg(
        long,
        default_value_t = 1,
        allow_negative_numbers = true,
        value_name = "N"
    )]
    repeat: i64,
    /// Take the root's travel out of the motion: the loop stays in place.
    #[arg(long)]
    in_place: bool,
    /// The effector made to wrap, or `all`.
    #[arg(long, default_value = "all", value_name = "E|all")]
    effector: String,
    /// Bake the layers that play into the base first (else they are refused).
    #[arg(long)]
    flatten: bool,
    #[arg(long)]
    out: PathBuf,
}

/// A core parameter's name as the command line spells its flag.
fn flag(field: &str) -> &str {
    match field {
        "displacement" => "by",
        other => other,
    }
}

pub fn drag(a: DragArgs) -> CmdResult {
    let mut take = load(&a.take)?;
    let layer = layer::resolve_opt(&take, &a.take, a.layer.as_deref())?;
    let e = layer::effector_in(&take, &a.take, layer, &a.effector)?;
    let by = parse_vec3(&a.by, "--by")?;
    let profile = Profile::from_name(&a.profile).ok_or_else(|| {
        Failure::bad(format!(
            "--profile: unknown profile {:?}; profiles are smooth, linear, constant",
            a.profile
        ))
    })?;
    let track = layer::track_in(&take, &a.take, layer, &a.effector)?;
    let moved = drag::drag(track, a.time, by, a.falloff, profile).map_err(|err| match err {
        DragError::Invalid { field, reason } => {
            Failure::bad(format!("--{}: {reason}", flag(field)))
        }
        other => Failure::bad(format!("{}: {e}: {other}", a.take.display())),
    })?;
    layer::set_in(&mut take, layer, e, moved)?;
    save(&a.out, &take)
}

/// `take` with the layers `playing` (those in the way of `what`, which acts on the base tracks)
/// baked into its base, or refused naming them unless `flatten`.
fn base_of(
    take: Take,
    path: &Path,
    playing: Vec<usize>,
    flatten: bool,
    what: &str,
) -> Result<Take, Failure> {
    if playing.is_empty() {
        return Ok(take);
    }
    if !flatten {
        let names: Vec<String> = playing
            .iter()
            .map(|&i| format!("{:?}", take.layers()[i].name))
            .collect();
        return Err(Failure::bad(format!(
            "{}: {what} acts on the base tracks, and layer{} {} play{} over them; \
             give --flatten to bake {} into the base first",
            path.display(),
            if names.len() > 1 { "s" } else { "" },
            names.join(", "),
            if names.len() > 1 { "" } else { "s" },
            if names.len() > 1 { "them" } else { "it" },
        )));
    }
    crate::core::layer::flatten(&take, &playing)
        .map_err(|err| Failure::bad(format!("{}: --flatten: {err}", path.display())))
}

pub fn cleanup(a: CleanupArgs) -> CmdResult {
    let take = load(&a.take)?;
    let in_the_way = cleanup::layers_in_the_way(&take);
    let mut take = base_of(take, &a.take, in_the_way, a.flatten, "cleanup")?;
    let range = a
        .range
        .as_deref()
        .map(parse_range)
        .transpose()?
        .map(|r| (r.start, r.end));
    let params = CleanupParams {
        ground: a.ground,
        speed: a.speed,
        height: a.height,
        min_contact: a.min_contact,
        blend: a.blend,
        range,
    };
    let done = cleanup::cleanup(&take, &params).map_err(|err| match err {
        CleanupError::Invalid { field, reason } => Failure::bad(format!("--{field}: {reason}")),
        CleanupError::NoFeet => Failure::bad(format!(
            "{}: --feet: the take has no left_foot or right_foot track",
            a.take.display()
        )),
        other => Failure::bad(format!("{}: {other}", a.take.display())),
    })?;
    done.apply_to(&mut take);
    save(&a.out, &take)?;
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    let printed = (|| {
        writeln!(w, "foot,start,end")?;
        for c in &done.contacts {
            writeln!(w, "{},{},{}", c.foot, c.start, c.end)?;
        }
        w.flush()
    })();
    match printed {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        other => other.map_err(|e| Failure::Other(e.into()))?,
    }
    eprintln!(
        "{} contacts, ground at y = {} m",
        done.contacts.len(),
        done.ground
    );
    Ok(())
}

pub fn cycle(a: CycleArgs) -> CmdResult {
    let take = load(&a.take)?;
    let in_the_way = cycle::layers_in_the_way(&take);
    let take = base_of(take, &a.take, in_the_way, a.flatten, "cycle")?;
    let repeat = u32::try_from(a.repeat)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| {
            Failure::bad(format!(
                "--repeat: {} is not a whole number of repetitions of at least 1",
                a.repeat
            ))
        })?;
    let effector = match a.effector.as_str() {
        "all" => None,
        name => Some(effector_of(&take, &a.take, name)?),
    };
    let params = CycleParams {
        start: a.start,
        end: a.end,
        blend: a.blend,
        repeat,
        in_place: a.in_place,
        effector,
    };
    let done = cycle::cycle(&take, &params).map_err(|err| bad_cycle(err, &a.take))?;
    save(&a.out, &done.take)?;
    let r = done.root_motion;
    eprintln!(
        "cycle of {} s × {repeat}, blend {} s, root motion per repetition ({}, {}, {}) m",
        done.period, done.blend, r.x, r.y, r.z
    );
    Ok(())
}

fn bad_cycle(err: CycleError, path: &Path) -> Failure {
    match err {
        CycleError::Invalid {
            field: "take",
            reason,
        } => Failure::bad(format!("{}: {reason}", path.display())),
        CycleError::Invalid { field, reason } => Failure::bad(format!("--{field}: {reason}")),
        other => Failure::bad(format!("{}: {other}", path.display())),
    }
}
