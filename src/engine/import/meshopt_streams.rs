//! `EXT_meshopt_compression`, as `gltfpack -c` writes it: buffer views whose bytes are
//! meshoptimizer streams kept in another buffer, the views' own buffer a placeholder without
//! data (a "fallback"). The file is rewritten before anything else reads it: every compressed
//! view decoded into a new binary chunk, the placeholders dropped, the extension taken out, so
//! that the checks, the `gltf` crate and `model.glb` see a plain GLB.

use std::path::Path;

use serde_json::{Value, json};

use crate::engine::memory_budget::MemoryBudget;

/// The extension's name.
pub const MESHOPT: &str = "EXT_meshopt_compression";

/// How a stream is coded (the extension's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Attributes,
    Triangles,
    Indices,
}

/// What is undone after decoding an attribute stream (the extension's `filter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Filter {
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

/// One compressed buffer view.
#[derive(Debug)]
struct Stream {
    /// The buffer view's index.
    view: usize,
    /// Where the compressed bytes are: buffer, offset, length.
    buffer: usize,
    offset: usize,
    length: usize,
    stride: usize,
    count: usize,
    mode: Mode,
    filter: Filter,
    /// The view's own length: where its decoded bytes go.
    view_length: usize,
}

impl Stream {
    /// The stream of `view` (index `index`), `None` when it is not compressed.
    fn of_view(index: usize, view: &Value, buffers: usize) -> Result<Option<Self>, String> {
        let Some(ext) = view.get("extensions").and_then(|e| e.get(MESHOPT)) else {
            return Ok(None);
        };
        let at = format!("bufferViews[{index}].extensions.{MESHOPT}");
        let field = |key: &str, default: Option<u64>| -> Result<usize, String> {
            match ext.get(key) {
                None => default.ok_or_else(|| format!("{at} has no {key}")),
                Some(v) => v
                    .as_u64()
                    .ok_or_else(|| format!("{at}.{key} is {v}, not a whole number")),
            }
            .and_then(|v| usize::try_from(v).map_err(|_| format!("{at}.{key} is too large")))
        };
        let text = |key: &str, default: &'static str| -> Result<String, String> {
            match ext.get(key) {
                None => Ok(default.to_owned()),
                Some(v) => v
                    .as_str()
                    .map(str::to_owned)
                    .ok_or_else(|| format!("{at}.{key} is {v}, not a name")),
            }
        };
        let buffer = field("buffer", None)?;
        if buffer >= buffers {
            return Err(format!(
                "{at}.buffer is {buffer}, but the file has {buffers} buffers"
            ));
        }
        let mode = match text("mode", "")?.as_str() {
            "ATTRIBUTES" => Mode::Attributes,
            "TRIANGLES" => Mode::Triangles,
            "INDICES" => Mode::Indices,
            other => {
                return Err(format!(
                    "{at}.mode is '{other}', not ATTRIBUTES, TRIANGLES or INDICES"
                ));
            }
        };
        let filter = match text("filter", "NONE")?.as_str() {
            "NONE" => Filter::None,
            "OCTAHEDRAL" => Filter::Octahedral,
            "QUATERNION" => Filter::Quaternion,
            "EXPONENTIAL" => Filter::Exponential,
            other => {
                return Err(format!(
                    "{at}.filter is '{other}', which isodecal does not know"
                ));
            }
        };
        let stream = Self {
            view: index,
            buffer,
            offset: field("byteOffset", Some(0))?,
            length: field("byteLength", None)?,
            stride: field("byteStride", None)?,
            count: field("count", None)?,
            mode,
            filter,
            view_length: view
                .get("byteLength")
                .and_then(Value::as_u64)
                .and_then(|v| usize::try_from(v).ok())
                .ok_or_else(|| format!("bufferViews[{index}] has no byteLength"))?,
        };
        stream.check(&at)?;
        Ok(Some(stream))
    }

    /// The combinations of mode, stride and filter the extension allows, and a decoded size
    /// that fits the view.
    fn check(&self, at: &str) -> Result<(), String> {
        let stride_ok = match self.mode {
            Mode::Attributes => self.stride.is_multiple_of(4) && (4..=256).contains(&self.stride),
            Mode::Triangles | Mode::Indices => matches!(self.stride, 2 | 4),
        };
        if !stride_ok {
            return Err(format!(
                "{at}.byteStride is {}, which mode {:?} does not allow",
                self.stride, self.mode
            ));
        }
        if self.mode == Mode::Triangles && !self.count.is_multiple_of(3) {
            return Err(format!(
                "{at}.count is {}, not a whole number of triangles",
                self.count
            ));
        }
        let filter_ok = match self.filter {
            Filter::None => true,
            _ if self.mode != Mode::Attributes => false,
            Filter::Octahedral => matches!(self.stride, 4 | 8),
            Filter::Quaternion => self.stride == 8,
            Filter::Exponential => true,
        };
        if !filter_ok {
            return Err(format!(
                "{at}.filter {:?} cannot apply to mode {:?} with byteStride {}",
                self.filter, self.mode, self.stride
            ));
        }
        match self.count.checked_mul(self.stride) {
            Some(n) if n <= self.view_length => {}
            _ => {
                return Err(format!(
                    "{at}: {} elements of {} bytes do not fit the view's {} bytes",
                    self.count, self.stride, self.view_length
                ));
            }
        }
        // No stream expands beyond its codec's ratio, so the memory a file claims is bounded by
        // its size, checked before allocating.
        let ratio = match self.mode {
            Mode::Attributes => 2048,
            Mode::Triangles => 16,
            Mode::Indices => 8,
        };
        let most = self.length.saturating_mul(ratio).saturating_add(1 << 16);
        if self.view_length > most {
            return Err(format!(
                "{at}: {} compressed bytes cannot make the view's {} bytes",
                self.length, self.view_length
            ));
        }
        Ok(())
    }

    /// The decoded bytes, as long as the view.
    fn decode(&self, source: &[u8]) -> Result<Vec<u8>, String> {
        let at = format!("bufferViews[{}].extensions.{MESHOPT}", self.view);
        let end = self.offset.checked_add(self.length);
        let encoded = end
            .and_then(|end| source.get(self.offset..end))
            .ok_or_else(|| {
                format!(
                    "{at}: bytes {}..+{} lie outside buffer {} ({} bytes)",
                    self.offset,
                    self.length,
                    self.buffer,
                    source.len()
                )
            })?;
        let invalid = |e: meshopt::Error| format!("{at} is not a valid meshopt stream ({e})");
        let mut out = match (self.mode, self.stride) {
            (Mode::Attributes, _) => self.decode_attributes(encoded).map_err(invalid)?,
            (Mode::Triangles, 2) => le_bytes(
                meshopt::decode_index_buffer::<u16>(encoded, self.count).map_err(invalid)?,
                u16::to_le_bytes,
            ),
            (Mode::Triangles, _) => le_bytes(
                meshopt::decode_index_buffer::<u32>(encoded, self.count).map_err(invalid)?,
                u32::to_le_bytes,
            ),
            (Mode::Indices, 2) => le_bytes(
                meshopt::decode_index_sequence::<u16>(encoded, self.count).map_err(invalid)?,
                u16::to_le_bytes,
            ),
            (Mode::Indices, _) => le_bytes(
                meshopt::decode_index_sequence::<u32>(encoded, self.count).map_err(invalid)?,
                u32::to_le_bytes,
            ),
        };
        out.resize(self.view_length, 0);
        Ok(out)
    }

    /// A vertex stream decoded and its filter undone.
    fn decode_attributes(&self, encoded: &[u8]) -> Result<Vec<u8>, meshopt::Error> {
        let mut words = vertex_words(encoded, self.count, self.stride / 4)?;
        match (self.filter, self.stride) {
            (Filter::None, _) => {}
            (Filter::Octahedral, 4) => {
                let mut v: Vec<[i8; 4]> = words
                    .iter()
                    .map(|w| w.to_le_bytes().map(|b| b as i8))
                    .collect();
                meshopt::decode_filter_oct(&mut v);
                words = v
                    .iter()
                    .map(|c| u32::from_le_bytes(c.map(|b| b as u8)))
                    .collect();
            }
            (Filter::Octahedral, _) => octahedral_16(&mut words),
            (Filter::Quaternion, _) => {
                let mut v: Vec<[i16; 4]> =
                    words.chunks_exact(2).map(|w| halves(w[0], w[1])).collect();
                meshopt::decode_filter_quat(&mut v);
                words = v.iter().flat_map(|q| words_of(*q)).collect();
            }
            (Filter::Exponential, _) => {
                // Each 32-bit component is decoded on its own.
                let mut v: Vec<[u32; 1]> = words.iter().map(|&w| [w]).collect();
                meshopt::decode_filter_exp(&mut v);
                words = v.into_iter().map(|[w]| w).collect();
            }
        }
        Ok(words.into_iter().flat_map(u32::to_le_bytes).collect())
    }
}

