//! The material extensions over the metallic-roughness base: `KHR_materials_specular` (which
//! the gltf crate reads) and `KHR_materials_clearcoat`, `_sheen` and `_iridescence` (which it
//! does not: read here from their JSON). Each factor is checked as the core ones are: a value
//! outside its range is a warning, and is replaced.

use super::Loader;
use crate::bsdf::sheen;
use crate::scene::{Material, Texture, TextureRef, WarningKind, WrapMode};
use crate::Result;
use glam::Vec3;
use gltf::json::Value;

/// A JSON number, or NaN where the key holds something else (the range checks then warn);
/// `default` where the key is absent.
fn number(v: &Value, key: &str, default: f32) -> f32 {
    match v.get(key) {
        None => default,
        Some(x) => x.as_f64().map_or(f32::NAN, |x| x as f32),
    }
}

/// A JSON colour of three numbers (NaN where malformed), or `default`.
fn colour(v: &Value, key: &str, default: Vec3) -> Vec3 {
    match v.get(key).and_then(Value::as_array) {
        None if v.get(key).is_none() => default,
        Some(a) if a.len() == 3 => {
            Vec3::from([0, 1, 2].map(|i| a[i].as_f64().map_or(f32::NAN, |x| x as f32)))
        }
        _ => Vec3::NAN,
    }
}

