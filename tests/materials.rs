//! Textured characters: a skinned box figure written here (a four-colour checker on the
//! torso, PNG and JPEG; a MASK sign beside it) is imported, drawn on lavapipe with the
//! validation layer (pixels where the UVs put the colours, the masked half shows the
//! background), exported and imported again; bad images are refused with exit code 2; the
//! shared third-party models render with their texture colours.

use std::path::{Path, PathBuf};
use std::process::Command;

use airpuppet::core::camera::OrbitCamera;
use airpuppet::core::material::Appearance;
use airpuppet::core::take::EffectorTargets;
use airpuppet::gpu::offscreen::{Headless, RgbaImage};
use airpuppet::gpu::scene::{CharacterPose, FrameInput, BACKGROUND};
use airpuppet::gpu::take_scene::{upload_character, Posing, RigPosing};
use airpuppet::io::gltf_rig::{builtin_rig, load_rig};
use glam::{Mat4, Vec3};
use serde_json::json;

mod render_common;
mod rig_common;

const W: u32 = 320;
const H: u32 = 320;

/// The checker's quadrants, top-left, top-right, bottom-left, bottom-right (sRGB bytes).
const QUADRANTS: [[u8; 3]; 4] = [[230, 30, 30], [30, 200, 40], [40, 60, 230], [240, 220, 30]];
/// The torso box: centre and half extents (metres); its front face (+Z) carries the checker.
const TORSO: (Vec3, Vec3) = (Vec3::new(0.0, 1.25, 0.0), Vec3::new(0.2, 0.2, 0.1));
/// The sign quad beside the figure: centre and half size; facing +Z.
const SIGN: (Vec3, f32) = (Vec3::new(0.55, 1.25, 0.1), 0.15);

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_airpuppet"))
}

/// A 64x64 checker of [`QUADRANTS`], RGBA.
fn checker_rgba() -> Vec<u8> {
    let mut px = Vec::with_capacity(64 * 64 * 4);
    for y in 0..64 {
        for x in 0..64 {
            let q = (y / 32) * 2 + x / 32;
            px.extend_from_slice(&QUADRANTS[q]);
            px.push(255);
        }
    }
    px
}

fn png_bytes(w: u32, h: u32, rgba: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().expect("png header");
    wr.write_image_data(rgba).expect("png data");
    wr.finish().expect("png end");
    out
}

fn jpeg_bytes(w: u32, h: u32, rgba: &[u8]) -> Vec<u8> {
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95)
        .encode(&rgb, w, h, image::ExtendedColorType::Rgb8)
        .expect("jpeg");
    out
}

/// The sign's texture: 2x1, the left texel transparent, the right one magenta.
fn sign_png() -> Vec<u8> {
    png_bytes(2, 1, &[255, 255, 255, 0, 230, 20, 220, 255])
}

/// Vertices of a quad (corners counter-clockwise seen from its front) with UVs 0..1 (v down).
struct Quad {
    corners: [Vec3; 4],
    normal: Vec3,
}

fn box_quads(c: Vec3, h: Vec3) -> Vec<Quad> {
    let v = |x: f32, y: f32, z: f32| c + Vec3::new(x * h.x, y * h.y, z * h.z);
    vec![
        // Front (+Z): top-left, bottom-left, bottom-right, top-right.
        Quad {
            corners: [
                v(-1., 1., 1.),
                v(-1., -1., 1.),
                v(1., -1., 1.),
                v(1., 1., 1.),
            ],
            normal: Vec3::Z,
        },
        Quad {
            corners: [
                v(1., 1., -1.),
                v(1., -1., -1.),
                v(-1., -1., -1.),
                v(-1., 1., -1.),
            ],
            normal: -Vec3::Z,
        },
        Quad {
            corners: [
                v(1., 1., 1.),
                v(1., -1., 1.),
                v(1., -1., -1.),
                v(1., 1., -1.),
            ],
            normal: Vec3::X,
        },
        Quad {
            corners: [
                v(-1., 1., -1.),
                v(-1., -1., -1.),
                v(-1., -1., 1.),
                v(-1., 1., 1.),
            ],
            normal: -Vec3::X,
        },
        Quad {
            corners: [
                v(-1., 1., -1.),
                v(-1., 1., 1.),
                v(1., 1., 1.),
                v(1., 1., -1.),
            ],
            normal: Vec3::Y,
        },
        Quad {
            corners: [
                v(-1., -1., 1.),
                v(-1., -1., -1.),
                v(1., -1., -1.),
                v(1., -1., 1.),
            ],
            normal: -Vec3::Y,
        },
    ]
}

