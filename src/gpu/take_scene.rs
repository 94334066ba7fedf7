//! Builds the frame of a take at time t: character pose (through a [`Posing`]), effector cubes,
//! trajectories, ghost poses in inspection mode. Shared by `airpuppet render`, the tests and
//! the benchmark. Must not load files or touch windows.

use glam::{Mat4, Quat, Vec3};

use super::error::GpuResult;
use super::offscreen::{Headless, RgbaImage};
use super::renderer::{MeshData, Renderer};
use super::scene::{
    CharacterPose, EffectorCube, EffectorState, FrameInput, Ghost, MeshId, Trajectories,
    TrajectoryView,
};
use super::stand_in;
use crate::core::camera::OrbitCamera;
use crate::core::material::{Appearance, MeshSurface};
use crate::core::take::EffectorTargets;
use crate::core::{Effector, Take};

/// Turns effector targets into skinning matrices for one mesh.
pub trait Posing {
    /// The meshes posed by [`Posing::pose`] (one skin shared by all), without materials.
    fn meshes(&self) -> Vec<MeshData>;
    /// Materials, textures and which mesh uses which (`None`: base colours only).
    fn appearance(&self) -> Option<&Appearance> {
        None
    }
    /// World-space skinning matrices (`world_from_bind`, per skin joint) and where each
    /// effector is in that pose, for these targets (`None`: at rest).
    fn pose(&mut self, targets: &EffectorTargets) -> (Vec<Mat4>, [(Vec3, Quat); 6]);
}

/// Opacity of the onion-skin poses of inspection mode.
pub const GHOST_ALPHA: f32 = 0.18;

/// Skinning matrices of `count` onion-skin poses spread evenly over the take (the middle of
/// each of `count` equal slices).
pub fn ghost_skinning(
    posing: &mut (impl Posing + ?Sized),
    take: &Take,
    count: usize,
) -> Vec<Vec<Mat4>> {
    let duration = take.duration();
    if count == 0 || duration <= 0.0 {
        return Vec::new();
    }
    (0..count)
        .map(|i| duration * (i as f64 + 0.5) / count as f64)
        .map(|t| posing.pose(&take.sample(t)).0)
        .collect()
}

/// The ghosts to draw for skinning matrices made by [`ghost_skinning`].
pub fn ghosts_of(poses: &[Vec<Mat4>]) -> Vec<Ghost<'_>> {
    poses
        .iter()
        .map(|s| Ghost {
            skinning: s,
            alpha: GHOST_ALPHA,
        })
        .collect()
}

/// The box figure of [`stand_in`].
#[derive(Clone, Copy, Debug, Default)]
pub struct StandIn;

impl Posing for StandIn {
    fn meshes(&self) -> Vec<MeshData> {
        vec![stand_in::mesh()]
    }
    fn pose(&mut self, targets: &EffectorTargets) -> (Vec<Mat4>, [(Vec3, Quat); 6]) {
        (stand_in::skinning(targets), stand_in::complete(targets))
    }
}

/// A rigged character (from `io::gltf_rig`) posed by the rig's IK (`core::pose`).
pub struct RigPosing {
    pub rig: crate::core::rig::Rig,
    pub options: crate::core::pose::PoseOptions,
    pose: crate::core::pose::Pose,
}

impl RigPosing {
    pub fn new(rig: crate::core::rig::Rig) -> RigPosing {
        let pose = crate::core::pose::Pose::new(&rig);
        RigPosing {
            rig,
            options: Default::default(),
            pose,
        }
    }
}

/// A rig's skinned mesh as renderer mesh data (grey when it has no base colour), with the
/// UVs and vertex colours of its surface; the material is set by [`upload_character`].
pub fn mesh_data(
    m: &crate::core::skeleton::SkinnedMesh,
    surface: Option<&MeshSurface>,
) -> MeshData {
    MeshData {
        positions: m.positions.iter().map(|p| p.to_array()).collect(),
        normals: m.normals.iter().map(|n| n.to_array()).collect(),
        joints: m.joints.clone(),
        weights: m.weights.clone(),
        indices: m.indices.clone(),
        base_colour: m.base_colour.unwrap_or([0.78, 0.74, 0.68, 1.0]),
        uvs: surface.map(|s| s.uvs.clone()).unwrap_or_default(),
        colours: surface.map(|s| s.colours.clone()).unwrap_or_default(),
        material: None,
    }
}