impl Loader<'_> {
    /// The extensions of material `m` (`name`) into `material.extensions`.
    pub(super) fn read_extensions(
        &mut self,
        doc: &gltf::Document,
        name: &str,
        m: &gltf::Material,
        material: &mut Material,
    ) -> Result<()> {
        if let Some(s) = m.specular() {
            let ext = &mut material.extensions;
            ext.specular = s.specular_factor();
            ext.specular_color = Vec3::from(s.specular_color_factor());
            let texture = self.info_texture(name, s.specular_texture(), "specular", false)?;
            let color =
                self.info_texture(name, s.specular_color_texture(), "specular colour", true)?;
            let ext = &mut material.extensions;
            (ext.specular_texture, ext.specular_color_texture) = (texture, color);
            material.extensions.specular =
                self.unit_factor(name, "specularFactor", material.extensions.specular);
            let c = material.extensions.specular_color;
            if !c.is_finite() || c.min_element() < 0.0 {
                self.warn(
                    WarningKind::InvalidValue,
                    format!(
                        "{name}: specularColorFactor {c} is not a non-negative colour; using white"
                    ),
                );
                material.extensions.specular_color = Vec3::ONE;
            }
        }
        if let Some(v) = m.extension_value("KHR_materials_clearcoat") {
            self.read_clearcoat(doc, name, v, material)?;
        }
        if let Some(v) = m.extension_value("KHR_materials_sheen") {
            self.read_sheen(doc, name, v, material)?;
        }
        if let Some(v) = m.extension_value("KHR_materials_iridescence") {
            self.read_iridescence(doc, name, v, material)?;
        }
        Ok(())
    }

    fn read_clearcoat(
        &mut self,
        doc: &gltf::Document,
        name: &str,
        v: &Value,
        material: &mut Material,
    ) -> Result<()> {
        let coat = self.unit_factor(name, "clearcoatFactor", number(v, "clearcoatFactor", 0.0));
        let roughness = number(v, "clearcoatRoughnessFactor", 0.0);
        let roughness = self.unit_factor(name, "clearcoatRoughnessFactor", roughness);
        let texture = self.json_texture(doc, name, v.get("clearcoatTexture"), "clearcoat")?;
        let rough_texture = self.json_texture(
            doc,
            name,
            v.get("clearcoatRoughnessTexture"),
            "clearcoat roughness",
        )?;
        let normal = v.get("clearcoatNormalTexture");
        let normal_texture = self.json_texture(doc, name, normal, "clearcoat normal")?;
        let mut scale = normal.map_or(1.0, |n| number(n, "scale", 1.0));
        if !scale.is_finite() {
            self.warn(
                WarningKind::InvalidValue,
                format!("{name}: clearcoatNormalTexture's scale {scale} is not a number; using 1"),
            );
            scale = 1.0;
        }
        let ext = &mut material.extensions;
        (ext.clearcoat, ext.clearcoat_roughness) = (coat, roughness);
        (ext.clearcoat_texture, ext.clearcoat_roughness_texture) = (texture, rough_texture);
        (ext.clearcoat_normal_texture, ext.clearcoat_normal_scale) = (normal_texture, scale);
        Ok(())
    }

    fn read_sheen(
        &mut self,
        doc: &gltf::Document,
        name: &str,
        v: &Value,
        material: &mut Material,
    ) -> Result<()> {
        let mut color = colour(v, "sheenColorFactor", Vec3::ZERO);
        if !color.is_finite() || color.min_element() < 0.0 || color.max_element() > 1.0 {
            let clamped = if color.is_finite() {
                color.clamp(Vec3::ZERO, Vec3::ONE)
            } else {
                Vec3::ZERO
            };
            self.warn(
                WarningKind::InvalidValue,
                format!(
                    "{name}: sheenColorFactor {color} is not a colour in [0, 1]; using {clamped}"
                ),
            );
            color = clamped;
        }
        let roughness = number(v, "sheenRoughnessFactor", 0.0);
        let roughness = self.unit_factor(name, "sheenRoughnessFactor", roughness);
        let texture =
            self.json_texture_srgb(doc, name, v.get("sheenColorTexture"), "sheen colour", true)?;
        let rough_texture =
            self.json_texture(doc, name, v.get("sheenRoughnessTexture"), "sheen roughness")?;
        let ext = &mut material.extensions;
        (ext.sheen_color, ext.sheen_roughness) = (color, roughness);
        (ext.sheen_color_texture, ext.sheen_roughness_texture) = (texture, rough_texture);
        Ok(())
    }

    fn read_iridescence(
        &mut self,
        doc: &gltf::Document,
        name: &str,
        v: &Value,
        material: &mut Material,
    ) -> Result<()> {
        let factor = number(v, "iridescenceFactor", 0.0);
        let factor = self.unit_factor(name, "iridescenceFactor", factor);
        let mut ior = number(v, "iridescenceIor", 1.3);
        if !(ior.is_finite() && ior >= 1.0) {
            self.warn(
                WarningKind::InvalidValue,
                format!("{name}: iridescenceIor {ior} is not a number ≥ 1; using 1.3"),
            );
            ior = 1.3;
        }
        let mut range = [
            number(v, "iridescenceThicknessMinimum", 100.0),
            number(v, "iridescenceThicknessMaximum", 400.0),
        ];
        if !range.iter().all(|t| t.is_finite() && *t >= 0.0) {
            self.warn(WarningKind::InvalidValue, format!(
                "{name}: iridescence thickness range {range:?} nm is not two non-negative numbers; using [100, 400]"
            ));
            range = [100.0, 400.0];
        } else if range[0] > range[1] {
            self.warn(WarningKind::InvalidValue, format!(
                "{name}: iridescence thickness range {range:?} nm runs backwards (minimum above maximum); the thickness texture maps 0 to the minimum and 1 to the maximum as given"
            ));
        }
        let texture = self.json_texture(doc, name, v.get("iridescenceTexture"), "iridescence")?;
        let thickness = self.json_texture(
            doc,
            name,
            v.get("iridescenceThicknessTexture"),
            "iridescence thickness",
        )?;
        let ext = &mut material.extensions;
        (
            ext.iridescence,
            ext.iridescence_ior,
            ext.iridescence_thickness,
        ) = (factor, ior, range);
        (ext.iridescence_texture, ext.iridescence_thickness_texture) = (texture, thickness);
        Ok(())
    }

    /// A linear texture from an extension's JSON textureInfo.
    fn json_texture(
        &mut self,
        doc: &gltf::Document,
        name: &str,
        info: Option<&Value>,
        what: &str,
    ) -> Result<Option<TextureRef>> {
        self.json_texture_srgb(doc, name, info, what, false)
    }

    /// A texture from an extension's JSON textureInfo (`index`, `texCoord` and
    /// `KHR_texture_transform`); an index past the file's textures is an error.
    fn json_texture_srgb(
        &mut self,
        doc: &gltf::Document,
        name: &str,
        info: Option<&Value>,
        what: &str,
        srgb: bool,
    ) -> Result<Option<TextureRef>> {
        let Some(info) = info else { return Ok(None) };
        let count = doc.textures().len();
        let texture = info
            .get("index")
            .and_then(Value::as_u64)
            .and_then(|i| doc.textures().nth(i as usize));
        let Some(texture) = texture else {
            return Err(self.err(format!(
                "{name}: its {what} texture's index {} is not one of the file's {count} textures",
                info.get("index").map_or("(none)".into(), |i| i.to_string())
            )));
        };
        let set = info
            .get("texCoord")
            .and_then(Value::as_u64)
            .map_or(0, |t| t.min(u32::MAX as u64) as u32);
        let (transform, set) = match info
            .get("extensions")
            .and_then(|e| e.get("KHR_texture_transform"))
        {
            Some(t) => super::textures::transform_from_json(t, set),
            None => (TextureRef::IDENTITY, set),
        };
        self.texture_ref(name, what, &texture, srgb, set, transform)
    }

    /// Gives every material with a sheen the albedo table the GPU reads (one texture, added
    /// once).
    pub(super) fn add_sheen_table(&mut self) {
        let has_sheen = |m: &Material| m.extensions.sheen_color.max_element() > 0.0;
        if !self.scene.materials.iter().any(has_sheen) {
            return;
        }
        self.scene.textures.push(Texture {
            width: sheen::ALBEDO_SIZE as u32,
            height: sheen::ALBEDO_SIZE as u32,
            texels: sheen::albedo_texels(),
            srgb: false,
            wrap_s: WrapMode::ClampToEdge,
            wrap_t: WrapMode::ClampToEdge,
        });
        let table = Some(TextureRef::new(self.scene.textures.len() as u32 - 1));
        for m in self.scene.materials.iter_mut().filter(|m| has_sheen(m)) {
            m.extensions.sheen_albedo_table = table;
        }
    }
}
