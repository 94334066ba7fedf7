//! Builds the frame of a take at time t: character pose (through a [`Posing`]), effector cubes,
//! trajectories, ghost poses in inspection mode. Shared by `airpuppet render`, the tests and
//! the benchmark. Must not load files or touch windows.

use glam::{Mat4, Vec3};

use super::error::GpuResult;
use super::offscreen::{Headless, RgbaImage};
use super::renderer::{MeshData, MeshId};
use super::scene::{CharacterPose, EffectorCube, EffectorState, FrameInput, Ghost, Trajectories, TrajectoryView};
use super::stand_in;
use crate::core::camera::OrbitCamera;
use crate::core::take::EffectorTargets;
use crate::core::{Effector, Take};

/// Turns effector targets into skinning matrices for one mesh.
pub trait Posing {
    /// The mesh posed by [`Posing::skinning`].
    fn mesh(&self) -> MeshData;
    /// `model_from_bind` per joint of the mesh for these targets.
    fn skinning(&self, targets: &EffectorTargets) -> Vec<Mat4>;
}

/// The box figure of [`stand_in`].
#[derive(Clone, Copy, Debug, Default)]
pub struct StandIn;

impl Posing for StandIn {
    fn mesh(&self) -> MeshData {
        stand_in::mesh()
    }
    fn skinning(&self, targets: &EffectorTargets) -> Vec<Mat4> {
        stand_in::skinning(targets)
    }
}

/// How a take is shown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShowOptions {
    pub time: f64,
    pub camera: OrbitCamera,
    pub inspect: bool,
    pub selected: Option<Effector>,
    pub segment: Option<(f64, f64)>,
    /// Onion-skin poses in inspection mode.
    pub ghosts: usize,
}

impl Default for ShowOptions {
    fn default() -> Self {
        ShowOptions { time: 0.0, camera: OrbitCamera::default(), inspect: false, selected: None, segment: None, ghosts: 8 }
    }
}

/// A take prepared for drawing (mesh uploaded, trajectories built once).
pub struct TakeScene<P: Posing> {
    pub posing: P,
    pub mesh: MeshId,
    pub trajectories: Trajectories,
    pub take: Take,
}

impl<P: Posing> TakeScene<P> {
    pub fn new(headless: &mut Headless, take: Take, posing: P, generation: u64) -> GpuResult<TakeScene<P>> {
        let mesh = headless.renderer.upload_mesh(&posing.mesh())?;
        let trajectories = Trajectories::from_take(&take, generation);
        Ok(TakeScene { posing, mesh, trajectories, take })
    }

    /// Renders the take at `opts.time`.
    pub fn render(&self, headless: &mut Headless, opts: &ShowOptions) -> GpuResult<RgbaImage> {
        let targets = self.take.sample(opts.time);
        let skinning = self.posing.skinning(&targets);
        let complete = stand_in::complete(&targets);
        let cubes: Vec<EffectorCube> = Effector::ALL
            .iter()
            .map(|&e| EffectorCube {
                effector: e,
                position: complete[e.index()].0,
                rotation: complete[e.index()].1,
                state: if opts.selected == Some(e) { EffectorState::Selected } else { EffectorState::Normal },
            })
            .collect();
        let duration = self.take.duration();
        let ghost_poses: Vec<Vec<Mat4>> = if opts.inspect && opts.ghosts > 0 && duration > 0.0 {
            (0..opts.ghosts)
                .map(|i| duration * (i as f64 + 0.5) / opts.ghosts as f64)
                .map(|t| self.posing.skinning(&self.take.sample(t)))
                .collect()
        } else {
            Vec::new()
        };
        let ghosts: Vec<Ghost> = ghost_poses.iter().map(|s| Ghost { skinning: s, alpha: 0.18 }).collect();
        let input = FrameInput {
            camera: opts.camera,
            grid: true,
            character: Some(CharacterPose { mesh: self.mesh, skinning: &skinning, world_from_model: Mat4::IDENTITY }),
            ghosts: &ghosts,
            cubes: &cubes,
            trajectories: Some(&self.trajectories),
            view: TrajectoryView {
                time: opts.time,
                selected: opts.selected,
                segment: opts.segment,
                inspect: opts.inspect,
                key_dots: opts.inspect,
            },
            ..FrameInput::empty(opts.camera)
        };
        headless.render(&input)
    }
}

/// The centre of a take's motion (mean of the key positions), to aim the camera at.
pub fn take_centre(take: &Take) -> Option<Vec3> {
    let mut sum = Vec3::ZERO;
    let mut n = 0usize;
    for (_, t) in take.tracks() {
        for k in t.keys() {
            sum += k.pos.as_vec3();
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f32).filter(|c| c.is_finite())
}
