//! The GLB container: a JSON chunk and one binary chunk.
//!
//! Kept beside `gltf::binary::Glb` on purpose: these readers run on hostile files before the
//! `gltf` crate sees them, and their errors say which chunk claims how many bytes past the end,
//! where that crate's say "unknown chunk type" or "could not completely read the object". The
//! writer is the one `model.glb` has always been written with (its bytes are pinned).

use serde_json::Value;

/// The GLB file of a glTF JSON document and its binary buffer.
pub fn container(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_bytes = doc.to_string().into_bytes();
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// The JSON of a `.gltf` file (anything not starting with the GLB magic), or of a GLB's JSON
/// chunk.
///
/// # Errors
/// A GLB header or JSON chunk that does not hold together.
pub fn json_chunk(bytes: &[u8]) -> Result<&[u8], String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(bytes);
    }
    let (Some(chunk_len), Some(kind)) = (word(bytes, 12), word(bytes, 16)) else {
        return Err("the GLB file ends inside its header".into());
    };
    if kind != JSON_CHUNK {
        return Err("the GLB's first chunk is not its JSON".into());
    }
    let end = 20usize.saturating_add(chunk_len as usize);
    bytes.get(20..end).ok_or_else(|| {
        format!("the GLB's JSON chunk claims {chunk_len} bytes, past the end of the file")
    })
}

/// The chunks of a glTF file: its JSON, and a GLB's binary chunk when it has one.
///
/// # Errors
/// A GLB header or chunk that does not hold together.
pub fn chunks(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let json = json_chunk(bytes)?;
    if !bytes.starts_with(b"glTF") {
        return Ok((json, None));
    }
    let end = 20 + json.len();
    let bin = match (word(bytes, end), word(bytes, end + 4)) {
        (Some(len), Some(BIN_CHUNK)) => {
            let start = end + 8;
            let data = bytes
                .get(start..start.saturating_add(len as usize))
                .ok_or_else(|| {
                    format!("the GLB's binary chunk claims {len} bytes, past the end of the file")
                })?;
            Some(data)
        }
        _ => None,
    };
    Ok((json, bin))
}

fn word(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

const JSON_CHUNK: u32 = 0x4E4F_534A;
const BIN_CHUNK: u32 = 0x004E_4942;