/// Where the figure's images are stored.
#[derive(Clone, Copy, PartialEq)]
enum Store {
    /// GLB buffer views.
    Glb,
    /// `data:` URIs in a `.gltf`.
    DataUri,
    /// Files beside a `.gltf` (`checker.*`, `sign.png`).
    Files,
}

/// Writes the figure (the built-in rig's skeleton; a torso box with the checker, a MASK sign
/// beside it) to `dir` and returns its path. `checker` is PNG or JPEG bytes.
fn write_figure(dir: &Path, name: &str, checker: &[u8], store: Store) -> PathBuf {
    let builtin = builtin_rig().expect("built-in rig").rig;
    let s = builtin.skeleton();
    let chest = s.find("chest").expect("chest joint");
    let slot = s
        .skin_joints()
        .iter()
        .position(|&j| j == chest)
        .expect("chest in the skin") as u16;
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push = |bin: &mut Vec<u8>, bytes: &[u8], target: Option<u32>| {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        bin.extend_from_slice(bytes);
        views.push(v);
        views.len() - 1
    };
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut meshes = Vec::new();
    for (material, quads) in [
        (0, box_quads(TORSO.0, TORSO.1)),
        (1, {
            let (c, h) = SIGN;
            vec![Quad {
                corners: [
                    c + Vec3::new(-h, h, 0.0),
                    c + Vec3::new(-h, -h, 0.0),
                    c + Vec3::new(h, -h, 0.0),
                    c + Vec3::new(h, h, 0.0),
                ],
                normal: Vec3::Z,
            }]
        }),
    ] {
        let (mut pos, mut nrm, mut uv, mut idx) = (vec![], vec![], vec![], vec![]);
        for q in &quads {
            let base = (pos.len() / 3) as u16;
            for (k, c) in q.corners.iter().enumerate() {
                pos.extend_from_slice(&c.to_array());
                nrm.extend_from_slice(&q.normal.to_array());
                let (u, v) = [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)][k];
                uv.extend_from_slice(&[u, v]);
            }
            idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        let n = pos.len() / 3;
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in pos.chunks_exact(3) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let joints: Vec<u8> = (0..n)
            .flat_map(|_| [slot, 0, 0, 0])
            .flat_map(u16::to_le_bytes)
            .collect();
        let weights = f32s(
            &(0..n)
                .flat_map(|_| [1.0, 0.0, 0.0, 0.0])
                .collect::<Vec<_>>(),
        );
        let idx_bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let mut acc =
            |view: usize, count: usize, ty: &str, ct: u32, extra: Option<(Vec<f32>, Vec<f32>)>| {
                let mut a =
                    json!({"bufferView": view, "count": count, "type": ty, "componentType": ct});
                if let Some((lo, hi)) = extra {
                    a["min"] = json!(lo);
                    a["max"] = json!(hi);
                }
                accessors.push(a);
                accessors.len() - 1
            };
        let p = acc(
            push(&mut bin, &f32s(&pos), Some(34962)),
            n,
            "VEC3",
            5126,
            Some((lo.to_vec(), hi.to_vec())),
        );
        let nn = acc(
            push(&mut bin, &f32s(&nrm), Some(34962)),
            n,
            "VEC3",
            5126,
            None,
        );
        let t = acc(
            push(&mut bin, &f32s(&uv), Some(34962)),
            n,
            "VEC2",
            5126,
            None,
        );
        let j = acc(push(&mut bin, &joints, Some(34962)), n, "VEC4", 5123, None);
        let w = acc(push(&mut bin, &weights, Some(34962)), n, "VEC4", 5126, None);
        let i = acc(
            push(&mut bin, &idx_bytes, Some(34963)),
            idx.len(),
            "SCALAR",
            5123,
            None,
        );
        let mesh_name = ["torso", "sign"][material];
        meshes.push(json!({"name": mesh_name, "primitives": [{
            "attributes": {"POSITION": p, "NORMAL": nn, "TEXCOORD_0": t, "JOINTS_0": j, "WEIGHTS_0": w},
            "indices": i, "material": material}]}));
    }
    let ibm: Vec<f32> = s
        .joint_from_mesh()
        .iter()
        .flat_map(Mat4::to_cols_array)
        .collect();
    let ibm_view = push(&mut bin, &f32s(&ibm), None);
    accessors.push(json!({"bufferView": ibm_view, "count": s.skin_joints().len(), "type": "MAT4", "componentType": 5126}));
    let ibm_acc = accessors.len() - 1;
    let checker_mime = if checker.starts_with(&[0xFF, 0xD8]) {
        "image/jpeg"
    } else {
        "image/png"
    };
    let checker_ext = if checker_mime == "image/jpeg" {
        "jpg"
    } else {
        "png"
    };
    let sign = sign_png();
    let mut images = Vec::new();
    for (img_name, bytes, mime, file) in [
        (
            "checker",
            checker.to_vec(),
            checker_mime,
            format!("checker.{checker_ext}"),
        ),
        ("sign", sign, "image/png", "sign.png".to_string()),
    ] {
        images.push(match store {
            Store::Glb => {
                let v = push(&mut bin, &bytes, None);
                json!({"name": img_name, "bufferView": v, "mimeType": mime})
            }
            Store::DataUri => {
                use base64::Engine as _;
                let b = base64::engine::general_purpose::STANDARD.encode(&bytes);
                json!({"name": img_name, "uri": format!("data:{mime};base64,{b}")})
            }
            Store::Files => {
                std::fs::write(dir.join(&file), &bytes).expect("image file");
                json!({"name": img_name, "uri": file})
            }
        });
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let mut nodes: Vec<serde_json::Value> = s
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let mut n = json!({"name": j.name, "translation": j.rest.translation.to_array(),
                "rotation": j.rest.rotation.to_array()});
            let children = s.children(i);
            if !children.is_empty() {
                n["children"] = json!(children);
            }
            n
        })
        .collect();
    let roots: Vec<usize> = (0..s.len()).filter(|&i| s.parent(i).is_none()).collect();
    let mut scene = roots.clone();
    for m in 0..2 {
        scene.push(nodes.len());
        let node_name = ["torso", "sign"][m];
        nodes.push(json!({"name": node_name, "mesh": m, "skin": 0}));
    }
    let nearest = json!({"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071});
    let mut root = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": scene}],
        "nodes": nodes,
        "skins": [{"joints": s.skin_joints(), "inverseBindMatrices": ibm_acc}],
        "meshes": meshes,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
        "samplers": [nearest],
        "images": images,
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
        "materials": [
            {"name": "checker", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}},
            {"name": "sign", "alphaMode": "MASK", "alphaCutoff": 0.5, "doubleSided": true,
             "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}, "metallicFactor": 0.0}},
        ],
    });
    let path = dir.join(name);
    if store == Store::Glb {
        std::fs::write(&path, rig_common::glb(&root, &bin)).expect("write glb");
    } else {
        use base64::Engine as _;
        let b = base64::engine::general_purpose::STANDARD.encode(&bin);
        root["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{b}"));
        std::fs::write(&path, serde_json::to_vec_pretty(&root).expect("json")).expect("write gltf");
    }
    path
}

