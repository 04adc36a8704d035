//! The GLB container: a JSON chunk and one binary chunk, with a builder for the binary buffer.

use serde_json::{Value, json};

/// The binary chunk being built and the buffer views into it (all in buffer 0).
#[derive(Default)]
pub struct BinBuilder {
    /// The bytes so far.
    pub bytes: Vec<u8>,
    /// The buffer views, as glTF JSON.
    pub views: Vec<Value>,
}

impl BinBuilder {
    /// Appends `data` (aligned to 4 bytes) as a new buffer view, returning its index.
    pub fn push(&mut self, data: &[u8], target: Option<u32>) -> usize {
        self.align(4);
        let mut view =
            json!({ "buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len() });
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.bytes.extend_from_slice(data);
        self.views.push(view);
        self.views.len() - 1
    }

    /// Pads with zeros to a multiple of `n` bytes.
    pub fn align(&mut self, n: usize) {
        while !self.bytes.len().is_multiple_of(n) {
            self.bytes.push(0);
        }
    }
}

/// Little-endian bytes of float vectors.
pub fn floats<const N: usize>(v: &[[f32; N]]) -> Vec<u8> {
    v.iter()
        .flat_map(|a| a.iter().flat_map(|f| f.to_le_bytes()))
        .collect()
}

pub use crate::engine::import::glb_container::container;
