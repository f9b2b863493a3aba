//! `Renderer`: one scene on one backend, rendered as often as asked, whole or in steps.

use super::kept::{self, Kept};
use super::settings::RenderSettings;
use super::{check_strict, render_warnings};
use crate::bench::{self, BenchPlan, BenchReport};
use crate::bvh::Bvh;
use crate::film::adaptive::AdaptiveSums;
use crate::film::part::AovSums;
use crate::film::stats::Variance;
use crate::film::sums::FilmSums;
use crate::film::Film;
use crate::gpu::Gpu;
use crate::progressive::{self, Ending, State};
use crate::render::{self, Backend, RenderJob, Rendered, StrategyCount, StrategyFilms};
use crate::scene::{Camera, Scene};
use crate::warning::Warning;
use crate::wavefront::{GpuOptions, GpuStats, Wavefront};
use crate::{Error, Result};
use std::ops::Range;
use std::time::{Duration, Instant};

/// A finished render: the image and everything it was made from and of.
#[derive(Clone, Debug)]
pub struct Render {
    /// The image: linear radiance, the mean over the samples rendered.
    pub film: Film,
    /// The per-pixel sums in 32.32 fixed point: what parts of a render add, bit for bit.
    pub sums: FilmSums,
    /// The AOVs' sums (albedo RGB, normal XYZ, depth), when asked for.
    pub aovs: Option<AovSums>,
    /// An adaptive render's per-pixel sample counts and the other sums its image is made of.
    pub adaptive: Option<AdaptiveSums>,
    /// The backend that rendered.
    pub backend: Backend,
    /// The samples of every pixel in the image: all those asked for unless a stepped render
    /// ended early (`ending`).
    pub sample_range: Range<u32>,
    /// Why the render stopped.
    pub ending: Ending,
    /// Seconds of rendering in this process, after the set-up.
    pub seconds: f64,
    /// Camera samples or light paths traced.
    pub samples: u64,
    /// Rays traced.
    pub rays: u64,
    /// Samples whose estimate was not finite and was dropped.
    pub invalid_samples: u64,
    /// Film adds past the fixed-point range, clamped or wrapped.
    pub saturated: u64,
    /// bdpt: contributions per strategy.
    pub strategies: Vec<StrategyCount>,
    /// The wavefront's figures (Vulkan only).
    pub gpu: Option<GpuStats>,
    /// What the scene, the device and the render warned of.
    pub warnings: Vec<Warning>,
}

/// How a render in steps (`Renderer::render_steps`) goes: when it saves, when it stops early
/// and where it starts. The default renders every sample in one step.
#[derive(Default)]
pub struct Steps<'a> {
    /// Hand the progress to the checkpoint callback after a step once this long has passed
    /// since the last time.
    pub checkpoint_every: Option<Duration>,
    /// Start no pass expected to end after this instant (a time limit).
    pub deadline: Option<Instant>,
    /// Asked between steps: true checkpoints and stops the render (`Ending::Interrupted`).
    pub cancel: Option<&'a (dyn Fn() -> bool + Sync)>,
    /// The sums of samples `settings.samples.start .. resume.done` to go on from (a
    /// checkpoint's), instead of nothing. They must come from the same settings: the state
    /// records neither seed nor sampler, so a zsobol render resumed with another
    /// `samples.end` (its default budget) goes on with another layout. Give `sampler_budget`,
    /// or check as the CLI does (a part's settings hold the sampler and the budget).
    pub resume: Option<State>,
}

/// What the renderer's set-up took.
#[derive(Clone, Copy, Debug, Default)]
pub struct SetUp {
    /// Building the scene's BVH.
    pub bvh_seconds: f64,
    /// Opening the Vulkan device (0 on the CPU).
    pub startup_seconds: f64,
}

/// What a benchmark sweeps (`Renderer::bench`).
#[derive(Clone, Debug)]
pub struct BenchSweep {
    /// Timed renders per configuration, after one warm-up render.
    pub repeat: u32,
    /// Paths in flight to sweep (None: the device's default); unused on the CPU.
    pub wavefront_sizes: Vec<Option<u32>>,
    /// Threads per workgroup to sweep (None: the default); unused on the CPU.
    pub workgroup_sizes: Vec<Option<u32>>,
}

enum Device {
    Cpu,
    Vulkan(Box<Gpu>),
    /// A device that stopped answering with work in flight: leaked, never waited for again.
    Faulted,
}

