//! Checks of a glTF file's JSON before the `gltf` crate reads it. That crate asserts (and so
//! panics) on references out of range, strides shorter than their elements, index accessors of
//! a float type and the like; here each is refused with a message naming the field at fault. The
//! node graph is checked to be a forest (no node its own ancestor, none with two parents), so
//! the scene walk ends.

use serde_json::Value;

/// The JSON of a `.gltf` file, or of a GLB's JSON chunk.
///
/// # Errors
/// A GLB header or chunk that does not hold together.
fn json_bytes(bytes: &[u8]) -> Result<&[u8], String> {
    super::glb_container::json_chunk(bytes)
}

/// The document's arrays by name, and their lengths.
struct Counts<'a> {
    root: &'a Value,
}

/// The extension whose integer attributes isodecal reads itself.
pub const QUANTIZATION: &str = "KHR_mesh_quantization";

impl Counts<'_> {
    /// Whether the document names `extension` among those it uses.
    fn uses(&self, extension: &str) -> bool {
        self.root
            .get("extensionsUsed")
            .and_then(Value::as_array)
            .is_some_and(|a| a.iter().any(|e| e.as_str() == Some(extension)))
    }

    fn len(&self, array: &str) -> usize {
        self.root
            .get(array)
            .and_then(Value::as_array)
            .map_or(0, Vec::len)
    }

    fn items(&self, array: &str) -> impl Iterator<Item = (usize, &Value)> {
        self.root
            .get(array)
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .enumerate()
    }
}

/// `value[key]`, when present, must index `array` (of `len` items).
fn reference(value: &Value, key: &str, array: &str, len: usize, at: &str) -> Result<(), String> {
    let Some(v) = value.get(key) else {
        return Ok(());
    };
    match v.as_u64() {
        Some(i) if (i as usize) < len => Ok(()),
        _ => Err(format!("{at}.{key} is {v}, but the file has {len} {array}")),
    }
}

/// Bytes per component of an accessor's component type (the GL enums `gltf::json` names).
pub(crate) fn component_size(component_type: u64) -> Option<u64> {
    use gltf::json::accessor::{BYTE, FLOAT, SHORT, UNSIGNED_BYTE, UNSIGNED_INT, UNSIGNED_SHORT};
    match u32::try_from(component_type).ok()? {
        BYTE | UNSIGNED_BYTE => Some(1),
        SHORT | UNSIGNED_SHORT => Some(2),
        UNSIGNED_INT | FLOAT => Some(4),
        _ => None,
    }
}

/// Bytes per component and components per element of an accessor's JSON, where both are known.
pub(crate) fn element_layout(accessor: &Value) -> Option<(usize, usize)> {
    let size = component_size(accessor.get("componentType")?.as_u64()?)?;
    let comps = components(accessor.get("type")?.as_str()?)?;
    Some((size as usize, comps as usize))
}

/// Components per element of an accessor's type.
pub(crate) fn components(kind: &str) -> Option<u64> {
    match kind {
        "SCALAR" => Some(1),
        "VEC2" => Some(2),
        "VEC3" => Some(3),
        "VEC4" | "MAT2" => Some(4),
        "MAT3" => Some(9),
        "MAT4" => Some(16),
        _ => None,
    }
}

fn check_buffers(c: &Counts<'_>) -> Result<(), String> {
    let buffers = c.len("buffers");
    for (i, view) in c.items("bufferViews") {
        let at = format!("bufferViews[{i}]");
        reference(view, "buffer", "buffers", buffers, &at)?;
        if view.get("buffer").is_none() {
            return Err(format!("{at} names no buffer"));
        }
        if let Some(stride) = view.get("byteStride") {
            let ok = stride
                .as_u64()
                .is_some_and(|s| (4..=252).contains(&s) && s % 4 == 0);
            if !ok {
                return Err(format!(
                    "{at}.byteStride is {stride}: it must be a multiple of 4 from 4 to 252"
                ));
            }
        }
        let end = view
            .get("byteOffset")
            .and_then(Value::as_u64)
            .unwrap_or(0)
            .saturating_add(view.get("byteLength").and_then(Value::as_u64).unwrap_or(0));
        let buffer = view.get("buffer").and_then(Value::as_u64).unwrap_or(0) as usize;
        let buffer_len = c
            .root
            .get("buffers")
            .and_then(|b| b.get(buffer))
            .and_then(|b| b.get("byteLength"))
            .and_then(Value::as_u64)
            .unwrap_or(0);
        if end > buffer_len {
            return Err(format!(
                "{at} ends at byte {end}, past the {buffer_len} bytes of buffers[{buffer}]"
            ));
        }
    }
    Ok(())
}

