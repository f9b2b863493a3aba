//! `EXT_meshopt_compression`: buffer views whose bytes are stored compressed, decoded with
//! meshoptimizer's codecs and filters (the `meshopt` crate) before any accessor reads them.
//!
//! A compressed view names, in its extension object, the buffer range that holds the stream,
//! the element size and count it decodes to, the codec (`mode`: ATTRIBUTES, TRIANGLES or
//! INDICES) and, for attributes, a filter applied after it (`filter`: NONE, OCTAHEDRAL,
//! QUATERNION or EXPONENTIAL). Its own `buffer` and `byteOffset` name a fallback: uncompressed
//! data for loaders without the extension, or a placeholder buffer without data. Each decoded
//! view is appended to one new buffer (after the file's own), and the view is pointed at its
//! place there in the document's JSON: the accessors then read it exactly as an uncompressed
//! view. A buffer only compressed views name as their fallback is never read
//! (`unread_buffers`), so a placeholder without a `uri` is not an error.
//!
//! Everything the extension's spec makes invalid is refused with the view's index: a missing or
//! negative field, an unknown mode or filter, a byteStride the mode or filter forbids, a size
//! (count × byteStride) that overflows or differs from the view's byteLength, a stream outside
//! its buffer or one that does not decode.

use gltf::json::validation::USize64;
use serde_json::Value;

/// The extension's name: in `extensionsUsed`, on a buffer view, and on a fallback buffer.
pub(super) const EXTENSION: &str = "EXT_meshopt_compression";

/// No valid stream decodes to more than this many times its own length: an attribute stream
/// holds at least one byte of group headers for each 4 groups of 16 elements of each byte of
/// the element (2 bits per 16 bytes of output, 1/64), a triangle stream one byte per triangle
/// (at most 12 bytes of output) and an index stream one per index (at most 4). Checked before
/// the output is allocated, so a small file cannot ask for any amount of memory.
const MAX_EXPANSION: u64 = 64;

/// The codec of a compressed view (its `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Attributes,
    Triangles,
    Indices,
}

impl Mode {
    /// The first byte of a stream of this mode, as the extension's bitstream specifies it
    /// (meshoptimizer's decoders also take versions the extension does not allow).
    fn header(self) -> u8 {
        match self {
            Mode::Attributes => 0xa0,
            Mode::Triangles => 0xe1,
            Mode::Indices => 0xd1,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Mode::Attributes => "ATTRIBUTES",
            Mode::Triangles => "TRIANGLES",
            Mode::Indices => "INDICES",
        }
    }
}

/// The filter applied to decoded attributes (its `filter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Filter {
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

/// A view's extension object, read and checked against the spec's rules.
#[derive(Debug)]
struct Compressed {
    buffer: usize,
    offset: u64,
    length: u64,
    stride: usize,
    count: usize,
    mode: Mode,
    filter: Filter,
}

/// The extension object of `view`, if it is compressed.
fn extension(view: &gltf::json::buffer::View) -> Option<&Value> {
    view.extensions.as_ref()?.others.get(EXTENSION)
}

/// Whether buffer `buffer` says it is a fallback (`"fallback": true`).
fn is_fallback(buffer: &gltf::json::Buffer) -> bool {
    let ext = buffer
        .extensions
        .as_ref()
        .and_then(|e| e.others.get(EXTENSION));
    ext.is_some_and(|e| e["fallback"] == Value::Bool(true))
}

/// For each buffer of `root`, whether the loader need not read it: buffer views name it, and
/// every one of them is compressed (it is only their fallback). A buffer marked as a fallback
/// that an uncompressed view reads, or that holds a compressed stream, is an error (the spec
/// forbids both).
pub(super) fn unread_buffers(root: &gltf::json::Root) -> Result<Vec<bool>, String> {
    let n = root.buffers.len();
    let (mut named, mut read) = (vec![false; n], vec![false; n]);
    for (v, view) in root.buffer_views.iter().enumerate() {
        let b = view.buffer.value();
        let Some(ext) = extension(view) else {
            if let Some(buffer) = root.buffers.get(b) {
                if is_fallback(buffer) {
                    return Err(format!(
                        "buffer view {v} is not compressed, yet it reads buffer {b}, which is \
                         marked as {EXTENSION}'s fallback (only compressed views may name it)"
                    ));
                }
            }
            mark(&mut read, b);
            continue;
        };
        mark(&mut named, b);
        if let Some(source) = ext["buffer"].as_u64() {
            let s = source as usize;
            if root.buffers.get(s).is_some_and(is_fallback) {
                return Err(format!(
                    "buffer view {v}: its {EXTENSION} stream is in buffer {s}, which is marked as \
                     a fallback (a fallback buffer holds no compressed data)"
                ));
            }
            mark(&mut read, s);
        }
    }
    Ok((0..n).map(|b| named[b] && !read[b]).collect())
}

