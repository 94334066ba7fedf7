//! Fuzz target: arbitrary bytes into the glTF rig importer; a rig that loads is posed at rest and
//! at its rest targets. Must never panic, hang or make non-finite matrices.
#![no_main]

use airpuppet::core::pose::{solve_pose, Pose, PoseOptions};
use airpuppet::io::gltf_rig::load_rig_from_slice;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(rf) = load_rig_from_slice(data, "fuzz.glb", "fuzz", None, &[]) {
        let rig = &rf.rig;
        let mut pose = Pose::new(rig);
        let targets = rig.rest_targets().map(Some);
        solve_pose(rig, &targets, &PoseOptions::default(), &mut pose);
        assert!(pose.world_from_joint.iter().all(|w| w.is_finite()));
    }
});