/// A vertex stream of `count` elements of `n` 32-bit words (the file's stride over 4, from 1 to
/// 64), as little-endian words: the decoder's element type is picked by size.
fn vertex_words(encoded: &[u8], count: usize, n: usize) -> Result<Vec<u32>, meshopt::Error> {
    /// An element of `N` words (arrays past 32 items have no `Default`).
    #[derive(Clone)]
    struct Element<const N: usize>([[u8; 4]; N]);
    impl<const N: usize> Default for Element<N> {
        fn default() -> Self {
            Self([[0; 4]; N])
        }
    }
    fn decode<const N: usize>(encoded: &[u8], count: usize) -> Result<Vec<u32>, meshopt::Error> {
        let elements = meshopt::decode_vertex_buffer::<Element<N>>(encoded, count)?;
        Ok(elements
            .iter()
            .flat_map(|e| e.0)
            .map(u32::from_le_bytes)
            .collect())
    }
    macro_rules! by_size {
        ($($k:literal)*) => {
            match n {
                $($k => decode::<$k>(encoded, count),)*
                _ => Err(meshopt::Error::Parse(format!("{} bytes a vertex", 4 * n))),
            }
        };
    }
    by_size!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31
        32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61
        62 63 64)
}

/// Two little-endian words as four 16-bit integers.
fn halves(a: u32, b: u32) -> [i16; 4] {
    let h = |w: u32, k: u32| (w >> (16 * k)) as u16 as i16;
    [h(a, 0), h(a, 1), h(b, 0), h(b, 1)]
}