/// Sets `flags[i]`, where there is one (a buffer index past the file's is reported elsewhere).
fn mark(flags: &mut [bool], i: usize) {
    if let Some(f) = flags.get_mut(i) {
        *f = true;
    }
}

/// Decodes every compressed view of `document` into a new buffer appended to `buffers` (the
/// data of the document's buffers, as loaded, those of `unread_buffers` empty) and returns the
/// document with those views pointing at it. A document without compressed views comes back as
/// it was.
pub(super) fn decode_views(
    document: gltf::Document,
    buffers: &mut Vec<gltf::buffer::Data>,
) -> Result<gltf::Document, String> {
    if !document
        .as_json()
        .buffer_views
        .iter()
        .any(|v| extension(v).is_some())
    {
        return Ok(document);
    }
    let mut root = document.into_json();
    let new_buffer = root.buffers.len();
    let mut decoded: Vec<u8> = Vec::new();
    for (v, view) in root.buffer_views.iter_mut().enumerate() {
        let Some(ext) = extension(view) else { continue };
        let at = format!("buffer view {v}: {EXTENSION}");
        let c = parse(ext, view).map_err(|m| format!("{at}: {m}"))?;
        let Some(declared) = root.buffers.get(c.buffer).map(|b| b.byte_length.0) else {
            return Err(format!(
                "{at}: its stream is in buffer {}, and the file has {} buffers",
                c.buffer,
                root.buffers.len()
            ));
        };
        let bytes = decode(&c, buffers, declared).map_err(|m| format!("{at}: {m}"))?;
        // Each view starts 4-byte aligned, as the components it holds need.
        decoded.resize(decoded.len().next_multiple_of(4), 0);
        view.buffer = gltf::json::Index::new(new_buffer as u32);
        view.byte_offset = Some(USize64(decoded.len() as u64));
        decoded.extend_from_slice(&bytes);
    }
    let buffer: gltf::json::Buffer =
        serde_json::from_value(serde_json::json!({ "byteLength": decoded.len() }))
            .map_err(|e| format!("cannot describe the decoded views' buffer: {e}"))?;
    root.buffers.push(buffer);
    decoded.resize(decoded.len().next_multiple_of(4), 0);
    buffers.push(gltf::buffer::Data(decoded));
    // The document was valid and still is: each view now lies inside the new buffer.
    Ok(gltf::Document::from_json_without_validation(root))
}

/// A non-negative integer field `name` of `ext`; None where it is absent.
fn integer(ext: &Value, name: &str) -> Result<Option<u64>, String> {
    match &ext[name] {
        Value::Null => Ok(None),
        v => v
            .as_u64()
            .map(Some)
            .ok_or_else(|| format!("{name} {v} is not a non-negative integer")),
    }
}

/// A field the spec requires.
fn required(ext: &Value, name: &str) -> Result<u64, String> {
    integer(ext, name)?.ok_or_else(|| format!("it has no {name}, which is required"))
}