fn check_accessors(c: &Counts<'_>) -> Result<(), String> {
    let views = c.len("bufferViews");
    for (i, a) in c.items("accessors") {
        let at = format!("accessors[{i}]");
        reference(a, "bufferView", "bufferViews", views, &at)?;
        let component = a.get("componentType").and_then(Value::as_u64);
        let Some(size) = component.and_then(component_size) else {
            return Err(format!("{at}.componentType is not a glTF component type"));
        };
        let kind = a.get("type").and_then(Value::as_str).unwrap_or("");
        let Some(n) = components(kind) else {
            return Err(format!("{at}.type '{kind}' is not a glTF accessor type"));
        };
        let element = size * n;
        let count = a.get("count").and_then(Value::as_u64).unwrap_or(0);
        if let Some(sparse) = a.get("sparse") {
            for part in ["indices", "values"] {
                if let Some(p) = sparse.get(part) {
                    reference(
                        p,
                        "bufferView",
                        "bufferViews",
                        views,
                        &format!("{at}.sparse.{part}"),
                    )?;
                }
            }
        }
        let Some(view) = a
            .get("bufferView")
            .and_then(Value::as_u64)
            .and_then(|v| c.root.get("bufferViews")?.get(v as usize))
        else {
            continue;
        };
        let stride = view
            .get("byteStride")
            .and_then(Value::as_u64)
            .unwrap_or(element);
        if stride < element {
            return Err(format!(
                "{at} has {element}-byte elements but its buffer view's byteStride is {stride}"
            ));
        }
        let offset = a.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
        let needed = if count == 0 {
            0
        } else {
            offset
                .saturating_add(stride.saturating_mul(count - 1))
                .saturating_add(element)
        };
        let length = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
        if needed > length {
            return Err(format!(
                "{at} needs {needed} bytes of its buffer view, which has {length}"
            ));
        }
    }
    Ok(())
}