/// Renders one scene on one backend, as often as asked: it keeps the device, its pipeline
/// cache and the scene's BVH between renders (each render builds its wavefront anew, unless
/// `keep_wavefront` says to keep it).
pub struct Renderer {
    // Before `device`, so that it drops first: a kept wavefront borrows the device.
    kept: Option<Kept>,
    keep: bool,
    scene: Scene,
    bvh: Bvh,
    device: Device,
    setup: SetUp,
    fallback: Option<Error>,
}

impl Renderer {
    /// A renderer of `scene` on `backend`: `Auto` takes a Vulkan device where there is one
    /// and the CPU otherwise.
    pub fn new(scene: &Scene, backend: Backend) -> Result<Renderer> {
        Renderer::with_scene(scene.clone(), backend, None)
    }

    /// `new` on the Vulkan device `selector` names (an index or a name substring).
    pub fn on_device(scene: &Scene, backend: Backend, selector: Option<&str>) -> Result<Renderer> {
        Renderer::with_scene(scene.clone(), backend, selector)
    }

    /// `on_device`, keeping `scene` rather than a copy of it.
    pub fn with_scene(scene: Scene, backend: Backend, selector: Option<&str>) -> Result<Renderer> {
        let t = Instant::now();
        let bvh = crate::bvh::build_for_scene(&scene);
        let bvh_seconds = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let (device, fallback) = match backend {
            Backend::Cpu => (Device::Cpu, None),
            Backend::Vulkan => (Device::Vulkan(Box::new(Gpu::new(selector)?)), None),
            Backend::Auto => match Gpu::new(selector) {
                Ok(gpu) => (Device::Vulkan(Box::new(gpu)), None),
                Err(e) => (Device::Cpu, Some(e)),
            },
        };
        let startup_seconds = match device {
            Device::Vulkan(_) => t.elapsed().as_secs_f64(),
            _ => 0.0,
        };
        Ok(Renderer {
            kept: None,
            keep: false,
            scene,
            bvh,
            device,
            setup: SetUp {
                bvh_seconds,
                startup_seconds,
            },
            fallback,
        })
    }

    /// The backend this renderer renders on (never `Auto`).
    pub fn backend(&self) -> Backend {
        match self.device {
            Device::Cpu => Backend::Cpu,
            Device::Vulkan(_) | Device::Faulted => Backend::Vulkan,
        }
    }

    /// Why `Backend::Auto` took the CPU: the error opening a Vulkan device gave.
    pub fn fallback(&self) -> Option<&Error> {
        self.fallback.as_ref()
    }

    /// The Vulkan device's name (None on the CPU).
    pub fn device_name(&self) -> Option<&str> {
        match &self.device {
            Device::Vulkan(gpu) => Some(&gpu.info.name),
            _ => None,
        }
    }

    /// The scene as the renderer holds it (at the size of the last render).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Renders from `camera` from now on (at each render's resolution), instead of the
    /// file's camera or the one that frames the scene.
    pub fn set_camera(&mut self, camera: Camera) {
        self.scene.camera = camera;
        self.scene.framed = None;
    }

    /// Changes the scene for the renders to come (its lights, say): `edit` works on a copy,
    /// which replaces the scene only where it succeeds; the BVH is then built again and a kept
    /// wavefront dropped.
    pub fn edit_scene(&mut self, edit: impl FnOnce(&mut Scene) -> Result<()>) -> Result<()> {
        let mut scene = self.scene.clone();
        edit(&mut scene)?;
        self.kept = None;
        self.bvh = crate::bvh::build_for_scene(&scene);
        self.scene = scene;
        Ok(())
    }

    /// Whether `render_steps` (and so `render`) keeps its Vulkan wavefront for the next
    /// render, with the device memory it holds (path state, films, the scene): a next render
    /// with the same integrator, max depth, size, AOVs and GPU options then compiles nothing
    /// and uploads only the camera and the seed (its `GpuStats` say 0 s of both). Off by
    /// default; `false` frees a kept one.
    pub fn keep_wavefront(&mut self, keep: bool) {
        self.keep = keep;
        if !keep {
            self.kept = None;
        }
    }

    /// Nodes in the scene's BVH.
    pub fn bvh_nodes(&self) -> usize {
        self.bvh.nodes.len()
    }

    /// What the set-up took.
    pub fn setup(&self) -> SetUp {
        self.setup
    }

    /// Renders with `settings`.
    pub fn render(&mut self, settings: &RenderSettings) -> Result<Render> {
        self.render_with(settings, &|_| {})
    }

