//! Checks of every accessor the loader reads, before the gltf crate's reader touches its bytes:
//! the type and component type its use allows, normalisation, count, stride, offsets, the
//! view inside its buffer, and sparse indices inside the accessor. The reader assumes all of
//! these (a debug build panics, a release build reads past the view or wraps).

use gltf::accessor::{DataType, Dimensions};

/// What a use of an accessor allows.
pub struct Usage {
    pub name: &'static str,
    pub dimensions: &'static [Dimensions],
    /// Component types, each with whether it must be normalised (floats never are).
    pub components: &'static [(DataType, bool)],
    /// Vertex attributes may be interleaved (byteStride); indices are tightly packed.
    pub vertex: bool,
}

const FLOAT: (DataType, bool) = (DataType::F32, false);
const UNORM8: (DataType, bool) = (DataType::U8, true);
const UNORM16: (DataType, bool) = (DataType::U16, true);

pub const POSITION: Usage = Usage {
    name: "POSITION",
    dimensions: &[Dimensions::Vec3],
    components: &[FLOAT],
    vertex: true,
};
pub const NORMAL: Usage = Usage {
    name: "NORMAL",
    dimensions: &[Dimensions::Vec3],
    components: &[FLOAT],
    vertex: true,
};
pub const TANGENT: Usage = Usage {
    name: "TANGENT",
    dimensions: &[Dimensions::Vec4],
    components: &[FLOAT],
    vertex: true,
};
pub const TEXCOORD: Usage = Usage {
    name: "TEXCOORD",
    dimensions: &[Dimensions::Vec2],
    components: &[FLOAT, UNORM8, UNORM16],
    vertex: true,
};
pub const COLOR: Usage = Usage {
    name: "COLOR_0",
    dimensions: &[Dimensions::Vec3, Dimensions::Vec4],
    components: &[FLOAT, UNORM8, UNORM16],
    vertex: true,
};
pub const INDICES: Usage = Usage {
    name: "indices",
    dimensions: &[Dimensions::Scalar],
    components: &[
        (DataType::U8, false),
        (DataType::U16, false),
        (DataType::U32, false),
    ],
    vertex: false,
};

/// The most elements an accessor may hold (2^31: more than any buffer glTF can address holds).
const MAX_COUNT: usize = 1 << 31;
/// The most elements of an accessor without a buffer view (all zeros but for sparse values):
/// its size comes from no file, so a count alone could ask for any amount of memory.
const MAX_ZERO_COUNT: usize = 1 << 24;

/// `buffers` are the loaded buffers (each at least its declared byteLength).
pub fn check(
    acc: &gltf::Accessor,
    usage: &Usage,
    buffers: &[gltf::buffer::Data],
) -> Result<(), String> {
    let at = format!("{} (accessor {})", usage.name, acc.index());
    let (dims, data) = (acc.dimensions(), acc.data_type());
    if !usage.dimensions.contains(&dims) {
        return Err(format!(
            "{at}: type {dims:?} is not allowed (glTF allows {:?})",
            usage.dimensions
        ));
    }
    match usage.components.iter().find(|(c, _)| *c == data) {
        None => {
            let allowed: Vec<String> = usage
                .components
                .iter()
                .map(|(c, n)| format!("{c:?}{}", if *n { " normalized" } else { "" }))
                .collect();
            return Err(format!(
                "{at}: component type {data:?} is not allowed (glTF allows {})",
                allowed.join(", ")
            ));
        }
        Some((_, normalized)) if *normalized != acc.normalized() => {
            return Err(format!(
                "{at}: {data:?} components must {}be normalized",
                if *normalized { "" } else { "not " }
            ));
        }
        Some(_) => {}
    }
    let count = acc.count();
    if count == 0 || count > MAX_COUNT {
        return Err(format!(
            "{at}: count {count} is not between 1 and {MAX_COUNT}"
        ));
    }
    let component = data.size();
    let element = component * dims.multiplicity();
    if acc.view().is_none() && count > MAX_ZERO_COUNT {
        return Err(format!(
            "{at}: {count} elements without a buffer view (at most {MAX_ZERO_COUNT})"
        ));
    }
    if let Some(view) = acc.view() {
        let span = view_span(&view, buffers, &at)?;
        let stride = match view.stride() {
            None => element,
            Some(_) if !usage.vertex => {
                return Err(format!(
                    "{at}: buffer view {} has a byteStride, which index data may not have",
                    view.index()
                ))
            }
            Some(s) if s < element || s > 252 || !s.is_multiple_of(4) => {
                return Err(format!(
                    "{at}: byteStride {s} of buffer view {} is not a multiple of 4 between {element} (the element) and 252",
                    view.index()
                ))
            }
            Some(s) => s,
        };
        if !acc.offset().is_multiple_of(component) {
            return Err(format!(
                "{at}: byteOffset {} is not a multiple of its component size {component}",
                acc.offset()
            ));
        }
        let needed = (count as u64 - 1) * stride as u64 + element as u64 + acc.offset() as u64;
        if needed > span as u64 {
            return Err(format!(
                "{at}: {count} elements of {element} bytes (stride {stride}) from byteOffset {} need {needed} bytes; buffer view {} has {span}",
                acc.offset(),
                view.index()
            ));
        }
    }
    if let Some(sparse) = acc.sparse() {
        check_sparse(&sparse, count, element, buffers, &at)?;
    }
    Ok(())
}

