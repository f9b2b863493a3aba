//! `Renderer::keep_wavefront`: a render on the kept wavefront is the render a fresh one gives,
//! bit for bit (image, AOVs, rays), from another camera and seed too, and it compiles and
//! uploads nothing.

mod common;

use pathwave::scene::Camera;
use pathwave::{Backend, Integrator, RenderSettings, Renderer, Scene};

#[test]
fn a_kept_wavefront_renders_what_a_fresh_one_renders() {
    let _turn = common::GPU_TURN.lock().unwrap_or_else(|p| p.into_inner());
    let scene = Scene::load(common::repo("scenes/cornell.gltf")).unwrap();
    let opened = (
        Renderer::new(&scene, Backend::Vulkan),
        Renderer::new(&scene, Backend::Vulkan),
    );
    let (mut kept, mut fresh) = match opened {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            let why = format!("no Vulkan device ({e})");
            return common::skip("GPU test", &why, "PATHWAVE_REQUIRE_GPU");
        }
    };
    kept.keep_wavefront(true);
    let moved = Camera {
        position: scene.camera.position + glam::Vec3::new(0.2, 0.1, 0.0),
        ..scene.camera
    };
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let views = [(scene.camera, 1), (moved, 2), (scene.camera, 3)];
        for (i, (camera, seed)) in views.into_iter().enumerate() {
            let s = RenderSettings::new(24, 16)
                .integrator(integrator)
                .spp(3)
                .seed(seed)
                .aovs(true);
            kept.set_camera(camera);
            fresh.set_camera(camera);
            let (a, b) = (kept.render(&s).unwrap(), fresh.render(&s).unwrap());
            let what = format!("{integrator:?}, view {i}");
            assert_eq!(a.sums.sums, b.sums.sums, "{what}");
            assert_eq!(
                a.aovs.as_ref().map(|x| &x.sums),
                b.aovs.as_ref().map(|x| &x.sums),
                "{what}"
            );
            assert_eq!(a.rays, b.rays, "{what}");
            let g = a.gpu.expect("a Vulkan render has GPU figures");
            if i > 0 {
                assert_eq!((g.compile_seconds, g.upload_seconds), (0.0, 0.0), "{what}");
            }
        }
    }
    kept.keep_wavefront(false);
}
