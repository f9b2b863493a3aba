//! Materials: `pbrMetallicRoughness`, emission, transmission, IOR, volume, normal textures and
//! alpha, each value checked (a value out of its range is a warning, and is replaced).

use super::Loader;
use crate::scene::{AlphaMode, Material, WarningKind};
use crate::Result;
use glam::Vec3;

impl Loader<'_> {
    /// Every material of `doc`, in order, then the default material of primitives without one.
    pub(super) fn load_materials(&mut self, doc: &gltf::Document) -> Result<()> {
        for (mi, m) in doc.materials().enumerate() {
            let material = self.read_material(doc, mi, &m)?;
            self.scene.materials.push(material);
        }
        // The default material of primitives without one.
        self.scene.materials.push(Material::default());
        self.add_sheen_table();
        Ok(())
    }

    /// Material `m`, the `index`th of the file; an error for a colour that is negative or not a
    /// number.
    fn read_material(
        &mut self,
        doc: &gltf::Document,
        index: usize,
        m: &gltf::Material,
    ) -> Result<Material> {
        let name = m
            .name()
            .map(|n| format!("material {index} '{n}'"))
            .unwrap_or(format!("material {index}"));
        let pbr = m.pbr_metallic_roughness();
        let bc = pbr.base_color_factor();
        let mut material = Material {
            name: name.clone(),
            base_color: Vec3::new(bc[0], bc[1], bc[2]),
            metallic: self.unit_factor(&name, "metallicFactor", pbr.metallic_factor()),
            roughness: self.unit_factor(&name, "roughnessFactor", pbr.roughness_factor()),
            emission: Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0),
            double_sided: m.double_sided(),
            ..Material::default()
        };
        self.read_textures(&name, m, &mut material)?;
        self.read_transmission(&name, m, &mut material);
        self.read_extensions(doc, &name, m, &mut material)?;
        if m.occlusion_texture().is_some() {
            // One warning per file (the warnings are a set): not a missing feature.
            self.warn(
                WarningKind::UnusedData,
                "occlusion textures are ignored: a path tracer computes ambient occlusion itself"
                    .into(),
            );
        }
        material.base_alpha = self.unit_factor(&name, "baseColorFactor alpha", bc[3]);
        material.alpha_mode = self.alpha_mode(&name, m);
        let c = material.base_color.to_array();
        let e = material.emission.to_array();
        if c.iter().chain(e.iter()).any(|x| !x.is_finite() || *x < 0.0) {
            return Err(self.err(format!(
                "{name}: base colour or emission is negative or not a number"
            )));
        }
        Ok(material)
    }

    /// The textures of material `m` (`name`), decoded in the order the scene's texture list
    /// keeps: base colour, metallic-roughness, emissive, transmission, normal.
    fn read_textures(
        &mut self,
        name: &str,
        m: &gltf::Material,
        material: &mut Material,
    ) -> Result<()> {
        let pbr = m.pbr_metallic_roughness();
        material.base_color_texture =
            self.info_texture(name, pbr.base_color_texture(), "base colour", true)?;
        material.metallic_roughness_texture = self.info_texture(
            name,
            pbr.metallic_roughness_texture(),
            "metallic-roughness",
            false,
        )?;
        material.emissive_texture =
            self.info_texture(name, m.emissive_texture(), "emissive", true)?;
        if let Some(t) = m.transmission() {
            material.transmission_texture =
                self.info_texture(name, t.transmission_texture(), "transmission", false)?;
        }
        if let Some(nt) = m.normal_texture() {
            self.read_normal_texture(name, &nt, material)?;
        }
        Ok(())
    }

    /// A material's normal texture and its scale; texels that decode to zero-length normals
    /// are a warning.
    fn read_normal_texture(
        &mut self,
        name: &str,
        nt: &gltf::material::NormalTexture,
        material: &mut Material,
    ) -> Result<()> {
        // The crate reads KHR_texture_transform on texture infos only: here it is JSON.
        let (transform, set) = match nt.extension_value("KHR_texture_transform") {
            Some(v) => super::textures::transform_from_json(v, nt.tex_coord()),
            None => (crate::scene::TextureRef::IDENTITY, nt.tex_coord()),
        };
        let slot = self.texture_ref(name, "normal", &nt.texture(), false, set, transform)?;
        material.normal_texture = slot;
        material.normal_scale = nt.scale();
        if let Some(r) = slot {
            let t = &self.scene.textures[r.texture as usize];
            let zero = (0..t.texels.len())
                .filter(|&i| (2.0 * t.texel(i).truncate() - Vec3::ONE).length() < 1e-3)
                .count();
            if zero > 0 {
                self.warn(WarningKind::InvalidValue, format!(
                    "{name}: {zero} texels of its normal texture decode to zero-length normals; the interpolated normal is used there"
                ));
            }
        }
        Ok(())
    }

    /// KHR_materials_transmission's factor, KHR_materials_ior and KHR_materials_volume.
    fn read_transmission(&mut self, name: &str, m: &gltf::Material, material: &mut Material) {
        if let Some(t) = m.transmission() {
            material.transmission =
                self.unit_factor(name, "transmissionFactor", t.transmission_factor());
        }
        if let Some(ior) = m.ior() {
            if ior.is_finite() && ior > 0.0 {
                material.ior = ior;
            } else {
                self.warn(
                    WarningKind::InvalidValue,
                    format!("{name}: ior {ior} is not a positive number; using 1.5"),
                );
            }
        }
        if let Some(v) = m.volume() {
            self.read_volume(name, &v, material);
        }
    }

    /// KHR_materials_volume: thin-walled or a solid, and its Beer-Lambert absorption.
    fn read_volume(&mut self, name: &str, v: &gltf::material::Volume, material: &mut Material) {
        // A thickness of 0 (or NaN) is thin-walled.
        material.thin_walled = v.thickness_factor().is_nan() || v.thickness_factor() <= 0.0;
        let (distance, color) = (v.attenuation_distance(), v.attenuation_color());
        if distance.is_finite() {
            if distance <= 0.0 {
                self.warn(
                    WarningKind::InvalidValue,
                    format!(
                    "{name}: attenuationDistance {distance} is not positive; the volume is clear"
                ),
                );
            } else if !color.iter().all(|c| c.is_finite() && *c >= 0.0) {
                self.warn(
                    WarningKind::InvalidValue,
                    format!(
                        "{name}: attenuationColor {color:?} is not a colour; the volume is clear"
                    ),
                );
            } else {
                // A colour of 0 absorbs everything: a finite coefficient that does.
                let c = Vec3::from(color).clamp(Vec3::splat(1e-30), Vec3::ONE);
                material.absorption = Vec3::from(c.to_array().map(|x| -x.ln() / distance));
                let c = Vec3::from(color);
                if c.max_element() > 1.0 {
                    self.warn(
                        WarningKind::InvalidValue,
                        format!(
                        "{name}: attenuationColor {color:?} is outside [0, 1]; using it clamped"
                    ),
                    );
                }
            }
        }
    }

    /// `alphaMode`, with `alphaCutoff` for a mask (0.5, with a warning, where it is negative or
    /// not a number).
    fn alpha_mode(&mut self, name: &str, m: &gltf::Material) -> AlphaMode {
        match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
            gltf::material::AlphaMode::Mask => {
                let cutoff = m.alpha_cutoff().unwrap_or(0.5);
                if cutoff.is_finite() && cutoff >= 0.0 {
                    AlphaMode::Mask(cutoff)
                } else {
                    self.warn(
                        WarningKind::InvalidValue,
                        format!(
                            "{name}: alphaCutoff {cutoff} is not a non-negative number; using 0.5"
                        ),
                    );
                    AlphaMode::Mask(0.5)
                }
            }
        }
    }

    /// A factor the spec bounds to [0, 1]: clamped (NaN read as 0), with a warning.
    pub(super) fn unit_factor(&mut self, material: &str, what: &str, value: f32) -> f32 {
        if (0.0..=1.0).contains(&value) {
            return value;
        }
        let clamped = if value.is_nan() {
            0.0
        } else {
            value.clamp(0.0, 1.0)
        };
        self.warn(
            WarningKind::InvalidValue,
            format!("{material}: {what} {value} is outside [0, 1]; using {clamped}"),
        );
        clamped
    }
}