/// Four 16-bit integers as two little-endian words.
fn words_of(q: [i16; 4]) -> [u32; 2] {
    let w = |lo: i16, hi: i16| u32::from(lo as u16) | (u32::from(hi as u16) << 16);
    [w(q[0], q[1]), w(q[2], q[3])]
}

/// Undoes the octahedral filter on 16-bit components (elements of 8 bytes): x and y on the
/// octahedron, z holding what 1 is, w kept; meshoptimizer's own formula (its Rust binding
/// offers the filter for 8-bit components only).
fn octahedral_16(words: &mut [u32]) {
    let one = f32::from(i16::MAX);
    for pair in words.chunks_exact_mut(2) {
        let [x, y, z, w] = halves(pair[0], pair[1]).map(f32::from);
        let mut v = [x, y, z - x.abs() - y.abs()];
        let t = v[2].min(0.0);
        v[0] += if v[0] >= 0.0 { t } else { -t };
        v[1] += if v[1] >= 0.0 { t } else { -t };
        let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let s = if length > 0.0 { one / length } else { 0.0 };
        let round = |c: f32| (c * s + if c >= 0.0 { 0.5 } else { -0.5 }) as i16;
        pair.copy_from_slice(&words_of([round(v[0]), round(v[1]), round(v[2]), w as i16]));
    }
}

fn le_bytes<T: Copy, const N: usize>(values: Vec<T>, bytes: fn(T) -> [u8; N]) -> Vec<u8> {
    values.into_iter().flat_map(bytes).collect()
}

/// The file with every compressed view decoded, as a GLB; `None` when it compresses nothing.
/// `base` is the folder its relative URIs are read from.
///
/// # Errors
/// One line naming the field at fault: a stream that does not decode or lies outside its
/// buffer, a buffer that cannot be read, decoded views larger than `budget`.
pub fn decompressed(
    bytes: &[u8],
    base: &Path,
    budget: MemoryBudget,
) -> Result<Option<Vec<u8>>, String> {
    let (json, bin) = super::glb_container::chunks(bytes)?;
    // Malformed JSON is the gltf crate's to describe.
    let Ok(mut root) = serde_json::from_slice::<Value>(json) else {
        return Ok(None);
    };
    let buffers = array(&root, "buffers").len();
    let mut streams = Vec::new();
    for (i, view) in array(&root, "bufferViews").iter().enumerate() {
        streams.extend(Stream::of_view(i, view, buffers)?);
    }
    if streams.is_empty() {
        return Ok(None);
    }
    let decoded: u64 = streams.iter().map(|s| s.view_length as u64).sum();
    budget
        .check(
            || format!("the {} meshopt-compressed buffer views", streams.len()),
            decoded,
        )
        .map_err(|e| e.to_string())?;

    // The GLB's own chunk stays first in the new one; decoded views follow it.
    let has_bin = bin.is_some()
        && array(&root, "buffers")
            .first()
            .is_some_and(|b| b.get("uri").is_none());
    let mut new_bin = if has_bin {
        bin.unwrap_or_default().to_vec()
    } else {
        Vec::new()
    };
    let mut sources = BufferSources::new(&root, bin, base);
    let mut placed = Vec::with_capacity(streams.len());
    for s in &streams {
        let data = s.decode(sources.get(s.buffer)?)?;
        while !new_bin.len().is_multiple_of(16) {
            new_bin.push(0);
        }
        placed.push((s.view, new_bin.len(), data.len()));
        new_bin.extend(data);
    }
    rewrite(&mut root, &placed, has_bin, new_bin.len());
    Ok(Some(super::glb_container::container(&root, &new_bin)))
}

