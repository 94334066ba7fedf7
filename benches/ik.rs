//! IK benchmarks: the five effectors of the built-in humanoid (budget < 5 µs), and a whole frame
//! (solve + world + skinning matrices). Run with `cargo bench --bench ik`.

use std::hint::black_box;

use airpuppet::core::effector::Effector;
use airpuppet::core::ik::{PoseState, TwoBoneIk};
use airpuppet::core::pose::{solve_pose, Pose, PoseOptions};
use airpuppet::core::rig::LIMBS;
use airpuppet::core::take::EffectorTargets;
use airpuppet::io::gltf_rig::builtin_rig;
use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Quat, Vec3};

fn targets(rig: &airpuppet::core::rig::Rig, phase: f32) -> EffectorTargets {
    let rest = rig.rest_targets();
    let mut t: EffectorTargets = [None; 6];
    let wobble = Vec3::new(phase.sin(), phase.cos(), (2.0 * phase).sin()) * 0.1;
    for e in [
        Effector::LeftHand,
        Effector::RightHand,
        Effector::LeftFoot,
        Effector::RightFoot,
        Effector::Head,
    ] {
        let (p, _) = rest[e.index()];
        t[e.index()] = Some((
            p + wobble + Vec3::new(0.0, 0.1, 0.15),
            Quat::from_rotation_y(0.2 * phase.sin()),
        ));
    }
    t
}

fn bench(c: &mut Criterion) {
    let rig = builtin_rig().expect("built-in rig").rig;
    let frames: Vec<EffectorTargets> = (0..64).map(|i| targets(&rig, i as f32 * 0.1)).collect();
    let mut pose = Pose::new(&rig);
    let options = PoseOptions::default();

    c.bench_function("ik_5_effectors_builtin_humanoid", |b| {
        let mut i = 0;
        let ik = TwoBoneIk::default();
        b.iter(|| {
            let t = &frames[i % frames.len()];
            i += 1;
            for (local, joint) in pose.locals.iter_mut().zip(rig.skeleton().joints()) {
                *local = joint.rest;
            }
            let mut state = PoseState {
                skeleton: rig.skeleton(),
                world_from_model: glam::Affine3A::IDENTITY,
                locals: &mut pose.locals,
                world_from_joint: &mut pose.world_from_joint,
            };
            state.update_all();
            for e in LIMBS {
                if let (Some((p, q)), Some(chain)) = (t[e.index()], rig.limb(e)) {
                    black_box(ik.solve(&mut state, chain, p, Some(q * rig.rest_end_rotation(e))));
                }
            }
            if let Some((p, _)) = t[Effector::Head.index()] {
                black_box(rig.look_at().solve(&mut state, p));
            }
        })
    });

    c.bench_function("pose_frame_with_skinning", |b| {
        let mut i = 0;
        b.iter(|| {
            let mut t = frames[i % frames.len()];
            t[Effector::Root.index()] =
                Some((Vec3::new(0.1, 0.95, 0.2), Quat::from_rotation_y(0.3)));
            i += 1;
            solve_pose(&rig, black_box(&t), &options, &mut pose);
            black_box(&pose.world_from_mesh);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
