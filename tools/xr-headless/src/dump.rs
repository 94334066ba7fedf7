//! Evidence for tests (`AIRPUPPET_XR_HEADLESS_DUMP=DIR`): capturing the images the last
//! submitted frame showed, writing view0.png / view1.png / quad0.png and session.json, and
//! rewriting session.json's violations when the instance is destroyed. It must not change
//! OpenXR state other than the session's `dumped` flag.

use std::path::{Path, PathBuf};

use ash::vk;
use openxr_sys as xr;
use serde::Serialize;

use crate::state::Runtime;

/// Pixels read back from a swapchain image (RGBA8, sRGB-encoded).
pub struct Pixels {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// One sub-image of the last submitted frame.
pub struct ViewRef {
    pub swapchain: u64,
    pub image: usize,
    pub layer: u32,
    pub rect: xr::Rect2Di,
    /// Captured before the image could change (re-acquired or destroyed).
    pub pixels: Option<Pixels>,
}

/// What the last frames submitted: the first projection layer's two views and the first
/// quad layer (each from the latest frame that had one).
#[derive(Default)]
pub struct Capture {
    pub views: Vec<ViewRef>,
    pub quad: Option<ViewRef>,
}

#[derive(Serialize, Clone)]
pub struct Layers {
    pub projection: u64,
    pub quad: u64,
}

#[derive(Serialize, Clone)]
pub struct Report {
    pub frames_submitted: u64,
    pub states: Vec<String>,
    pub layers: Layers,
    pub profile: Option<String>,
    pub hand_tracking: bool,
    pub violations: Vec<String>,
    pub extensions: Vec<String>,
}

/// A session.json already written, kept so xrDestroyInstance can add late violations.
pub struct Written {
    pub path: PathBuf,
    pub report: Report,
}

impl Written {
    pub fn rewrite_violations(&self, violations: &[String]) {
        if violations.len() == self.report.violations.len() {
            return;
        }
        let mut r = self.report.clone();
        r.violations = violations.to_vec();
        write_json(&self.path, &r);
    }
}

fn write_json(path: &Path, r: &Report) {
    let text = match serde_json::to_string_pretty(r) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("xr-headless: cannot encode session.json: {e}");
            return;
        }
    };
    if let Err(e) = std::fs::write(path, text + "\n") {
        eprintln!("xr-headless: cannot write {}: {e}", path.display());
    }
}

fn write_png(path: &Path, px: &Pixels) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), px.width, px.height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(&px.rgba).map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())
}

/// Reads back one reference if it has not been captured yet.
fn capture_ref(rt: &Runtime, session: u64, r: &mut ViewRef) {
    if r.pixels.is_some() {
        return;
    }
    let (Some(s), Some(sc)) = (rt.sessions.get(&session), rt.swapchains.get(&r.swapchain)) else {
        return;
    };
    let Some(img) = sc.images.get(r.image) else {
        return;
    };
    let rect = vk::Rect2D {
        offset: vk::Offset2D {
            x: r.rect.offset.x,
            y: r.rect.offset.y,
        },
        extent: vk::Extent2D {
            width: r.rect.extent.width as u32,
            height: r.rect.extent.height as u32,
        },
    };
    match s.vk.read_back(img.image, sc.format, r.layer, rect) {
        Ok(rgba) => {
            r.pixels = Some(Pixels {
                width: rect.extent.width,
                height: rect.extent.height,
                rgba,
            })
        }
        Err(e) => eprintln!("xr-headless: cannot read back a swapchain image: {e}"),
    }
}

/// Captures the last frame's references to `swapchain` (only image `image` when given),
/// when the dump is enabled and the images are about to change.
pub fn capture_swapchain(rt: &mut Runtime, session: u64, swapchain: u64, image: Option<usize>) {
    let Some(s) = rt.sessions.get(&session) else {
        return;
    };
    if s.dumped
        || rt
            .instances
            .get(&s.instance)
            .is_none_or(|i| i.cfg.dump.is_none())
    {
        return;
    }
    let mut cap = std::mem::take(&mut rt.sessions.get_mut(&session).expect("live").capture);
    for r in cap.views.iter_mut().chain(cap.quad.iter_mut()) {
        if r.swapchain == swapchain && image.is_none_or(|i| i == r.image) {
            capture_ref(rt, session, r);
        }
    }
    rt.sessions.get_mut(&session).expect("live").capture = cap;
}

/// Writes the PNGs and session.json of a session into the dump directory.
pub fn write(rt: &mut Runtime, session: u64) {
    let Some(s) = rt.sessions.get(&session) else {
        return;
    };
    let inst_raw = s.instance;
    let Some(dir) = rt.instances.get(&inst_raw).and_then(|i| i.cfg.dump.clone()) else {
        return;
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("xr-headless: cannot create {}: {e}", dir.display());
        return;
    }
    let mut cap = std::mem::take(&mut rt.sessions.get_mut(&session).expect("live").capture);
    for r in cap.views.iter_mut().chain(cap.quad.iter_mut()) {
        capture_ref(rt, session, r);
    }
    let mut files: Vec<(String, &ViewRef)> = cap
        .views
        .iter()
        .enumerate()
        .map(|(i, v)| (format!("view{i}.png"), v))
        .collect();
    if let Some(q) = &cap.quad {
        files.push(("quad0.png".into(), q));
    }
    for (name, r) in files {
        if let Some(px) = &r.pixels {
            if let Err(e) = write_png(&dir.join(&name), px) {
                eprintln!("xr-headless: cannot write {name}: {e}");
            }
        }
    }
    let s = rt.sessions.get_mut(&session).expect("live");
    s.capture = cap;
    s.dumped = true;
    let inst = &rt.instances[&inst_raw];
    let s = &rt.sessions[&session];
    let mut extensions = Vec::new();
    if inst.ext.vulkan2 {
        extensions.push("XR_KHR_vulkan_enable2".to_owned());
    }
    if inst.ext.timespec {
        extensions.push("XR_KHR_convert_timespec_time".to_owned());
    }
    if inst.ext.hands {
        extensions.push("XR_EXT_hand_tracking".to_owned());
    }
    let report = Report {
        frames_submitted: s.frames_submitted,
        states: s.states.clone(),
        layers: Layers {
            projection: s.projection_layers,
            quad: s.quad_layers,
        },
        profile: inst.paths.name(s.profile).map(str::to_owned),
        hand_tracking: s.hand_trackers_created > 0,
        violations: inst.violations.clone(),
        extensions,
    };
    let path = dir.join("session.json");
    write_json(&path, &report);
    rt.instances.get_mut(&inst_raw).expect("live").report = Some(Written { path, report });
}
