//! `KHR_materials_variants`: the material each primitive has in the variant `LoadOptions`
//! names. Every material is loaded either way (`load_materials`), so a variant only changes
//! which index a primitive's triangles take.

use std::collections::BTreeMap;

/// A primitive's identity: its mesh's index and its own.
pub(super) type PrimitiveId = (usize, usize);

/// The file's variant names, in the order of the root's `KHR_materials_variants.variants`.
pub fn variant_names(doc: &gltf::Document) -> Vec<String> {
    doc.variants()
        .map(|v| v.map(|v| v.name().to_owned()).collect())
        .unwrap_or_default()
}

/// Why a variant's materials cannot be chosen.
pub(super) enum VariantError {
    /// The name asked for is not among the file's variants (the message lists them).
    Unknown(String),
    /// A mapping names a material or a variant the file lacks (the message names it).
    Invalid(String),
}

/// The material of every primitive that variant `name` maps (`None`: the file's defaults, an
/// empty map). Every mapping of every mesh is checked, chosen or not: one that names a material
/// or a variant the file lacks is an error naming its primitive, and so is a name the file has
/// no variant of (the error lists the variants it has).
pub(super) fn variant_materials(
    doc: &gltf::Document,
    name: Option<&str>,
) -> Result<BTreeMap<PrimitiveId, u32>, VariantError> {
    let names = variant_names(doc);
    let chosen = match name {
        None => None,
        Some(n) => Some(
            names
                .iter()
                .position(|v| v == n)
                .ok_or_else(|| {
                    if names.is_empty() {
                        format!(
                    "no variant '{n}': the file has no material variants (KHR_materials_variants)"
                )
                    } else {
                        let list: Vec<String> = names.iter().map(|v| format!("'{v}'")).collect();
                        format!(
                            "no variant '{n}': the file's variants are {}",
                            list.join(", ")
                        )
                    }
                })
                .map_err(VariantError::Unknown)?,
        ),
    };
    let material_count = doc.materials().len();
    let mut picked = BTreeMap::new();
    for (mi, mesh) in doc.as_json().meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let Some(ext) = prim
                .extensions
                .as_ref()
                .and_then(|e| e.khr_materials_variants.as_ref())
            else {
                continue;
            };
            let label = match &mesh.name {
                Some(n) => format!("mesh {mi} '{n}' primitive {pi}"),
                None => format!("mesh {mi} primitive {pi}"),
            };
            for (k, mapping) in ext.mappings.iter().enumerate() {
                let at = format!("{label}: KHR_materials_variants mapping {k}");
                if mapping.material as usize >= material_count {
                    return Err(VariantError::Invalid(format!(
                        "{at} names material {}, but the file has {material_count} materials",
                        mapping.material
                    )));
                }
                if let Some(&v) = mapping
                    .variants
                    .iter()
                    .find(|&&v| v as usize >= names.len())
                {
                    return Err(VariantError::Invalid(format!(
                        "{at} names variant {v}, but the file has {} variants",
                        names.len()
                    )));
                }
                // A variant in two mappings of one primitive is invalid; the first one wins.
                if let Some(c) = chosen {
                    if mapping.variants.contains(&(c as u32)) {
                        picked.entry((mi, pi)).or_insert(mapping.material);
                    }
                }
            }
        }
    }
    Ok(picked)
}