/// The extension object `ext` of `view`, checked against the spec's rules but for its source
/// range (`decode` checks that against the data).
fn parse(ext: &Value, view: &gltf::json::buffer::View) -> Result<Compressed, String> {
    if !ext.is_object() {
        return Err(format!("the extension is {ext}, not an object"));
    }
    let mode = match &ext["mode"] {
        Value::String(s) if s == "ATTRIBUTES" => Mode::Attributes,
        Value::String(s) if s == "TRIANGLES" => Mode::Triangles,
        Value::String(s) if s == "INDICES" => Mode::Indices,
        Value::Null => return Err("it has no mode, which is required".into()),
        other => {
            return Err(format!(
                "mode {other} is not one of \"ATTRIBUTES\", \"TRIANGLES\", \"INDICES\""
            ))
        }
    };
    let filter = match &ext["filter"] {
        Value::Null => Filter::None,
        Value::String(s) if s == "NONE" => Filter::None,
        Value::String(s) if s == "OCTAHEDRAL" => Filter::Octahedral,
        Value::String(s) if s == "QUATERNION" => Filter::Quaternion,
        Value::String(s) if s == "EXPONENTIAL" => Filter::Exponential,
        other => {
            return Err(format!(
                "filter {other} is not one of \"NONE\", \"OCTAHEDRAL\", \"QUATERNION\", \
                 \"EXPONENTIAL\""
            ))
        }
    };
    let too_large = |name: &str, v: u64| format!("{name} {v} is too large");
    let buffer = required(ext, "buffer")?;
    let stride = required(ext, "byteStride")?;
    let count = required(ext, "count")?;
    let c = Compressed {
        buffer: usize::try_from(buffer).map_err(|_| too_large("buffer", buffer))?,
        offset: integer(ext, "byteOffset")?.unwrap_or(0),
        length: required(ext, "byteLength")?,
        stride: usize::try_from(stride).map_err(|_| too_large("byteStride", stride))?,
        count: usize::try_from(count).map_err(|_| too_large("count", count))?,
        mode,
        filter,
    };
    check_layout(&c, view)?;
    Ok(c)
}

/// The spec's rules on byteStride, count and filter for `c`'s mode, and on the size it decodes
/// to against its view's.
fn check_layout(c: &Compressed, view: &gltf::json::buffer::View) -> Result<(), String> {
    let (mode, stride) = (c.mode.name(), c.stride);
    match c.mode {
        Mode::Attributes if stride == 0 || stride > 256 || !stride.is_multiple_of(4) => {
            return Err(format!(
                "byteStride {stride} is not a multiple of 4 between 4 and 256, as {mode} needs"
            ))
        }
        Mode::Triangles | Mode::Indices if stride != 2 && stride != 4 => {
            return Err(format!(
                "byteStride {stride} is not 2 or 4, as {mode} needs"
            ))
        }
        Mode::Triangles | Mode::Indices if c.filter != Filter::None => {
            return Err(format!(
                "filter {:?} is not allowed with {mode} (only ATTRIBUTES take a filter)",
                c.filter
            ))
        }
        Mode::Triangles if !c.count.is_multiple_of(3) => {
            return Err(format!(
                "count {} is not a multiple of 3, as TRIANGLES needs",
                c.count
            ))
        }
        _ => {}
    }
    match c.filter {
        Filter::Octahedral if stride != 4 && stride != 8 => {
            return Err(format!(
                "byteStride {stride} is not 4 or 8, as the OCTAHEDRAL filter needs"
            ))
        }
        Filter::Quaternion if stride != 8 => {
            return Err(format!(
                "byteStride {stride} is not 8, as the QUATERNION filter needs"
            ))
        }
        _ => {}
    }
    if let Some(s) = view.byte_stride {
        if s.0 != stride {
            return Err(format!(
                "byteStride {stride} differs from the buffer view's own byteStride {}",
                s.0
            ));
        }
    }
    let size = c
        .count
        .checked_mul(stride)
        .ok_or_else(|| format!("count {} × byteStride {stride} overflows", c.count))?;
    if size as u64 != view.byte_length.0 {
        return Err(format!(
            "count {} × byteStride {stride} is {size} bytes, but the buffer view's byteLength \
             is {}",
            c.count, view.byte_length.0
        ));
    }
    if size as u64 > c.length.saturating_mul(MAX_EXPANSION) {
        return Err(format!(
            "{size} bytes cannot come from a stream of {} (at most {MAX_EXPANSION} times its \
             length)",
            c.length
        ));
    }
    Ok(())
}

