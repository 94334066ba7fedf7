//! glTF animation import: plays a glTF animation on the humanoid rig of the same file and turns
//! the limb ends, head and hips into effector tracks of a new take. Owns sampling glTF channels
//! and reading effectors off joint transforms. Must not touch: the take file format, the CLI.

use std::path::Path;

use glam::{Affine3A, Quat, Vec3};

use super::gltf_rig::{load_rig, RigImportError};
use crate::core::effector::Effector;
use crate::core::humanoid::Bone;
use crate::core::skeleton::{rotation_of, Trs};
use crate::core::{Key, Take, Track};

/// Why a glTF animation could not become a take.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error(transparent)]
    Rig(#[from] RigImportError),
    #[error("{file}: {reason}")]
    Bad { file: String, reason: String },
}

impl ImportError {
    pub fn is_bad_input(&self) -> bool {
        match self {
            ImportError::Rig(e) => e.is_bad_input(),
            ImportError::Bad { .. } => true,
        }
    }
}

enum Values {
    Translation(Vec<Vec3>),
    Rotation(Vec<Quat>),
}

struct Channel {
    joint: usize,
    times: Vec<f32>,
    values: Values,
    step: bool,
}

/// Index `i` and blend `u` so the value at `t` lies between keys `i` and `i + 1`.
fn bracket(times: &[f32], t: f32) -> (usize, f32) {
    if times.len() < 2 || t <= times[0] {
        return (0, 0.0);
    }
    let last = times.len() - 1;
    if t >= times[last] {
        return (last, 0.0);
    }
    let i = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(last - 1);
    let span = times[i + 1] - times[i];
    let u = if span > 0.0 {
        (t - times[i]) / span
    } else {
        0.0
    };
    (i, u.clamp(0.0, 1.0))
}

