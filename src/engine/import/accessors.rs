//! Attribute accessors read whatever their component type: floats, and the integer types
//! `KHR_mesh_quantization` allows (normalised or not), as `gltfpack` and other optimisers write
//! them. The `gltf` crate's readers assume the core spec's types.

use gltf::accessor::DataType;

/// The values of an accessor of `N` components per element, as f64; `None` for a sparse
/// accessor or one whose bytes lie outside its buffer.
pub fn read_components<const N: usize>(
    accessor: &gltf::Accessor<'_>,
    buffers: &[gltf::buffer::Data],
) -> Option<Vec<[f64; N]>> {
    if accessor.sparse().is_some() || accessor.dimensions().multiplicity() != N {
        return None;
    }
    let view = accessor.view()?;
    let data = &buffers.get(view.buffer().index())?.0;
    let size = accessor.data_type().size();
    let stride = view.stride().unwrap_or(size * N);
    let base = view.offset() + accessor.offset();
    let normalized = accessor.normalized();
    let read = |at: usize| -> Option<f64> {
        let b = data.get(at..at + size)?;
        Some(match accessor.data_type() {
            DataType::I8 => {
                let v = f64::from(b[0] as i8);
                if normalized { (v / 127.0).max(-1.0) } else { v }
            }
            DataType::U8 => {
                let v = f64::from(b[0]);
                if normalized { v / 255.0 } else { v }
            }
            DataType::I16 => {
                let v = f64::from(i16::from_le_bytes([b[0], b[1]]));
                if normalized {
                    (v / 32767.0).max(-1.0)
                } else {
                    v
                }
            }
            DataType::U16 => {
                let v = f64::from(u16::from_le_bytes([b[0], b[1]]));
                if normalized { v / 65535.0 } else { v }
            }
            DataType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            DataType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        })
    };
    (0..accessor.count())
        .map(|i| {
            let at = base + i * stride;
            let mut out = [0.0; N];
            for (c, o) in out.iter_mut().enumerate() {
                *o = read(at + c * size)?;
            }
            Some(out)
        })
        .collect()
}
