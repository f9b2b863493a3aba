//! A scene's content hash: SHA-256 of everything the integrators read (geometry, materials,
//! texels, emitters with the environment, the camera at its resolution), so parts of a render
//! can tell that they rendered the same scene, whatever its files were called.

use super::Scene;
use sha2::{Digest, Sha256};

/// Feeds a hasher in blocks: one `update` per float is slow.
struct Feed {
    hasher: Sha256,
    block: Vec<u8>,
}

impl Feed {
    fn bytes(&mut self, b: &[u8]) {
        self.block.extend_from_slice(b);
        if self.block.len() >= 1 << 16 {
            self.hasher.update(&self.block);
            self.block.clear();
        }
    }

    fn floats(&mut self, v: impl IntoIterator<Item = f32>) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }

    fn words(&mut self, v: impl IntoIterator<Item = u32>) {
        for x in v {
            self.bytes(&x.to_le_bytes());
        }
    }

    /// A labelled section, so that equal bytes in different places hash apart.
    fn section(&mut self, name: &str, len: usize) {
        self.bytes(name.as_bytes());
        self.bytes(&(len as u64).to_le_bytes());
    }
}

impl Scene {
    /// The content hash as 64 hex digits.
    pub fn fingerprint(&self) -> String {
        let mut f = Feed {
            hasher: Sha256::new(),
            block: Vec::with_capacity(1 << 17),
        };
        f.section("positions", self.positions.len());
        f.floats(self.positions.iter().flat_map(|p| p.to_array()));
        f.section("normals", self.normals.len());
        f.floats(self.normals.iter().flat_map(|p| p.to_array()));
        f.section("uvs", self.uvs.len());
        f.floats(self.uvs.iter().flat_map(|p| p.to_array()));
        f.section("uvs1", self.uvs1.len());
        f.floats(self.uvs1.iter().flat_map(|p| p.to_array()));
        f.section("colors", self.colors.len());
        f.floats(self.colors.iter().flat_map(|p| p.to_array()));
        f.section("tangents", self.tangents.len());
        f.floats(self.tangents.iter().flat_map(|p| p.to_array()));
        f.section("triangles", self.triangles.len());
        f.words(self.triangles.iter().flatten().copied());
        f.words(self.triangle_material.iter().copied());
        // Small structs by their Debug text, which prints every field (floats exactly).
        f.section("materials", self.materials.len());
        f.bytes(format!("{:?}", self.materials).as_bytes());
        f.section("textures", self.textures.len());
        for t in &self.textures {
            let header = format!(
                "{}x{} {} {:?} {:?}",
                t.width, t.height, t.srgb, t.wrap_s, t.wrap_t
            );
            f.bytes(header.as_bytes());
            f.bytes(t.texels.as_flattened());
        }
        let e = &self.emitters;
        f.section("emitters", e.triangles.len());
        f.bytes(format!("{:?} {:?}", e.triangles, e.punctual).as_bytes());
        if let Some(env) = &e.environment {
            f.section("environment", 1);
            f.floats(env.radiance.to_array());
            if let Some(map) = &env.map {
                f.section("environment map", map.texels.len());
                f.words([map.width, map.height]);
                f.floats([map.rotation]);
                f.floats(map.texels.iter().flat_map(|t| t.to_array()));
            }
        }
        f.section("camera", 1);
        f.bytes(format!("{:?}", self.camera).as_bytes());
        let Feed { mut hasher, block } = f;
        hasher.update(&block);
        hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }
}
