//! The wavefront a renderer keeps between renders (`Renderer::keep_wavefront`): a render with
//! the same estimator, depth, size and GPU options as the last renders on it again, from any
//! camera and seed, without compiling the kernels or uploading the scene.

use crate::bvh::Bvh;
use crate::gpu::Gpu;
use crate::integrator::Integrator;
use crate::progressive::{self, Ending, Schedule, State};
use crate::render::RenderJob;
use crate::scene::Scene;
use crate::wavefront::{GpuOptions, GpuStats, Wavefront};
use crate::{Error, Result};

/// What a wavefront is made for, besides the camera and the sampler (`Wavefront::set_view`).
#[derive(PartialEq)]
struct Key {
    integrator: Integrator,
    max_depth: u32,
    width: u32,
    height: u32,
    /// The GPU options as `Debug` prints them (they have no `PartialEq`).
    options: String,
    /// Adaptive sampling's films and pixel list (`Plan::adaptive`).
    adaptive: bool,
    /// Vertex merging's options and its first radius (uploaded with the parameters; the
    /// default one depends on the camera).
    merging: Option<(crate::integrator::Merging, u32)>,
}

impl Key {
    fn of(job: &RenderJob, options: &GpuOptions, scene: &Scene) -> Key {
        Key {
            integrator: job.integrator,
            max_depth: job.max_depth,
            width: scene.camera.width,
            height: scene.camera.height,
            options: format!("{options:?}"),
            adaptive: job.adaptive.is_some(),
            merging: job.integrator.merges().then(|| {
                let r1 = crate::render::vcm::first_radius(scene, &job.merging);
                (job.merging, r1.to_bits())
            }),
        }
    }
}

/// A wavefront and what it was made for.
pub(super) struct Kept {
    key: Key,
    /// Borrows the `Gpu` that the renderer's `Device::Vulkan` boxes (see `steps`).
    wavefront: Wavefront<'static>,
}

/// Where the context of a render in steps comes from.
pub(super) struct On<'a> {
    pub gpu: &'a Gpu,
    pub scene: &'a Scene,
    pub bvh: &'a Bvh,
    pub job: &'a RenderJob,
    pub options: &'a GpuOptions,
}

/// The steps of a render on the wavefront `kept` holds, made first where it holds none or one
/// for other settings. A device fault forgets the wavefront (its objects may be in use); any
/// other error drops it.
pub(super) fn steps(
    kept: &mut Option<Kept>,
    on: On,
    schedule: &Schedule,
    state: State,
    progress: &(dyn Fn(u64) + Sync),
    checkpoint: &mut dyn FnMut(&State) -> Result<()>,
) -> Result<(State, Ending, Option<GpuStats>)> {
    let key = Key::of(on.job, on.options, on.scene);
    if kept.as_ref().is_some_and(|k| k.key != key) {
        // Freed before the next one is made: both may not fit.
        *kept = None;
    }
    let k = match kept {
        Some(k) => k,
        None => {
            let wavefront = Wavefront::new(on.gpu, on.scene, on.bvh, on.job, on.options)?;
            // SAFETY: only the lifetime changes. The `Gpu` it borrows is boxed in the
            // renderer's `Device::Vulkan`, so it does not move with the renderer, and the
            // renderer drops or forgets its `Kept` before that device: the field comes first,
            // and `leak_device_if_faulted` and `keep_wavefront(false)` take it out first. The
            // 'static borrow never leaves this module.
            let wavefront =
                unsafe { std::mem::transmute::<Wavefront<'_>, Wavefront<'static>>(wavefront) };
            kept.insert(Kept { key, wavefront })
        }
    };
    let (width, height) = (on.scene.camera.width, on.scene.camera.height);
    let run = k
        .wavefront
        .set_view(&on.scene.camera, &on.job.sampler(width, height))
        .and_then(|()| {
            let wf = &mut k.wavefront;
            let step = |range: std::ops::Range<u32>, pixels: Option<&[u32]>| {
                let rendered = wf.render_pixels(range, pixels, progress)?;
                Ok(progressive::Step {
                    rendered,
                    aovs: wf.aovs()?,
                })
            };
            progressive::run(schedule, state, step, checkpoint)
        });
    match run {
        Ok((state, ending)) => Ok((state, ending, Some(k.wavefront.take_stats()))),
        Err(e @ Error::DeviceFault(_)) => {
            std::mem::forget(kept.take());
            Err(e)
        }
        Err(e) => {
            *kept = None;
            Err(e)
        }
    }
}
