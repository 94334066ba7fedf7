//! `airpuppet take retarget …`, and the body check of `take export --rig` (`--retarget`) and
//! `render --rig`: loads rigs, reads their bodies and calls `core::retarget`. Owns arguments and
//! messages only; must not hold the retargeting maths.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{CmdResult, Failure};
use crate::core::retarget::{body_of, offer, retarget, Body, Ratios};
use crate::core::rig::Rig;
use crate::core::Take;
use crate::io::take_file;

#[derive(Args, Debug)]
pub struct RetargetArgs {
    /// The take to rescale.
    take: PathBuf,
    /// Rigged glTF / GLB file of the body the take was acted on.
    #[arg(long, value_name = "RIG_A")]
    from: PathBuf,
    /// Rigged glTF / GLB file of the body it is to play on.
    #[arg(long, value_name = "RIG_B")]
    to: PathBuf,
    /// Bone-map override file for RIG_A (default: RIG_A's MODEL.bonemap.json, when present).
    #[arg(long, value_name = "MAP")]
    map_from: Option<PathBuf>,
    /// Bone-map override file for RIG_B.
    #[arg(long, value_name = "MAP")]
    map_to: Option<PathBuf>,
    #[arg(long)]
    out: PathBuf,
}

/// `take retarget`: the take rescaled from RIG_A's body to RIG_B's; the result remembers RIG_B.
pub fn run(a: RetargetArgs) -> CmdResult {
    let take = take_file::load(&a.take)?;
    let from = body_of(&super::rig::load(Some(&a.from), a.map_from.as_deref())?.rig);
    let to = body_of(&super::rig::load(Some(&a.to), a.map_to.as_deref())?.rig);
    if let Some(acted) = take.body.as_ref().filter(|b| !b.matches(&from)) {
        eprintln!(
            "note: {} says it was acted on {} (leg {:.3} m), not {} (leg {:.3} m); retargeting from {} as --from says",
            a.take.display(),
            acted.name,
            acted.leg,
            from.name,
            from.leg,
            a.from.display()
        );
    }
    let out = retarget(&take, &from, &to)
        .map_err(|e| Failure::bad(format!("{}: {e}", a.take.display())))?;
    let k = Ratios::between(&from, &to);
    eprintln!(
        "retargeted from {} to {}: legs ×{:.3}, arms ×{:.3}, torso ×{:.3}",
        from.name, to.name, k.leg, k.arm, k.torso
    );
    super::take::save(&a.out, &out)
}

/// The take to pose on `rig` (`take export --rig`): retargeted from the body it remembers (the
/// built-in humanoid's when it remembers none) when `retarget` is set; otherwise as it is, with
/// a note on stderr when it was acted on another body.
pub fn for_rig(take: Take, rig: &Rig, retarget_it: bool, path: &Path) -> Result<Take, Failure> {
    let to = body_of(rig);
    if !retarget_it {
        note_body(&take, &to, path);
        return Ok(take);
    }
    let from = match &take.body {
        Some(b) => b.clone(),
        None => {
            let builtin = crate::io::gltf_rig::builtin_rig()
                .map_err(|e| Failure::Other(anyhow::anyhow!("{e}")))?;
            eprintln!(
                "note: {} does not say which body it was acted on; retargeting from the built-in humanoid",
                path.display()
            );
            body_of(&builtin.rig)
        }
    };
    retarget(&take, &from, &to).map_err(|e| Failure::bad(format!("{}: {e}", path.display())))
}

/// Prints the editor's offer as a note when `take` was acted on a body other than `rig_body`.
pub fn note_body(take: &Take, rig_body: &Body, path: &Path) {
    if let Some(o) = offer(take, rig_body) {
        eprintln!(
            "note: {}: {o} (take retarget, or take export --retarget)",
            path.display()
        );
    }
}
