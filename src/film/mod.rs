//! The film: box-filtered RGB pixels, written as linear float EXR or tone-mapped sRGB PNG, and
//! the image statistics the tests and `pathwave diff` use.

pub mod heatmap;
pub mod part;
pub mod stats;
pub mod sums;
pub mod tonemap;

pub use tonemap::Tonemap;

use crate::{Error, Result};
use glam::Vec3;
use std::io::Cursor;
use std::path::Path;

/// Linear RGB, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Film {
            width,
            height,
            pixels: vec![Vec3::ZERO; width as usize * height as usize],
        }
    }

    /// Adds `other` (same size) pixel by pixel.
    pub fn add(&mut self, other: &Film) {
        for (a, b) in self.pixels.iter_mut().zip(&other.pixels) {
            *a += *b;
        }
    }

    pub fn scale(&mut self, factor: f32) {
        for p in &mut self.pixels {
            *p *= factor;
        }
    }

    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Mean over pixels and channels.
    pub fn mean(&self) -> f64 {
        let s: f64 = self.pixels.iter().map(|p| (p.x + p.y + p.z) as f64).sum();
        s / (3.0 * self.pixels.len() as f64)
    }

    /// Per-channel mean.
    pub fn mean_rgb(&self) -> [f64; 3] {
        let mut s = [0.0f64; 3];
        for p in &self.pixels {
            s[0] += p.x as f64;
            s[1] += p.y as f64;
            s[2] += p.z as f64;
        }
        s.map(|v| v / self.pixels.len() as f64)
    }

    /// Box-filters by an integer factor (a render at a lower resolution of the same camera).
    pub fn downsample(&self, factor: u32) -> Film {
        let (w, h) = (self.width / factor, self.height / factor);
        let mut out = Film::new(w, h);
        let inv = 1.0 / (factor * factor) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut s = Vec3::ZERO;
                for dy in 0..factor {
                    for dx in 0..factor {
                        s += self.get(x * factor + dx, y * factor + dy);
                    }
                }
                out.pixels[(y * w + x) as usize] = s * inv;
            }
        }
        out
    }

    /// Writes EXR (linear float) or PNG (scaled by 2^exposure, PBR Neutral tone mapped, sRGB) by
    /// extension, to a temporary file first so a failure leaves no partial output.
    pub fn save(&self, path: &Path, exposure: f32) -> Result<()> {
        self.save_with(path, exposure, Tonemap::default())
    }

    /// `save` with the PNG's tone mapping.
    pub fn save_with(&self, path: &Path, exposure: f32, tonemap: Tonemap) -> Result<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let bytes = match ext.as_deref() {
            Some("exr") => self.encode_exr(path)?,
            Some("png") => self.encode_png(path, exposure, tonemap)?,
            _ => {
                return Err(Error::Settings(format!(
                    "{}: output must end in .exr or .png",
                    path.display()
                )))
            }
        };
        write_atomically(path, &bytes)
    }

    fn encode_exr(&self, path: &Path) -> Result<Vec<u8>> {
        self.encode_exr_with(path, None)
    }

    /// Writes a variance image (EXR), recording how many batches it was estimated from in the
    /// header attribute `BATCHES_ATTRIBUTE`.
    pub fn save_variance(&self, path: &Path, batches: u32) -> Result<()> {
        write_atomically(path, &self.encode_exr_with(path, Some(batches))?)
    }

    fn encode_exr_with(&self, path: &Path, batches: Option<u32>) -> Result<Vec<u8>> {
        use exr::prelude::*;
        let w = self.width as usize;
        let mut image = Image::from_channels(
            (w, self.height as usize),
            SpecificChannels::rgb(|p: Vec2<usize>| {
                let v = self.pixels[p.y() * w + p.x()];
                (v.x, v.y, v.z)
            }),
        );
        if let Some(n) = batches {
            image.layer_data.attributes.other.insert(
                Text::from(BATCHES_ATTRIBUTE),
                exr::meta::attribute::AttributeValue::I32(n as i32),
            );
        }
        let mut cursor = Cursor::new(Vec::new());
        // Sequential writing keeps the chunk order, so the same image gives the same bytes.
        image
            .write()
            .non_parallel()
            .to_buffered(&mut cursor)
            .map_err(|e| crate::Error::Image {
                path: path.to_path_buf(),
                message: format!("cannot encode EXR: {e}"),
            })?;
        Ok(cursor.into_inner())
    }

    fn encode_png(&self, path: &Path, exposure: f32, tonemap: Tonemap) -> Result<Vec<u8>> {
        let scale = exposure.exp2();
        let mut rgb = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            let c = tonemap.apply(*p * scale);
            for c in [c.x, c.y, c.z] {
                rgb.push((linear_to_srgb(c) * 255.0 + 0.5) as u8);
            }
        }
        encode_rgb8_png(path, &rgb, self.width, self.height)
    }

    /// Reads the RGB channels of an EXR's first layer.
    pub fn load_exr(path: &Path) -> Result<Film> {
        use exr::prelude::*;
        let image = read_first_rgba_layer_from_file(
            path,
            |res, _| {
                // Too large an image becomes an empty film, refused below.
                if res.width() as u64 * res.height() as u64 > crate::scene::MAX_PIXELS {
                    return Film::new(0, 0);
                }
                Film::new(res.width() as u32, res.height() as u32)
            },
            |film: &mut Film, p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                let w = film.width as usize;
                if let Some(px) = film.pixels.get_mut(p.y() * w + p.x()) {
                    *px = glam::Vec3::new(r, g, b);
                }
            },
        )
        .map_err(|e| match e {
            exr::error::Error::Io(io) => crate::Error::io(path, io),
            other => crate::Error::Image {
                path: path.to_path_buf(),
                message: format!("cannot read EXR: {other}"),
            },
        })?;
        let film = image.layer_data.channel_data.pixels;
        if film.pixels.is_empty() {
            return Err(crate::Error::Image {
                path: path.to_path_buf(),
                message: format!(
                    "the image has no pixels or more than {}",
                    crate::scene::MAX_PIXELS
                ),
            });
        }
        Ok(film)
    }
}

