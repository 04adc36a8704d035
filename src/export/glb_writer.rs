//! What the parts of `model.glb` write through: the source JSON being edited, the binary chunk
//! being gathered and the export's encoded PNGs, with the JSON helpers they share.

use serde_json::{Value, json};

use super::encode;
use super::glb_binary::BinBuilder;

pub(super) use gltf::json::buffer::{ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER};
/// `componentType` FLOAT as the JSON holds it.
pub(super) const FLOAT: u64 = gltf::json::accessor::FLOAT as u64;

/// The model's JSON and binary chunk as they are being written.
pub(super) struct Writer<'a> {
    pub(super) doc: Value,
    pub(super) bin: BinBuilder,
    /// The export's PNGs, embedded as they are.
    pub(super) pngs: &'a encode::EncodedPngs<'a>,
}

impl Writer<'_> {
    pub(super) fn push_accessor(&mut self, accessor: Value) -> usize {
        let accessors = array_mut(&mut self.doc, "accessors");
        accessors.push(accessor);
        accessors.len() - 1
    }
}

pub(super) fn array<'a>(doc: &'a Value, key: &str) -> &'a [Value] {
    doc.get(key)
        .and_then(Value::as_array)
        .map_or(&[], Vec::as_slice)
}

pub(super) fn array_mut<'a>(doc: &'a mut Value, key: &str) -> &'a mut Vec<Value> {
    if !doc.get(key).is_some_and(Value::is_array) {
        doc[key] = json!([]);
    }
    match doc.get_mut(key) {
        Some(Value::Array(a)) => a,
        _ => unreachable!("just made an array"),
    }
}

pub(super) fn usize_at(v: &Value, key: &str) -> Option<usize> {
    v.get(key).and_then(Value::as_u64).map(|x| x as usize)
}
