//! The bone-map override file (`--map FILE`, or `MODEL.bonemap.json` beside a model): which
//! joint plays which humanoid bone, winning over names and shape. Reads and checks the file, and
//! names it when the model lacks a joint it names. Must not touch: glTF data, GPU.

use std::path::{Path, PathBuf};

use super::gltf_rig::{ImportErrorKind, RigImportError};
use crate::core::humanoid::{Bone, MapError};
use crate::core::rig::RigError;

/// Bone-map overrides: (bone, joint name).
pub type BoneOverrides = Vec<(Bone, String)>;

/// The overrides for the model at `model` (in folder `dir`): from `map` when given, else from
/// `<model stem>.bonemap.json` beside the model when it exists; with the file they came from.
pub(super) fn overrides_for(
    model: &Path,
    dir: &Path,
    map: Option<&Path>,
) -> Result<(BoneOverrides, Option<PathBuf>), RigImportError> {
    if let Some(m) = map {
        return Ok((read_bone_map(m)?, Some(m.to_path_buf())));
    }
    let stem = model
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let side = dir.join(format!("{stem}.bonemap.json"));
    if side.is_file() {
        Ok((read_bone_map(&side)?, Some(side)))
    } else {
        Ok((Vec::new(), None))
    }
}

/// A joint the override file names but the model lacks: the override file is at fault, so the
/// error names it (and the model). Other errors pass through.
pub(super) fn blame_map(e: RigImportError, map_file: Option<&Path>) -> RigImportError {
    match (&e.kind, map_file) {
        (ImportErrorKind::Rig(RigError::Map(MapError::UnknownJoint { bone, joint })), Some(m)) => {
            RigImportError::new(
                &m.display().to_string(),
                ImportErrorKind::BoneMap(format!(
                    "no joint named {joint:?} in {} (for {bone})",
                    e.file
                )),
            )
        }
        _ => e,
    }
}

/// Reads a bone-map override file (format in `docs/rig.md`):
/// `{"format": "airpuppet-bonemap", "version": 1, "bones": {"left_hand": "arm_joint_L_3", …}}`.
pub fn read_bone_map(path: &Path) -> Result<BoneOverrides, RigImportError> {
    let file = path.display().to_string();
    let err = |m: String| RigImportError::new(&file, ImportErrorKind::BoneMap(m));
    let meta = std::fs::metadata(path).map_err(|e| {
        RigImportError::new(&file, ImportErrorKind::Io(format!("cannot open: {e}")))
    })?;
    if meta.len() > 1 << 20 {
        return Err(err("file is over 1 MiB".into()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| {
        RigImportError::new(&file, ImportErrorKind::Io(format!("cannot read: {e}")))
    })?;
    parse_bone_map(&text).map_err(err)
}

/// Parses the bone-map JSON text.
pub fn parse_bone_map(text: &str) -> Result<BoneOverrides, String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let obj = v.as_object().ok_or("expected a JSON object")?;
    if let Some(f) = obj.get("format") {
        if f.as_str() != Some("airpuppet-bonemap") {
            return Err(format!(
                "field \"format\": expected \"airpuppet-bonemap\", found {f}"
            ));
        }
    }
    if let Some(ver) = obj.get("version") {
        if ver.as_u64() != Some(1) {
            return Err(format!(
                "field \"version\": only version 1 is known, found {ver}"
            ));
        }
    }
    let bones = obj
        .get("bones")
        .and_then(|b| b.as_object())
        .ok_or("missing object field \"bones\"")?;
    let mut out = Vec::new();
    for (k, v) in bones {
        let bone = Bone::from_name(k).ok_or_else(|| {
            format!(
                "unknown bone {k:?} (known: {})",
                Bone::ALL
                    .iter()
                    .map(|b| b.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        let joint = v
            .as_str()
            .ok_or_else(|| format!("bone {k:?}: expected a joint name string"))?;
        out.push((bone, joint.to_string()));
    }
    Ok(out)
}
