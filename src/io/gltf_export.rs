//! glTF 2.0 export: a rig (written by `gltf_rig_write`) plus one animation baked from a take's
//! solved pose, and animated empty nodes for the effector targets. Owns the glTF layout only;
//! posing is `core::pose`. Must not touch: the take or rig it is given, GPU types, the clock.

use std::io::{self, Write};
use std::path::Path;

use base64::Engine as _;
use glam::{Quat, Vec3};
use gltf_json as json;
use json::validation::Checked;

use super::bvh::{frame_count, ExportError, Progress};
use super::gltf_bin::{f32_bytes, glb, Bin};
use super::gltf_rig_write::{add_accessor, write_rig, ImageFiles, Images};
use crate::core::effector::Effector;
use crate::core::pose::{pose_take_cursor, Pose, PoseOptions};
use crate::core::rig::Rig;
use crate::core::take::{Take, TakeCursor};

/// What was written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfSummary {
    pub joints: usize,
    pub frames: usize,
}

/// Local TRS of joint `j` in `pose` (parent from joint, the root motion folded into roots).
fn local_of(rig: &Rig, pose: &Pose, j: usize) -> (Vec3, Quat, Vec3) {
    let w = pose.world_from_joint[j];
    let local = match rig.skeleton().parent(j) {
        Some(p) => pose.world_from_joint[p].inverse() * w,
        None => w,
    };
    let (s, r, t) = local.to_scale_rotation_translation();
    (t, r.normalize(), s)
}

/// The glTF document and binary buffer of `take` posed on `rig` at `fps`.
pub(crate) fn build_gltf(
    rig: &Rig,
    take: &Take,
    fps: f64,
    options: &PoseOptions,
    progress: Progress,
    images: &mut (Images<'_>, ImageFiles),
) -> Result<(json::Root, Vec<u8>, GltfSummary), ExportError> {
    use json::accessor::{ComponentType as C, Type as T};
    let frames = frame_count(take.duration(), fps)?;
    let s = rig.skeleton();
    let n = s.len();
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some("airpuppet take export".into()),
            version: "2.0".into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin::default();

    // Nodes: 0..n = joints (skeleton order), then one node per mesh, then one per effector.
    let mut scene_nodes = write_rig(
        &mut root,
        &mut bin,
        &rig.name,
        s,
        rig.meshes(),
        rig.appearance(),
        images,
    );
    let effector_node0 = root.nodes.len();
    for e in Effector::ALL {
        scene_nodes.push(json::Index::new(root.nodes.len() as u32));
        root.nodes.push(json::Node {
            name: Some(e.name().to_string()),
            ..Default::default()
        });
    }

    // Sample the pose.
    let mut pose = Pose::new(rig);
    let mut cursor = TakeCursor::default();
    let mut rot: Vec<Vec<f32>> = (0..n).map(|_| Vec::with_capacity(frames * 4)).collect();
    let mut trans: Vec<Vec<f32>> = vec![Vec::new(); n];
    let mut eff_t: Vec<Vec<f32>> = (0..6).map(|_| Vec::with_capacity(frames * 3)).collect();
    let mut eff_r: Vec<Vec<f32>> = (0..6).map(|_| Vec::with_capacity(frames * 4)).collect();
    for i in 0..frames {
        pose_take_cursor(rig, take, &mut cursor, i as f64 / fps, options, &mut pose);
        for j in 0..n {
            let (t, r, _) = local_of(rig, &pose, j);
            rot[j].extend_from_slice(&r.to_array());
            if s.parent(j).is_none() {
                trans[j].extend_from_slice(&t.to_array());
            }
        }
        for (k, (p, q)) in pose.effectors.iter().enumerate() {
            eff_t[k].extend_from_slice(&p.to_array());
            eff_r[k].extend_from_slice(&q.normalize().to_array());
        }
        if !progress(i + 1, frames) {
            return Err(ExportError::Cancelled);
        }
    }
    let times: Vec<f32> = (0..frames).map(|i| (i as f64 / fps) as f32).collect();
    let last = times.last().copied().unwrap_or(0.0);
    let input = add_accessor(
        &mut root,
        &mut bin,
        &f32_bytes(times),
        None,
        frames,
        C::F32,
        T::Scalar,
        Some((vec![0.0], vec![last])),
    );
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut channel = |root: &mut json::Root,
                       bin: &mut Bin,
                       node: usize,
                       values: &[f32],
                       path: json::animation::Property| {
        let (type_, width) = match path {
            json::animation::Property::Rotation => (T::Vec4, 4),
            _ => (T::Vec3, 3),
        };
        let output = add_accessor(
            root,
            bin,
            &f32_bytes(values.iter().copied()),
            None,
            values.len() / width,
            C::F32,
            type_,
            None,
        );
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Checked::Valid(json::animation::Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler: json::Index::new(samplers.len() as u32 - 1),
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node: json::Index::new(node as u32),
                path: Checked::Valid(path),
            },
            extensions: None,
            extras: Default::default(),
        });
    };
    use json::animation::Property as P;
    for j in 0..n {
        if s.parent(j).is_none() {
            channel(&mut root, &mut bin, j, &trans[j], P::Translation);
        }
        channel(&mut root, &mut bin, j, &rot[j], P::Rotation);
    }
    for k in 0..6 {
        channel(
            &mut root,
            &mut bin,
            effector_node0 + k,
            &eff_t[k],
            P::Translation,
        );
        channel(
            &mut root,
            &mut bin,
            effector_node0 + k,
            &eff_r[k],
            P::Rotation,
        );
    }
    let take_name = if take.name.is_empty() {
        "take".to_string()
    } else {
        take.name.clone()
    };
    let extras = serde_json::json!({
        "airpuppet": {
            "take": take.name,
            "duration": take.duration(),
            "fps": fps,
            "frames": frames,
        }
    });
    root.animations.push(json::Animation {
        extensions: None,
        extras: serde_json::value::to_raw_value(&extras).ok(),
        channels,
        name: Some(take_name.clone()),
        samplers,
    });
    root.extras = serde_json::value::to_raw_value(&extras).ok();
    let data = bin.into_root(&mut root);
    root.scenes.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(take_name),
        nodes: scene_nodes,
    });
    root.scene = Some(json::Index::new(0));
    Ok((root, data, GltfSummary { joints: n, frames }))
}

