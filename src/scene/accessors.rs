//! Checks of every accessor the loader reads, before the gltf crate's reader touches its bytes:
//! the type and component type its use allows, normalisation, count, stride, offsets, the
//! view inside its buffer, and sparse indices inside the accessor. The reader assumes all of
//! these (a debug build panics, a release build reads past the view or wraps).
//!
//! Also the reading of checked accessors as floats, dequantised (`read_floats`): the gltf
//! crate's `read_positions` and its kin read every accessor as f32, whatever its type.

use gltf::accessor::{DataType, Dimensions, Item, Iter};

/// What a use of an accessor allows.
pub struct Usage {
    pub name: &'static str,
    pub dimensions: &'static [Dimensions],
    /// Component types, each with whether it must be normalised (floats never are); a type
    /// listed twice may be either.
    pub components: &'static [(DataType, bool)],
    /// Vertex attributes may be interleaved (byteStride); indices are tightly packed.
    pub vertex: bool,
}

const FLOAT: (DataType, bool) = (DataType::F32, false);
const UNORM8: (DataType, bool) = (DataType::U8, true);
const UNORM16: (DataType, bool) = (DataType::U16, true);
const SNORM8: (DataType, bool) = (DataType::I8, true);
const SNORM16: (DataType, bool) = (DataType::I16, true);
const I8: (DataType, bool) = (DataType::I8, false);
const U8: (DataType, bool) = (DataType::U8, false);
const I16: (DataType, bool) = (DataType::I16, false);
const U16: (DataType, bool) = (DataType::U16, false);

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
// KHR_mesh_quantization's component types for each attribute (its table "Extending mesh
// attributes" and "Extending morph target attributes").

