//! Track edits of a recording session: overwrite a segment with new keys (DESIGN §3.3) and
//! smooth its splices (§3.4: `retime`, `retime-local`, `blend`). Pure; every edit returns a
//! new validated track and leaves its input untouched.

use glam::DQuat;

use super::pchip;
use super::{Key, Track, TrackError};

/// Default stretch factor of the splice gaps for `retime` / `retime-local`.
pub const DEFAULT_FACTOR: f64 = 10.0;
/// Default window (seconds) for `retime-local` and `blend`.
pub const DEFAULT_WINDOW: f64 = 0.5;

/// A time range `[start, end]` on the timeline; `end: None` is open (an extension).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub start: f64,
    pub end: Option<f64>,
}

impl Segment {
    /// A checked segment: finite bounds, `end` (when closed) not before `start`.
    pub fn new(start: f64, end: Option<f64>) -> Result<Segment, EditError> {
        let seg = Segment { start, end };
        seg.check()?;
        Ok(seg)
    }

    fn check(&self) -> Result<(), EditError> {
        if !self.start.is_finite() || self.end.is_some_and(|e| !e.is_finite()) {
            return Err(EditError::Invalid(
                "segment bounds must be finite numbers".into(),
            ));
        }
        if let Some(e) = self.end {
            if e < self.start {
                return Err(EditError::Invalid(format!(
                    "segment end {e} is before its start {}",
                    self.start
                )));
            }
        }
        Ok(())
    }

    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && self.end.is_none_or(|e| t <= e)
    }
}

/// Where the new keys of an overwrite sit in the resulting track (inclusive indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Splice {
    pub first: usize,
    pub last: usize,
}

/// The splice smoothing methods (§3.4), as the UI, the editing session and the command line
/// name them. The editor's default is [`SmoothingMethod::Blend`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SmoothingMethod {
    #[default]
    Blend,
    Retime,
    RetimeLocal,
}

impl SmoothingMethod {
    pub const ALL: [SmoothingMethod; 3] = [
        SmoothingMethod::Blend,
        SmoothingMethod::Retime,
        SmoothingMethod::RetimeLocal,
    ];

    /// `blend`, `retime`, `retime-local`.
    pub fn name(self) -> &'static str {
        match self {
            SmoothingMethod::Blend => "blend",
            SmoothingMethod::Retime => "retime",
            SmoothingMethod::RetimeLocal => "retime-local",
        }
    }

    pub fn from_name(name: &str) -> Option<SmoothingMethod> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The next method in [`Self::ALL`] (the editor's M key).
    pub fn next(self) -> SmoothingMethod {
        let i = Self::ALL.iter().position(|m| *m == self).unwrap_or(0);
        Self::ALL[(i + 1) % Self::ALL.len()]
    }

    /// The smoothing of this method with these parameters (each method reads the ones it uses).
    pub fn with(self, window: f64, factor: f64) -> Smoothing {
        match self {
            SmoothingMethod::Blend => Smoothing::Blend { window },
            SmoothingMethod::Retime => Smoothing::Retime { factor },
            SmoothingMethod::RetimeLocal => Smoothing::RetimeLocal { factor, window },
        }
    }
}

impl std::fmt::Display for SmoothingMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How to smooth the splices of an overwrite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// Stretch the splice gaps by `factor`, scale every other gap to keep the duration.
    Retime { factor: f64 },
    /// Stretch the splice gaps by `factor`, taking the time only from gaps within `window`.
    RetimeLocal { factor: f64, window: f64 },
    /// Offset the new keys so the curve meets the old motion, fading out over `window`.
    Blend { window: f64 },
}

