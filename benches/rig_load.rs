//! Load time of a textured character: the glTF file read, its meshes, skin and humanoid map,
//! its PNG / JPEG textures decoded (`io::gltf_rig::load_rig`), and its upload to the GPU
//! (textures with their mip chains, one descriptor set per material, meshes). The character is
//! `AIRPUPPET_BENCH_RIG` (default: the shared KayKit knight, `../shared/testdata/models`; the
//! bench says so and stops when it is absent). Run: `cargo bench --bench rig_load`.

use std::path::PathBuf;
use std::time::Duration;

use airpuppet::gpu::offscreen::Headless;
use airpuppet::gpu::take_scene::{upload_character, RigPosing};
use airpuppet::gpu::{RenderOptions, Validation};
use airpuppet::io::gltf_rig::load_rig;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

fn rig_path() -> PathBuf {
    std::env::var_os("AIRPUPPET_BENCH_RIG")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../shared/testdata/models/KayKit_Knight.glb"
            ))
        })
}

fn bench(c: &mut Criterion) {
    let path = rig_path();
    if !path.is_file() {
        eprintln!("rig_load bench skipped: {} is absent", path.display());
        return;
    }
    let file = match load_rig(&path, None) {
        Ok(f) => f,
        Err(e) => panic!("{e}"),
    };
    let a = file.rig.appearance();
    let texels: u64 = a
        .images
        .iter()
        .map(|i| i.width as u64 * i.height as u64)
        .sum();
    println!(
        "{}: {} joints, {} meshes, {} materials, {} images ({} texels)",
        path.display(),
        file.rig.skeleton().len(),
        file.rig.meshes().len(),
        a.materials.len(),
        a.images.len(),
        texels
    );
    let mut group = c.benchmark_group("textured_character");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("load_file_with_textures", |b| {
        b.iter(|| load_rig(&path, None).map(|f| f.rig.appearance().images.len()))
    });
    // The renderer's switches of the environment (AIRPUPPET_GPU, AIRPUPPET_MSAA, ...), as
    // the binary reads them, with validation off.
    let opts = RenderOptions {
        validation: Validation::Off,
        ..airpuppet::app::switches::render_options()
    };
    let posing = RigPosing::new(file.rig.clone());
    group.bench_function("upload_to_gpu", |b| {
        b.iter_batched(
            || Headless::new(&opts, 64, 64).expect("device"),
            |mut h| upload_character(&mut h.renderer, &posing).map(|m| m.len()),
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
