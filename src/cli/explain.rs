//! `pathwave explain`: one camera sample's paths, term by term (`pathwave::explain`).

use super::check_output_path;
use super::options::RenderOptions;
use anyhow::{bail, Context, Result};
use pathwave::explain::Target;
use pathwave::io::atomic::write_atomically;
use pathwave::wavefront::GpuOptions;
use pathwave::{Backend, Renderer};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ExplainArgs {
    /// The render whose sample to explain: the scene and the options `render` takes (the
    /// sample is replayed on the CPU reference, whose numbers the wavefront draws too).
    #[command(flatten)]
    pub render: RenderOptions,
    /// The pixel, X,Y from the top left.
    #[arg(long, value_parser = parse_pixel)]
    pub pixel: (u32, u32),
    /// The sample index in the pixel, below --spp.
    #[arg(long, default_value_t = 0)]
    pub sample: u32,
    /// Also write the explanation as JSON (format pathwave-explain/1; with --top, the paths).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// The firefly hunt: the K paths of the pixel's first --samples samples that contribute
    /// most, brightest first.
    #[arg(long, value_name = "K", requires = "samples")]
    pub top: Option<usize>,
    /// With --top: the samples to search, 0 .. N (at most --spp).
    #[arg(long, value_name = "N", requires = "top")]
    pub samples: Option<u32>,
    /// Draw the sample's paths over the image, as SVG or PNG (by the extension): vertices as
    /// dots, segments coloured by their subpath (camera blue, light orange, connection green,
    /// merge magenta), connections and merges dashed, each labelled with its density.
    #[arg(long, value_name = "FILE.svg|FILE.png", conflicts_with = "top")]
    pub draw: Option<PathBuf>,
    /// With --draw: the image under the paths (EXR or PNG); without it, a render of the scene
    /// with the same options at up to 16 samples per pixel.
    #[arg(long, value_name = "FILE", requires = "draw")]
    pub background_image: Option<PathBuf>,
}

/// "X,Y", two pixel coordinates.
fn parse_pixel(text: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("{text:?} is not a pixel X,Y (two whole numbers from 0)");
    let (x, y) = text.split_once(',').ok_or_else(bad)?;
    match (x.trim().parse::<u32>(), y.trim().parse::<u32>()) {
        (Ok(x), Ok(y)) => Ok((x, y)),
        _ => Err(bad()),
    }
}

/// The PNG under the drawing: --background-image's (an EXR converted), or a render of up to
/// 16 samples per pixel.
fn background(
    args: &ExplainArgs,
    renderer: &mut Renderer,
    settings: &pathwave::RenderSettings,
) -> Result<Vec<u8>> {
    let tonemap = pathwave::film::tonemap::Tonemap::default();
    match &args.background_image {
        Some(p) if super::has_extension(p, "png") => {
            std::fs::read(p).with_context(|| format!("reading {}", p.display()))
        }
        Some(p) => Ok(pathwave::film::Film::load_exr(p)?.encode_png(p, 0.0, tonemap)?),
        None => {
            let quick = settings.clone().spp(args.render.spp.min(16));
            let film = renderer.render(&quick)?.film;
            Ok(film.encode_png(std::path::Path::new("the background"), 0.0, tonemap)?)
        }
    }
}

/// `pathwave explain`: the explanation in words on standard output, and as JSON where asked.
pub fn run(args: &ExplainArgs) -> Result<()> {
    if let Some(path) = &args.json {
        check_output_path(path)?;
    }
    if let Some(path) = &args.draw {
        check_output_path(path)?;
        if !(super::has_extension(path, "svg") || super::has_extension(path, "png")) {
            bail!(
                "{}: --draw writes an .svg or a .png (by the file's extension)",
                path.display()
            );
        }
    }
    let (scene, _) = args.render.load()?;
    super::print_warnings(&scene.warnings);
    let settings = args.render.settings(GpuOptions::default());
    let mut renderer = Renderer::with_scene(scene, Backend::Cpu, None)?;
    let target = Target {
        pixel: args.pixel,
        sample: args.sample,
    };
    let mut out = std::io::stdout().lock();
    let json = if let (Some(k), Some(n)) = (args.top, args.samples) {
        let (top, sum) = renderer.top_paths(&settings, args.pixel, n, k)?;
        pathwave::explain::write_top(args.pixel, n, &top, sum, &mut out)
            .context("writing the paths")?;
        serde_json::to_string_pretty(&top)?
    } else {
        let explanation = renderer.explain(&settings, target)?;
        pathwave::explain::write_text(&explanation, &mut out).context("writing the explanation")?;
        if let Some(path) = &args.draw {
            let background = background(args, &mut renderer, &settings)?;
            let camera = renderer.scene().camera;
            let scale = (512.0 / camera.width as f32).ceil().max(1.0);
            let drawing = if super::has_extension(path, "png") {
                pathwave::explain::draw::png(&explanation, &camera, Some(&background), scale)?
            } else {
                pathwave::explain::draw::svg(&explanation, &camera, Some(&background), scale)
                    .into_bytes()
            };
            write_atomically(path, &drawing)?;
        }
        serde_json::to_string_pretty(&explanation)?
    };
    if let Some(path) = &args.json {
        write_atomically(path, json.as_bytes())?;
    }
    Ok(())
}
