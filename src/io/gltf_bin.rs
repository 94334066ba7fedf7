//! The binary side of the glTF files this project writes (the built-in rig, exports): one
//! buffer of 4-byte aligned views, little-endian float packing and the GLB container.
//! Owns no glTF semantics beyond buffers; must not touch files.

use std::io;

use gltf_json as json;
use json::validation::{Checked, USize64};

/// The one binary buffer of a file and its views.
#[derive(Debug, Default)]
pub(crate) struct Bin {
    pub data: Vec<u8>,
    pub views: Vec<json::buffer::View>,
}

impl Bin {
    /// Appends `bytes` as a new view (4-byte aligned) and returns its index.
    pub fn push(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        self.views.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        });
        json::Index::new(self.views.len() as u32 - 1)
    }

    /// Declares the buffer and its views in `root` (padded to 4 bytes, no URI: the GLB chunk)
    /// and gives back the bytes.
    pub fn into_root(mut self, root: &mut json::Root) -> Vec<u8> {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
        root.buffers.push(json::Buffer {
            byte_length: USize64(self.data.len() as u64),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        root.buffer_views = self.views;
        self.data
    }
}

/// Little-endian bytes of `v`.
pub(crate) fn f32_bytes(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// GLB container: 12-byte header, JSON chunk, BIN chunk (both already 4-byte aligned).
pub(crate) fn glb(json_chunk: &[u8], bin_chunk: &[u8]) -> io::Result<Vec<u8>> {
    let total = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
    let len = |x: usize| {
        u32::try_from(x).map_err(|_| io::Error::other("the file is over 4 GiB, too large for GLB"))
    };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&len(total)?.to_le_bytes());
    out.extend_from_slice(&len(json_chunk.len())?.to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json_chunk);
    out.extend_from_slice(&len(bin_chunk.len())?.to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin_chunk);
    Ok(out)
}