/// POSITION with `KHR_mesh_quantization`: integers, normalised or not (the node's transform
/// dequantises them).
pub const QUANTIZED_POSITION: Usage = Usage {
    components: &[FLOAT, I8, SNORM8, U8, UNORM8, I16, SNORM16, U16, UNORM16],
    ..POSITION
};
/// NORMAL with `KHR_mesh_quantization`: normalised signed bytes or shorts.
pub const QUANTIZED_NORMAL: Usage = Usage {
    components: &[FLOAT, SNORM8, SNORM16],
    ..NORMAL
};
/// TANGENT with `KHR_mesh_quantization`: normalised signed bytes or shorts.
pub const QUANTIZED_TANGENT: Usage = Usage {
    components: &[FLOAT, SNORM8, SNORM16],
    ..TANGENT
};
/// TEXCOORD_n with `KHR_mesh_quantization`: integers, normalised or not (a texture transform
/// dequantises them).
pub const QUANTIZED_TEXCOORD: Usage = Usage {
    components: &[FLOAT, I8, SNORM8, U8, UNORM8, I16, SNORM16, U16, UNORM16],
    ..TEXCOORD
};
/// A morph target's POSITION displacements.
pub const TARGET_POSITION: Usage = Usage {
    name: "target POSITION",
    dimensions: &[Dimensions::Vec3],
    components: &[FLOAT],
    vertex: true,
};
/// A morph target's NORMAL displacements.
pub const TARGET_NORMAL: Usage = Usage {
    name: "target NORMAL",
    ..TARGET_POSITION
};
/// A morph target's TANGENT displacements (xyz only).
pub const TARGET_TANGENT: Usage = Usage {
    name: "target TANGENT",
    ..TARGET_POSITION
};
/// Morph target POSITION displacements with `KHR_mesh_quantization`.
pub const QUANTIZED_TARGET_POSITION: Usage = Usage {
    components: &[FLOAT, I8, SNORM8, I16, SNORM16],
    ..TARGET_POSITION
};
/// Morph target NORMAL displacements with `KHR_mesh_quantization`.
pub const QUANTIZED_TARGET_NORMAL: Usage = Usage {
    components: &[FLOAT, SNORM8, SNORM16],
    ..TARGET_NORMAL
};
/// Morph target TANGENT displacements with `KHR_mesh_quantization`.
pub const QUANTIZED_TARGET_TANGENT: Usage = Usage {
    components: &[FLOAT, SNORM8, SNORM16],
    ..TARGET_TANGENT
};
/// JOINTS_n: indices into the skin's joints.
pub const JOINTS: Usage = Usage {
    name: "JOINTS",
    dimensions: &[Dimensions::Vec4],
    components: &[U8, U16],
    vertex: true,
};
/// WEIGHTS_n: each joint's influence.
pub const WEIGHTS: Usage = Usage {
    name: "WEIGHTS",
    dimensions: &[Dimensions::Vec4],
    components: &[FLOAT, UNORM8, UNORM16],
    vertex: true,
};
/// A skin's inverseBindMatrices.
pub const INVERSE_BIND_MATRICES: Usage = Usage {
    name: "inverseBindMatrices",
    dimensions: &[Dimensions::Mat4],
    components: &[FLOAT],
    vertex: true,
};
/// An animation sampler's input: key times in seconds.
pub const ANIMATION_INPUT: Usage = Usage {
    name: "input",
    dimensions: &[Dimensions::Scalar],
    components: &[FLOAT],
    vertex: true,
};
/// The output of a sampler animating translation or scale.
pub const ANIMATION_VEC3: Usage = Usage {
    name: "output",
    dimensions: &[Dimensions::Vec3],
    components: &[FLOAT],
    vertex: true,
};
/// The output of a sampler animating rotation (quaternions, xyzw).
pub const ANIMATION_ROTATION: Usage = Usage {
    name: "output",
    dimensions: &[Dimensions::Vec4],
    components: &[FLOAT, SNORM8, UNORM8, SNORM16, UNORM16],
    vertex: true,
};
/// The output of a sampler animating morph target weights.
pub const ANIMATION_WEIGHTS: Usage = Usage {
    name: "output",
    dimensions: &[Dimensions::Scalar],
    components: &[FLOAT, SNORM8, UNORM8, SNORM16, UNORM16],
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
    let normalized = acc.normalized();
    let same_type = |&&(c, _): &&(DataType, bool)| c == data;
    let exact = usage
        .components
        .iter()
        .find(|(c, n)| *c == data && *n == normalized);
    match exact.or_else(|| usage.components.iter().find(same_type)) {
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
        Some((_, must)) if *must != normalized => {
            return Err(format!(
                "{at}: {data:?} components must {}be normalized",
                if *must { "" } else { "not " }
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

/// A component type an accessor may hold, and its value as a float.
trait Component: Item + Copy {
    /// glTF's dequantisation where `normalized` (signed: max(c / (2^(b−1) − 1), −1); unsigned:
    /// c / (2^b − 1)), else the integer's value.
    fn to_f32(self, normalized: bool) -> f32;
}

impl Component for f32 {
    fn to_f32(self, _: bool) -> f32 {
        self
    }
}

macro_rules! integer_component {
    ($t:ty, $max:expr) => {
        impl Component for $t {
            fn to_f32(self, normalized: bool) -> f32 {
                if normalized {
                    (self as f32 / $max).max(-1.0)
                } else {
                    self as f32
                }
            }
        }
    };
}
integer_component!(i8, 127.0);
integer_component!(u8, 255.0);
integer_component!(i16, 32767.0);
integer_component!(u16, 65535.0);
integer_component!(u32, 4294967295.0);

/// `acc`'s elements of `N` components of type `T` as floats.
fn read_as<T: Component, const N: usize>(
    acc: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
) -> Vec<[f32; N]>
where
    [T; N]: Item,
{
    let normalized = acc.normalized();
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    Iter::<[T; N]>::new(acc.clone(), get)
        .map(|it| it.map(|e| e.map(|c| c.to_f32(normalized))).collect())
        .unwrap_or_default()
}

/// The elements of `acc` (of `N` components, passed by `check`) as floats: normalised integers
/// dequantised, other integers as their values, sparse values applied.
pub fn read_floats<const N: usize>(
    acc: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
) -> Vec<[f32; N]>
where
    [f32; N]: Item,
    [i8; N]: Item,
    [u8; N]: Item,
    [i16; N]: Item,
    [u16; N]: Item,
    [u32; N]: Item,
{
    debug_assert_eq!(acc.dimensions().multiplicity(), N);
    match acc.data_type() {
        DataType::F32 => read_as::<f32, N>(acc, buffers),
        DataType::I8 => read_as::<i8, N>(acc, buffers),
        DataType::U8 => read_as::<u8, N>(acc, buffers),
        DataType::I16 => read_as::<i16, N>(acc, buffers),
        DataType::U16 => read_as::<u16, N>(acc, buffers),
        DataType::U32 => read_as::<u32, N>(acc, buffers),
    }
}

/// The elements of a scalar accessor `acc` (passed by `check`) as floats, as `read_floats`.
pub fn read_scalars(acc: &gltf::Accessor, buffers: &[gltf::buffer::Data]) -> Vec<f32> {
    fn read<T: Component>(acc: &gltf::Accessor, buffers: &[gltf::buffer::Data]) -> Vec<f32> {
        let normalized = acc.normalized();
        let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
        Iter::<T>::new(acc.clone(), get)
            .map(|it| it.map(|c| c.to_f32(normalized)).collect())
            .unwrap_or_default()
    }
    match acc.data_type() {
        DataType::F32 => read::<f32>(acc, buffers),
        DataType::I8 => read::<i8>(acc, buffers),
        DataType::U8 => read::<u8>(acc, buffers),
        DataType::I16 => read::<i16>(acc, buffers),
        DataType::U16 => read::<u16>(acc, buffers),
        DataType::U32 => read::<u32>(acc, buffers),
    }
}

/// The elements of a MAT4 accessor `acc` (passed by `check`), column-major.
pub fn read_matrices(acc: &gltf::Accessor, buffers: &[gltf::buffer::Data]) -> Vec<[[f32; 4]; 4]> {
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    Iter::<[[f32; 4]; 4]>::new(acc.clone(), get)
        .map(Iterator::collect)
        .unwrap_or_default()
}