/// A take of a left hand moving 16 cm to the side over 2 s, imported from a log into `dir`.
fn small_take(dir: &Path) -> PathBuf {
    let log = dir.join("lh.log");
    let lines: String = (0..40)
        .map(|i| format!("0.05, {}, 1.1, 0.25, 0, 0, 0\n", 0.3 + 0.004 * i as f64))
        .collect();
    std::fs::write(&log, lines).expect("log");
    let take = dir.join("t.take.json");
    let o = bin()
        .args(["take", "import-log", "--effector", "left_hand"])
        .arg(&log)
        .arg("--out")
        .arg(&take)
        .output()
        .expect("run airpuppet take import-log");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    take
}

/// `airpuppet take export TAKE --format gltf --rig RIG --out OUT`, which must succeed.
fn export_take(take: &Path, rig: &Path, out: &Path) {
    let o = bin()
        .args(["take", "export"])
        .arg(take)
        .args(["--format", "gltf", "--rig"])
        .arg(rig)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run airpuppet take export");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `airpuppet render --rig RIG --size SIZE --out OUT`.
fn render_with(rig: &Path, size: &str, out: &Path) -> std::process::Output {
    bin()
        .arg("render")
        .arg("--rig")
        .arg(rig)
        .args(["--size", size, "--out"])
        .arg(out)
        .output()
        .expect("run airpuppet render")
}

/// Rewrites the JSON of the `.gltf` at `path` with `edit`.
fn edit_gltf(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).expect("read")).expect("json");
    edit(&mut v);
    std::fs::write(path, serde_json::to_vec(&v).expect("json")).expect("write");
}

