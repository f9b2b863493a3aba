//! Helpers shared by the integration tests: loading, rendering, and comparing with the image
//! statistics, writing both images when a comparison fails.
#![allow(dead_code)]

use pathwave::film::stats::{self, Bounds, Variance};
use pathwave::film::{heatmap, Film};
use pathwave::render::{self, Integrator, RenderJob};
use pathwave::scene::Scene;
use std::path::PathBuf;

/// Every `.rs` file under `dir`, at any depth.
pub fn rust_files(dir: &std::path::Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn load(rel: &str, width: u32, height: u32) -> Scene {
    Scene::load_sized(&repo(rel), width, height).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

pub fn render(scene: &Scene, integrator: Integrator, spp: u32, max_depth: u32, seed: u32) -> Film {
    let bvh = render::build_bvh(scene);
    let settings = RenderJob {
        integrator,
        spp,
        max_depth,
        seed,
        first_sample: 0,
        ..Default::default()
    };
    let r = render::render_cpu(scene, &bvh, &settings, &|_| {}).expect("render");
    assert_eq!(r.invalid_samples, 0, "non-finite samples");
    r.film
}

/// A Mitsuba reference in tests/data/reference (`NAME.exr`, `NAME_var.exr`, the batch count from
/// `NAME.json`) at 1/`factor` of its resolution: the mean of `factor`² pixels of a box-filtered
/// image is the pixel of the same camera at the lower resolution, and the variance of that mean
/// is their mean variance / `factor`².
pub fn mitsuba_reference(name: &str, factor: u32) -> (Film, Variance) {
    let dir = repo("tests/data/reference");
    let film = Film::load_exr(&dir.join(format!("{name}.exr"))).expect("reference image");
    let var = Variance::load(&dir.join(format!("{name}_var.exr"))).expect("variance");
    let mut v = var.film.downsample(factor);
    v.scale(1.0 / (factor * factor) as f32);
    (
        film.downsample(factor),
        Variance {
            film: v,
            batches: var.batches,
        },
    )
}

/// The scenes on which the wavefront must trace the CPU's paths with the same seed (file, image
/// size), for every estimator (tests/gpu_*.rs). Not alpha_screen.gltf: a blended surface's coin
/// hashes the ray's bits, which differ where the backends build a shadow ray from different
/// ends (bdpt: 70% of its pixels agree); tests/gpu_path.rs checks its analytic values instead.
pub const SAME_SEED_SCENES: &[(&str, u32)] = &[
    ("scenes/cornell.gltf", 64),
    ("scenes/furnace.gltf", 32),
    // No emitter: the environment lights it (light paths and light subpaths start there).
    ("tests/data/models/Box/glTF-Binary/Box.glb", 48),
    // Interpolated normals, under an area light and under the environment: the adjoint
    // correction and the shading-horizon tests.
    ("tests/data/scenes/smooth_area.gltf", 48),
    ("tests/data/scenes/smooth_env.gltf", 48),
    // The white sphere under the environment (it reads 1: tests/estimators.rs).
    ("tests/data/scenes/white_sphere.gltf", 48),
    // Rough metal, dielectric and glass lobes and a normal map; delta lobes (glass, a mirror)
    // with and without other lobes beside them.
    ("tests/data/scenes/materials.gltf", 48),
    // The material extensions: clearcoats (smooth and rough, over metal, plastic and a
    // Lambertian wall, whose coat has its own normal texture), sheens, a coloured specular, an
    // iridescent film, a rough thin wall.
    ("tests/data/scenes/layers.gltf", 48),
    ("tests/data/scenes/furnace_glass_mirror.gltf", 32),
    ("tests/data/reference/glass_mirror.gltf", 48),
    // Absorbing volumes inside rough and smooth glass (bdpt's connections inside them).
    ("tests/data/scenes/absorbing_glass.gltf", 48),
    // A point, a spot and a directional light beside an area light (delta light vertices),
    // and a mirror (light subpaths from a delta light through a delta lobe).
    ("tests/data/scenes/punctual_mirror.gltf", 48),
];

/// The white furnace's other spheres under the uniform environment of radiance 1: (scene, max
/// depth, what path tracing and bdpt read on the sphere, what light tracing reads there). A
/// light tracer cannot see the mirror or the glass (delta surfaces), so it reads 0 on them.
pub const FURNACE_SPHERES: &[(&str, u32, f64, f64)] = &[
    ("tests/data/scenes/grey_sphere.gltf", 8, 0.5, 0.5),
    (
        "tests/data/scenes/mirror_sphere.gltf",
        pathwave::render::UNBOUNDED,
        1.0,
        0.0,
    ),
    (
        "tests/data/scenes/glass_sphere.gltf",
        pathwave::render::UNBOUNDED,
        1.0,
        0.0,
    ),
];

/// Where failing tests leave the images they compared.
pub fn output_dir() -> PathBuf {
    let d = repo("target/test-output");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 128×128 Cornell box (tests/data/reference/cornell.gltf) against Mitsuba's `reference`
/// at half its resolution: the mean within 1%, 16×16 blocks within 5%, and the per-pixel z-test
/// at alpha 0.01 with at most 0.1% of pixel-channels outside its bound (where the boxes stand
/// on the floor, Mitsuba's ray offsets light a sliver that ours shadow).
pub fn assert_matches_cornell_reference(name: &str, film: &Film, var: &Variance, reference: &str) {
    assert_matches_cornell_reference_at(name, film, var, reference, 2);
}

/// `assert_matches_cornell_reference` of an image at 1/`factor` of the reference's 256×256.
pub fn assert_matches_cornell_reference_at(
    name: &str,
    film: &Film,
    var: &Variance,
    reference: &str,
    factor: u32,
) {
    let (reference, var_ref) = mitsuba_reference(reference, factor);
    assert_bounds(
        name,
        film,
        &reference,
        Some(var),
        Some(&var_ref),
        Bounds {
            max_mean_err: Some(0.01),
            max_block_err: Some(0.05),
            max_outside: Some(1e-3),
            ..Default::default()
        },
    );
}

/// A job of `integrator` (the default sampler and merging options, samples 0..spp).
pub fn job(
    integrator: Integrator,
    spp: u32,
    max_depth: u32,
    seed: u32,
) -> pathwave::render::RenderJob {
    pathwave::render::RenderJob {
        integrator,
        spp,
        max_depth,
        seed,
        ..Default::default()
    }
}

/// `job` rendered on the CPU reference, which must drop no sample as not finite.
pub fn render_job(scene: &Scene, job: &pathwave::render::RenderJob) -> pathwave::render::Rendered {
    let bvh = pathwave::render::build_bvh(scene);
    let r = pathwave::render::render_cpu(scene, &bvh, job, &|_| {}).expect("render");
    assert_eq!(r.invalid_samples, 0, "non-finite samples");
    r
}

/// Renders `batches` independent batches of spp / batches samples on the CPU: their mean and the
/// per-pixel variance of that mean (as `pathwave render --variance`).
pub fn render_with_variance(
    scene: &Scene,
    integrator: Integrator,
    spp: u32,
    max_depth: u32,
    seed: u32,
    batches: u32,
) -> (Film, Variance) {
    let settings = RenderJob {
        integrator,
        spp,
        max_depth,
        seed,
        first_sample: 0,
        ..Default::default()
    };
    render_job_with_variance(scene, &settings, batches)
}

/// `render_with_variance` of any job (its sampler included).
pub fn render_job_with_variance(
    scene: &Scene,
    settings: &RenderJob,
    batches: u32,
) -> (Film, Variance) {
    let bvh = render::build_bvh(scene);
    let (r, _, v) = render::render_batches::<(), pathwave::Error>(settings, batches, |s| {
        let r = render::render_cpu(scene, &bvh, s, &|_| {})?;
        assert_eq!(r.invalid_samples, 0, "non-finite samples");
        Ok((r, None))
    })
    .expect("render");
    (r.film, v)
}

/// Asserts the per-channel image statistics of `a` against `b` (mean ratio within `mean_tol`,
/// every 16×16 block within `block_tol`); on failure writes both images and a heatmap.
///
/// The usual bounds, 1% on the means and 5% on a block, against what independent correct
/// renders give in this suite (per channel, at the tests' sample counts, measured with
/// `--nocapture`): means within 0.16% (0.61% for light tracing's one-segment furnace), blocks
/// at most 3.45% (Cornell path vs light), 3.3% GPU vs CPU, 2.7% against Mitsuba. Exact
/// references (the furnace) take tighter blocks: at most 1.45% measured (light, depth 8).
pub fn assert_agree(name: &str, a: &Film, b: &Film, mean_tol: f64, block_tol: f64) {
    assert_bounds(
        name,
        a,
        b,
        None,
        None,
        Bounds {
            max_mean_err: Some(mean_tol),
            max_block_err: Some(block_tol),
            ..Bounds::default()
        },
    );
}

/// Asserts `bounds` on `a` against `b`, with the z-test where `var_b` is given (at
/// `bounds.alpha`, 0.01 if unset); on failure writes the images and a heatmap to
/// target/test-output.
pub fn assert_bounds(
    name: &str,
    a: &Film,
    b: &Film,
    var_a: Option<&Variance>,
    var_b: Option<&Variance>,
    mut bounds: Bounds,
) -> stats::Comparison {
    if var_b.is_some() && bounds.alpha.is_none() {
        bounds.alpha = Some(0.01);
    }
    let c = stats::compare_with(a, b, var_a, var_b, bounds.alpha.unwrap_or(0.01));
    println!("{name}:\n{}", c.report());
    let failures = c.failures(&bounds);
    if !failures.is_empty() {
        let dir = output_dir();
        a.save(&dir.join(format!("{name}_a.exr")), 0.0).unwrap();
        b.save(&dir.join(format!("{name}_b.exr")), 0.0).unwrap();
        heatmap::write(
            &dir.join(format!("{name}_error.png")),
            a,
            b,
            var_a,
            var_b,
            &c,
        )
        .unwrap();
        panic!(
            "{name}: {}; images and heatmap in {}",
            failures.join("; "),
            dir.display()
        );
    }
    c
}

/// lavapipe runs every dispatch on all cores: GPU tests take turns, so one test's timing is not
/// another's load.
pub static GPU_TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Says that the running test was not run, where a person sees it: straight to the process's
/// stderr, which the test harness does not capture (it captures `print!` and `eprint!`). With
/// `require` set in the environment, a skip fails the test instead (`.ci/run` sets both).
pub fn skip(what: &str, why: &str, require: &str) {
    use std::io::Write;
    let test = std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string();
    assert!(
        std::env::var_os(require).is_none(),
        "{test}: {require} is set but {why}"
    );
    let n = SKIPPED.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
    let _ = writeln!(
        std::io::stderr(),
        "NOT RUN ({what}): {test}: {why} (set {require} to make this a failure; {n} not run in this test binary so far)"
    );
}

/// Tests of this binary that said NOT RUN.
static SKIPPED: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// The Vulkan device with validation on where the layer is installed, or None (and a line that
/// the harness shows) without one; `.ci/run` installs lavapipe and sets PATHWAVE_REQUIRE_GPU,
/// so there it must exist.
pub fn gpu() -> Option<pathwave::gpu::Gpu> {
    use pathwave::gpu::Gpu;
    // The tests' renders are small: their kernels compile without LLVM's optimisation passes,
    // as `--compile quick` does (the same images, in a fraction of the compile time). Once, and
    // before this process opens a device: the driver reads the setting when it loads.
    static QUICK: std::sync::Once = std::sync::Once::new();
    QUICK.call_once(|| {
        pathwave::gpu::driver::request_compile(true);
    });
    let validation = Gpu::validation_available();
    if !validation {
        println!("VK_LAYER_KHRONOS_validation is not installed: running without validation");
    }
    match Gpu::with_validation(None, validation) {
        Ok(g) => Some(g),
        Err(e) => {
            skip(
                "GPU test",
                &format!("no Vulkan device ({e})"),
                "PATHWAVE_REQUIRE_GPU",
            );
            None
        }
    }
}

/// A wavefront render of `scene` (BVH `bvh`) with `settings`: no validation error and no
/// non-finite sample, or the test fails.
pub fn gpu_film(
    gpu: &pathwave::gpu::Gpu,
    scene: &Scene,
    bvh: &pathwave::bvh::Bvh,
    settings: &RenderJob,
) -> Film {
    let (r, _) =
        pathwave::wavefront::render(gpu, scene, bvh, settings, None, &|_| {}).expect("GPU render");
    assert_eq!(pathwave::gpu::validation_errors(), 0, "validation errors");
    assert_eq!(r.invalid_samples, 0, "non-finite samples");
    r.film
}

/// Mean and standard error, per channel, over the pixels the white sphere covers fully (black
/// in a render of emission seen directly: the sphere emits nothing and the environment is 1).
pub fn covered_mean(film: &Film, direct: &Film) -> ([f64; 3], [f64; 3]) {
    let covered: Vec<glam::Vec3> = film
        .pixels
        .iter()
        .zip(&direct.pixels)
        .filter(|(_, d)| **d == glam::Vec3::ZERO)
        .map(|(p, _)| *p)
        .collect();
    assert!(
        covered.len() > 1000,
        "the sphere covers {} pixels",
        covered.len()
    );
    let n = covered.len() as f64;
    let mean: [f64; 3] =
        std::array::from_fn(|c| covered.iter().map(|p| p[c] as f64).sum::<f64>() / n);
    let err = std::array::from_fn(|c| {
        let v = covered
            .iter()
            .map(|p| (p[c] as f64 - mean[c]).powi(2))
            .sum::<f64>()
            / (n - 1.0);
        (v / n).sqrt()
    });
    (mean, err)
}

/// Asserts that `covered_mean` is within `tol` of `expected` in every channel (and prints it).
pub fn assert_covered_mean(what: &str, film: &Film, direct: &Film, expected: f64, tol: f64) {
    let (mean, err) = covered_mean(film, direct);
    println!("{what}: {mean:?} ± {err:?}");
    for c in 0..3 {
        assert!(
            (mean[c] - expected).abs() <= tol,
            "{what}, channel {c}: {} ± {} (expected {expected}, bound {tol})",
            mean[c],
            err[c]
        );
    }
}

/// tests/data/scenes/alpha_screen.gltf at 64 × 64 (scenes/make_spheres.py): the left half cut
/// out by a checker of 8 × 8-pixel cells read through TEXCOORD_1 and a KHR_texture_transform
/// (each cell reads 1 through its holes, 0 where opaque: the transform shifts the checker by one
/// cell, so ignoring it inverts the pattern), the right half blended to read 0.7.
pub fn assert_alpha_screen(name: &str, film: &Film) {
    assert_eq!((film.width, film.height), (64, 64));
    for cy in 0..8u32 {
        for cx in 0..4u32 {
            let hole = ((cx + 1) % 4 + cy % 4) % 2 == 1;
            let mut sum = 0.0f64;
            for y in cy * 8..cy * 8 + 8 {
                for x in cx * 8..cx * 8 + 8 {
                    sum += film.get(x, y).x as f64;
                }
            }
            let mean = sum / 64.0;
            let expected = if hole { 1.0 } else { 0.0 };
            assert!(
                (mean - expected).abs() < 0.1,
                "{name}: checker cell ({cx}, {cy}) reads {mean:.3}, not {expected}"
            );
        }
    }
    let mut blend = [0.0f64; 3];
    for y in 0..64 {
        for x in 32..64 {
            let p = film.get(x, y);
            for (c, v) in [p.x, p.y, p.z].into_iter().enumerate() {
                blend[c] += v as f64 / (32.0 * 64.0);
            }
        }
    }
    println!("{name}: blended half {blend:.4?} (expected 0.7)");
    for m in blend {
        assert!(
            (m - 0.7).abs() < 0.01,
            "{name}: blended half reads {m:.4}, not 0.7"
        );
    }
}

/// `bytes` in base64 (RFC 4648, padded), for data URIs.
pub fn base64(bytes: &[u8]) -> String {
    pathwave::io::base64::encode(bytes)
}