/// The component types and element types the core glTF spec allows for an attribute (the gltf
/// crate's readers assume them), by its name; `None` for attributes the loader does not read.
fn attribute_kinds(
    name: &str,
    quantized: bool,
) -> Option<(&'static [u64], &'static [&'static str])> {
    const FLOAT: &[u64] = &[5126];
    const COLOURS: &[u64] = &[5126, 5121, 5123];
    // KHR_mesh_quantization: positions and UVs of any integer type, normals of signed ones.
    const ANY: &[u64] = &[5126, 5120, 5121, 5122, 5123];
    const SIGNED: &[u64] = &[5126, 5120, 5122];
    let prefix = name.split('_').next().unwrap_or(name);
    Some(match (name, prefix) {
        ("POSITION", _) if quantized => (ANY, &["VEC3"]),
        ("NORMAL", _) if quantized => (SIGNED, &["VEC3"]),
        ("POSITION" | "NORMAL", _) => (FLOAT, &["VEC3"]),
        ("TANGENT", _) if quantized => (SIGNED, &["VEC4"]),
        ("TANGENT", _) => (FLOAT, &["VEC4"]),
        (_, "TEXCOORD") if quantized => (ANY, &["VEC2"]),
        (_, "TEXCOORD") => (COLOURS, &["VEC2"]),
        (_, "COLOR") => (COLOURS, &["VEC3", "VEC4"]),
        (_, "JOINTS") => (&[5121, 5123], &["VEC4"]),
        (_, "WEIGHTS") => (COLOURS, &["VEC4"]),
        _ => return None,
    })
}

/// An attribute's accessor is of a kind the spec allows for it.
fn check_attribute(c: &Counts<'_>, at: &str, name: &str, accessor: &Value) -> Result<(), String> {
    let Some((components, kinds)) = attribute_kinds(name, c.uses(QUANTIZATION)) else {
        return Ok(());
    };
    let Some(k) = accessor.as_u64() else {
        return Ok(());
    };
    let a = c.root.get("accessors").and_then(|a| a.get(k as usize));
    let component = a
        .and_then(|a| a.get("componentType"))
        .and_then(Value::as_u64);
    let kind = a
        .and_then(|a| a.get("type"))
        .and_then(Value::as_str)
        .unwrap_or("");
    if component.is_some_and(|t| components.contains(&t)) && kinds.contains(&kind) {
        Ok(())
    } else {
        Err(format!(
            "{at}.attributes.{name} names accessors[{k}], whose component type or type ({kind}) a {name} attribute may not have"
        ))
    }
}

fn check_meshes(c: &Counts<'_>) -> Result<(), String> {
    let (accessors, materials) = (c.len("accessors"), c.len("materials"));
    for (i, mesh) in c.items("meshes") {
        let primitives = mesh.get("primitives").and_then(Value::as_array);
        for (j, p) in primitives.into_iter().flatten().enumerate() {
            let at = format!("meshes[{i}].primitives[{j}]");
            reference(p, "indices", "accessors", accessors, &at)?;
            reference(p, "material", "materials", materials, &at)?;
            let attributes = p.get("attributes").and_then(Value::as_object);
            for (name, accessor) in attributes.into_iter().flatten() {
                let holder = p.get("attributes").unwrap_or(&Value::Null);
                reference(
                    holder,
                    name,
                    "accessors",
                    accessors,
                    &format!("{at}.attributes"),
                )?;
                check_attribute(c, &at, name, accessor)?;
            }
            let targets = p.get("targets").and_then(Value::as_array);
            for (t, target) in targets.into_iter().flatten().enumerate() {
                for (name, _) in target.as_object().into_iter().flatten() {
                    reference(
                        target,
                        name,
                        "accessors",
                        accessors,
                        &format!("{at}.targets[{t}]"),
                    )?;
                }
            }
            if let Some(k) = p.get("indices").and_then(Value::as_u64) {
                let a = c.root.get("accessors").and_then(|a| a.get(k as usize));
                let component = a
                    .and_then(|a| a.get("componentType"))
                    .and_then(Value::as_u64);
                let kind = a.and_then(|a| a.get("type")).and_then(Value::as_str);
                if !matches!(component, Some(5121 | 5123 | 5125)) || kind != Some("SCALAR") {
                    return Err(format!(
                        "{at}.indices names accessors[{k}], which is not of unsigned integer scalars"
                    ));
                }
            }
        }
    }
    Ok(())
}

fn check_textures_and_materials(c: &Counts<'_>) -> Result<(), String> {
    let (images, samplers, textures) = (c.len("images"), c.len("samplers"), c.len("textures"));
    for (i, t) in c.items("textures") {
        let at = format!("textures[{i}]");
        reference(t, "source", "images", images, &at)?;
        reference(t, "sampler", "samplers", samplers, &at)?;
    }
    for (i, image) in c.items("images") {
        reference(
            image,
            "bufferView",
            "bufferViews",
            c.len("bufferViews"),
            &format!("images[{i}]"),
        )?;
    }
    for (i, m) in c.items("materials") {
        let at = format!("materials[{i}]");
        let pbr = m.get("pbrMetallicRoughness");
        let infos = [
            (
                "pbrMetallicRoughness.baseColorTexture",
                pbr.and_then(|p| p.get("baseColorTexture")),
            ),
            (
                "pbrMetallicRoughness.metallicRoughnessTexture",
                pbr.and_then(|p| p.get("metallicRoughnessTexture")),
            ),
            ("normalTexture", m.get("normalTexture")),
            ("occlusionTexture", m.get("occlusionTexture")),
            ("emissiveTexture", m.get("emissiveTexture")),
        ];
        for (name, info) in infos {
            if let Some(info) = info {
                reference(info, "index", "textures", textures, &format!("{at}.{name}"))?;
            }
        }
    }
    Ok(())
}

/// Nodes' references, and the node graph a forest: no node with two parents, none its own
/// ancestor.
fn check_nodes(c: &Counts<'_>) -> Result<(), String> {
    let n = c.len("nodes");
    let (meshes, skins, cameras) = (c.len("meshes"), c.len("skins"), c.len("cameras"));
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in c.items("nodes") {
        let at = format!("nodes[{i}]");
        reference(node, "mesh", "meshes", meshes, &at)?;
        reference(node, "skin", "skins", skins, &at)?;
        reference(node, "camera", "cameras", cameras, &at)?;
        let children = node.get("children").and_then(Value::as_array);
        for (k, child) in children.into_iter().flatten().enumerate() {
            let Some(ch) = child.as_u64().map(|v| v as usize).filter(|&v| v < n) else {
                return Err(format!(
                    "{at}.children[{k}] is {child}, but the file has {n} nodes"
                ));
            };
            if ch == i {
                return Err(format!("{at} is its own child"));
            }
            if let Some(p) = parent[ch] {
                return Err(format!(
                    "nodes[{ch}] is a child of both nodes[{p}] and nodes[{i}]"
                ));
            }
            parent[ch] = Some(i);
        }
    }
    // With one parent each, a cycle is a walk up that comes back.
    for start in 0..n {
        let mut at = start;
        for _ in 0..=n {
            match parent[at] {
                Some(p) if p == start => {
                    return Err(format!(
                        "nodes[{start}] is its own ancestor: the node graph has a cycle"
                    ));
                }
                Some(p) => at = p,
                None => break,
            }
        }
    }
    for (i, s) in c.items("scenes") {
        let nodes = s.get("nodes").and_then(Value::as_array);
        for (k, node) in nodes.into_iter().flatten().enumerate() {
            if node.as_u64().is_none_or(|v| (v as usize) >= n) {
                return Err(format!(
                    "scenes[{i}].nodes[{k}] is {node}, but the file has {n} nodes"
                ));
            }
        }
    }
    reference(c.root, "scene", "scenes", c.len("scenes"), "the document")
}

/// The file with `extension` taken out of its `extensionsRequired`, for an extension isodecal
/// reads itself (the `gltf` crate refuses a file that requires one it does not know); the file as
/// it is when it does not require it.
pub fn without_required<'a>(bytes: &'a [u8], extension: &str) -> std::borrow::Cow<'a, [u8]> {
    let unchanged = std::borrow::Cow::Borrowed(bytes);
    let Ok(json) = json_bytes(bytes) else {
        return unchanged;
    };
    let Ok(mut root) = serde_json::from_slice::<Value>(json) else {
        return unchanged;
    };
    let Some(required) = root
        .get_mut("extensionsRequired")
        .and_then(Value::as_array_mut)
    else {
        return unchanged;
    };
    let before = required.len();
    required.retain(|e| e.as_str() != Some(extension));
    if required.len() == before {
        return unchanged;
    }
    let mut new_json = root.to_string().into_bytes();
    if !bytes.starts_with(b"glTF") {
        return std::borrow::Cow::Owned(new_json);
    }
    while !new_json.len().is_multiple_of(4) {
        new_json.push(b' ');
    }
    // The GLB: its header, the new JSON chunk, then the chunks after the old one as they were.
    let rest = &bytes[(20 + json.len()).min(bytes.len())..];
    let total = 12 + 8 + new_json.len() + rest.len();
    let mut out = Vec::with_capacity(total);
    out.extend(&bytes[..8]);
    out.extend((total as u32).to_le_bytes());
    out.extend((new_json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(new_json);
    out.extend(rest);
    std::borrow::Cow::Owned(out)
}

/// Checks a glTF or GLB file's JSON for what the `gltf` crate would panic on or loop over.
///
/// # Errors
/// One line naming the field at fault.
pub fn check(bytes: &[u8]) -> Result<(), String> {
    let json = json_bytes(bytes)?;
    // Malformed JSON is the gltf crate's to describe.
    let Ok(root) = serde_json::from_slice::<Value>(json) else {
        return Ok(());
    };
    let c = Counts { root: &root };
    check_buffers(&c)?;
    check_meshes(&c)?;
    check_accessors(&c)?;
    check_textures_and_materials(&c)?;
    check_nodes(&c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn triangle() -> Value {
        json!({
            "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "buffers": [{"byteLength": 44}],
            "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
            ]
        })
    }

    fn refused(edit: impl Fn(&mut Value)) -> String {
        let mut v = triangle();
        edit(&mut v);
        check(&serde_json::to_vec(&v).expect("json")).expect_err("refused")
    }

    #[test]
    fn what_the_gltf_crate_panics_on_is_refused_by_name() {
        assert_eq!(
            check(&serde_json::to_vec(&triangle()).expect("json")),
            Ok(())
        );
        type Edit = Box<dyn Fn(&mut Value)>;
        let cases: [(&str, Edit); 8] = [
            (
                "byteStride",
                Box::new(|v| v["bufferViews"][0]["byteStride"] = json!(4)),
            ),
            (
                "unsigned integer",
                Box::new(|v| v["accessors"][1]["componentType"] = json!(5126)),
            ),
            (
                "attributes.POSITION",
                Box::new(|v| v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99)),
            ),
            (
                "0 accessors",
                Box::new(|v| {
                    v.as_object_mut().map(|o| o.remove("accessors"));
                }),
            ),
            (
                "own child",
                Box::new(|v| v["nodes"][0]["children"] = json!([0])),
            ),
            (
                "cycle",
                Box::new(|v| {
                    v["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
                }),
            ),
            (
                "both",
                Box::new(|v| {
                    v["nodes"] = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}]);
                }),
            ),
            (
                "needs",
                Box::new(|v| v["accessors"][0]["count"] = json!(1000)),
            ),
        ];
        for (words, edit) in cases {
            let e = refused(edit);
            assert!(e.contains(words), "{words}: {e}");
        }
    }
}
