//! Rigs written by the tests: a glTF file (the built-in humanoid or a shared model) edited as
//! JSON — names stripped or renamed, joints moved or turned, stood along another axis, in other
//! units, with other proportions — and written back as a GLB. Joint world transforms are edited
//! directly; local transforms and inverse bind matrices are rebuilt from them.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{Mat4, Quat, Vec3};
use serde_json::{json, Value};

/// A GLB file of the document `json` and the binary chunk `bin` (the JSON chunk padded with
/// spaces to 4 bytes; `bin` as given).
pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).expect("json");
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

/// A glTF document and its one binary buffer.
pub struct Gltf {
    pub json: Value,
    pub bin: Vec<u8>,
}

impl Gltf {
    /// Reads a GLB, or glTF JSON whose buffer is a base64 `data:` URI.
    pub fn parse(bytes: &[u8]) -> Gltf {
        if bytes.starts_with(b"glTF") {
            let u32_at =
                |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
            let json_len = u32_at(12);
            let json = serde_json::from_slice(&bytes[20..20 + json_len]).expect("GLB JSON");
            let bin_at = 20 + json_len;
            let bin = if bin_at + 8 <= bytes.len() {
                let n = u32_at(bin_at);
                bytes[bin_at + 8..bin_at + 8 + n].to_vec()
            } else {
                Vec::new()
            };
            return Gltf { json, bin };
        }
        let mut json: Value = serde_json::from_slice(bytes).expect("glTF JSON");
        let uri = json["buffers"][0]["uri"].as_str().unwrap_or("").to_string();
        let payload = uri.split_once(',').map(|(_, p)| p).unwrap_or("");
        use base64::Engine;
        let bin = base64::engine::general_purpose::STANDARD
            .decode(payload)
            .expect("a base64 data URI buffer");
        json["buffers"][0]
            .as_object_mut()
            .expect("buffer")
            .remove("uri");
        Gltf { json, bin }
    }

    pub fn builtin() -> Gltf {
        Gltf::parse(airpuppet::io::gltf_rig::BUILTIN_RIG_GLB)
    }

    pub fn open(path: &Path) -> Gltf {
        Gltf::parse(&std::fs::read(path).expect("model readable"))
    }

    /// The file as GLB bytes.
    pub fn to_glb(&self) -> Vec<u8> {
        let mut json = self.json.clone();
        let mut bin = self.bin.clone();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        json["buffers"][0]["byteLength"] = json!(bin.len());
        glb(&json, &bin)
    }

    /// Writes `DIR/NAME.glb` and gives its path.
    pub fn write(&self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(format!("{name}.glb"));
        std::fs::write(&path, self.to_glb()).expect("writable");
        path
    }

    fn nodes(&self) -> &Vec<Value> {
        self.json["nodes"].as_array().expect("nodes")
    }

    /// The joints of the skin with the most joints (node indices, in skin order).
    pub fn joints(&self) -> Vec<usize> {
        let skin = self.skin_index();
        self.json["skins"][skin]["joints"]
            .as_array()
            .expect("joints")
            .iter()
            .map(|j| j.as_u64().unwrap() as usize)
            .collect()
    }

    fn skin_index(&self) -> usize {
        let skins = self.json["skins"].as_array().expect("skins");
        (0..skins.len())
            .max_by_key(|&i| {
                (
                    skins[i]["joints"].as_array().map_or(0, Vec::len),
                    usize::MAX - i,
                )
            })
            .expect("a skin")
    }

    /// The node named `name`.
    pub fn node(&self, name: &str) -> usize {
        self.nodes()
            .iter()
            .position(|n| n["name"] == name)
            .unwrap_or_else(|| panic!("no node {name}"))
    }

    /// Removes every node's name.
    pub fn strip_names(&mut self) {
        for n in self.json["nodes"].as_array_mut().unwrap() {
            n.as_object_mut().unwrap().remove("name");
        }
    }

