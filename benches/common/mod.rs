//! What the benches share: the generated scenes.

use std::path::{Path, PathBuf};

/// Writes the Cornell box with a smooth UV sphere of about `n` triangles (radius 0.35, in the
/// middle of the box, albedo 0.8) as `dir/sphere_N.gltf` (`pathwave::scene::generate`).
pub fn sphere_scene(dir: &Path, n: u32) -> PathBuf {
    let cornell = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf");
    pathwave::scene::generate::cornell_with_sphere(&cornell, dir, n).expect("sphere scene")
}
