//! BVH export: a rig's skeleton as a BVH hierarchy and a take's solved pose as per-frame root
//! positions and joint rotations. Owns the BVH text layout only; posing is `core::pose`.
//! Must not touch: the take or rig it is given, GPU types, the clock.
//!
//! Conventions (see `docs/export.md`): every joint's BVH frame is aligned with the scene axes in
//! the rest pose (all rotations zero = the rig's rest pose); OFFSETs are rest-pose world
//! displacements from the parent joint, in centimetres; the root's position channels are its
//! absolute scene position in centimetres; rotations are Euler ZXY in degrees, applied in the
//! channel order `Zrotation Xrotation Yrotation` (R = Rz · Rx · Ry).

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

use glam::{DQuat, DVec3, EulerRot};

use crate::core::humanoid::Bone;
use crate::core::pose::{pose_take_cursor, Pose, PoseOptions};
use crate::core::rig::Rig;
use crate::core::skeleton::rotation_of;
use crate::core::take::{Take, TakeCursor};

/// Metres to BVH units.
pub const CM_PER_M: f64 = 100.0;

/// Why an export (BVH or glTF) could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("--fps must be a positive finite number of frames per second, not {0}")]
    BadFps(f64),
    #[error("the take lasts {0} s; at {1} fps that is more than {MAX_FRAMES} frames")]
    TooLong(f64, f64),
    #[error("export cancelled; nothing was written")]
    Cancelled,
    #[error("{path}: {source}")]
    Write {
        path: String,
        #[source]
        source: io::Error,
    },
}

impl ExportError {
    /// The caller's input was at fault (exit code 2), not the machine.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, ExportError::Write { .. } | ExportError::Cancelled)
    }
}

/// Upper bound on frames (24 h at 120 fps), so a bad `--fps` cannot exhaust memory or disk.
pub const MAX_FRAMES: u64 = 24 * 3600 * 120;

/// What was written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhSummary {
    pub joints: usize,
    pub frames: usize,
    pub frame_time: f64,
}

/// Slack (in frames) when the duration is turned into a frame count: a take lasting a whole
/// number of frames up to rounding (a cycle of 3 × 1.2 s is 3.5999999999999996 s) keeps its
/// last frame, so a loop's last frame is its wrap.
const FRAME_SLACK: f64 = 1e-6;

/// The number of frames exported for `duration` seconds at `fps`: `floor(duration · fps) + 1`
/// (frame `i` is the pose at `i / fps`), up to [`FRAME_SLACK`].
pub fn frame_count(duration: f64, fps: f64) -> Result<usize, ExportError> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(ExportError::BadFps(fps));
    }
    let d = if duration.is_finite() && duration > 0.0 {
        duration
    } else {
        0.0
    };
    let n = (d * fps + FRAME_SLACK).floor();
    if n >= MAX_FRAMES as f64 {
        return Err(ExportError::TooLong(d, fps));
    }
    Ok(n as usize + 1)
}

/// The joints exported, in BVH (depth-first) order: the skeleton tree holding the hips.
struct Layout {
    /// Skeleton joint index per BVH joint, parents before children.
    order: Vec<usize>,
    /// Unique, whitespace-free name per skeleton joint.
    names: Vec<String>,
}

fn layout(rig: &Rig) -> Layout {
    let s = rig.skeleton();
    let mut root = rig.map().get(Bone::Hips).unwrap_or(0);
    while let Some(p) = s.parent(root) {
        root = p;
    }
    let mut order = Vec::with_capacity(s.len());
    let mut stack = vec![root];
    while let Some(j) = stack.pop() {
        order.push(j);
        stack.extend(s.children(j).iter().rev().copied());
    }
    let mut names: Vec<String> = Vec::with_capacity(s.len());
    for (i, joint) in s.joints().iter().enumerate() {
        let mut base: String = joint
            .name
            .chars()
            .map(|c| {
                if c.is_whitespace() || c == '{' || c == '}' {
                    '_'
                } else {
                    c
                }
            })
            .collect();
        if base.is_empty() {
            base = format!("joint{i}");
        }
        let mut name = base.clone();
        let mut k = 1;
        while names.contains(&name) {
            k += 1;
            name = format!("{base}_{k}");
        }
        names.push(name);
    }
    Layout { order, names }
}

fn dvec(v: glam::Vec3A) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn dquat(q: glam::Quat) -> DQuat {
    q.as_dquat().normalize()
}

fn num(x: f64) -> String {
    let r = format!("{x:.6}");
    if r.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0.000000".to_string()
    } else {
        r
    }
}

/// Called after each exported frame with (frames done, frames in all); returning `false` cancels.
pub type Progress<'a> = &'a mut dyn FnMut(usize, usize) -> bool;

