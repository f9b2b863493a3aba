//! Textures: a material's references to them, and their images decoded into the scene's
//! RGBA8 texel store (once per image, colour space and wrapping).

use super::Loader;
use crate::scene::{Texture, TextureRef, WarningKind, WrapMode};
use crate::Result;

/// A decoded texture's identity: image, sRGB, wrap_s, wrap_t (GL enums).
pub(super) type TextureKey = (usize, bool, u32, u32);

impl Loader<'_> {
    /// A material's texture through texture info `info` (with its `KHR_texture_transform`), or
    /// None where there is none; as `texture_ref`.
    pub(super) fn info_texture(
        &mut self,
        material: &str,
        info: Option<gltf::texture::Info>,
        what: &str,
        srgb: bool,
    ) -> Result<Option<TextureRef>> {
        let Some(info) = info else { return Ok(None) };
        let (transform, set) = match info.texture_transform() {
            Some(t) => (
                TextureRef::transform_of(t.offset(), t.rotation(), t.scale()),
                t.tex_coord().unwrap_or(info.tex_coord()),
            ),
            None => (TextureRef::IDENTITY, info.tex_coord()),
        };
        self.texture_ref(material, what, &info.texture(), srgb, set, transform)
    }

    /// A material's reference to glTF texture `tex` through texture coordinates `set` and
    /// `transform`, decoding the image the first time it is used with this `srgb` and wrapping
    /// (`Loader::decoded`); a set other than 0 and 1 is a warning, and so is an image it cannot
    /// read.
    pub(super) fn texture_ref(
        &mut self,
        material: &str,
        what: &str,
        tex: &gltf::Texture,
        srgb: bool,
        set: u32,
        transform: [[f32; 3]; 2],
    ) -> Result<Option<TextureRef>> {
        if set > 1 {
            self.warn(WarningKind::InvalidValue, format!(
                "{material}: {what} texture uses TEXCOORD_{set}; only TEXCOORD_0 and TEXCOORD_1 are supported, the texture is ignored"
            ));
            return Ok(None);
        }
        if !transform.iter().flatten().all(|x| x.is_finite()) {
            self.warn(
                WarningKind::InvalidValue,
                format!(
                "{material}: {what} texture's KHR_texture_transform is not finite; it is ignored"
            ),
            );
            return Ok(None);
        }
        let sampler = tex.sampler();
        let key = (
            tex.source().index(),
            srgb,
            sampler.wrap_s().as_gl_enum(),
            sampler.wrap_t().as_gl_enum(),
        );
        let slot = match self.decoded.get(&key) {
            Some(slot) => *slot,
            None => {
                let slot = self.load_texture(tex, srgb, what)?;
                self.decoded.insert(key, slot);
                slot
            }
        };
        self.uses_uv1 |= slot.is_some() && set == 1;
        Ok(slot.map(|texture| TextureRef {
            texture,
            uv_set: set,
            transform,
        }))
    }

    /// An image in a buffer view must lie inside its buffer: the gltf crate slices it out
    /// unchecked.
    fn check_image_view(&self, tex: &gltf::Texture, label: &str) -> Result<()> {
        let gltf::image::Source::View { view, .. } = tex.source().source() else {
            return Ok(());
        };
        let have = self
            .buffers
            .get(view.buffer().index())
            .map_or(0, |d| d.len());
        let end = view.offset() as u64 + view.length() as u64;
        if end > have as u64 {
            return Err(self.err(format!(
                "{label}: its buffer view {} spans bytes {}..{end} of buffer {}, which has {have}",
                view.index(),
                view.offset(),
                view.buffer().index()
            )));
        }
        Ok(())
    }

    /// Reads a texture's image as RGBA8 (`srgb`: its rgb is sRGB-encoded, a colour); an image
    /// it cannot read is a warning.
    fn load_texture(&mut self, tex: &gltf::Texture, srgb: bool, what: &str) -> Result<Option<u32>> {
        let label = format!("texture {} (image {})", tex.index(), tex.source().index());
        if let Some(why) = super::extensions::texture_fallback(tex) {
            self.warn(WarningKind::TextureFallback, format!("{label}: {why}"));
        }
        if let Some(Some(why)) = self.unusable_images.get(tex.source().index()) {
            self.warn(
                WarningKind::TextureFallback,
                format!("{label}: cannot read the image ({why}); the {what} factor is used alone"),
            );
            return Ok(None);
        }
        self.check_image_view(tex, &label)?;
        let data = match gltf::image::Data::from_source(
            tex.source().source(),
            self.path.parent(),
            &self.buffers,
        ) {
            Ok(d) => d,
            Err(e) => {
                self.warn(
                    WarningKind::TextureFallback,
                    format!(
                        "{label}: cannot read the image ({e}); the {what} factor is used alone"
                    ),
                );
                return Ok(None);
            }
        };
        if data.width == 0 || data.height == 0 {
            return Err(self.err(format!(
                "{label}: image has zero size ({}x{})",
                data.width, data.height
            )));
        }
        use gltf::image::Format as F;
        let (channels, bytes_per_channel) = match data.format {
            F::R8 => (1, 1),
            F::R8G8 => (2, 1),
            F::R8G8B8 => (3, 1),
            F::R8G8B8A8 => (4, 1),
            F::R16 => (1, 2),
            F::R16G16 => (2, 2),
            F::R16G16B16 => (3, 2),
            F::R16G16B16A16 => (4, 2),
            other => {
                self.warn(WarningKind::TextureFallback, format!(
                    "{label}: pixel format {other:?} is not supported; the {what} factor is used alone"
                ));
                return Ok(None);
            }
        };
        let stride = channels * bytes_per_channel;
        let texel_count = (data.width * data.height) as usize;
        if data.pixels.len() < texel_count * stride {
            return Err(self.err(format!("{label}: image data is truncated")));
        }
        // 16-bit channels keep their high byte: the texel store is RGBA8 on both backends.
        let byte = |px: &[u8], c: usize| -> u8 {
            if bytes_per_channel == 1 {
                px[c]
            } else {
                let v = u16::from_le_bytes([px[2 * c], px[2 * c + 1]]);
                ((v as u32 * 255 + 32767) / 65535) as u8
            }
        };
        let texels = data
            .pixels
            .chunks_exact(stride)
            .take(texel_count)
            .map(|px| match channels {
                // Grey, and grey with alpha.
                1 => [byte(px, 0), byte(px, 0), byte(px, 0), 255],
                2 => [byte(px, 0), byte(px, 0), byte(px, 0), byte(px, 1)],
                3 => [byte(px, 0), byte(px, 1), byte(px, 2), 255],
                _ => [byte(px, 0), byte(px, 1), byte(px, 2), byte(px, 3)],
            })
            .collect();
        let sampler = tex.sampler();
        let wrap = |w: gltf::texture::WrappingMode| match w {
            gltf::texture::WrappingMode::Repeat => WrapMode::Repeat,
            gltf::texture::WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
            gltf::texture::WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
        };
        self.scene.textures.push(Texture {
            width: data.width,
            height: data.height,
            texels,
            srgb,
            wrap_s: wrap(sampler.wrap_s()),
            wrap_t: wrap(sampler.wrap_t()),
        });
        Ok(Some(self.scene.textures.len() as u32 - 1))
    }
}

/// KHR_texture_transform's matrix and texture coordinate set from its JSON (on a normal
/// texture, where the crate does not read it); `set` where it names none.
pub(super) fn transform_from_json(v: &gltf::json::Value, set: u32) -> ([[f32; 3]; 2], u32) {
    let pair = |key: &str, default: [f32; 2]| -> [f32; 2] {
        match v.get(key).and_then(|a| a.as_array()) {
            Some(a) if a.len() == 2 => [0, 1].map(|i| a[i].as_f64().map_or(f32::NAN, |x| x as f32)),
            Some(_) => [f32::NAN; 2],
            None => default,
        }
    };
    let rotation = v
        .get("rotation")
        .map_or(0.0, |r| r.as_f64().map_or(f32::NAN, |x| x as f32));
    let set = v
        .get("texCoord")
        .and_then(|t| t.as_u64())
        .map_or(set, |t| t.min(u32::MAX as u64) as u32);
    (
        TextureRef::transform_of(pair("offset", [0.0; 2]), rotation, pair("scale", [1.0; 2])),
        set,
    )
}