/// Points the decoded views at the new binary chunk (buffer 0), drops the buffers no view reads
/// any more (the placeholders, the compressed data) and the extension's names.
fn rewrite(root: &mut Value, placed: &[(usize, usize, usize)], has_bin: bool, bin_len: usize) {
    let old_buffers = array_mut(root, "buffers")
        .map(std::mem::take)
        .unwrap_or_default();
    let mut new_index: Vec<Option<usize>> = vec![None; old_buffers.len()];
    let mut kept = vec![json!({ "byteLength": bin_len })];
    if has_bin {
        new_index[0] = Some(0);
    }
    for (i, v) in array_mut(root, "bufferViews")
        .into_iter()
        .flatten()
        .enumerate()
    {
        if let Some(&(_, offset, length)) = placed.iter().find(|p| p.0 == i) {
            v["buffer"] = json!(0);
            v["byteOffset"] = json!(offset);
            v["byteLength"] = json!(length);
            let ext = v.get_mut("extensions").and_then(Value::as_object_mut);
            if ext.is_some_and(|e| {
                e.remove(MESHOPT);
                e.is_empty()
            }) && let Some(o) = v.as_object_mut()
            {
                o.remove("extensions");
            }
            continue;
        }
        // An uncompressed view keeps its buffer, renumbered (the checks refuse a bad index).
        let Some(b) = v.get("buffer").and_then(Value::as_u64).map(|b| b as usize) else {
            continue;
        };
        if let Some(old) = old_buffers.get(b) {
            let n = *new_index[b].get_or_insert_with(|| {
                kept.push(old.clone());
                kept.len() - 1
            });
            v["buffer"] = json!(n);
        }
    }
    let Some(root) = root.as_object_mut() else {
        return;
    };
    root.insert("buffers".into(), Value::Array(kept));
    for list in ["extensionsUsed", "extensionsRequired"] {
        let Some(a) = root.get_mut(list).and_then(Value::as_array_mut) else {
            continue;
        };
        a.retain(|e| e.as_str() != Some(MESHOPT));
        if a.is_empty() {
            root.remove(list);
        }
    }
}

/// The bytes of the buffers compressed streams are read from, each loaded once.
struct BufferSources<'a> {
    buffers: Vec<Value>,
    bin: Option<&'a [u8]>,
    base: &'a Path,
    loaded: Vec<Option<std::borrow::Cow<'a, [u8]>>>,
}

impl<'a> BufferSources<'a> {
    fn new(root: &Value, bin: Option<&'a [u8]>, base: &'a Path) -> Self {
        let buffers = array(root, "buffers").to_vec();
        let loaded = vec![None; buffers.len()];
        Self {
            buffers,
            bin,
            base,
            loaded,
        }
    }

    /// Buffer `index`'s bytes: the GLB's chunk, a data URI or a regular file beside the model.
    fn get(&mut self, index: usize) -> Result<&[u8], String> {
        if self.loaded[index].is_none() {
            let data = self.load(index)?;
            self.loaded[index] = Some(data);
        }
        Ok(self.loaded[index].as_deref().unwrap_or_default())
    }

