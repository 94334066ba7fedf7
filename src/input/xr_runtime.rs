//! Finds the installed OpenXR runtime the way the Linux loader does (`XR_RUNTIME_JSON`, then
//! `openxr/1/active_runtime.json` under the XDG config dirs and /etc) and reads its manifest.
//! Must not touch: the OpenXR API itself (no instance is created here).

use std::path::{Path, PathBuf};

/// What the active runtime manifest says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RuntimeManifest {
    pub manifest: PathBuf,
    pub name: Option<String>,
    pub library_path: Option<String>,
}

/// The manifest files the loader would look at, in order.
pub fn candidate_manifests() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(p) = std::env::var_os("XR_RUNTIME_JSON").filter(|p| !p.is_empty()) {
        out.push(PathBuf::from(p));
    }
    let rel = Path::new("openxr/1/active_runtime.json");
    let config_home = std::env::var_os("XDG_CONFIG_HOME")
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")));
    if let Some(h) = config_home {
        out.push(h.join(rel));
    }
    let dirs = std::env::var("XDG_CONFIG_DIRS")
        .ok()
        .filter(|d| !d.is_empty())
        .unwrap_or_else(|| "/etc/xdg".into());
    for d in dirs.split(':').filter(|d| !d.is_empty()) {
        out.push(Path::new(d).join(rel));
    }
    out.push(Path::new("/etc").join(rel));
    out
}

/// The first manifest that exists, with the runtime's name and library when it parses.
pub fn find_runtime() -> Result<RuntimeManifest, Vec<PathBuf>> {
    let candidates = candidate_manifests();
    for path in &candidates {
        let Ok(text) = std::fs::read_to_string(path) else {
            continue;
        };
        let json: Option<serde_json::Value> = serde_json::from_str(&text).ok();
        let field = |k: &str| {
            json.as_ref()
                .and_then(|j| j.get("runtime"))
                .and_then(|r| r.get(k))
                .and_then(|v| v.as_str())
                .map(str::to_owned)
        };
        return Ok(RuntimeManifest {
            manifest: path.clone(),
            name: field("name"),
            library_path: field("library_path"),
        });
    }
    Err(candidates)
}
