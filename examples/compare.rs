//! Renders a scene twice through the API, path tracing and light tracing, and compares the two
//! images channel by channel (two estimators of one integral must agree):
//! `cargo run --release --example compare -- [SCENE] [SPP]`. Exits 1 when they disagree.

use pathwave::film::stats::Bounds;
use pathwave::{compare, Backend, Integrator, RenderSettings, Renderer, Scene};

fn main() -> pathwave::Result<()> {
    let mut args = std::env::args().skip(1);
    let scene_path = args.next().unwrap_or_else(|| "scenes/cornell.gltf".into());
    let spp = args.next().and_then(|s| s.parse().ok()).unwrap_or(64);

    let scene = Scene::load(&scene_path)?;
    let mut renderer = Renderer::new(&scene, Backend::Auto)?;
    let settings = RenderSettings::new(64, 64).spp(spp);
    let path = renderer.render(&settings.clone().integrator(Integrator::Path))?;
    let light = renderer.render(&settings.integrator(Integrator::Light))?;
    let bounds = Bounds {
        max_mean_err: Some(0.03),
        ..Bounds::default()
    };
    let (comparison, failures) = compare(&light.film, &path.film, None, &bounds)?;
    println!("{}", comparison.report());
    for f in &failures {
        println!("DIFFERS: {f}");
    }
    if !failures.is_empty() {
        std::process::exit(1);
    }
    println!(
        "path and light tracing agree on {scene_path} ({:?})",
        path.backend
    );
    Ok(())
}