/// Uploads a character: its appearance's textures and materials once, then its meshes, each
/// with its material.
pub fn upload_character(
    renderer: &mut Renderer,
    posing: &(impl Posing + ?Sized),
) -> GpuResult<Vec<MeshId>> {
    let (materials, surfaces) = match posing.appearance() {
        Some(a) => (renderer.upload_appearance(a)?, a.meshes.as_slice()),
        None => (Vec::new(), &[][..]),
    };
    posing
        .meshes()
        .into_iter()
        .enumerate()
        .map(|(i, mut m)| {
            m.material = surfaces
                .get(i)
                .and_then(|s| s.material)
                .and_then(|k| materials.get(k).copied());
            renderer.upload_mesh(&m)
        })
        .collect()
}

impl Posing for RigPosing {
    fn meshes(&self) -> Vec<MeshData> {
        let a = self.rig.appearance();
        self.rig
            .meshes()
            .iter()
            .enumerate()
            .map(|(i, m)| mesh_data(m, a.surface(i)))
            .collect()
    }
    fn appearance(&self) -> Option<&Appearance> {
        Some(self.rig.appearance())
    }
    fn pose(&mut self, targets: &EffectorTargets) -> (Vec<Mat4>, [(Vec3, Quat); 6]) {
        crate::core::pose::solve_pose(&self.rig, targets, &self.options, &mut self.pose);
        (self.pose.world_from_mesh.clone(), self.pose.effectors)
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
        ShowOptions {
            time: 0.0,
            camera: OrbitCamera::default(),
            inspect: false,
            selected: None,
            segment: None,
            ghosts: 8,
        }
    }
}

/// A take prepared for drawing (mesh uploaded, trajectories built once).
pub struct TakeScene<P: Posing> {
    pub posing: P,
    pub meshes: Vec<MeshId>,
    pub trajectories: Trajectories,
    pub take: Take,
}

impl<P: Posing> TakeScene<P> {
    pub fn new(
        headless: &mut Headless,
        take: Take,
        posing: P,
        generation: u64,
    ) -> GpuResult<TakeScene<P>> {
        let meshes = upload_character(&mut headless.renderer, &posing)?;
        let trajectories = Trajectories::from_take(&take, generation);
        Ok(TakeScene {
            posing,
            meshes,
            trajectories,
            take,
        })
    }

    /// Renders the take at `opts.time`.
    pub fn render(&mut self, headless: &mut Headless, opts: &ShowOptions) -> GpuResult<RgbaImage> {
        let targets = self.take.sample(opts.time);
        let (skinning, complete) = self.posing.pose(&targets);
        let cubes: Vec<EffectorCube> = Effector::ALL
            .iter()
            .map(|&e| EffectorCube {
                effector: e,
                position: complete[e.index()].0,
                rotation: complete[e.index()].1,
                state: if opts.selected == Some(e) {
                    EffectorState::Selected
                } else {
                    EffectorState::Normal
                },
            })
            .collect();
        let ghost_poses = if opts.inspect {
            ghost_skinning(&mut self.posing, &self.take, opts.ghosts)
        } else {
            Vec::new()
        };
        let ghosts = ghosts_of(&ghost_poses);
        let input = FrameInput {
            camera: opts.camera,
            grid: true,
            character: Some(CharacterPose {
                meshes: &self.meshes,
                skinning: &skinning,
                world_from_model: Mat4::IDENTITY,
            }),
            ghosts: &ghosts,
            cubes: &cubes,
            trajectories: Some(&self.trajectories),
            view: TrajectoryView {
                time: opts.time,
                selected: opts.selected,
                segment: opts.segment,
                inspect: opts.inspect,
                key_dots: opts.inspect,
                drag_span: None,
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