/// A view's byteLength, once its range is inside its buffer's data.
fn view_span(
    view: &gltf::buffer::View,
    buffers: &[gltf::buffer::Data],
    at: &str,
) -> Result<usize, String> {
    let buffer = view.buffer();
    let have = buffers.get(buffer.index()).map_or(0, |d| d.len()) as u64;
    let end = view.offset() as u64 + view.length() as u64;
    if end > have.min(buffer.length() as u64) {
        return Err(format!(
            "{at}: buffer view {} spans bytes {}..{end} of buffer {}, which has {}",
            view.index(),
            view.offset(),
            buffer.index(),
            have.min(buffer.length() as u64)
        ));
    }
    Ok(view.length())
}

fn check_sparse(
    sparse: &gltf::accessor::sparse::Sparse,
    count: usize,
    element: usize,
    buffers: &[gltf::buffer::Data],
    at: &str,
) -> Result<(), String> {
    use gltf::accessor::sparse::IndexType;
    let n = sparse.count();
    if n == 0 || n > count {
        return Err(format!(
            "{at}: sparse count {n} is not between 1 and the accessor's {count}"
        ));
    }
    let indices = sparse.indices();
    let size = match indices.index_type() {
        IndexType::U8 => 1,
        IndexType::U16 => 2,
        IndexType::U32 => 4,
    };
    let view = indices.view();
    let span = view_span(&view, buffers, at)?;
    if view.stride().is_some() {
        return Err(format!(
            "{at}: the sparse indices' buffer view has a byteStride"
        ));
    }
    let start = indices.offset() as u64;
    if start + (n * size) as u64 > span as u64 {
        return Err(format!(
            "{at}: {n} sparse indices of {size} bytes from byteOffset {start} overrun buffer view {} ({span} bytes)",
            view.index()
        ));
    }
    let values = sparse.values();
    let vview = values.view();
    let vspan = view_span(&vview, buffers, at)?;
    if vview.stride().is_some() {
        return Err(format!(
            "{at}: the sparse values' buffer view has a byteStride"
        ));
    }
    if values.offset() as u64 + (n * element) as u64 > vspan as u64 {
        return Err(format!(
            "{at}: {n} sparse values of {element} bytes from byteOffset {} overrun buffer view {} ({vspan} bytes)",
            values.offset(),
            vview.index()
        ));
    }
    // Every index inside the accessor (the reader writes the value at that element).
    let data = &buffers[view.buffer().index()].0;
    let base = view.offset() + indices.offset();
    let mut previous = None;
    for k in 0..n {
        let b = &data[base + k * size..base + (k + 1) * size];
        let i = match size {
            1 => b[0] as usize,
            2 => u16::from_le_bytes([b[0], b[1]]) as usize,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
        };
        if i >= count {
            return Err(format!(
                "{at}: sparse index {i} (entry {k}) is past the accessor's {count} elements"
            ));
        }
        if previous.is_some_and(|p| i <= p) {
            return Err(format!(
                "{at}: sparse indices must strictly increase (entry {k} is {i})"
            ));
        }
        previous = Some(i);
    }
    Ok(())
}