    /// Renders with `settings`; `progress` hears the number of samples finished since its
    /// last call.
    pub fn render_with(
        &mut self,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Render> {
        self.render_steps(settings, Steps::default(), progress, &mut |_| Ok(()))
    }

    /// Renders with `settings` in steps of whole passes, as `steps` says: `checkpoint` gets
    /// the progress when one is due and before a cancel stops the render; `progress` hears the
    /// samples finished. However the samples are cut into steps, the image is the one a
    /// single render gives, bit for bit.
    pub fn render_steps(
        &mut self,
        settings: &RenderSettings,
        steps: Steps,
        progress: &(dyn Fn(u64) + Sync),
        checkpoint: &mut dyn FnMut(&State) -> Result<()>,
    ) -> Result<Render> {
        let job = settings.job()?;
        let mut warnings = self.prepare(settings)?;
        let state = self.start_state(settings, steps.resume)?;
        let schedule = progressive::Schedule {
            samples: settings.samples.clone(),
            checkpoint_every: steps.checkpoint_every,
            deadline: steps.deadline,
            stop: steps.cancel,
            adaptive: job.adaptive,
        };
        let (scene, bvh) = (&self.scene, &self.bvh);
        let sampler = job.sampler(settings.width, settings.height);
        let run = match &self.device {
            Device::Faulted => Err(faulted_device()),
            Device::Cpu => progressive::run(
                &schedule,
                state,
                |range, pixels| {
                    let step = RenderJob {
                        first_sample: range.start,
                        spp: range.end - range.start,
                        ..job
                    };
                    Ok(progressive::Step {
                        rendered: render::render_cpu_pixels(scene, bvh, &step, pixels, progress)?,
                        aovs: settings
                            .aovs
                            .then(|| crate::aov::render(scene, bvh, range, pixels, &sampler)),
                    })
                },
                checkpoint,
            )
            .map(|(state, ending)| (state, ending, None)),
            Device::Vulkan(gpu) => {
                let options = GpuOptions {
                    aovs: settings.aovs,
                    ..settings.gpu
                };
                if self.keep {
                    let on = kept::On {
                        gpu,
                        scene,
                        bvh,
                        job: &job,
                        options: &options,
                    };
                    kept::steps(&mut self.kept, on, &schedule, state, progress, checkpoint)
                } else {
                    let on_gpu = Wavefront::new(gpu, scene, bvh, &job, &options);
                    on_gpu.and_then(|wf| steps_on_gpu(wf, &schedule, state, progress, checkpoint))
                }
            }
        };
        self.leak_device_if_faulted();
        let (state, ending, gpu) = run?;
        if let Device::Vulkan(gpu) = &self.device {
            warnings.extend(gpu.take_warnings());
        }
        let film = state.image(state.done - settings.samples.start);
        self.finish(settings, state, film, ending, gpu, warnings)
    }

    /// Renders `batches` independent batches of `settings` (batch k with its own seed, batch 0
    /// with the settings' seed), and returns their mean as the image with the per-pixel
    /// variance of that mean: a reference for `compare`.
    pub fn render_batches(
        &mut self,
        settings: &RenderSettings,
        batches: u32,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Render, Variance)> {
        let job = settings.job()?;
        if batches < 2 || !job.spp.is_multiple_of(batches) {
            return Err(Error::Settings(format!(
                "a render in batches needs at least 2 batches that divide its samples ({} \
                 samples, {batches} batches)",
                job.spp
            )));
        }
        if settings.aovs {
            return Err(Error::Settings("a render in batches keeps no AOVs".into()));
        }
        if settings.adaptive.is_some() {
            return Err(Error::Settings(
                "a render in batches (--variance) samples every pixel alike: it does not take \
                 --adaptive"
                    .into(),
            ));
        }
        let mut warnings = self.prepare(settings)?;
        let (scene, bvh) = (&self.scene, &self.bvh);
        let device = &self.device;
        let run = render::render_batches(&job, batches, |batch| match device {
            Device::Faulted => Err(faulted_device()),
            Device::Cpu => Ok((render::render_cpu(scene, bvh, batch, progress)?, None)),
            Device::Vulkan(gpu) => {
                let range = batch.first_sample..batch.first_sample + batch.spp;
                let mut wf = Wavefront::new(gpu, scene, bvh, batch, &settings.gpu)?;
                match wf.render(range, progress) {
                    Err(e @ Error::DeviceFault(_)) => {
                        std::mem::forget(wf);
                        Err(e)
                    }
                    Err(e) => Err(e),
                    Ok(rendered) => Ok((rendered, Some(wf.finish()?))),
                }
            }
        });
        self.leak_device_if_faulted();
        let (rendered, gpu, variance) = run?;
        if let Device::Vulkan(g) = &self.device {
            warnings.extend(g.take_warnings());
        }
        let (state, film) = finished_state(settings, rendered);
        let render = self.finish(settings, state, film, Ending::Finished, gpu, warnings)?;
        Ok((render, variance))
    }

    /// A bdpt render on the CPU reference with the film of every strategy (s, t), weighted
    /// (they sum to the image) and unweighted.
    pub fn render_strategies(
        &mut self,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Render, StrategyFilms)> {
        let job = settings.job()?;
        if !matches!(self.device, Device::Cpu) {
            return Err(Error::Settings(
                "strategy images are rendered on the CPU reference only".into(),
            ));
        }
        if settings.aovs {
            return Err(Error::Settings(
                "a render with strategy images keeps no AOVs".into(),
            ));
        }
        if settings.adaptive.is_some() {
            return Err(Error::Settings(
                "strategy images (--bdpt-strategies) are of uniform sampling: they do not take \
                 --adaptive"
                    .into(),
            ));
        }
        let warnings = self.prepare(settings)?;
        let (rendered, films) =
            render::render_cpu_strategies(&self.scene, &self.bvh, &job, progress)?;
        let (state, film) = finished_state(settings, rendered);
        let render = self.finish(settings, state, film, Ending::Finished, None, warnings)?;
        Ok((render, films))
    }

    /// Times renders of `settings`, once to warm up and then `sweep.repeat` times per
    /// configuration `sweep` lists, and reports the spread of the rates and where the GPU's
    /// time went.
    pub fn bench(&mut self, settings: &RenderSettings, sweep: &BenchSweep) -> Result<BenchReport> {
        let job = settings.job()?;
        self.prepare(settings)?;
        let plan = BenchPlan {
            settings: job,
            repeat: sweep.repeat,
            gpu: match &self.device {
                Device::Cpu => None,
                Device::Vulkan(gpu) => Some((gpu.as_ref(), settings.gpu)),
                Device::Faulted => return Err(faulted_device()),
            },
            wavefront_sizes: sweep.wavefront_sizes.clone(),
            workgroup_sizes: sweep.workgroup_sizes.clone(),
        };
        let report = bench::run(&self.scene, &self.bvh, &plan);
        self.leak_device_if_faulted();
        report
    }

    /// Explains one camera sample of the render `settings` make (`crate::explain`): replayed on
    /// the CPU reference with the numbers either backend draws for it.
    pub fn explain(
        &mut self,
        settings: &RenderSettings,
        target: crate::explain::Target,
    ) -> Result<crate::explain::Explanation> {
        self.prepare(settings)?;
        let job = settings.job()?;
        crate::explain::explain(&self.scene, &self.bvh, &job, target)
    }

    /// The `k` brightest paths of the first `samples` samples of `pixel` of the render
    /// `settings` make, and the sum of all their contributions (`crate::explain::top`).
    pub fn top_paths(
        &mut self,
        settings: &RenderSettings,
        pixel: (u32, u32),
        samples: u32,
        k: usize,
    ) -> Result<(Vec<crate::explain::TopPath>, [f64; 3])> {
        self.prepare(settings)?;
        let job = settings.job()?;
        if samples == 0 || samples > job.spp {
            return Err(Error::Settings(format!(
                "--samples {samples}: search 1 to the render's {} samples",
                job.spp
            )));
        }
        crate::explain::top(&self.scene, &self.bvh, &job, pixel, samples, k)
    }

    /// Sizes the scene for `settings` and returns its warnings and the device's so far (an
    /// error with `strict`, before any sample).
    fn prepare(&mut self, settings: &RenderSettings) -> Result<Vec<Warning>> {
        self.scene.set_resolution(settings.width, settings.height)?;
        let mut warnings = self.scene.warnings.clone();
        if let Device::Vulkan(gpu) = &self.device {
            warnings.extend(gpu.take_warnings());
        }
        check_strict(settings, &warnings)?;
        Ok(warnings)
    }

    /// Nothing rendered yet, or the checkpoint to go on from (checked against `settings`).
    fn start_state(&self, settings: &RenderSettings, resume: Option<State>) -> Result<State> {
        let samples = &settings.samples;
        let bdpt = settings.integrator == crate::Integrator::Bdpt;
        let Some(state) = resume else {
            let (w, h) = (settings.width, settings.height);
            let mut state = State::empty(w, h, settings.aovs, samples.start);
            if settings.adaptive.is_some() {
                state.adaptive = Some(AdaptiveSums::new(w, h, bdpt));
            }
            return Ok(state);
        };
        let size = (state.sums.width, state.sums.height);
        if size != (settings.width, settings.height) {
            return Err(Error::Settings(format!(
                "the progress to resume is {}x{}, the render {}x{}",
                size.0, size.1, settings.width, settings.height
            )));
        }
        if !(samples.start..=samples.end).contains(&state.done) {
            return Err(Error::Settings(format!(
                "the progress to resume has samples up to {}, outside {}..{}",
                state.done, samples.start, samples.end
            )));
        }
        if state.aovs.is_some() != settings.aovs {
            return Err(Error::Settings(
                "the progress to resume and the render differ in their AOVs".into(),
            ));
        }
        let kept = state.adaptive.as_ref().map(|a| a.light.is_some());
        if kept != settings.adaptive.map(|_| bdpt) {
            return Err(Error::Settings(
                "the progress to resume and the render differ in adaptive sampling".into(),
            ));
        }
        Ok(state)
    }

    /// The render of `state`, with the warnings of its figures (an error with `strict`).
    fn finish(
        &self,
        settings: &RenderSettings,
        state: State,
        film: Film,
        ending: Ending,
        gpu: Option<GpuStats>,
        mut warnings: Vec<Warning>,
    ) -> Result<Render> {
        warnings.extend(render_warnings(state.invalid_samples, state.saturated));
        // A cancelled render is not finished: it checkpointed, and its caller says so.
        if ending != Ending::Interrupted {
            check_strict(settings, &warnings)?;
        }
        Ok(Render {
            film,
            sums: state.sums,
            aovs: state.aovs,
            adaptive: state.adaptive,
            backend: self.backend(),
            sample_range: settings.samples.start..state.done,
            ending,
            seconds: state.seconds,
            samples: state.samples,
            rays: state.rays,
            invalid_samples: state.invalid_samples,
            saturated: state.saturated,
            strategies: state.strategies,
            gpu,
            warnings,
        })
    }

    /// After a device fault (wherever it happened: an upload, a build, a render), the device
    /// is never used, waited for or torn down again: it may still run the work that faulted.
    fn leak_device_if_faulted(&mut self) {
        if !matches!(&self.device, Device::Vulkan(gpu) if gpu.faulted()) {
            return;
        }
        std::mem::forget(self.kept.take());
        if let Device::Vulkan(gpu) = std::mem::replace(&mut self.device, Device::Faulted) {
            std::mem::forget(gpu);
        }
    }
}

/// The steps of a render on the wavefront `wf`, and its figures.
fn steps_on_gpu(
    mut wf: Wavefront,
    schedule: &progressive::Schedule,
    state: State,
    progress: &(dyn Fn(u64) + Sync),
    checkpoint: &mut dyn FnMut(&State) -> Result<()>,
) -> Result<(State, Ending, Option<GpuStats>)> {
    let step = |range: Range<u32>, pixels: Option<&[u32]>| {
        let rendered = wf.render_pixels(range, pixels, progress)?;
        Ok(progressive::Step {
            rendered,
            aovs: wf.aovs()?,
        })
    };
    match progressive::run(schedule, state, step, checkpoint) {
        Err(e @ Error::DeviceFault(_)) => {
            // Its objects may be in use and waiting may never end: never free them.
            std::mem::forget(wf);
            Err(e)
        }
        Err(e) => Err(e),
        Ok((state, ending)) => Ok((state, ending, Some(wf.finish()?))),
    }
}

/// A render in one go as the progress of every sample asked for, with its image.
fn finished_state(settings: &RenderSettings, r: Rendered) -> (State, Film) {
    let state = State {
        sums: r.sums,
        aovs: None,
        adaptive: r.adaptive,
        done: settings.samples.end,
        rays: r.rays,
        samples: r.samples,
        invalid_samples: r.invalid_samples,
        saturated: r.saturated,
        strategies: r.strategies,
        seconds: r.seconds,
    };
    (state, r.film)
}

fn faulted_device() -> Error {
    Error::DeviceFault("the device stopped answering in an earlier render".into())
}
