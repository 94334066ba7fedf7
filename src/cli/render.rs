//! `airpuppet render`: draws a take (or the rest pose) offscreen to a PNG, no display needed.
//! Maps renderer failures to exit codes only through `Failure`; holds no rendering logic.

use std::path::PathBuf;

use clap::Args;
use glam::Vec3;

use super::{CmdResult, Failure};
use crate::core::camera::OrbitCamera;
use crate::core::demo::{demo_take, RestTargets};
use crate::core::Effector;
use crate::gpu::offscreen::{Headless, MAX_EDGE};
use crate::gpu::take_scene::{take_centre, RigPosing, ShowOptions, TakeScene};
use crate::gpu::GpuError;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Take file to draw (default: the built-in demo take).
    pub take: Option<PathBuf>,
    /// PNG file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Time in the take, seconds.
    #[arg(long, default_value_t = 0.0)]
    pub time: f64,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Orbit camera: YAW,PITCH (degrees), DISTANCE (metres) around the character.
    #[arg(long)]
    pub camera: Option<String>,
    /// Trajectory inspection mode: every path, ghost poses, key dots.
    #[arg(long)]
    pub inspect: bool,
    /// Rigged glTF character (default: the built-in humanoid).
    #[arg(long)]
    pub rig: Option<PathBuf>,
}

fn parse_size(s: &str) -> Result<(u32, u32), Failure> {
    let bad = || {
        Failure::bad(format!(
            "--size {s:?}: expected WIDTHxHEIGHT with each in 1..={MAX_EDGE}, e.g. 1280x720"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 || w > MAX_EDGE || h > MAX_EDGE {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_camera(s: &str) -> Result<(f32, f32, f32), Failure> {
    let bad = || {
        Failure::bad(format!(
            "--camera {s:?}: expected YAW,PITCH,DISTANCE (degrees, degrees, metres > 0)"
        ))
    };
    let parts: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match parts[..] {
        [y, p, d] if y.is_finite() && p.is_finite() && d.is_finite() && d > 0.0 => Ok((y, p, d)),
        _ => Err(bad()),
    }
}

fn gpu_failure(e: GpuError) -> Failure {
    Failure::Other(anyhow::anyhow!("{e}"))
}

pub fn run(args: RenderArgs) -> CmdResult {
    let (width, height) = parse_size(&args.size)?;
    if !args.time.is_finite() {
        return Err(Failure::bad(format!(
            "--time {}: not a finite number of seconds",
            args.time
        )));
    }
    let cam = args.camera.as_deref().map(parse_camera).transpose()?;
    let rig_file = match &args.rig {
        Some(path) => crate::io::gltf_rig::load_rig(path, None),
        None => crate::io::gltf_rig::builtin_rig(),
    }
    .map_err(|e| {
        if e.is_bad_input() {
            Failure::bad(e.to_string())
        } else {
            Failure::Other(anyhow::anyhow!("{e}"))
        }
    })?;
    for w in &rig_file.warnings {
        eprintln!("airpuppet: warning: {w}");
    }
    let rig = rig_file.rig;
    let rest = rig.rest_targets().map(|(p, _)| p.as_dvec3());
    let take = match &args.take {
        Some(path) => {
            let take = crate::io::take_file::load(path)?;
            super::retarget::note_body(&take, &crate::core::retarget::body_of(&rig), path);
            take
        }
        None => demo_take(&RestTargets(rest)),
    };
    let mut camera = match cam {
        Some((y, p, d)) => OrbitCamera::from_degrees(y, p, d),
        None => OrbitCamera::default(),
    };
    // Aim at the motion's centre, at least half way up the character; distance scales with
    // the character's height (the numbers given are for a 1.7 m humanoid).
    let size = if rig.height().is_finite() && rig.height() > 0.0 {
        rig.height()
    } else {
        1.7
    };
    camera.target = Vec3::new(0.0, size * 0.53, 0.0);
    if let Some(c) = take_centre(&take) {
        camera.target = Vec3::new(c.x, c.y.max(size * 0.3), c.z);
    }
    camera.distance *= size / 1.7;
    camera.near = (0.05 * size / 1.7).max(1e-4);
    camera.far = 200.0 * size.max(1.0);
    let mut headless = Headless::new(&crate::app::switches::render_options(), width, height)
        .map_err(gpu_failure)?;
    let selected = take
        .effectors()
        .first()
        .copied()
        .or(Some(Effector::LeftHand));
    let mut scene =
        TakeScene::new(&mut headless, take, RigPosing::new(rig), 1).map_err(gpu_failure)?;
    let opts = ShowOptions {
        time: args.time,
        camera,
        inspect: args.inspect,
        selected,
        ..ShowOptions::default()
    };
    let image = scene.render(&mut headless, &opts).map_err(gpu_failure)?;
    image.write_png(&args.out).map_err(|e| {
        Failure::Other(anyhow::anyhow!(
            "{}: cannot write the PNG: {e}",
            args.out.display()
        ))
    })?;
    let messages = headless.validation_messages();
    if messages > 0 {
        return Err(Failure::Other(anyhow::anyhow!(
            "{messages} Vulkan validation message(s) while rendering"
        )));
    }
    Ok(())
}