    /// Renames every node: `name(node index)`.
    pub fn rename(&mut self, name: impl Fn(usize) -> String) {
        for (i, n) in self.json["nodes"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .enumerate()
        {
            n["name"] = json!(name(i));
        }
    }

    pub fn parents(&self) -> Vec<Option<usize>> {
        let mut p = vec![None; self.nodes().len()];
        for (i, n) in self.nodes().iter().enumerate() {
            for c in n["children"].as_array().into_iter().flatten() {
                p[c.as_u64().unwrap() as usize] = Some(i);
            }
        }
        p
    }

    fn local(&self, i: usize) -> Mat4 {
        let n = &self.nodes()[i];
        if let Some(m) = n["matrix"].as_array() {
            let v: Vec<f32> = m.iter().map(|x| x.as_f64().unwrap() as f32).collect();
            return Mat4::from_cols_slice(&v);
        }
        let v3 = |k: &str, d: Vec3| {
            n[k].as_array()
                .map_or(d, |a| Vec3::new(f(&a[0]), f(&a[1]), f(&a[2])))
        };
        let r = n["rotation"].as_array().map_or(Quat::IDENTITY, |a| {
            Quat::from_xyzw(f(&a[0]), f(&a[1]), f(&a[2]), f(&a[3]))
        });
        Mat4::from_scale_rotation_translation(
            v3("scale", Vec3::ONE),
            r,
            v3("translation", Vec3::ZERO),
        )
    }

    /// World transform of every node.
    pub fn world(&self) -> Vec<Mat4> {
        let parents = self.parents();
        let mut w: Vec<Option<Mat4>> = vec![None; parents.len()];
        fn get(g: &Gltf, parents: &[Option<usize>], w: &mut Vec<Option<Mat4>>, i: usize) -> Mat4 {
            if let Some(m) = w[i] {
                return m;
            }
            let above = parents[i].map_or(Mat4::IDENTITY, |p| get(g, parents, w, p));
            let m = above * g.local(i);
            w[i] = Some(m);
            m
        }
        (0..parents.len())
            .map(|i| get(self, &parents, &mut w, i))
            .collect()
    }

    /// Gives the nodes new world transforms (`world`, one per node) by rewriting every node's
    /// local TRS, and rebuilds the inverse bind matrices so that at rest the mesh lies at
    /// `mesh(joint node) * (where it lay before)`: `Mat4::IDENTITY` keeps the mesh in place,
    /// `new_world * old_world⁻¹` makes it follow its joint.
    pub fn set_world(&mut self, world: &[Mat4], mesh: impl Fn(usize) -> Mat4) {
        let old = self.world();
        let parents = self.parents();
        let ibm = self.inverse_binds();
        for i in 0..world.len() {
            let local = match parents[i] {
                Some(p) => world[p].inverse() * world[i],
                None => world[i],
            };
            let (s, r, t) = local.to_scale_rotation_translation();
            let n = self.json["nodes"][i].as_object_mut().unwrap();
            n.remove("matrix");
            n.insert("translation".into(), json!([t.x, t.y, t.z]));
            n.insert("rotation".into(), json!([r.x, r.y, r.z, r.w]));
            n.insert("scale".into(), json!([s.x, s.y, s.z]));
        }
        let joints = self.joints();
        let new_ibm: Vec<Mat4> = joints
            .iter()
            .zip(&ibm)
            .map(|(&j, b)| world[j].inverse() * mesh(j) * old[j] * *b)
            .collect();
        self.set_inverse_binds(&new_ibm);
    }

    fn inverse_binds(&self) -> Vec<Mat4> {
        let skin = &self.json["skins"][self.skin_index()];
        let n = self.joints().len();
        let Some(a) = skin["inverseBindMatrices"].as_u64() else {
            return vec![Mat4::IDENTITY; n];
        };
        let acc = &self.json["accessors"][a as usize];
        let view = &self.json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        (0..n)
            .map(|k| {
                let at = start + 64 * k;
                let v: Vec<f32> = self.bin[at..at + 64]
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                    .collect();
                Mat4::from_cols_slice(&v)
            })
            .collect()
    }

    fn set_inverse_binds(&mut self, m: &[Mat4]) {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        for x in m {
            for v in x.to_cols_array() {
                self.bin.extend_from_slice(&v.to_le_bytes());
            }
        }
        let views = self.json["bufferViews"].as_array_mut().unwrap();
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": 64 * m.len()}));
        let view = views.len() - 1;
        let accessors = self.json["accessors"].as_array_mut().unwrap();
        accessors.push(
            json!({"bufferView": view, "componentType": 5126, "count": m.len(), "type": "MAT4"}),
        );
        let acc = accessors.len() - 1;
        let skin = self.skin_index();
        self.json["skins"][skin]["inverseBindMatrices"] = json!(acc);
    }

    /// Every node's world transform mapped by `f(node, old world)`.
    pub fn map_world(&mut self, f: impl Fn(usize, Mat4) -> Mat4, mesh_follows: bool) {
        let old = self.world();
        let new: Vec<Mat4> = old.iter().enumerate().map(|(i, w)| f(i, *w)).collect();
        let follow = |j: usize| new[j] * old[j].inverse();
        if mesh_follows {
            self.set_world(&new, follow);
        } else {
            self.set_world(&new, |_| Mat4::IDENTITY);
        }
    }

    /// Other proportions: every node's offset from its parent times `stretch(node)`, frames
    /// unchanged, then everything moved by `lift`; the mesh follows its joints.
    pub fn reshape(&mut self, stretch: impl Fn(usize) -> f32, lift: Vec3) {
        let old = self.world();
        let parents = self.parents();
        let mut order: Vec<usize> = (0..old.len()).collect();
        let depth = |mut i: usize| {
            let mut d = 0;
            while let Some(p) = parents[i] {
                d += 1;
                i = p;
            }
            d
        };
        order.sort_by_key(|&i| depth(i));
        let mut new = old.clone();
        for i in order {
            let at = match parents[i] {
                Some(p) => {
                    new[p].w_axis.truncate()
                        + (old[i].w_axis.truncate() - old[p].w_axis.truncate()) * stretch(i)
                }
                None => old[i].w_axis.truncate(),
            };
            new[i].w_axis = at.extend(1.0);
        }
        for m in &mut new {
            m.w_axis = (m.w_axis.truncate() + lift).extend(1.0);
        }
        let follow: Vec<Mat4> = new
            .iter()
            .zip(&old)
            .map(|(n, o)| *n * o.inverse())
            .collect();
        self.set_world(&new, |j| follow[j]);
    }

    /// Every node's world transform scaled by `k` about `centre`, frames without scale; the
    /// mesh scales with it.
    pub fn scale_about(&mut self, k: f32, centre: Vec3) {
        let about = Mat4::from_translation(centre)
            * Mat4::from_scale(Vec3::splat(k))
            * Mat4::from_translation(-centre);
        let unscale = Mat4::from_scale(Vec3::splat(1.0 / k));
        let new: Vec<Mat4> = self.world().iter().map(|w| about * *w * unscale).collect();
        self.set_world(&new, |_| about);
    }

    /// Nodes below (and including) `top`.
    pub fn subtree(&self, top: usize) -> Vec<usize> {
        let parents = self.parents();
        (0..parents.len())
            .filter(|&i| {
                let mut j = Some(i);
                while let Some(k) = j {
                    if k == top {
                        return true;
                    }
                    j = parents[k];
                }
                false
            })
            .collect()
    }

    /// The file as it would be written by a Z-up tool in `units` per metre, with no root node
    /// to correct it: every joint in those units, stood along +Z, frames without scale; the mesh
    /// goes with it.
    pub fn stand_along_z(&mut self, units: f32) {
        let convert = Mat4::from_quat(Quat::from_rotation_x(90f32.to_radians()))
            * Mat4::from_scale(Vec3::splat(units));
        let unscale = Mat4::from_scale(Vec3::splat(1.0 / units));
        let old = self.world();
        let parents = self.parents();
        let joints = self.joints();
        // Plain root nodes stay as they are: the joints themselves carry the Z-up frame.
        let new: Vec<Mat4> = old
            .iter()
            .enumerate()
            .map(|(i, w)| {
                if parents[i].is_none() && !joints.contains(&i) {
                    *w
                } else {
                    convert * *w * unscale
                }
            })
            .collect();
        self.set_world(&new, |_| convert);
    }

    /// Wraps the scene's root nodes in one new root node with this local matrix.
    pub fn add_root(&mut self, matrix: Mat4, name: &str) {
        let parents = self.parents();
        let roots: Vec<usize> = (0..parents.len())
            .filter(|&i| parents[i].is_none())
            .collect();
        let nodes = self.json["nodes"].as_array_mut().unwrap();
        nodes.push(json!({"name": name, "children": roots, "matrix": matrix.to_cols_array()}));
        let root = nodes.len() - 1;
        for s in self.json["scenes"].as_array_mut().into_iter().flatten() {
            s["nodes"] = json!([root]);
        }
    }
}

fn f(v: &Value) -> f32 {
    v.as_f64().unwrap() as f32
}

/// Runs the real binary from the crate root.
pub fn airpuppet(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_airpuppet"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The shared third-party models' folder, or `None` (with a notice) when it is absent.
pub fn models() -> Option<PathBuf> {
    let p = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/testdata/models"
    ));
    if p.is_dir() {
        Some(p)
    } else {
        println!("skipping: ../shared/testdata not present");
        None
    }
}