/// The textured figure in a `.gltf` with its images as `data:` URIs, as `edit` changes it.
fn edited_figure(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let path = write_figure(
        dir,
        "t.gltf",
        &png_bytes(64, 64, &checker_rgba()),
        Store::DataUri,
    );
    edit_gltf(&path, edit);
    path
}

fn headless() -> Headless {
    render_common::headless(W, H)
}

/// The camera of the figure tests: straight in front of the torso.
fn camera() -> OrbitCamera {
    let mut c = OrbitCamera::from_degrees(0.0, 0.0, 1.6);
    c.target = Vec3::new(0.25, 1.25, 0.0);
    c
}

/// `posing`'s character at rest, alone (no grid, cubes or paths), in a fresh renderer.
fn draw(posing: &mut dyn Posing, camera: OrbitCamera) -> RgbaImage {
    let mut h = headless();
    let meshes = upload_character(&mut h.renderer, posing).expect("upload");
    let (skinning, _) = posing.pose(&EffectorTargets::default());
    let input = FrameInput {
        character: Some(CharacterPose {
            meshes: &meshes,
            skinning: &skinning,
            world_from_model: Mat4::IDENTITY,
        }),
        ..FrameInput::empty(camera)
    };
    let img = h.render(&input).expect("render");
    let log = h.instance.validation_log();
    assert_eq!(log.count(), 0, "validation messages: {:#?}", log.messages());
    img
}

/// The pixel where `p` projects.
fn pixel_at(img: &RgbaImage, cam: &OrbitCamera, p: Vec3) -> [u8; 4] {
    let px = cam
        .world_to_pixel(p, img.width, img.height)
        .expect("in front");
    img.pixel(px.x as i64, px.y as i64).expect("inside")
}

/// The hue of `c` is that of `want` (its strongest and weakest channels the same, clearly).
fn same_hue(c: [u8; 4], want: [u8; 3]) -> bool {
    let order = |v: [i32; 3]| {
        let mut i = [0usize, 1, 2];
        i.sort_by_key(|&k| v[k]);
        i
    };
    let got = [c[0] as i32, c[1] as i32, c[2] as i32];
    let w = [want[0] as i32, want[1] as i32, want[2] as i32];
    let (go, wo) = (order(got), order(w));
    go[2] == wo[2] && go[0] == wo[0] && got[go[2]] - got[go[0]] > 40
}

/// The front face's point at texture coordinates (u, v).
fn torso_front(u: f32, v: f32) -> Vec3 {
    let (c, h) = TORSO;
    c + Vec3::new(-h.x + 2.0 * h.x * u, h.y - 2.0 * h.y * v, h.z)
}

fn check_figure(img: &RgbaImage, what: &str) {
    let cam = camera();
    for (q, &(u, v)) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)]
        .iter()
        .enumerate()
    {
        let c = pixel_at(img, &cam, torso_front(u, v));
        assert!(
            same_hue(c, QUADRANTS[q]),
            "{what}: quadrant {q} at uv ({u}, {v}) is {c:?}, expected the hue of {:?}",
            QUADRANTS[q]
        );
    }
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as u8);
    let (c, h) = SIGN;
    let masked = pixel_at(img, &cam, c + Vec3::new(-h * 0.5, 0.0, 0.0));
    assert_eq!(
        [masked[0], masked[1], masked[2]],
        bg,
        "{what}: the masked half of the sign shows the background"
    );
    let kept = pixel_at(img, &cam, c + Vec3::new(h * 0.5, 0.0, 0.0));
    assert!(
        same_hue(kept, [230, 20, 220]),
        "{what}: the sign's opaque half is magenta, got {kept:?}"
    );
}

#[test]
fn the_checker_appears_where_the_uvs_put_it_and_the_mask_shows_the_background() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rgba = checker_rgba();
    let cases = [
        ("png.glb", png_bytes(64, 64, &rgba), Store::Glb),
        ("jpeg.glb", jpeg_bytes(64, 64, &rgba), Store::Glb),
        ("data.gltf", png_bytes(64, 64, &rgba), Store::DataUri),
        ("files.gltf", jpeg_bytes(64, 64, &rgba), Store::Files),
    ];
    for (name, checker, store) in cases {
        let sub = dir.path().join(name.replace('.', "_"));
        std::fs::create_dir_all(&sub).expect("dir");
        let path = write_figure(&sub, name, &checker, store);
        let file = load_rig(&path, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(file.warnings.is_empty(), "{name}: {:?}", file.warnings);
        let a = file.rig.appearance();
        assert_eq!((a.materials.len(), a.images.len()), (2, 2), "{name}");
        let mut posing = RigPosing::new(file.rig);
        let img = draw(&mut posing, camera());
        check_figure(&img, name);
    }
}