impl Smoothing {
    pub fn method(&self) -> SmoothingMethod {
        match self {
            Smoothing::Retime { .. } => SmoothingMethod::Retime,
            Smoothing::RetimeLocal { .. } => SmoothingMethod::RetimeLocal,
            Smoothing::Blend { .. } => SmoothingMethod::Blend,
        }
    }
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EditError {
    #[error("{0}")]
    Invalid(String),
    #[error("the result is not a valid track: {0}")]
    Track(#[from] TrackError),
}

/// Replaces `[seg.start, seg.end]` of `old` with `new` (times from 0 at the segment start).
///
/// Result: old keys with `t < s`, then new keys shifted by `s` (for a closed segment only
/// those with `t <= e`), then old keys with `t > e`. An open segment drops every old key at
/// or after `s`.
pub fn overwrite(old: &Track, seg: Segment, new: &Track) -> Result<(Track, Splice), EditError> {
    seg.check()?;
    if new.start_time() < 0.0 {
        return Err(EditError::Invalid(
            "new keys must start at time 0 or later".into(),
        ));
    }
    let s = seg.start;
    let old_keys = old.keys();
    let before = old_keys.partition_point(|k| k.t < s);
    let after = match seg.end {
        Some(e) => old_keys.partition_point(|k| k.t <= e),
        None => old_keys.len(),
    };
    let inserted: Vec<Key> = new
        .keys()
        .iter()
        .map(|k| Key { t: k.t + s, ..*k })
        .filter(|k| seg.end.is_none_or(|e| k.t <= e))
        .collect();
    if inserted.is_empty() {
        return Err(EditError::Invalid(
            "no new key falls inside the segment".into(),
        ));
    }
    let splice = Splice {
        first: before,
        last: before + inserted.len() - 1,
    };
    Ok((old.splice_keys(before, after - before, &inserted)?, splice))
}

/// The splice of a track without an edit history: the first key at or after `seg.start`
/// and the last key at or before `seg.end` (or the last key for an open segment).
pub fn splice_from_segment(track: &Track, seg: Segment) -> Result<Splice, EditError> {
    seg.check()?;
    let keys = track.keys();
    let first = keys.partition_point(|k| k.t < seg.start);
    let end = match seg.end {
        Some(e) => keys.partition_point(|k| k.t <= e),
        None => keys.len(),
    };
    if first >= end {
        return Err(EditError::Invalid(format!(
            "no key lies inside the segment [{}, {}]",
            seg.start,
            seg.end.map_or("open".to_string(), |e| e.to_string())
        )));
    }
    Ok(Splice {
        first,
        last: end - 1,
    })
}

/// The gaps a splice stretches: `g_a` (before the first new key) and `g_(b+1)` (after the
/// last), by the index of the key that ends each gap, for those that exist.
fn splice_gaps(track: &Track, splice: Splice) -> Result<Vec<usize>, EditError> {
    if splice.first > splice.last || splice.last >= track.len() {
        return Err(EditError::Invalid(format!(
            "splice keys {}..={} do not fit a track of {} keys",
            splice.first,
            splice.last,
            track.len()
        )));
    }
    let mut gaps = Vec::new();
    if splice.first > 0 {
        gaps.push(splice.first);
    }
    if splice.last + 1 < track.len() {
        gaps.push(splice.last + 1);
    }
    if gaps.is_empty() {
        return Err(EditError::Invalid(
            "the new keys cover the whole track: there is no splice to smooth".into(),
        ));
    }
    Ok(gaps)
}

fn check_factor(factor: f64) -> Result<(), EditError> {
    if !(factor.is_finite() && factor > 0.0) {
        return Err(EditError::Invalid(format!(
            "factor must be a positive number, not {factor}"
        )));
    }
    Ok(())
}

/// Smooths the splices of `track` (the result of an overwrite). `old` is the track before the
/// overwrite; only `blend` uses it (the motion the new keys must meet).
pub fn smooth(
    track: Track,
    splice: Splice,
    how: Smoothing,
    old: &Track,
) -> Result<Track, EditError> {
    match how {
        Smoothing::Retime { factor } => retime(track, splice, factor),
        Smoothing::RetimeLocal { factor, window } => retime_local(track, splice, factor, window),
        Smoothing::Blend { window } => blend(track, splice, old, window),
    }
}

/// `retime`: multiply the splice gaps by `factor` and scale every other gap by one common
/// factor so that the track's duration is unchanged.
pub fn retime(track: Track, splice: Splice, factor: f64) -> Result<Track, EditError> {
    check_factor(factor)?;
    let gaps = splice_gaps(&track, splice)?;
    let keys = track.keys();
    let total = track.end_time() - track.start_time();
    let splice_sum: f64 = gaps.iter().map(|&i| keys[i].t - keys[i - 1].t).sum();
    let other = total - splice_sum;
    let scale = (total - factor * splice_sum) / other;
    if !(other > 0.0 && scale > 0.0 && scale.is_finite()) {
        return Err(EditError::Invalid(format!(
            "cannot retime: stretching the splice gaps ({splice_sum:.4} s) by {factor} leaves no time \
             for the rest of the track ({total:.4} s); use a smaller factor or retime-local"
        )));
    }
    let (n, end) = (track.len(), track.end_time());
    Ok(track.edit_times(|keys| {
        let (mut prev, mut t) = (keys[0].t, keys[0].t);
        for i in 1..n {
            let g = keys[i].t - prev;
            prev = keys[i].t;
            t += if gaps.contains(&i) {
                g * factor
            } else {
                g * scale
            };
            keys[i].t = t;
        }
        // The end stays exactly where it was.
        keys[n - 1].t = end;
    })?)
}

/// `retime-local`: the same stretch, but each splice takes its time only from the other gaps
/// within `window` seconds on either side of it; keys outside those windows keep their times.
/// Windows are found on the original times; two that overlap share one region.
pub fn retime_local(
    track: Track,
    splice: Splice,
    factor: f64,
    window: f64,
) -> Result<Track, EditError> {
    check_factor(factor)?;
    if !(window.is_finite() && window > 0.0) {
        return Err(EditError::Invalid(format!(
            "window must be a positive number of seconds, not {window}"
        )));
    }
    let gaps = splice_gaps(&track, splice)?;
    let orig = track.keys();
    // Regions (first key, last key, splice gaps inside), on the original times.
    let mut regions: Vec<(usize, usize, Vec<usize>)> = Vec::new();
    for g in gaps {
        let lo = orig.partition_point(|k| k.t < orig[g - 1].t - window);
        let hi = orig.partition_point(|k| k.t <= orig[g].t + window) - 1;
        match regions.last_mut() {
            Some(r) if lo < r.1 => {
                r.1 = r.1.max(hi);
                r.2.push(g);
            }
            _ => regions.push((lo, hi, vec![g])),
        }
    }
    let mut updates: Vec<(usize, f64)> = Vec::new();
    let mut changed = Vec::new();
    for (lo, hi, splices) in regions {
        let gap = |i: usize| orig[i].t - orig[i - 1].t;
        let stretched: f64 = splices.iter().map(|&g| gap(g)).sum();
        let others = (orig[hi].t - orig[lo].t) - stretched;
        let scale = 1.0 - (factor - 1.0) * stretched / others;
        if !(others > 0.0 && scale > 0.0 && scale.is_finite()) {
            return Err(EditError::Invalid(format!(
                "cannot retime locally: the {window} s windows around the splice at {:.4} s hold \
                 {others:.4} s of other gaps, too little to stretch {stretched:.4} s of splice gaps by \
                 {factor}; widen the window or lower the factor",
                orig[splices[0]].t
            )));
        }
        let mut t = orig[lo].t;
        for i in lo + 1..hi {
            t += gap(i) * if splices.contains(&i) { factor } else { scale };
            updates.push((i, t));
        }
        // keys[hi] keeps its time: the region's total is unchanged.
        changed.push(lo + 1..hi);
    }
    Ok(track.edit_keys(&changed, |keys| {
        for (i, t) in updates {
            keys[i].t = t;
        }
    })?)
}

/// `blend`: no retiming. The new keys get an offset that makes the curve meet the old motion
/// in value and slope at both seams and fades smoothly to zero inside the new segment over
/// `window` seconds (a cubic Hermite fade). Rotations get the matching rotation offset, faded
/// the same way. Keys outside the new segment are untouched.
pub fn blend(track: Track, splice: Splice, old: &Track, window: f64) -> Result<Track, EditError> {
    if !(window.is_finite() && window > 0.0) {
        return Err(EditError::Invalid(format!(
            "window must be a positive number of seconds, not {window}"
        )));
    }
    splice_gaps(&track, splice)?;
    let keys = track.keys();
    let (a, b) = (splice.first, splice.last);
    let (ta, tb) = (keys[a].t, keys[b].t);
    // The new segment's own curve, for its slopes at the seams.
    let new_seg = Track::new(keys[a..=b].to_vec())?;
    // A fade may not reach the other seam, or the other seam would move.
    let w = if b > a { window.min(tb - ta) } else { window };
    // Seams that exist: the old motion is there on the other side.
    let start_seam = a > 0 && old.start_time() <= ta;
    let end_seam = b + 1 < keys.len() && old.end_time() >= tb;
    let seam = |t: f64, i_new: usize| {
        let (p_old, q_old) = old.sample(t);
        let value = p_old - keys[i_new].pos;
        let slope = old_slope(old, t) - new_seg.slope(i_new - a);
        let rot = q_old * keys[i_new].rot.inverse();
        (value, slope, rot)
    };
    let start = start_seam.then(|| seam(ta, a));
    let end = end_seam.then(|| seam(tb, b));
    let fade = |keys: &mut [Key]| {
        for k in &mut keys[a..=b] {
            let mut dp = glam::DVec3::ZERO;
            let mut dq = DQuat::IDENTITY;
            let mut touched = false;
            if let Some((value, slope, rot)) = start {
                let u = (k.t - ta) / w;
                if u < 1.0 {
                    let [h00, h10, _, _] = pchip::hermite_weights(u);
                    dp += value * h00 + slope * (w * h10);
                    dq = DQuat::IDENTITY.slerp(rot, h00) * dq;
                    touched = true;
                }
            }
            if let Some((value, slope, rot)) = end {
                let u = (tb - k.t) / w;
                if u < 1.0 {
                    let [h00, h10, _, _] = pchip::hermite_weights(u);
                    dp += value * h00 - slope * (w * h10);
                    dq = DQuat::IDENTITY.slerp(rot, h00) * dq;
                    touched = true;
                }
            }
            // Keys beyond both fades stay exactly as recorded.
            if touched {
                k.pos += dp;
                k.rot = (dq * k.rot).normalize();
            }
        }
    };
    Ok(track.edit_keys(std::slice::from_ref(&(a..b + 1)), fade)?)
}

/// The slope of the old track's position curve at `t` (zero outside its keys, where it holds).
fn old_slope(old: &Track, t: f64) -> glam::DVec3 {
    let keys = old.keys();
    if old.len() < 2 || t < old.start_time() || t > old.end_time() {
        return glam::DVec3::ZERO;
    }
    let i = old.interval(t).min(old.len() - 2);
    let (k0, k1) = (&keys[i], &keys[i + 1]);
    let h = k1.t - k0.t;
    let s = ((t - k0.t) / h).clamp(0.0, 1.0);
    let (d0, d1) = (old.slope(i), old.slope(i + 1));
    glam::DVec3::new(
        pchip::hermite_derivative(s, h, k0.pos.x, k1.pos.x, d0.x, d1.x),
        pchip::hermite_derivative(s, h, k0.pos.y, k1.pos.y, d0.y, d1.y),
        pchip::hermite_derivative(s, h, k0.pos.z, k1.pos.z, d0.z, d1.z),
    )
}
