//! The options `render` and `bench` share (one flattened set), and how they become a scene and
//! the API's `RenderSettings`.

use anyhow::{bail, Result};
use pathwave::scene::{EnvironmentMap, LoadOptions, Scene};
use pathwave::wavefront::{GpuOptions, Queues, Schedule, Traversal};
use pathwave::{Backend, Integrator, MaxDepth, Merging, RenderSettings, SamplerKind};
use std::path::PathBuf;
use std::time::Instant;

/// What to render and where: the scene, the estimator, the backend, the image and its samples.
#[derive(clap::Args)]
pub struct RenderOptions {
    /// The scene (.gltf or .glb).
    pub scene: PathBuf,
    /// KHR_materials_variants: render the variant of this name (`pathwave info SCENE.gltf`
    /// lists them); without it, the file's default materials.
    #[arg(long)]
    pub variant: Option<String>,
    /// Seconds into the file's animations: node animations, skins and morph targets are
    /// evaluated at this time (0, the pose viewers show, by default).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    #[arg(long, value_enum, default_value = "path")]
    pub integrator: Integrator,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Vulkan device: an index from `pathwave devices` or a name substring.
    #[arg(long)]
    pub device: Option<String>,
    /// GPU schedule: queues between stages (wavefront, or staged with every stage timed apart), or
    /// whole paths per dispatch.
    #[arg(long, value_enum, default_value = "wavefront")]
    pub kernel: Schedule,
    /// How the wavefront's queue stages share out their items (claimed: lavapipe's threads take
    /// chunks as they go; indirect: one invocation per item).
    #[arg(long, value_enum, default_value = "auto")]
    pub queues: Queues,
    /// How the GPU finds ray hits: our BVH, or ray queries through an acceleration structure
    /// the device builds (VK_KHR_ray_query); auto takes ray queries on GPUs that have them and
    /// our BVH on CPU devices (lavapipe's ray queries are slower).
    #[arg(long, value_enum, default_value = "auto")]
    pub traversal: Traversal,
    /// Samples per pixel (light tracing: light paths per pixel).
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Path segments from the camera: 1 = emitters seen directly, 2 = direct lighting; -1 = unbounded.
    #[arg(long, default_value = "8", allow_negative_numbers = true, value_parser = parse_max_depth)]
    pub max_depth: MaxDepth,
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    #[arg(long, default_value_t = 256)]
    pub height: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Which numbers the samples draw: independent (hashed), sobol (an Owen-scrambled Sobol'
    /// sequence per pixel) or zsobol (the image's samples in Morton order over one scrambled
    /// sequence, so that neighbouring pixels' errors cancel).
    #[arg(long, value_enum, default_value = "sobol")]
    pub sampler: SamplerKind,
    /// The samples per pixel zsobol lays out, rounded up to a power of two (default: --spp, or
    /// the end of --samples; --variance batches each take their own): the parts of one render
    /// need the same budget to draw the whole render's numbers.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub sampler_budget: Option<u32>,
    /// Adaptive sampling (path, bdpt): a pixel stops once the estimated relative error of its
    /// mean, and of its neighbours', is at most THRESHOLD (say 0.05) after --adaptive-min-spp
    /// samples, THRESHOLD × sqrt(n / min) after n (the split of samples that minimises the
    /// image's mean relative MSE); --spp is then the most a pixel takes. A part records each
    /// pixel's sample count.
    #[arg(long, value_name = "THRESHOLD")]
    pub adaptive: Option<f32>,
    /// Samples every pixel takes before adaptive sampling decides (default: --spp / 16, at
    /// least 8 and at most 64).
    #[arg(long, requires = "adaptive", value_parser = clap::value_parser!(u32).range(2..))]
    pub adaptive_min_spp: Option<u32>,
    /// vcm, bpm, ppm: the merge radius r_1 of the first iteration, in scene units (default:
    /// one pixel's footprint at the scene's centre, at most 0.05 × the scene's bounding
    /// radius); iteration i merges within r_1 · i^((α−1)/2).
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub merge_radius: Option<f32>,
    /// vcm, bpm, ppm: α in (0, 1], how fast the merge radius shrinks (1: never).
    #[arg(
        long,
        value_name = "A",
        default_value_t = 0.75,
        allow_negative_numbers = true
    )]
    pub merge_alpha: f32,
    /// vcm, bpm, ppm: light paths per iteration (default: one per pixel).
    #[arg(long, value_name = "N")]
    pub light_paths: Option<u32>,
    #[command(flatten)]
    pub lights: EnvironmentArgs,
}

impl RenderOptions {
    /// The scene at the image's size, lit as asked, and the seconds its load took.
    pub fn load(&self) -> Result<(Scene, f64)> {
        let t = Instant::now();
        let options = LoadOptions {
            variant: self.variant.clone(),
            time: self.time,
        };
        let mut scene = Scene::load_with(&self.scene, self.width, self.height, &options)?;
        self.lights.apply(&mut scene)?;
        Ok((scene, t.elapsed().as_secs_f64()))
    }