    fn load(&self, index: usize) -> Result<std::borrow::Cow<'a, [u8]>, String> {
        let at = format!("buffers[{index}]");
        let Some(uri) = self.buffers[index].get("uri") else {
            return match self.bin {
                Some(bin) if index == 0 => Ok(std::borrow::Cow::Borrowed(bin)),
                _ => Err(format!(
                    "{at} holds no data (no uri, and not the GLB's binary chunk), yet a compressed view reads it"
                )),
            };
        };
        let uri = uri
            .as_str()
            .ok_or_else(|| format!("{at}.uri is {uri}, not text"))?;
        if let Some(rest) = uri.strip_prefix("data:") {
            let (_, data) = rest
                .split_once(";base64,")
                .ok_or_else(|| format!("{at}.uri is a data URI that is not base64"))?;
            use base64::Engine as _;
            return base64::engine::general_purpose::STANDARD
                .decode(data)
                .map(std::borrow::Cow::Owned)
                .map_err(|e| format!("{at}.uri: {e}"));
        }
        let relative = super::files::uri_path(uri).map_err(|e| format!("{at}: {e}"))?;
        super::files::read_regular_file(&self.base.join(relative))
            .map(std::borrow::Cow::Owned)
            .map_err(|e| format!("{at}: {e}"))
    }
}

fn array<'a>(root: &'a Value, key: &str) -> &'a [Value] {
    root.get(key)
        .and_then(Value::as_array)
        .map_or(&[], Vec::as_slice)
}

fn array_mut<'a>(root: &'a mut Value, key: &str) -> Option<&'a mut Vec<Value>> {
    root.get_mut(key).and_then(Value::as_array_mut)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit vectors on a sphere of directions.
    fn directions() -> Vec<[f32; 3]> {
        let mut out = Vec::new();
        for i in 0..24 {
            for j in 0..12 {
                let (a, b) = (i as f32 * 0.2618, j as f32 * 0.2618 - 1.5);
                out.push([b.cos() * a.cos(), b.cos() * a.sin(), b.sin()]);
            }
        }
        out
    }

    #[test]
    fn octahedral_16_bits_gives_back_the_directions() {
        // The encoding of meshoptimizer's encodeFilterOct: the octahedron, folded for z < 0.
        let mut words = Vec::new();
        for d in directions() {
            let n = d[0].abs() + d[1].abs() + d[2].abs();
            let (mut x, mut y) = (d[0] / n, d[1] / n);
            if d[2] < 0.0 {
                let (ox, oy) = (x, y);
                x = (1.0 - oy.abs()) * if ox >= 0.0 { 1.0 } else { -1.0 };
                y = (1.0 - ox.abs()) * if oy >= 0.0 { 1.0 } else { -1.0 };
            }
            let q = |c: f32| (c * 32767.0).round() as i16;
            words.extend(words_of([q(x), q(y), i16::MAX, 7]));
        }
        octahedral_16(&mut words);
        for (d, pair) in directions().iter().zip(words.chunks_exact(2)) {
            let [x, y, z, w] = halves(pair[0], pair[1]).map(|c| f32::from(c) / 32767.0);
            let error = ((x - d[0]).powi(2) + (y - d[1]).powi(2) + (z - d[2]).powi(2)).sqrt();
            assert!(error < 1e-3, "{d:?} -> {:?}", [x, y, z]);
            assert_eq!(w * 32767.0, 7.0);
        }
    }

    #[test]
    fn octahedral_16_bits_agrees_with_meshoptimizer_at_8_bits() {
        // The same formula at 8 bits is what the binding decodes: compare through the scale.
        let encoded: Vec<[i8; 4]> = meshopt::encode_filter_oct::<i8>(
            &directions()
                .iter()
                .map(|d| [d[0], d[1], d[2], 0.0])
                .collect::<Vec<_>>(),
            8,
        );
        let mut theirs = encoded.clone();
        meshopt::decode_filter_oct(&mut theirs);
        let mut words: Vec<u32> = encoded
            .iter()
            .flat_map(|e| {
                let up = |c: i8| {
                    if c == i8::MAX {
                        i16::MAX
                    } else {
                        i16::from(c) * 258
                    }
                };
                words_of([up(e[0]), up(e[1]), up(e[2]), 0])
            })
            .collect();
        octahedral_16(&mut words);
        for (t, pair) in theirs.iter().zip(words.chunks_exact(2)) {
            let ours = halves(pair[0], pair[1]);
            for c in 0..3 {
                let (a, b) = (f32::from(t[c]) / 127.0, f32::from(ours[c]) / 32767.0);
                assert!((a - b).abs() < 0.02, "{t:?} vs {ours:?}");
            }
        }
    }
}