/// Reads animation `name` (or the first) of the rigged glTF at `path` as a take: one key per
/// distinct sampler time, for the hands and feet (limb end joints; rotation relative to rest),
/// the head (a point ahead of the head, as the rig's rest target) and the root (the hips).
pub fn import_animation(path: &Path, name: Option<&str>) -> Result<Take, ImportError> {
    let file = path.display().to_string();
    let bad = |reason: String| ImportError::Bad {
        file: file.clone(),
        reason,
    };
    let rf = load_rig(path, None)?;
    let rig = &rf.rig;
    let (doc, buffers, _) = gltf::import(path).map_err(|e| bad(e.to_string()))?;
    let anim = match name {
        Some(n) => doc
            .animations()
            .find(|a| a.name() == Some(n))
            .ok_or_else(|| {
                let names: Vec<String> = doc
                    .animations()
                    .map(|a| format!("{:?}", a.name().unwrap_or("")))
                    .collect();
                bad(format!(
                    "no animation named {n:?}; it has: {}",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ))
            })?,
        None => doc
            .animations()
            .next()
            .ok_or_else(|| bad("the file has no animation".into()))?,
    };
    let mut channels = Vec::new();
    let mut all_times: Vec<f32> = Vec::new();
    for ch in anim.channels() {
        let node = ch.target().node().index();
        let Some(joint) = rf.node_joint.get(node).copied().flatten() else {
            continue;
        };
        let reader = ch.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(inputs) = reader.read_inputs() else {
            continue;
        };
        let times: Vec<f32> = inputs.collect();
        if times.is_empty() {
            continue;
        }
        let cubic = ch.sampler().interpolation() == gltf::animation::Interpolation::CubicSpline;
        // Cubic-spline outputs are (in-tangent, value, out-tangent) triples: keep the values.
        let pick = |i: usize| !cubic || i % 3 == 1;
        let values = match reader.read_outputs() {
            Some(gltf::animation::util::ReadOutputs::Translations(t)) => Values::Translation(
                t.enumerate()
                    .filter(|(i, _)| pick(*i))
                    .map(|(_, v)| Vec3::from(v))
                    .collect(),
            ),
            Some(gltf::animation::util::ReadOutputs::Rotations(r)) => Values::Rotation(
                r.into_f32()
                    .enumerate()
                    .filter(|(i, _)| pick(*i))
                    .map(|(_, q)| Quat::from_array(q).normalize())
                    .collect(),
            ),
            _ => continue,
        };
        let n = match &values {
            Values::Translation(v) => v.len(),
            Values::Rotation(v) => v.len(),
        };
        if n != times.len() || times.iter().any(|t| !t.is_finite()) {
            return Err(bad(format!(
                "animation channel for node {node}: {} times but {n} values",
                times.len()
            )));
        }
        all_times.extend_from_slice(&times);
        channels.push(Channel {
            joint,
            times,
            values,
            step: ch.sampler().interpolation() == gltf::animation::Interpolation::Step,
        });
    }
    if channels.is_empty() {
        return Err(bad("the animation moves none of the rig's joints".into()));
    }
    all_times.sort_by(f32::total_cmp);
    all_times.dedup();

    let s = rig.skeleton();
    let rest_world = rig.rest_world();
    // Channels hold the file's local transforms. A top joint's rest in the skeleton also holds
    // what sat above it in the file (a Z_UP node, the turn that stood a Z-up rig up): `fold`
    // carries that over, skeleton local = fold * file local.
    let mut joint_node = vec![None; s.len()];
    for (node, j) in rf.node_joint.iter().enumerate() {
        if let Some(j) = *j {
            joint_node[j] = Some(node);
        }
    }
    let mut file_rest: Vec<Trs> = s.rest_locals();
    let mut fold: Vec<Option<glam::Mat4>> = vec![None; s.len()];
    for j in (0..s.len()).filter(|&j| s.parent(j).is_none()) {
        let Some(node) = joint_node[j].and_then(|n| doc.nodes().nth(n)) else {
            continue;
        };
        let (t, r, sc) = node.transform().decomposed();
        let file = Trs::new(
            Vec3::from(t),
            Quat::from_array(r).normalize(),
            Vec3::from(sc),
        );
        let inverse = glam::Mat4::from(file.to_affine()).inverse();
        if inverse.is_finite() {
            fold[j] = Some(glam::Mat4::from(s.joint(j).rest.to_affine()) * inverse);
            file_rest[j] = file;
        }
    }
    let mut file_locals: Vec<Trs> = file_rest.clone();
    let mut locals: Vec<Trs> = s.rest_locals();
    let mut world = vec![Affine3A::IDENTITY; s.len()];
    let mut keys: [Vec<Key>; 6] = Default::default();
    let hips = rig.map().get(Bone::Hips);
    let head = rig.map().get(Bone::Head);
    for &t in &all_times {
        file_locals.copy_from_slice(&file_rest);
        for c in &channels {
            let (i, u) = bracket(&c.times, t);
            let u = if c.step { 0.0 } else { u };
            let j = (i + 1).min(c.times.len() - 1);
            match &c.values {
                Values::Translation(v) => file_locals[c.joint].translation = v[i].lerp(v[j], u),
                Values::Rotation(v) => {
                    file_locals[c.joint].rotation = v[i].slerp(v[j], u).normalize();
                }
            }
        }
        for (j, local) in locals.iter_mut().enumerate() {
            *local = match fold[j] {
                Some(f) => {
                    let (sc, r, tr) = (f * glam::Mat4::from(file_locals[j].to_affine()))
                        .to_scale_rotation_translation();
                    Trs::new(tr, r.normalize(), sc)
                }
                None => file_locals[j],
            };
        }
        s.world_from_locals(Affine3A::IDENTITY, &locals, &mut world);
        let at = |j: usize| -> (Vec3, Quat) {
            let rel = rotation_of(&world[j]) * rotation_of(&rest_world[j]).inverse();
            (Vec3::from(world[j].translation), rel.normalize())
        };
        for e in Effector::ALL {
            let place = match e {
                Effector::Root => hips.map(at),
                Effector::Head => head.map(|j| {
                    let (p, q) = at(j);
                    let rest = rig.rest_targets()[e.index()].0;
                    let ahead = rest - Vec3::from(rest_world[j].translation);
                    (p + q * ahead, q)
                }),
                _ => rig.limb(e).map(|c| at(c.end)),
            };
            if let Some((p, q)) = place {
                keys[e.index()].push(Key::new(t as f64, p.as_dvec3(), q.as_dquat()));
            }
        }
    }
    let mut take = Take::new(anim.name().unwrap_or("imported"));
    take.body = Some(crate::core::retarget::body_of(rig));
    for e in Effector::ALL {
        let k = std::mem::take(&mut keys[e.index()]);
        if k.is_empty() {
            continue;
        }
        let track = Track::new(k).map_err(|err| bad(format!("{e}: {err}")))?;
        take.set_track(e, track);
    }
    Ok(take)
}