    /// The settings of samples 0 .. spp; `gpu` sets the GPU options these do not.
    pub fn settings(&self, gpu: GpuOptions) -> RenderSettings {
        let mut settings = RenderSettings::new(self.width, self.height);
        settings.adaptive = self.adaptive;
        settings.adaptive_min_spp = self.adaptive_min_spp;
        settings
            .integrator(self.integrator)
            .spp(self.spp)
            .max_depth(self.max_depth)
            .seed(self.seed)
            .sampler(self.sampler)
            .sampler_budget(self.sampler_budget.unwrap_or(self.spp))
            .merging(Merging {
                radius: self.merge_radius,
                alpha: self.merge_alpha,
                light_paths: self.light_paths,
            })
            .gpu(GpuOptions {
                schedule: self.kernel,
                queues: self.queues,
                traversal: self.traversal,
                ..gpu
            })
    }
}

/// What lights the scene from infinity, besides its own emitters.
#[derive(clap::Args)]
pub struct EnvironmentArgs {
    /// An equirectangular HDR image (.exr or .hdr, Mitsuba 3's mapping) around the scene, or a
    /// number: a uniform white environment of that radiance (0: none). A scene without
    /// emitters gets a white one of radiance 1 unless told otherwise.
    #[arg(long, allow_negative_numbers = true)]
    environment: Option<String>,
    /// Multiplies the environment image's radiance.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    environment_scale: f32,
    /// Turns the environment image about +Y by this many degrees (counter-clockwise seen from
    /// above).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    environment_rotation: f32,
    /// A constant environment of this linear radiance: R,G,B or one number.
    #[arg(long, conflicts_with = "environment", allow_hyphen_values = true)]
    background: Option<String>,
}

impl EnvironmentArgs {
    fn apply(&self, scene: &mut Scene) -> Result<()> {
        if let Some(colour) = &self.background {
            scene.set_environment_radiance(parse_colour(colour)?)?;
        }
        let Some(env) = &self.environment else {
            return Ok(());
        };
        if let Ok(radiance) = env.trim().parse::<f32>() {
            if !(radiance.is_finite() && radiance >= 0.0) {
                bail!("environment radiance {radiance} is not a non-negative number");
            }
            scene.set_environment_radiance(glam::Vec3::splat(radiance))?;
            return Ok(());
        }
        let (map, warning) = EnvironmentMap::load(
            std::path::Path::new(env),
            self.environment_scale,
            self.environment_rotation,
        )?;
        scene.warnings.extend(warning);
        scene.set_environment_map(map)?;
        Ok(())
    }
}

/// "R,G,B" or one number, each a finite non-negative radiance.
fn parse_colour(text: &str) -> Result<glam::Vec3> {
    let parts: Vec<Option<f32>> = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
        })
        .collect();
    match parts[..] {
        [Some(v)] => Ok(glam::Vec3::splat(v)),
        [Some(r), Some(g), Some(b)] => Ok(glam::Vec3::new(r, g, b)),
        _ => bail!(
            "--background {text:?} is not a colour: give R,G,B or one number, each a \
             non-negative linear radiance"
        ),
    }
}

/// A count of at least 1, or -1 for unbounded.
fn parse_max_depth(text: &str) -> std::result::Result<MaxDepth, String> {
    text.trim()
        .parse::<i64>()
        .ok()
        .and_then(MaxDepth::from_signed)
        .ok_or_else(|| format!("{text:?}: --max-depth must be at least 1 (or -1 for unbounded)"))
}

/// "START..END" with START < END.
pub fn parse_sample_range(text: &str) -> std::result::Result<std::ops::Range<u32>, String> {
    let bad = || format!("{text:?} is not a sample range START..END (0 <= START < END)");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b) = (a.trim().parse::<u32>(), b.trim().parse::<u32>());
    match (a, b) {
        (Ok(a), Ok(b)) if a < b => Ok(a..b),
        _ => Err(bad()),
    }
}

/// "INDEX/COUNT" with INDEX < COUNT.
pub fn parse_part(text: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("{text:?} is not a part INDEX/COUNT (0 <= INDEX < COUNT)");
    let (a, b) = text.split_once('/').ok_or_else(bad)?;
    match (a.trim().parse::<u32>(), b.trim().parse::<u32>()) {
        (Ok(i), Ok(n)) if i < n => Ok((i, n)),
        _ => Err(bad()),
    }
}

impl RenderOptions {
    /// A renderer of `scene` on `backend` (the option's, or the CPU where a mode needs it);
    /// `auto` falls back to the CPU with a one-line warning.
    pub fn renderer(&self, scene: Scene, backend: Backend) -> Result<pathwave::Renderer> {
        let renderer = pathwave::Renderer::with_scene(scene, backend, self.device.as_deref())?;
        if let Some(e) = renderer.fallback() {
            eprintln!(
                "warning: {e}; rendering on the CPU (for Vulkan on the CPU: apt-get install \
                 mesa-vulkan-drivers)"
            );
        }
        Ok(renderer)
    }
}