/// Drawing through the material path (the built-in rig's own double-sided, untextured
/// materials) gives the pixels of drawing without any material, bit for bit.
#[test]
fn the_built_in_rig_draws_as_without_materials() {
    let rig = builtin_rig().expect("built-in rig").rig;
    assert_eq!(rig.appearance().materials.len(), 4);
    assert!(rig.appearance().materials.iter().all(|m| m.double_sided));
    let plain = rig
        .clone()
        .with_appearance(Appearance::default())
        .expect("no appearance");
    let mut cam = OrbitCamera::from_degrees(25.0, 10.0, 2.6);
    cam.target = Vec3::new(0.0, 1.0, 0.0);
    let with = draw(&mut RigPosing::new(rig), cam);
    let without = draw(&mut RigPosing::new(plain), cam);
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as u8);
    let drawn = with
        .pixels
        .chunks_exact(4)
        .filter(|p| p[..3] != bg[..])
        .count();
    assert!(drawn > 3000, "the rig is in view ({drawn} pixels)");
    assert!(with == without, "the built-in rig's pixels changed");
}

/// A missing image file is a warning; its material is drawn with the factor (white).
#[test]
fn a_missing_image_file_is_a_warning_and_draws_the_factor() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rgba = checker_rgba();
    let path = write_figure(
        dir.path(),
        "f.gltf",
        &png_bytes(64, 64, &rgba),
        Store::Files,
    );
    std::fs::remove_file(dir.path().join("checker.png")).expect("remove");
    let file = load_rig(&path, None).expect("loads with a warning");
    assert_eq!(file.warnings.len(), 1, "{:?}", file.warnings);
    assert!(
        file.warnings[0].contains("checker.png"),
        "{:?}",
        file.warnings
    );
    let img = draw(&mut RigPosing::new(file.rig), camera());
    let c = pixel_at(&img, &camera(), torso_front(0.25, 0.25));
    let spread = c[..3].iter().max().unwrap() - c[..3].iter().min().unwrap();
    assert!(
        spread < 12 && c[0] > 100,
        "grey-white factor colour, got {c:?}"
    );
    let out = dir.path().join("r.png");
    let o = render_with(&path, "64x64", &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("checker.png"),
        "{stderr}"
    );
    assert!(out.is_file());
}

/// Bad images and texture references are bad input: exit 2, one line naming the file and
/// the image, nothing written, no panic.
#[test]
fn bad_images_are_refused_with_exit_code_2() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rgba = checker_rgba();
    let png = png_bytes(64, 64, &rgba);
    let jpeg = jpeg_bytes(64, 64, &rgba);
    let wide = png_bytes(8193, 1, &vec![9; 8193 * 4]);
    for sub in ["a", "b", "c", "d", "e", "f"] {
        std::fs::create_dir_all(dir.path().join(sub)).expect("dir");
    }
    let figure = |sub: &str, name: &str, bytes: &[u8], store| {
        write_figure(&dir.path().join(sub), name, bytes, store)
    };
    let mut cases: Vec<(PathBuf, &str)> = vec![
        (
            figure("a", "truncated_png.glb", &png[..png.len() / 2], Store::Glb),
            "image 0",
        ),
        (
            figure(
                "b",
                "truncated_jpeg.glb",
                &jpeg[..jpeg.len() / 2],
                Store::Glb,
            ),
            "image 0",
        ),
        (figure("c", "wide.glb", &wide, Store::Glb), "8192"),
        (
            figure(
                "d",
                "garbage.gltf",
                b"\x89PNG\r\n\x1a\nnot really",
                Store::DataUri,
            ),
            "image 0",
        ),
    ];
    // A texture index out of range, and an image URI that leaves the model's folder.
    let ok = figure("e", "index.gltf", &png, Store::DataUri);
    edit_gltf(&ok, |v| {
        v["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = json!(7)
    });
    cases.push((ok, "baseColorTexture"));
    let esc = figure("f", "escape.gltf", &png, Store::Files);
    edit_gltf(&esc, |v| v["images"][0]["uri"] = json!("../a/checker.png"));
    cases.push((esc, "image 0"));
    for (path, names) in cases {
        let out = dir.path().join("out.png");
        let o = render_with(&path, "32x32", &out);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        assert_eq!(o.status.code(), Some(2), "{file}: {stderr}");
        assert_eq!(
            stderr.trim().lines().count(),
            1,
            "{file}: one line: {stderr}"
        );
        assert!(
            stderr.contains(&file) && stderr.contains(names),
            "{file}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{file}: {stderr}");
        assert!(!out.exists(), "{file}: nothing written");
    }
}