/// `c`'s stream, decoded and filtered: `c.count` × `c.stride` bytes. `declared` is its buffer's
/// byteLength.
fn decode(
    c: &Compressed,
    buffers: &[gltf::buffer::Data],
    declared: u64,
) -> Result<Vec<u8>, String> {
    let have = buffers
        .get(c.buffer)
        .map_or(0, |d| d.len() as u64)
        .min(declared);
    let end = c.offset.checked_add(c.length).filter(|&e| e <= have);
    let Some(end) = end else {
        return Err(format!(
            "its stream (byteOffset {}, byteLength {}) is not inside buffer {}, which has {have} \
             bytes",
            c.offset, c.length, c.buffer
        ));
    };
    // Inside a buffer that is in memory, so both ends fit a usize.
    let stream = &buffers[c.buffer].0[c.offset as usize..end as usize];
    let mode = c.mode.name();
    match stream.first() {
        None => return Err(format!("its {mode} stream is empty")),
        Some(&h) if h != c.mode.header() => {
            return Err(format!(
                "its {mode} stream begins with byte {h:#04x}, not {:#04x} (the only format \
                 version the extension allows)",
                c.mode.header()
            ))
        }
        Some(_) => {}
    }
    let bytes = match c.mode {
        Mode::Attributes => attributes(stream, c.count, c.stride, c.filter),
        Mode::Triangles if c.stride == 2 => meshopt::decode_index_buffer::<u16>(stream, c.count)
            .map(|v| bytemuck::cast_slice(&v).to_vec()),
        Mode::Triangles => meshopt::decode_index_buffer::<u32>(stream, c.count)
            .map(|v| bytemuck::cast_slice(&v).to_vec()),
        Mode::Indices if c.stride == 2 => meshopt::decode_index_sequence::<u16>(stream, c.count)
            .map(|v| bytemuck::cast_slice(&v).to_vec()),
        Mode::Indices => meshopt::decode_index_sequence::<u32>(stream, c.count)
            .map(|v| bytemuck::cast_slice(&v).to_vec()),
    };
    bytes.map_err(|e| {
        let why = match e {
            meshopt::Error::Native(-1) => "its header is not one the decoder knows".into(),
            meshopt::Error::Native(-2) => "it is truncated or corrupt".into(),
            meshopt::Error::Native(-3) => {
                "its data does not end where its tail begins (a byteLength that does not match \
                 the stream)"
                    .into()
            }
            other => other.to_string(),
        };
        format!(
            "its {mode} stream of {} bytes does not decode to {} elements of {} bytes: {why}",
            stream.len(),
            c.count,
            c.stride
        )
    })
}

