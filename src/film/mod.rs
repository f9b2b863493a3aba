//! The film: box-filtered RGB pixels, written as linear float EXR or tone-mapped sRGB PNG, and
//! the image statistics the tests and `pathwave diff` use.

pub mod adaptive;
pub mod heatmap;
pub mod part;
pub mod stats;
pub mod sums;
pub mod tonemap;

pub use tonemap::Tonemap;

use crate::io;
use crate::{Error, Result};
use glam::Vec3;
use std::path::Path;

/// Linear RGB, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// width × height pixels, row-major, row 0 at the top.
    pub pixels: Vec<Vec3>,
}

impl Film {
    /// A black film of `width` × `height` pixels.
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

    /// Multiplies every pixel by `factor`.
    pub fn scale(&mut self, factor: f32) {
        for p in &mut self.pixels {
            *p *= factor;
        }
    }

    /// The pixel in column `x` of row `y` (row 0 at the top).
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
        let attribute = batches.map(|n| (BATCHES_ATTRIBUTE, n as i32));
        io::image::encode_exr(path, self.width, self.height, &self.pixels, attribute)
    }

    /// The film as PNG bytes: scaled by 2^`exposure`, tone mapped, sRGB-encoded (`path` names
    /// it in errors).
    pub fn encode_png(&self, path: &Path, exposure: f32, tonemap: Tonemap) -> Result<Vec<u8>> {
        let scale = exposure.exp2();
        let mut rgb = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            let c = tonemap.apply(*p * scale);
            for c in [c.x, c.y, c.z] {
                rgb.push((linear_to_srgb(c) * 255.0 + 0.5) as u8);
            }
        }
        io::image::encode_rgb8_png(path, &rgb, self.width, self.height)
    }

    /// Reads the RGB channels of an EXR's first layer.
    pub fn load_exr(path: &Path) -> Result<Film> {
        let image = io::image::read_exr(path)?;
        Ok(Film {
            width: image.width,
            height: image.height,
            pixels: image.pixels,
        })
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
        let mut batches = io::image::exr_i32_attribute(path, BATCHES_ATTRIBUTE)
            .and_then(|n| u32::try_from(n).ok());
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

pub use io::image::write_rgb8_png;
pub use io::{write_atomically, write_atomically_with};
