//! `RenderSettings`: what one render computes, built by chained calls.

use crate::film::adaptive::Adaptive;
use crate::integrator::{Integrator, MaxDepth, Merging};
use crate::render;
use crate::sampling::SamplerKind;
use crate::wavefront::GpuOptions;
use crate::{Error, Result};
use std::ops::Range;

/// What a render computes: the image size, the estimator, which samples, how deep, the seed,
/// and how the GPU runs. Built from `new` by chained calls.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The path sampling technique.
    pub integrator: Integrator,
    /// The samples of every pixel rendered (light tracing: of every light path index). With
    /// the same seed, sample k draws the same numbers whatever the range, so ranges merge.
    pub samples: Range<u32>,
    /// The longest path, in segments from the camera.
    pub max_depth: MaxDepth,
    /// The seed of every random number.
    pub seed: u32,
    /// Which numbers the samples draw.
    pub sampler: SamplerKind,
    /// The samples per pixel the sampler lays out (zsobol's Morton block, rounded up to a
    /// power of two); None: `samples.end`. A part of a larger render needs the whole render's
    /// budget to draw the same numbers as the whole render.
    pub sampler_budget: Option<u32>,
    /// Adaptive sampling (path tracing and bdpt): a pixel stops once the estimated relative
    /// error of its mean and its neighbours' is at most this (`film::adaptive`); `samples`
    /// is then the most a pixel takes.
    pub adaptive: Option<f32>,
    /// Samples every pixel takes before adaptive sampling decides on any; None:
    /// `Adaptive::default_min_spp`.
    pub adaptive_min_spp: Option<u32>,
    /// Also render the first-hit albedo, normal and depth (means over camera samples).
    pub aovs: bool,
    /// Fail with `Error::Strict` on any warning instead of returning it with the image.
    pub strict: bool,
    /// How the wavefront runs on a Vulkan device (ignored on the CPU).
    pub gpu: GpuOptions,
    /// Vertex merging's options (vcm, bpm, ppm; ignored by the others).
    pub merging: Merging,
}

impl RenderSettings {
    /// Path tracing at `width` × `height`, 16 samples per pixel, at most 8 segments, seed 0,
    /// the `sobol` sampler.
    pub fn new(width: u32, height: u32) -> RenderSettings {
        RenderSettings {
            width,
            height,
            integrator: Integrator::Path,
            samples: 0..16,
            max_depth: MaxDepth::Bounded(8),
            seed: 0,
            // The sampler that measures best (BENCHMARKS.md, "Error per second"): zsobol's
            // error is the same or a little lower, but its parts need a shared budget.
            sampler: SamplerKind::Sobol,
            sampler_budget: None,
            adaptive: None,
            adaptive_min_spp: None,
            aovs: false,
            strict: false,
            gpu: GpuOptions::default(),
            merging: Merging::default(),
        }
    }

    /// Vertex merging's options (see `Merging`).
    pub fn merging(mut self, merging: Merging) -> Self {
        self.merging = merging;
        self
    }

    /// The estimator.
    pub fn integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// Samples 0 .. `spp` of every pixel.
    pub fn spp(mut self, spp: u32) -> Self {
        self.samples = 0..spp;
        self
    }

    /// Samples `range` of every pixel: a part of a larger render.
    pub fn samples(mut self, range: Range<u32>) -> Self {
        self.samples = range;
        self
    }

    /// The longest path.
    pub fn max_depth(mut self, max_depth: MaxDepth) -> Self {
        self.max_depth = max_depth;
        self
    }

    /// The seed.
    pub fn seed(mut self, seed: u32) -> Self {
        self.seed = seed;
        self
    }

    /// The sampler.
    pub fn sampler(mut self, sampler: SamplerKind) -> Self {
        self.sampler = sampler;
        self
    }

    /// The sampler's budget (see the field).
    pub fn sampler_budget(mut self, budget: u32) -> Self {
        self.sampler_budget = Some(budget);
        self
    }

    /// The budget the sampler lays out: the one set, or `samples.end`.
    pub fn resolved_sampler_budget(&self) -> u32 {
        self.sampler_budget.unwrap_or(self.samples.end).max(1)
    }

    /// Adaptive sampling at `threshold` (see the field).
    pub fn adaptive(mut self, threshold: f32) -> Self {
        self.adaptive = Some(threshold);
        self
    }

    /// The samples every pixel takes before adaptive sampling decides.
    pub fn adaptive_min_spp(mut self, spp: u32) -> Self {
        self.adaptive_min_spp = Some(spp);
        self
    }

    /// How adaptive sampling stops pixels, where the render samples adaptively.
    pub fn resolved_adaptive(&self) -> Option<Adaptive> {
        let spp = self.sample_count();
        self.adaptive.map(|threshold| Adaptive {
            threshold,
            min_spp: self
                .adaptive_min_spp
                .unwrap_or_else(|| Adaptive::default_min_spp(spp)),
        })
    }

    /// Whether to render the AOVs too.
    pub fn aovs(mut self, aovs: bool) -> Self {
        self.aovs = aovs;
        self
    }

    /// Whether a warning fails the render.
    pub fn strict(mut self, strict: bool) -> Self {
        self.strict = strict;
        self
    }

    /// The wavefront's options.
    pub fn gpu(mut self, options: GpuOptions) -> Self {
        self.gpu = options;
        self
    }

    /// Samples per pixel: the length of `samples`.
    pub fn sample_count(&self) -> u32 {
        self.samples.end.saturating_sub(self.samples.start)
    }

    /// The settings of one backend's render.
    pub(super) fn job(&self) -> Result<render::RenderJob> {
        if self.samples.start >= self.samples.end {
            return Err(Error::Settings(format!(
                "samples {}..{} is an empty range",
                self.samples.start, self.samples.end
            )));
        }
        let job = render::RenderJob {
            integrator: self.integrator,
            spp: self.samples.end - self.samples.start,
            first_sample: self.samples.start,
            max_depth: self.max_depth.segments(),
            seed: self.seed,
            sampler: self.sampler,
            sampler_budget: self.resolved_sampler_budget(),
            adaptive: self.resolved_adaptive(),
            merging: self.merging,
        };
        job.validate()?;
        Ok(job)
    }
}