/// An ATTRIBUTES stream decoded to `count` elements of `stride` bytes (a multiple of 4, at most
/// 256: `check_layout`), then `filter`ed in place.
fn attributes(
    stream: &[u8],
    count: usize,
    stride: usize,
    filter: Filter,
) -> meshopt::Result<Vec<u8>> {
    // Words, so that the filters may read the output as 16- and 32-bit components.
    let mut out = vec![0u32; count * stride / 4];
    // SAFETY: `out` holds count × stride bytes, all the decoder writes; `stream` is a live slice
    // of `stream.len()` bytes, all it reads (it checks every read against that length, for
    // untrusted input); `stride` is a multiple of 4 at most 256, as the decoder requires
    // (`check_layout`). Nothing else refers to either during the call.
    let code = unsafe {
        meshopt::ffi::meshopt_decodeVertexBuffer(
            out.as_mut_ptr().cast(),
            count,
            stride,
            stream.as_ptr(),
            stream.len(),
        )
    };
    if code != 0 {
        return Err(meshopt::Error::Native(code));
    }
    match (filter, stride) {
        (Filter::None, _) => {}
        (Filter::Octahedral, 4) => {
            meshopt::decode_filter_oct::<i8>(bytemuck::cast_slice_mut(&mut out));
        }
        (Filter::Octahedral, _) => {
            meshopt::decode_filter_oct::<i16>(bytemuck::cast_slice_mut(&mut out));
        }
        (Filter::Quaternion, _) => meshopt::decode_filter_quat(bytemuck::cast_slice_mut(&mut out)),
        // Each 32-bit component is decoded alone, whatever the element's size.
        (Filter::Exponential, _) => {
            meshopt::decode_filter_exp::<1>(bytemuck::cast_slice_mut(&mut out));
        }
    }
    Ok(bytemuck::cast_slice(&out).to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(length: u64, stride: Option<usize>) -> gltf::json::buffer::View {
        let mut v = serde_json::json!({"buffer": 0, "byteLength": length});
        if let Some(s) = stride {
            v["byteStride"] = s.into();
        }
        serde_json::from_value(v).unwrap()
    }

    fn ext(mode: &str, filter: &str, stride: usize, count: usize) -> Value {
        serde_json::json!({
            "buffer": 0, "byteLength": 100, "byteStride": stride, "count": count,
            "mode": mode, "filter": filter
        })
    }

    fn parse_error(ext: &Value, view: &gltf::json::buffer::View) -> String {
        parse(ext, view).expect_err("should be refused")
    }

    #[test]
    fn gltf_meshopt_layout_rules() {
        let v = view(48, None);
        assert!(parse(&ext("ATTRIBUTES", "NONE", 12, 4), &v).is_ok());
        assert!(parse_error(&ext("ATTRIBUTES", "NONE", 6, 8), &v).contains("multiple of 4"));
        assert!(parse_error(&ext("TRIANGLES", "NONE", 8, 6), &v).contains("not 2 or 4"));
        assert!(
            parse_error(&ext("TRIANGLES", "NONE", 4, 4), &view(16, None))
                .contains("not a multiple of 3")
        );
        assert!(parse_error(&ext("INDICES", "OCTAHEDRAL", 4, 12), &v).contains("not allowed"));
        assert!(parse_error(&ext("ATTRIBUTES", "QUATERNION", 4, 12), &v).contains("not 8"));
        assert!(parse_error(&ext("ATTRIBUTES", "OCTAHEDRAL", 12, 4), &v).contains("not 4 or 8"));
        assert!(parse_error(&ext("ATTRIBUTES", "COLOR", 4, 12), &v).contains("filter \"COLOR\""));
        assert!(parse_error(&ext("LINES", "NONE", 4, 12), &v).contains("mode \"LINES\""));
        assert!(parse_error(&ext("ATTRIBUTES", "NONE", 12, 5), &v).contains("byteLength is 48"));
        assert!(
            parse_error(&ext("ATTRIBUTES", "NONE", 12, 4), &view(48, Some(16)))
                .contains("own byteStride 16")
        );
        let huge = ext("ATTRIBUTES", "NONE", 256, usize::MAX / 2);
        assert!(parse_error(&huge, &v).contains("overflows"));
        let mut short = ext("ATTRIBUTES", "NONE", 16, 1000);
        short["byteLength"] = 10.into();
        assert!(parse_error(&short, &view(16000, None)).contains("at most 64 times"));
        let mut negative = ext("ATTRIBUTES", "NONE", 12, 4);
        negative["byteOffset"] = (-4).into();
        assert!(parse_error(&negative, &v).contains("byteOffset -4 is not a non-negative"));
        let mut missing = ext("ATTRIBUTES", "NONE", 12, 4);
        missing.as_object_mut().unwrap().remove("count");
        assert!(parse_error(&missing, &v).contains("no count"));
    }

    #[test]
    fn gltf_meshopt_filters_decode_what_the_encoders_wrote() {
        // Unit quaternions through the QUATERNION filter, and floats through EXPONENTIAL.
        let q = [
            [0.0f32, 0.0, 0.0, 1.0],
            [0.5, -0.5, 0.5, 0.5],
            [0.6, 0.0, 0.0, 0.8],
        ];
        let encoded = meshopt::encode_filter_quat(&q, 12);
        let stream = meshopt::encode_vertex_buffer_level(&encoded, 2, Some(0)).expect("encodes");
        let bytes = attributes(&stream, q.len(), 8, Filter::Quaternion).expect("decodes");
        let got: &[[i16; 4]] = bytemuck::cast_slice(&bytes);
        for (g, want) in got.iter().zip(q) {
            for (c, w) in g.iter().zip(want) {
                assert!((*c as f32 / 32767.0 - w).abs() < 2e-3, "{got:?} vs {q:?}");
            }
        }
        let f = [[1.5f32, -2.25, 1e-3], [100.0, 0.0, -7.0]];
        let encoded = meshopt::encode_filter_exp(&f, 24, meshopt::EncodeExpMode::Separate);
        let stream = meshopt::encode_vertex_buffer_level(&encoded, 2, Some(0)).expect("encodes");
        let bytes = attributes(&stream, f.len(), 12, Filter::Exponential).expect("decodes");
        let got: &[[f32; 3]] = bytemuck::cast_slice(&bytes);
        for (g, want) in got.iter().zip(f) {
            for (c, w) in g.iter().zip(want) {
                assert!((c - w).abs() <= w.abs() * 1e-6, "{got:?} vs {f:?}");
            }
        }
    }
}
