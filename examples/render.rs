//! Renders a scene through the library's API and saves it:
//! `cargo run --release --example render -- [SCENE] [OUTPUT] [SPP]`
//! (default: the Cornell box, cornell.exr, 16 spp).

use pathwave::{Backend, MaxDepth, RenderSettings, Renderer, Scene};

fn main() -> pathwave::Result<()> {
    let mut args = std::env::args().skip(1);
    let scene_path = args.next().unwrap_or_else(|| "scenes/cornell.gltf".into());
    let output = args.next().unwrap_or_else(|| "cornell.exr".into());
    let spp = args.next().and_then(|s| s.parse().ok()).unwrap_or(16);

    let scene = Scene::load(&scene_path)?;
    let mut renderer = Renderer::new(&scene, Backend::Auto)?;
    let settings = RenderSettings::new(256, 256)
        .spp(spp)
        .max_depth(MaxDepth::Bounded(8));
    let render = renderer.render(&settings)?;
    for w in &render.warnings {
        eprintln!("warning: {w}");
    }
    render.film.save(output.as_ref(), 0.0)?;
    println!(
        "{scene_path}: {spp} spp on {:?} in {:.2} s, mean {:.4} -> {output}",
        render.backend,
        render.seconds,
        render.film.mean()
    );
    Ok(())
}