/// Writes `take` posed on `rig` to `path`: `.gltf` embeds the buffer as a base64 data URI and
/// writes the images beside it as files (`STEM_N.png`, `.jpg`),
/// anything else is written as binary `.glb`. Atomic: nothing is left on error or when
/// `progress` cancels.
pub fn export_gltf(
    path: &Path,
    rig: &Rig,
    take: &Take,
    fps: f64,
    options: &PoseOptions,
    progress: Progress,
) -> Result<GltfSummary, ExportError> {
    let text_form = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "export".into());
    let mut images = if text_form {
        (Images::Files { stem: &stem }, Vec::new())
    } else {
        (Images::Embedded, Vec::new())
    };
    let (mut root, data, summary) = build_gltf(rig, take, fps, options, progress, &mut images)?;
    let write_err = |source| ExportError::Write {
        path: path.display().to_string(),
        source,
    };
    let bytes = if text_form {
        if let Some(b) = root.buffers.first_mut() {
            b.uri = Some(format!(
                "data:application/octet-stream;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(&data)
            ));
        }
        root.to_vec_pretty()
            .map_err(|e| write_err(io::Error::other(e)))?
    } else {
        let mut json_bytes = root.to_vec().map_err(|e| write_err(io::Error::other(e)))?;
        while json_bytes.len() % 4 != 0 {
            json_bytes.push(b' ');
        }
        glb(&json_bytes, &data).map_err(write_err)?
    };
    // The images first, so the document never names a file that is not there yet.
    let dir = path.parent().unwrap_or(Path::new(""));
    for (name, data) in &images.1 {
        let image_path = dir.join(name);
        super::atomic::write_atomic(&image_path, |w: &mut dyn Write| w.write_all(data)).map_err(
            |source| ExportError::Write {
                path: image_path.display().to_string(),
                source,
            },
        )?;
    }
    super::atomic::write_atomic(path, |w: &mut dyn Write| w.write_all(&bytes))
        .map_err(write_err)?;
    Ok(summary)
}