/// The image in the exported GLB is the source's, byte for byte, and decodes to its pixels;
/// the exported character reloads with its materials, UVs and textures, passes the Khronos
/// validator with no error and no warning, and `take import-gltf` reads the same effector
/// motion back as from the same export without materials.
#[test]
fn textured_exports_keep_their_materials_images_and_motion() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rgba = checker_rgba();
    let jpeg = jpeg_bytes(64, 64, &rgba);
    let figure = write_figure(dir.path(), "figure.glb", &jpeg, Store::Glb);
    let take = small_take(dir.path());
    let export = |rig: &Path, out: &Path| export_take(&take, rig, out);
    let glb = dir.path().join("out.glb");
    export(&figure, &glb);
    let (doc, buffers, _) = gltf::import(&glb).expect("the export opens with the gltf crate");
    let images: Vec<_> = doc.images().collect();
    assert_eq!(images.len(), 2);
    let gltf::image::Source::View { view, mime_type } = images[0].source() else {
        panic!("images are embedded in the GLB");
    };
    assert_eq!(mime_type, "image/jpeg");
    let bytes = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
    assert_eq!(bytes, &jpeg[..], "the source image, unchanged");
    let decoded = image::load_from_memory(bytes)
        .expect("decodes")
        .into_rgba8();
    let source = image::load_from_memory(&jpeg)
        .expect("decodes")
        .into_rgba8();
    assert_eq!(decoded.as_raw(), source.as_raw());
    let m = doc.materials().next().expect("material");
    assert!(m.pbr_metallic_roughness().base_color_texture().is_some());
    let sign = doc.materials().nth(1).expect("sign material");
    assert_eq!(sign.alpha_mode(), gltf::material::AlphaMode::Mask);
    assert_eq!(sign.alpha_cutoff(), Some(0.5));
    assert!(sign.double_sided());
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    assert!(prim.get(&gltf::Semantic::TexCoords(0)).is_some());

    let back = load_rig(&glb, None).expect("the export loads as a rig");
    let src = load_rig(&figure, None).expect("figure");
    assert_eq!(back.rig.appearance().images, src.rig.appearance().images);
    assert_eq!(
        back.rig.appearance().meshes[0].uvs,
        src.rig.appearance().meshes[0].uvs
    );
    let img = draw(&mut RigPosing::new(back.rig), camera());
    check_figure(&img, "exported GLB");

    // `.gltf`: the images are files beside it.
    let text = dir.path().join("text.gltf");
    export(&figure, &text);
    let beside: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with("text_"))
        .collect();
    assert_eq!(beside.len(), 2, "{beside:?}");
    assert_eq!(std::fs::read(dir.path().join("text_0.jpg")).unwrap(), jpeg);
    let back = load_rig(&text, None).expect("the .gltf export loads");
    assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    check_figure(
        &draw(&mut RigPosing::new(back.rig), camera()),
        "exported .gltf",
    );

    // The motion read back does not depend on the materials.
    let mut bare: serde_json::Value = {
        let g = gltf::Gltf::open(&figure).unwrap();
        serde_json::to_value(g.document.into_json()).unwrap()
    };
    for k in ["images", "textures", "samplers", "materials"] {
        bare.as_object_mut().unwrap().remove(k);
    }
    for m in bare["meshes"].as_array_mut().unwrap() {
        m["primitives"][0]
            .as_object_mut()
            .unwrap()
            .remove("material");
    }
    let g = gltf::Gltf::open(&figure).unwrap();
    let blob = g.blob.clone().unwrap();
    use base64::Engine as _;
    bare["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&blob)
    ));
    let bare_path = dir.path().join("bare.gltf");
    std::fs::write(&bare_path, serde_json::to_vec(&bare).unwrap()).unwrap();
    let bare_glb = dir.path().join("bare_out.glb");
    export(&bare_path, &bare_glb);
    let import = |f: &Path, out: &Path| {
        let o = bin()
            .args(["take", "import-gltf"])
            .arg(f)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut take: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        // The body a take remembers is named after the file it was read from.
        take["rig"].as_object_mut().unwrap().remove("name");
        take
    };
    assert_eq!(
        import(&glb, &dir.path().join("a.take.json")),
        import(&bare_glb, &dir.path().join("b.take.json")),
        "textures change nothing in the motion read back"
    );

    // The Khronos validator, when installed (`make deps-test`).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let validator = root.join("target/npm/node_modules/gltf-validator");
    let node_ok = Command::new("node").arg("--version").output().is_ok();
    if !node_ok || !validator.join("package.json").exists() {
        println!(
            "notice: {} is not installed (make deps-test): validator check skipped",
            validator.display()
        );
        return;
    }
    for f in [&glb, &text] {
        let o = Command::new("node")
            .arg(root.join("tests/support/validate_gltf.js"))
            .arg(&validator)
            .arg(f)
            .output()
            .expect("run node");
        let report = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(
            o.status.success(),
            "{}: {report} {}",
            f.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value =
            serde_json::from_str(report.trim()).unwrap_or_else(|e| panic!("{e}: {report}"));
        assert_eq!(v["numErrors"], 0, "{}: {report}", f.display());
        assert_eq!(v["numWarnings"], 0, "{}: {report}", f.display());
    }
}