/// Writes the BVH text of `take` posed on `rig` at `fps` frames per second.
pub fn write_bvh(
    w: &mut dyn Write,
    rig: &Rig,
    take: &Take,
    fps: f64,
    options: &PoseOptions,
    progress: Progress,
) -> Result<BvhSummary, ExportError> {
    let frames = frame_count(take.duration(), fps)?;
    let io_err = |source| ExportError::Write {
        path: String::new(),
        source,
    };
    let s = rig.skeleton();
    let lay = layout(rig);
    let rest_world = rig.rest_world();
    let rest_pos: Vec<DVec3> = rest_world.iter().map(|m| dvec(m.translation)).collect();
    let rest_rot_inv: Vec<DQuat> = rest_world
        .iter()
        .map(|m| dquat(rotation_of(m)).inverse())
        .collect();

    let mut text = String::with_capacity(4096);
    text.push_str("HIERARCHY\n");
    // Depth-first with explicit closing braces: walk `order`, closing blocks as depth drops.
    let mut open: Vec<usize> = Vec::new();
    for &j in &lay.order {
        while let Some(&top) = open.last() {
            if s.parent(j) == Some(top) {
                break;
            }
            close_block(&mut text, s, top, &open, &rest_pos);
            open.pop();
        }
        let indent = "  ".repeat(open.len());
        let offset = match s.parent(j) {
            Some(p) => (rest_pos[j] - rest_pos[p]) * CM_PER_M,
            None => rest_pos[j] * CM_PER_M,
        };
        if open.is_empty() {
            let _ = writeln!(text, "ROOT {}", lay.names[j]);
        } else {
            let _ = writeln!(text, "{indent}JOINT {}", lay.names[j]);
        }
        let _ = writeln!(text, "{indent}{{");
        let _ = writeln!(
            text,
            "{indent}  OFFSET {} {} {}",
            num(offset.x),
            num(offset.y),
            num(offset.z)
        );
        if open.is_empty() {
            let _ = writeln!(
                text,
                "{indent}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
        } else {
            let _ = writeln!(text, "{indent}  CHANNELS 3 Zrotation Xrotation Yrotation");
        }
        open.push(j);
    }
    while let Some(&top) = open.last() {
        close_block(&mut text, s, top, &open, &rest_pos);
        open.pop();
    }
    let _ = writeln!(
        text,
        "MOTION\nFrames: {frames}\nFrame Time: {:.9}",
        1.0 / fps
    );
    w.write_all(text.as_bytes()).map_err(io_err)?;

    let mut pose = Pose::new(rig);
    let mut cursor = TakeCursor::default();
    let mut world_rot = vec![DQuat::IDENTITY; s.len()];
    let mut line = String::with_capacity(lay.order.len() * 40);
    for i in 0..frames {
        let t = i as f64 / fps;
        pose_take_cursor(rig, take, &mut cursor, t, options, &mut pose);
        for &j in &lay.order {
            world_rot[j] = dquat(rotation_of(&pose.world_from_joint[j])) * rest_rot_inv[j];
        }
        line.clear();
        for &j in &lay.order {
            let local = match s.parent(j) {
                Some(p) => world_rot[p].inverse() * world_rot[j],
                None => {
                    let p = dvec(pose.world_from_joint[j].translation) * CM_PER_M;
                    let _ = write!(line, "{} {} {} ", num(p.x), num(p.y), num(p.z));
                    world_rot[j]
                }
            };
            let (z, x, y) = local.normalize().to_euler(EulerRot::ZXY);
            let _ = write!(
                line,
                "{} {} {} ",
                num(z.to_degrees()),
                num(x.to_degrees()),
                num(y.to_degrees())
            );
        }
        let trimmed = line.trim_end();
        w.write_all(trimmed.as_bytes()).map_err(io_err)?;
        w.write_all(b"\n").map_err(io_err)?;
        if !progress(i + 1, frames) {
            return Err(ExportError::Cancelled);
        }
    }
    Ok(BvhSummary {
        joints: lay.order.len(),
        frames,
        frame_time: 1.0 / fps,
    })
}

/// Closes the block of joint `j` (the last of `open`), adding an End Site for a leaf.
fn close_block(
    text: &mut String,
    s: &crate::core::skeleton::Skeleton,
    j: usize,
    open: &[usize],
    rest_pos: &[DVec3],
) {
    let indent = "  ".repeat(open.len() - 1);
    if s.children(j).is_empty() {
        // A leaf's end: its own bone direction continued a quarter of its length (5 cm when the
        // bone has no length), so importers that build bones from End Sites get a real bone.
        let dir = match s.parent(j) {
            Some(p) => (rest_pos[j] - rest_pos[p]) * 0.25 * CM_PER_M,
            None => DVec3::ZERO,
        };
        let end = if dir.length() > 1e-6 {
            dir
        } else {
            DVec3::new(0.0, 5.0, 0.0)
        };
        let _ = writeln!(text, "{indent}  End Site\n{indent}  {{");
        let _ = writeln!(
            text,
            "{indent}    OFFSET {} {} {}",
            num(end.x),
            num(end.y),
            num(end.z)
        );
        let _ = writeln!(text, "{indent}  }}");
    }
    let _ = writeln!(text, "{indent}}}");
}

/// Writes `take` posed on `rig` as a BVH file at `path`, atomically (nothing is left on error
/// or when `progress` cancels).
pub fn export_bvh(
    path: &Path,
    rig: &Rig,
    take: &Take,
    fps: f64,
    options: &PoseOptions,
    progress: Progress,
) -> Result<BvhSummary, ExportError> {
    frame_count(take.duration(), fps)?;
    let mut summary = None;
    let mut inner_err = None;
    let result = super::atomic::write_atomic(path, |w| {
        match write_bvh(w, rig, take, fps, options, progress) {
            Ok(s) => {
                summary = Some(s);
                Ok(())
            }
            Err(ExportError::Write { source, .. }) => Err(source),
            Err(e) => {
                inner_err = Some(e);
                Err(io::Error::other("export failed"))
            }
        }
    });
    if let Some(e) = inner_err {
        return Err(e);
    }
    result.map_err(|source| ExportError::Write {
        path: path.display().to_string(),
        source,
    })?;
    summary.ok_or_else(|| ExportError::Write {
        path: path.display().to_string(),
        source: io::Error::other("nothing written"),
    })
}
