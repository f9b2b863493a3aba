//! Skinning: each vertex of a skinned mesh placed by its joints' matrices (world transform of
//! the joint at the loader's time × its inverse bind matrix), blended by its weights, 4 per
//! JOINTS_n / WEIGHTS_n set (any number of sets: 8 influences are sets 0 and 1). The skinned
//! mesh's own node transform is ignored, as the spec says.
//!
//! Weights are divided by their sum (quantised weights rarely sum to exactly 1). A vertex whose
//! weights are negative, not finite or sum to 0 has no defined place: it follows its node's
//! transform, as an unskinned mesh would, and a warning counts such vertices. A joint index
//! past the skin's joints is an error where its weight is not 0 (a slot of weight 0 names no
//! joint that matters).

use super::Loader;
use crate::scene::accessors::{self, INVERSE_BIND_MATRICES, JOINTS, WEIGHTS};
use crate::scene::WarningKind;
use crate::Result;
use glam::Mat4;
use gltf::Semantic;

/// How errors and warnings name a skin.
fn skin_label(skin: &gltf::Skin) -> String {
    match skin.name() {
        Some(n) => format!("skin {} '{n}'", skin.index()),
        None => format!("skin {}", skin.index()),
    }
}

impl Loader<'_> {
    /// Each joint's matrix: its world transform at the time × its inverse bind matrix
    /// (identity where the skin has none).
    fn joint_matrices(&self, skin: &gltf::Skin) -> Result<Vec<Mat4>> {
        let at = skin_label(skin);
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        if joints.is_empty() {
            return Err(self.err(format!("{at}: has no joints")));
        }
        let inverse_bind = match skin.inverse_bind_matrices() {
            Some(acc) => {
                accessors::check(&acc, &INVERSE_BIND_MATRICES, &self.buffers)
                    .map_err(|m| self.err(format!("{at}: {m}")))?;
                let m = accessors::read_matrices(&acc, &self.buffers);
                if m.len() < joints.len() {
                    return Err(self.err(format!(
                        "{at}: {} inverse bind matrices for {} joints",
                        m.len(),
                        joints.len()
                    )));
                }
                m.iter().map(Mat4::from_cols_array_2d).collect()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let matrices: Vec<Mat4> = joints
            .iter()
            .zip(&inverse_bind)
            .map(|(&j, ibm)| self.pose.world(j) * *ibm)
            .collect();
        if let Some(i) = matrices.iter().position(|m| !m.is_finite()) {
            return Err(self.err(format!(
                "{at}: joint {i} (node {}) has a matrix that is not finite",
                joints[i]
            )));
        }
        Ok(matrices)
    }

    /// Each vertex's transform for primitive `prim` (of `vertex_count` vertices, named `label`)
    /// skinned by `skin`; `node_world` is the transform of vertices whose weights are unusable.
    pub(super) fn skin_transforms(
        &mut self,
        label: &str,
        skin: &gltf::Skin,
        prim: &gltf::Primitive,
        vertex_count: usize,
        node_world: Mat4,
    ) -> Result<Vec<Mat4>> {
        let joints = self.joint_matrices(skin)?;
        let mut blended = vec![Mat4::ZERO; vertex_count];
        let mut sums = vec![0.0f32; vertex_count];
        let mut usable = vec![true; vertex_count];
        let mut set = 0;
        while let Some(j_acc) = prim.get(&Semantic::Joints(set)) {
            let w_acc = prim.get(&Semantic::Weights(set)).ok_or_else(|| {
                self.err(format!("{label}: has JOINTS_{set} but no WEIGHTS_{set}"))
            })?;
            for (acc, usage) in [(&j_acc, &JOINTS), (&w_acc, &WEIGHTS)] {
                accessors::check(acc, usage, &self.buffers)
                    .map_err(|m| self.err(format!("{label}: {m} (set {set})")))?;
                if acc.count() != vertex_count {
                    return Err(self.err(format!(
                        "{label}: {} (accessor {}) has {} entries but POSITION has {vertex_count}",
                        usage.name,
                        acc.index(),
                        acc.count()
                    )));
                }
            }
            let indices = accessors::read_floats::<4>(&j_acc, &self.buffers);
            let weights = accessors::read_floats::<4>(&w_acc, &self.buffers);
            for (v, (js, ws)) in indices.iter().zip(&weights).enumerate() {
                for (&j, &w) in js.iter().zip(ws) {
                    if !(w.is_finite() && w >= 0.0) {
                        usable[v] = false;
                        continue;
                    }
                    if w == 0.0 {
                        continue;
                    }
                    let matrix = joints.get(j as usize).ok_or_else(|| {
                        self.err(format!(
                            "{label}: JOINTS_{set} (accessor {}): vertex {v} names joint {j}, past the {} joints of {}",
                            j_acc.index(),
                            joints.len(),
                            skin_label(skin)
                        ))
                    })?;
                    blended[v] += *matrix * w;
                    sums[v] += w;
                }
            }
            set += 1;
        }
        if set == 0 {
            return Err(self.err(format!(
                "{label}: its node has {} but the primitive has no JOINTS_0 and WEIGHTS_0",
                skin_label(skin)
            )));
        }
        let mut fallback = 0;
        for v in 0..vertex_count {
            if usable[v] && sums[v] > 0.0 && sums[v].is_finite() {
                blended[v] *= 1.0 / sums[v];
            } else {
                blended[v] = node_world;
                fallback += 1;
            }
        }
        if fallback > 0 {
            self.warn(
                WarningKind::InvalidValue,
                format!(
                    "{label}: {fallback} vertices have skin weights that are negative, not finite or sum to 0; they follow their node's transform instead of {}",
                    skin_label(skin)
                ),
            );
        }
        Ok(blended)
    }
}
