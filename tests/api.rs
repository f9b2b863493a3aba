//! The public API renders what the engine underneath renders, bit for bit; it sets the image
//! size per render; strict settings fail on a warning.

use pathwave::{Backend, Integrator, MaxDepth, RenderSettings, Renderer, Scene};
use std::path::Path;

fn cornell() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf")
}

#[test]
fn the_api_renders_the_engines_image_bit_for_bit() {
    let scene = Scene::load(cornell()).unwrap();
    let mut renderer = Renderer::new(&scene, Backend::Cpu).unwrap();
    for integrator in [Integrator::Path, Integrator::Light, Integrator::Bdpt] {
        let settings = RenderSettings::new(24, 16)
            .integrator(integrator)
            .samples(3..7)
            .max_depth(MaxDepth::Bounded(5))
            .seed(9);
        let render = renderer.render(&settings).unwrap();
        let sized = Scene::load_sized(&cornell(), 24, 16).unwrap();
        let bvh = pathwave::render::build_bvh(&sized);
        let job = pathwave::render::RenderJob {
            integrator,
            spp: 4,
            first_sample: 3,
            max_depth: 5,
            seed: 9,
            sampler: settings.sampler,
            sampler_budget: settings.resolved_sampler_budget(),
            adaptive: None,
            merging: Default::default(),
        };
        let direct = pathwave::render::render_cpu(&sized, &bvh, &job, &|_| {}).unwrap();
        assert_eq!(render.sums.sums, direct.sums.sums, "{integrator:?}");
        assert_eq!(render.film, direct.film, "{integrator:?}");
        assert_eq!(render.backend, Backend::Cpu);
    }
}

#[test]
fn a_framing_camera_is_framed_for_each_size() {
    // A scene without a camera is framed for the image's aspect ratio, as a load at that size is.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes/white_sphere.gltf");
    let mut scene = Scene::load(&path).unwrap();
    scene.set_resolution(40, 20).unwrap();
    let sized = Scene::load_sized(&path, 40, 20).unwrap();
    assert_eq!(scene.camera.position, sized.camera.position);
    assert_eq!((scene.camera.width, scene.camera.height), (40, 20));
    assert!(scene.set_resolution(0, 20).is_err());
}

#[test]
fn strict_settings_fail_on_a_warning() {
    // The white sphere has no emitters: the default lighting warns.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes/white_sphere.gltf");
    let scene = Scene::load(&path).unwrap();
    let mut renderer = Renderer::new(&scene, Backend::Cpu).unwrap();
    let lax = renderer.render(&RenderSettings::new(8, 8).spp(1)).unwrap();
    assert_eq!(lax.warnings.len(), 1, "{:?}", lax.warnings);
    assert_eq!(lax.warnings[0].kind, pathwave::WarningKind::DefaultLighting);
    let strict = renderer.render(&RenderSettings::new(8, 8).spp(1).strict(true));
    assert!(
        matches!(strict, Err(pathwave::Error::Strict(_))),
        "{strict:?}"
    );
}

#[test]
fn empty_sample_ranges_are_refused() {
    let scene = Scene::load(cornell()).unwrap();
    let mut renderer = Renderer::new(&scene, Backend::Cpu).unwrap();
    let err = renderer
        .render(&RenderSettings::new(8, 8).samples(4..4))
        .unwrap_err();
    assert!(err.to_string().contains("empty"), "{err}");
}

#[test]
fn a_render_in_steps_cancelled_and_resumed_gives_the_same_bits() {
    use pathwave::api::{Ending, Progress};
    use std::cell::Cell;
    use std::sync::atomic::{AtomicU32, Ordering};
    let scene = Scene::load(cornell()).unwrap();
    let mut renderer = Renderer::new(&scene, Backend::Cpu).unwrap();
    let settings = RenderSettings::new(16, 12)
        .integrator(Integrator::Bdpt)
        .samples(2..10)
        .seed(5)
        .aovs(true);
    let whole = renderer.render(&settings).unwrap();
    assert_eq!(whole.ending, Ending::Finished);
    assert_eq!(whole.sample_range, 2..10);

    // Cancel after the first step: the checkpoint callback gets the progress so far.
    let asked = AtomicU32::new(0);
    let cancel = || asked.fetch_add(1, Ordering::SeqCst) >= 1;
    let saved: Cell<Option<Progress>> = Cell::new(None);
    let steps = pathwave::Steps {
        cancel: Some(&cancel),
        ..Default::default()
    };
    let first = renderer
        .render_steps(&settings, steps, &|_| {}, &mut |p| {
            saved.set(Some(p.clone()));
            Ok(())
        })
        .unwrap();
    assert_eq!(first.ending, Ending::Interrupted);
    let progress = saved.take().expect("a checkpoint before the cancel");
    assert_eq!(first.sample_range, 2..progress.done);
    assert!(progress.done > 2 && progress.done < 10, "{}", progress.done);

    let steps = pathwave::Steps {
        resume: Some(progress),
        ..Default::default()
    };
    let rest = renderer
        .render_steps(&settings, steps, &|_| {}, &mut |_| Ok(()))
        .unwrap();
    assert_eq!(rest.ending, Ending::Finished);
    assert_eq!(rest.sample_range, 2..10);
    assert_eq!(rest.sums.sums, whole.sums.sums);
    assert_eq!(rest.film, whole.film);
    assert!(rest.aovs.is_some());
    assert_eq!(rest.aovs, whole.aovs);
}

#[test]
fn batches_give_a_variance_and_strategies_need_the_cpu() {
    let scene = Scene::load(cornell()).unwrap();
    let mut renderer = Renderer::new(&scene, Backend::Cpu).unwrap();
    let settings = RenderSettings::new(8, 8)
        .spp(8)
        .integrator(Integrator::Bdpt);
    let (render, variance) = renderer.render_batches(&settings, 4, &|_| {}).unwrap();
    assert_eq!((variance.film.width, variance.film.height), (8, 8));
    assert_eq!(variance.batches, Some(4));
    assert_eq!(render.sample_range, 0..8);
    assert!(renderer.render_batches(&settings, 3, &|_| {}).is_err());
    let (_, films) = renderer.render_strategies(&settings, &|_| {}).unwrap();
    assert_eq!(
        films.iter().count(),
        pathwave::integrator::strategy_count(8)
    );
}
