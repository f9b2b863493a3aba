//! Morph targets: a primitive's POSITION, NORMAL and TANGENT displaced by its targets, each
//! weighted: by the weights an animation gives the node at the loader's time, else the node's
//! `weights`, else the mesh's, else 0 (the spec's order). Displacements apply in the mesh's own
//! space, before skinning and the node's transform.

use super::primitive::Attributes;
use super::Loader;
use crate::scene::accessors::{self, Usage};
use crate::scene::WarningKind;
use crate::Result;
use glam::Vec3;

impl Loader<'_> {
    /// The morph weights of `node`'s `mesh` at the time, one per target of its primitives
    /// (missing ones 0, with a warning).
    pub(super) fn morph_weights(&mut self, node: &gltf::Node, mesh: &gltf::Mesh) -> Vec<f32> {
        let targets = mesh
            .primitives()
            .map(|p| p.morph_targets().count())
            .max()
            .unwrap_or(0);
        if targets == 0 {
            return Vec::new();
        }
        let given: Vec<f32> = match self.pose.weights(node) {
            Some(w) => w.to_vec(),
            None => node
                .weights()
                .or_else(|| mesh.weights())
                .unwrap_or(&[])
                .to_vec(),
        };
        let mut weights = vec![0.0; targets];
        for (w, g) in weights.iter_mut().zip(&given) {
            *w = if g.is_finite() { *g } else { 0.0 };
        }
        if (!given.is_empty() && given.len() != targets) || given.iter().any(|g| !g.is_finite()) {
            self.warn(
                WarningKind::InvalidValue,
                format!(
                    "node {} (mesh {}): {} morph weights (some not finite?) for {targets} morph targets; the missing or bad ones are 0",
                    node.index(),
                    mesh.index(),
                    given.len()
                ),
            );
        }
        weights
    }

    /// `attributes` of primitive `prim` (named `label`) displaced by its morph targets at
    /// `weights`; an error for a target accessor that is not valid or a displaced position
    /// that is not finite.
    pub(super) fn apply_morph_targets(
        &self,
        label: &str,
        prim: &gltf::Primitive,
        weights: &[f32],
        attributes: &mut Attributes,
    ) -> Result<()> {
        let count = attributes.positions.len();
        for (t, target) in prim.morph_targets().enumerate() {
            let w = weights.get(t).copied().unwrap_or(0.0);
            let [position, normal, tangent] = self.target_usages();
            let parts = [
                (target.positions(), position),
                (target.normals(), normal),
                (target.tangents(), tangent),
            ];
            for (which, (acc, usage)) in parts.into_iter().enumerate() {
                let Some(acc) = acc else { continue };
                let at = format!("{label}: morph target {t}");
                accessors::check(&acc, usage, &self.buffers)
                    .map_err(|m| self.err(format!("{at}: {m}")))?;
                if acc.count() != count {
                    return Err(self.err(format!(
                        "{at}: {} (accessor {}) has {} entries but POSITION has {count}",
                        usage.name,
                        acc.index(),
                        acc.count()
                    )));
                }
                if w == 0.0 {
                    continue;
                }
                let d: Vec<Vec3> = accessors::read_floats::<3>(&acc, &self.buffers)
                    .into_iter()
                    .map(|d| Vec3::from(d) * w)
                    .collect();
                match which {
                    0 => add(&mut attributes.positions, &d),
                    1 => {
                        if let Some(n) = attributes.normals.as_mut() {
                            add(n, &d);
                        }
                    }
                    _ => {
                        if let Some(tangents) = attributes.tangents.as_mut() {
                            for (t, d) in tangents.iter_mut().zip(&d) {
                                *t += d.extend(0.0);
                            }
                        }
                    }
                }
            }
        }
        if let Some(i) = attributes.positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(format!(
                "{label}: vertex {i}'s position is not finite once its morph targets are applied"
            )));
        }
        Ok(())
    }

    /// The usages of a morph target's POSITION, NORMAL and TANGENT (with or without
    /// `KHR_mesh_quantization`).
    fn target_usages(&self) -> [&'static Usage; 3] {
        if self.quantized {
            [
                &accessors::QUANTIZED_TARGET_POSITION,
                &accessors::QUANTIZED_TARGET_NORMAL,
                &accessors::QUANTIZED_TARGET_TANGENT,
            ]
        } else {
            [
                &accessors::TARGET_POSITION,
                &accessors::TARGET_NORMAL,
                &accessors::TARGET_TANGENT,
            ]
        }
    }
}

/// `values[i] += displacements[i]`.
fn add(values: &mut [Vec3], displacements: &[Vec3]) {
    for (v, d) in values.iter_mut().zip(displacements) {
        *v += *d;
    }
}
