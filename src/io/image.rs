//! Image files as plain pixels: linear RGB (`Vec3`, row-major, row 0 at the top) in OpenEXR and
//! Radiance HDR, and 8-bit RGB in PNG. What the pixels mean is the caller's (film, environment).

use super::MAX_PIXELS;
use crate::{Error, Result};
use glam::Vec3;
use std::io::Cursor;
use std::path::Path;

/// Linear RGB pixels read from a file.
pub struct RgbImage {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Row-major, row 0 at the top.
    pub pixels: Vec<Vec3>,
}

fn bad(path: &Path, message: String) -> Error {
    Error::Image {
        path: path.to_path_buf(),
        message,
    }
}

/// Reads the RGB channels of an EXR's first layer (at most `MAX_PIXELS`).
pub fn read_exr(path: &Path) -> Result<RgbImage> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            // Too large an image becomes an empty one, refused below.
            if res.width() as u64 * res.height() as u64 > MAX_PIXELS {
                return RgbImage {
                    width: 0,
                    height: 0,
                    pixels: Vec::new(),
                };
            }
            RgbImage {
                width: res.width() as u32,
                height: res.height() as u32,
                pixels: vec![Vec3::ZERO; res.width() * res.height()],
            }
        },
        |img: &mut RgbImage, p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width as usize;
            if let Some(px) = img.pixels.get_mut(p.y() * w + p.x()) {
                *px = Vec3::new(r, g, b);
            }
        },
    )
    .map_err(|e| match e {
        exr::error::Error::Io(io) => crate::Error::io(path, io),
        other => bad(path, format!("cannot read EXR: {other}")),
    })?;
    let img = image.layer_data.channel_data.pixels;
    if img.pixels.is_empty() {
        return Err(bad(
            path,
            format!("the image has no pixels or more than {MAX_PIXELS}"),
        ));
    }
    Ok(img)
}

/// The size of an EXR's first layer, from its header alone (None when it cannot be read).
pub fn exr_size(path: &Path) -> Option<(u64, u64)> {
    let meta = exr::meta::MetaData::read_from_file(path, false).ok()?;
    let h = meta.headers.first()?;
    Some((h.layer_size.0 as u64, h.layer_size.1 as u64))
}

/// An integer attribute of an EXR's headers, where one holds it.
pub fn exr_i32_attribute(path: &Path, name: &str) -> Option<i32> {
    let meta = exr::meta::MetaData::read_from_file(path, false).ok()?;
    let mut found = None;
    for h in &meta.headers {
        if let Some(exr::meta::attribute::AttributeValue::I32(n)) = h
            .own_attributes
            .other
            .get(&exr::meta::attribute::Text::from(name))
        {
            found = Some(*n);
        }
    }
    found
}

/// RGB pixels as the bytes of a one-layer EXR, with an integer header attribute where given
/// (`path` names the file in an error). The same pixels give the same bytes.
pub fn encode_exr(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[Vec3],
    attribute: Option<(&str, i32)>,
) -> Result<Vec<u8>> {
    use exr::prelude::*;
    let w = width as usize;
    let mut image = Image::from_channels(
        (w, height as usize),
        SpecificChannels::rgb(|p: Vec2<usize>| {
            let v = pixels[p.y() * w + p.x()];
            (v.x, v.y, v.z)
        }),
    );
    if let Some((name, value)) = attribute {
        image.layer_data.attributes.other.insert(
            Text::from(name),
            exr::meta::attribute::AttributeValue::I32(value),
        );
    }
    let mut cursor = Cursor::new(Vec::new());
    // Sequential writing keeps the chunk order, so the same image gives the same bytes.
    image
        .write()
        .non_parallel()
        .to_buffered(&mut cursor)
        .map_err(|e| bad(path, format!("cannot encode EXR: {e}")))?;
    Ok(cursor.into_inner())
}

/// Reads a Radiance `.hdr` image as linear RGB.
pub fn read_hdr(path: &Path) -> Result<RgbImage> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let image = image::load_from_memory_with_format(&bytes, image::ImageFormat::Hdr)
        .map_err(|e| bad(path, format!("cannot read Radiance HDR: {e}")))?
        .into_rgb32f();
    let (width, height) = image.dimensions();
    let pixels = image.pixels().map(|p| Vec3::from(p.0)).collect();
    Ok(RgbImage {
        width,
        height,
        pixels,
    })
}

/// 8-bit RGB rows as PNG bytes (`path` names the file in an error).
pub fn encode_rgb8_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    let mut png = Cursor::new(Vec::new());
    image::write_buffer_with_format(
        &mut png,
        rgb,
        width,
        height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| bad(path, format!("cannot encode PNG: {e}")))?;
    Ok(png.into_inner())
}

/// Encodes 8-bit RGB rows as PNG and writes them atomically (the plots and heatmaps).
pub fn write_rgb8_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<()> {
    super::write_atomically(path, &encode_rgb8_png(path, rgb, width, height)?)
}
