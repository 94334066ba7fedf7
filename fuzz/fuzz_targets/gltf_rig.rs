//! Fuzz target: arbitrary bytes into the glTF rig importer (a rig that loads is posed at rest
//! and at its rest targets) and into the PNG / JPEG decoder the importer reads textures with
//! (an image that decodes has the size it declares, within the limits). Must never panic,
//! hang, make non-finite matrices or allocate past the image limits.
#![no_main]

use airpuppet::core::pose::{solve_pose, Pose, PoseOptions};
use airpuppet::io::gltf_material::{decode_image, MAX_IMAGE_EDGE};
use airpuppet::io::gltf_rig::load_rig_from_slice;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(rf) = load_rig_from_slice(data, "fuzz.glb", "fuzz", None, &[]) {
        let rig = &rf.rig;
        let mut pose = Pose::new(rig);
        let targets = rig.rest_targets().map(Some);
        solve_pose(rig, &targets, &PoseOptions::default(), &mut pose);
        assert!(pose.world_from_joint.iter().all(|w| w.is_finite()));
        for im in &rig.appearance().images {
            assert_eq!(im.rgba.len(), im.width as usize * im.height as usize * 4);
        }
    }
    // The same bytes as an image: PNG and JPEG signatures are found by the fuzzer quickly.
    if let Ok(im) = decode_image(data, "fuzz") {
        assert!(im.width <= MAX_IMAGE_EDGE && im.height <= MAX_IMAGE_EDGE);
        assert_eq!(im.rgba.len(), im.width as usize * im.height as usize * 4);
    }
});
