//! Helpers shared by the integration tests: loading, rendering, and comparing with the image
//! statistics, writing both images when a comparison fails.
#![allow(dead_code)]

use pathwave::film::{stats, Film};
use pathwave::render::{self, Integrator, RenderSettings};
use pathwave::scene::Scene;
use std::path::PathBuf;

pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn load(rel: &str, width: u32, height: u32) -> Scene {
    Scene::load(&repo(rel), width, height).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

pub fn render(scene: &Scene, integrator: Integrator, spp: u32, max_depth: u32, seed: u32) -> Film {
    let bvh = render::build_bvh(scene);
    let settings = RenderSettings {
        integrator,
        spp,
        max_depth,
        seed,
    };
    let r = render::render_cpu(scene, &bvh, &settings, &|_| {}).expect("render");
    assert_eq!(r.invalid_samples, 0, "non-finite samples");
    r.film
}

/// Where failing tests leave the images they compared.
pub fn output_dir() -> PathBuf {
    let d = repo("target/test-output");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts the image statistics of `a` against `b`; on failure writes both as EXR.
pub fn assert_agree(name: &str, a: &Film, b: &Film, mean_tol: f64, block_tol: f64) {
    let c = stats::compare(a, b);
    println!(
        "{name}: mean ratio {:.5}, worst 16x16 block {:.4} at {:?}, relative MSE {:.3e}",
        c.mean_ratio, c.worst_block_error, c.worst_block, c.relative_mse
    );
    let ok = (c.mean_ratio - 1.0).abs() <= mean_tol && c.worst_block_error <= block_tol;
    if !ok {
        let dir = output_dir();
        a.save(&dir.join(format!("{name}_a.exr")), 0.0).unwrap();
        b.save(&dir.join(format!("{name}_b.exr")), 0.0).unwrap();
        panic!(
            "{name}: mean ratio {:.5} (tolerance {mean_tol}), worst block {:.4} (tolerance {block_tol}); images in {}",
            c.mean_ratio,
            c.worst_block_error,
            dir.display()
        );
    }
}

/// lavapipe runs every dispatch on all cores: GPU tests take turns, so one test's timing is not
/// another's load.
pub static GPU_TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The Vulkan device with validation on where the layer is installed, or None (and a message)
/// without one; CI installs lavapipe and sets PATHWAVE_REQUIRE_GPU, so there it must exist.
pub fn gpu() -> Option<pathwave::gpu::Gpu> {
    use pathwave::gpu::Gpu;
    let validation = Gpu::validation_available();
    if !validation {
        println!("VK_LAYER_KHRONOS_validation is not installed: running without validation");
    }
    match Gpu::with_validation(None, validation) {
        Ok(g) => Some(g),
        Err(e) => {
            assert!(
                std::env::var_os("PATHWAVE_REQUIRE_GPU").is_none(),
                "PATHWAVE_REQUIRE_GPU is set but there is no Vulkan device: {e}"
            );
            println!("skipped: no Vulkan device ({e})");
            None
        }
    }
}