/// Saturation of an sRGB pixel: (max - min) / max.
fn saturation(p: &[u8]) -> f32 {
    let max = *p[..3].iter().max().unwrap_or(&0) as f32;
    let min = *p[..3].iter().min().unwrap_or(&0) as f32;
    if max < 1.0 {
        0.0
    } else {
        (max - min) / max
    }
}

/// The shared KayKit knight is textured: drawn with its texture, the character's pixels are
/// far more colourful than drawn with its factors alone (which are white).
#[test]
fn shared_textured_models_render_with_their_texture_colours() {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/testdata/models"
    ));
    let path = dir.join("KayKit_Knight.glb");
    if !path.is_file() {
        println!(
            "notice: {} is absent: textured third-party model test skipped",
            path.display()
        );
        return;
    }
    let file = load_rig(&path, None).expect("knight loads");
    let a = file.rig.appearance();
    assert!(!a.images.is_empty(), "the knight has a texture");
    let source_sat = {
        let im = &a.images[0];
        let px = im
            .rgba
            .chunks_exact(4)
            .filter(|p| saturation(p) > 0.25)
            .count();
        px as f32 / (im.width * im.height) as f32
    };
    let mut cam = OrbitCamera::from_degrees(20.0, 5.0, 2.6);
    cam.target = Vec3::new(0.0, file.rig.height() * 0.55, 0.0);
    let plain = file
        .rig
        .clone()
        .with_appearance(Appearance::default())
        .expect("plain");
    let textured = draw(&mut RigPosing::new(file.rig), cam);
    let untextured = draw(&mut RigPosing::new(plain), cam);
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as u8);
    let colourful = |img: &RgbaImage| {
        let body: Vec<&[u8]> = img
            .pixels
            .chunks_exact(4)
            .filter(|p| p[..3] != bg[..])
            .collect();
        let n = body.iter().filter(|p| saturation(p) > 0.25).count();
        (n as f32 / body.len().max(1) as f32, body.len())
    };
    let (with, drawn) = colourful(&textured);
    let (without, _) = colourful(&untextured);
    assert!(drawn > 4000, "the knight is in view ({drawn} pixels)");
    assert!(
        with > 0.15 && with > 4.0 * without.max(0.01),
        "{:.0}% colourful pixels with the texture, {:.0}% without (texture: {:.0}%)",
        with * 100.0,
        without * 100.0,
        source_sat * 100.0
    );
}