/// The EXR header attribute of a variance image that says from how many independent batches it
/// was estimated.
pub const BATCHES_ATTRIBUTE: &str = "pathwave_batches";

impl stats::Variance {
    /// Reads a variance image; its batch count comes from `BATCHES_ATTRIBUTE`, or else from the
    /// `passes` of the JSON settings beside the reference it belongs to (`REF_var.exr` beside
    /// `REF.json`, as Mitsuba references here are laid out), or else is unknown.
    pub fn load(path: &Path) -> Result<stats::Variance> {
        let film = Film::load_exr(path)?;
        let mut batches = None;
        if let Ok(meta) = exr::meta::MetaData::read_from_file(path, false) {
            for h in &meta.headers {
                if let Some(exr::meta::attribute::AttributeValue::I32(n)) = h
                    .own_attributes
                    .other
                    .get(&exr::meta::attribute::Text::from(BATCHES_ATTRIBUTE))
                {
                    batches = u32::try_from(*n).ok();
                }
            }
        }
        if batches.is_none() {
            let stem = path.file_stem().unwrap_or_default().to_string_lossy();
            if let Some(reference) = stem.strip_suffix("_var") {
                let json = path.with_file_name(format!("{reference}.json"));
                if let Ok(text) = std::fs::read_to_string(json) {
                    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
                    batches = v["passes"].as_u64().and_then(|n| u32::try_from(n).ok());
                }
            }
        }
        if film
            .pixels
            .iter()
            .any(|p| !p.is_finite() || p.min_element() < 0.0)
        {
            return Err(Error::Image {
                path: path.to_path_buf(),
                message: "a variance image must be finite and non-negative".into(),
            });
        }
        Ok(stats::Variance { film, batches })
    }
}

/// sRGB transfer of a linear value, clamped to [0, 1].
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Encodes 8-bit RGB rows as PNG and writes them atomically (the plots and heatmaps).
pub fn write_rgb8_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<()> {
    write_atomically(path, &encode_rgb8_png(path, rgb, width, height)?)
}

/// 8-bit RGB rows as PNG bytes (`path` names the file in an error).
fn encode_rgb8_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    let mut png = Cursor::new(Vec::new());
    image::write_buffer_with_format(
        &mut png,
        rgb,
        width,
        height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| Error::Image {
        path: path.to_path_buf(),
        message: format!("cannot encode PNG: {e}"),
    })?;
    Ok(png.into_inner())
}

/// Writes a file through `write` beside `path` under a temporary name, then renames it into
/// place (large files stream to disk instead of waiting in memory).
pub fn write_atomically_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::Settings(format!("{}: not a file name", path.display())))?;
    // The process and a count: threads of one process may write the same file at once.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    let written = (|| {
        let file = std::fs::File::create(&tmp).map_err(|e| Error::write(path, e))?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        use std::io::Write;
        out.flush().map_err(|e| Error::write(path, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::write(path, e))
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Writes `bytes` beside `path` under a temporary name, then renames it into place.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically_with(path, |out| {
        use std::io::Write;
        out.write_all(bytes).map_err(|e| Error::write(path, e))
    })
}