/// `KHR_texture_transform` moves the texture (an offset of half a texture across shows the
/// right-hand quadrants on the left) and `KHR_materials_unlit` draws the texture's colours
/// without lighting, as they are in the image.
#[test]
fn texture_transform_and_unlit_are_applied() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = edited_figure(dir.path(), |v| {
        v["materials"][0]["extensions"] = json!({"KHR_materials_unlit": {}});
        v["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
            json!({"KHR_texture_transform": {"offset": [0.5, 0.0]}});
        v["extensionsUsed"] = json!(["KHR_materials_unlit", "KHR_texture_transform"]);
    });
    let file = load_rig(&path, None).expect("loads");
    let m = &file.rig.appearance().materials[0];
    assert!(m.unlit);
    assert_eq!(
        m.base_texture.expect("texture").transform.offset,
        glam::Vec2::new(0.5, 0.0)
    );
    let img = draw(&mut RigPosing::new(file.rig), camera());
    let cam = camera();
    // Left half of the face reads u + 0.5: the right-hand quadrants; clamped beyond 1.
    for (uv, q) in [((0.25, 0.25), 1), ((0.25, 0.75), 3)] {
        let c = pixel_at(&img, &cam, torso_front(uv.0, uv.1));
        let want = QUADRANTS[q];
        for k in 0..3 {
            assert!(
                (c[k] as i32 - want[k] as i32).abs() <= 2,
                "uv {uv:?}: {c:?}, unlit texel {want:?}"
            );
        }
    }
}

/// The editor opens a rig whose texture is missing: it says so on its status line (which is
/// also written to stderr) and keeps running; the side panel's summary counts its joints and
/// materials.
#[test]
fn the_editor_warns_of_a_missing_texture_and_names_the_rig() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_figure(
        dir.path(),
        "figure.gltf",
        &png_bytes(64, 64, &checker_rgba()),
        Store::Files,
    );
    std::fs::remove_file(dir.path().join("checker.png")).expect("remove");
    let summary = load_rig(&path, None).expect("loads").summary();
    assert_eq!(summary.name, "figure");
    assert_eq!(summary.materials, 2);
    assert_eq!(summary.joints, builtin_rig().unwrap().rig.skeleton().len());
    assert_eq!(summary.warnings.len(), 1);
    let Some(display) = std::env::var_os("DISPLAY").filter(|d| !d.is_empty()) else {
        println!("notice: no DISPLAY (run under xvfb-run): editor part skipped");
        return;
    };
    let shot = dir.path().join("shot.png");
    let o = bin()
        .args(["edit", "--rig"])
        .arg(&path)
        .args(["--exit-after", "1.5", "--screenshot"])
        .arg(&shot)
        .env("DISPLAY", display)
        .env("AIRPUPPET_VALIDATION", "1")
        .env("XDG_STATE_HOME", dir.path())
        .output()
        .expect("run the editor");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("airpuppet: warning: image 0 (\"checker.png\") not found"),
        "{stderr}"
    );
    assert!(shot.is_file(), "the editor drew frames");
}

/// Every material property read survives an export and a new import unchanged: factor,
/// texture with its sampler and transform, alpha mode and cutoff, sidedness, unlit; and the
/// images, UVs and vertex colours.
#[test]
fn materials_survive_an_export_and_a_new_import() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = edited_figure(dir.path(), |v| {
        v["materials"][0]["extensions"] = json!({"KHR_materials_unlit": {}});
        v["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = json!([0.9, 0.8, 0.7, 1.0]);
        v["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = json!({
            "KHR_texture_transform": {"offset": [0.25, 0.5], "rotation": 0.3, "scale": [2.0, 0.5]}
        });
        v["materials"][1]["alphaMode"] = json!("BLEND");
        v["materials"][1]
            .as_object_mut()
            .unwrap()
            .remove("alphaCutoff");
        v["samplers"][0] =
            json!({"magFilter": 9729, "minFilter": 9986, "wrapS": 33648, "wrapT": 10497});
        v["extensionsUsed"] = json!(["KHR_materials_unlit", "KHR_texture_transform"]);
    });
    let source = load_rig(&path, None).expect("source loads");

    let take = small_take(dir.path());
    for out in ["e.glb", "e.gltf"] {
        let out = dir.path().join(out);
        export_take(&take, &path, &out);
        let back = load_rig(&out, None).expect("export loads");
        let (a, b) = (source.rig.appearance(), back.rig.appearance());
        assert_eq!(a.materials, b.materials, "{}", out.display());
        assert_eq!(a.images.len(), b.images.len());
        for (x, y) in a.images.iter().zip(&b.images) {
            assert_eq!((x.width, x.height, x.format), (y.width, y.height, y.format));
            assert_eq!(x.rgba, y.rgba);
            assert_eq!(x.encoded, y.encoded);
        }
        assert_eq!(a.meshes, b.meshes, "{}", out.display());
    }
}
