//! Rendering a scene with a chosen integrator and backend, and what a render reports.

use crate::bvh::Bvh;
use crate::film::adaptive::{self, Adaptive, AdaptiveSums};
use crate::film::stats::Variance;
use crate::film::sums::{FilmSums, SplatFilm, Splats};
use crate::film::Film;
use crate::reference::{bdpt, light, path, Tracer};

pub(crate) mod vcm;
use crate::sampling::{Sampler, SamplerKind, Streams};
use crate::scene::Scene;
use crate::{Error, Result};
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

pub use crate::integrator::{Integrator, MaxDepth, Merging, UNBOUNDED};
pub use vcm::first_radius as merge_first_radius;

/// Where a render runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Vulkan when a device exists (and the integrator runs there), otherwise the CPU.
    Auto,
    /// The CPU reference renderer (rayon).
    Cpu,
    /// The wavefront on a Vulkan device (a GPU, or lavapipe on the CPU).
    Vulkan,
}

/// One render job as the backends take it: integrator, sample range, path depth and seed (the
/// public `RenderSettings` of `api` builds it).
#[derive(Clone, Copy, Debug)]
pub struct RenderJob {
    /// The light transport algorithm.
    pub integrator: Integrator,
    /// Samples per pixel: samples `first_sample` .. `first_sample + spp` of every pixel (light
    /// tracing: of every light path index). With the same seed, sample k draws the same random
    /// numbers whatever the range, so a render can be split into sample ranges.
    pub spp: u32,
    /// Index of the first sample rendered (see `spp`).
    pub first_sample: u32,
    /// Path segments from the camera: 1 = emitters seen directly, 2 = direct lighting.
    pub max_depth: u32,
    /// Seed of the random numbers.
    pub seed: u32,
    /// Which numbers the samples draw. `RenderJob::default()` has the independent sampler: the
    /// statistical tests' bounds were measured with it (tests/samplers.rs holds the others to
    /// the same references); the API and the CLI default to `sobol`.
    pub sampler: SamplerKind,
    /// The render's samples per pixel as the sampler lays them out (zsobol's Morton block,
    /// rounded up to a power of two): fixed render-wide, so that a sample range, a part or a
    /// resumed render draws the same numbers as the whole render. 0: `first_sample + spp`.
    pub sampler_budget: u32,
    /// Adaptive sampling (path tracing and bdpt): the backends keep the sums it decides from
    /// (`Rendered::adaptive`) and render the pixels they are given.
    pub adaptive: Option<Adaptive>,
    /// Vertex merging's radius, its shrinking and the light paths per iteration (vcm, bpm,
    /// ppm; the other integrators ignore it).
    pub merging: Merging,
}

impl RenderJob {
    /// The sampler of this job over a `width` × `height` image.
    pub fn sampler(&self, width: u32, height: u32) -> Sampler {
        let budget = match self.sampler_budget {
            0 => self.first_sample.saturating_add(self.spp),
            b => b,
        };
        Sampler::new(self.sampler, self.seed, budget, width, height)
    }

    /// The checks every backend makes before rendering.
    pub fn validate(&self) -> Result<()> {
        if self.spp == 0 {
            return Err(Error::Settings("spp must be at least 1".into()));
        }
        if self.first_sample.checked_add(self.spp).is_none() {
            return Err(Error::Settings(format!(
                "samples {}..{} pass the last sample index ({})",
                self.first_sample,
                self.first_sample as u64 + self.spp as u64,
                u32::MAX
            )));
        }
        if self.max_depth == 0 {
            return Err(Error::Settings(
                "max depth must be at least 1 (path segments; 1 = emitters seen directly)".into(),
            ));
        }
        if self.integrator.merges() {
            if let Some(why) = self.merging.invalid() {
                return Err(Error::Settings(why));
            }
        }
        if let Some(a) = &self.adaptive {
            if self.integrator.merges() {
                return Err(Error::Settings(format!(
                    "--adaptive does not go with --integrator {} (its light paths serve every \
                     pixel): use path or bdpt",
                    self.integrator.name()
                )));
            }
            if self.integrator == Integrator::Light {
                return Err(Error::Settings(
                    "--adaptive samples pixels, which light tracing does not own: use it with \
                     --integrator path or bdpt"
                        .into(),
                ));
            }
            a.validate()?;
        }
        Ok(())
    }
}

impl Default for RenderJob {
    fn default() -> Self {
        RenderJob {
            integrator: Integrator::Path,
            spp: 16,
            max_depth: 8,
            seed: 0,
            first_sample: 0,
            sampler: SamplerKind::Independent,
            sampler_budget: 0,
            adaptive: None,
            merging: Merging::default(),
        }
    }
}

/// A finished render and its figures.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The image: `sums` over the samples rendered.
    pub film: Film,
    /// The per-pixel sums of the samples in 32.32 fixed point: what parts of a render add.
    pub sums: FilmSums,
    /// Rays traced.
    pub rays: u64,
    /// Wall-clock seconds the render took.
    pub seconds: f64,
    /// Camera samples (path, bdpt) or light paths (light) traced: spp × pixels.
    pub samples: u64,
    /// Samples whose estimate was not finite and was dropped (a bug if ever non-zero).
    pub invalid_samples: u64,
    /// Film adds (per channel) that passed the fixed-point range and were clamped or wrapped
    /// (`film::sums`): the image is wrong there; 0 unless a pixel sums more than 2^32.
    pub saturated: u64,
    /// bdpt: how many connections of each strategy gave a contribution (empty otherwise).
    pub strategies: Vec<StrategyCount>,
    /// An adaptive render's counts and the sums it decides from (`film` is their image).
    pub adaptive: Option<AdaptiveSums>,
}

/// Contributions of one bdpt strategy (s light vertices, t camera vertices) over a render.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StrategyCount {
    /// Light vertices.
    pub s: u32,
    /// Camera vertices.
    pub t: u32,
    /// Samples where this strategy gave a contribution (a merge: light vertices merged).
    pub contributions: u64,
    /// A vertex merge (vcm, bpm, ppm): y_{s-1} merged into z_{t-1}, s + t − 2 segments.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub merge: bool,
}

/// The counts at `bdpt::strategy_index`, as a list (strategies that never contributed left out).
pub fn strategy_counts(counts: &[u64], max_depth: u32) -> Vec<StrategyCount> {
    (1..=max_depth)
        .take_while(|&k| bdpt::strategy_index(0, k + 1) < counts.len())
        .flat_map(|k| (0..=k).map(move |s| (s, k + 1 - s)))
        .filter_map(|(s, t)| {
            let n = counts.get(bdpt::strategy_index(s, t)).copied().unwrap_or(0);
            (n > 0).then_some(StrategyCount {
                s,
                t,
                contributions: n,
                merge: false,
            })
        })
        .collect()
}

/// The index of merge (s, t) (s, t ≥ 2) among `bdpt::strategy_count`: that of connection
/// (s − 1, t), the one of the same path length and camera vertices.
pub fn merge_index(s: u32, t: u32) -> usize {
    bdpt::strategy_index(s - 1, t)
}

/// `strategy_counts` of the merges, whose counts are at `merge_index`.
fn merge_counts(counts: &[u64], max_depth: u32) -> Vec<StrategyCount> {
    strategy_counts(counts, max_depth)
        .into_iter()
        .filter(|c| c.t >= 2)
        .map(|c| StrategyCount {
            s: c.s + 1,
            merge: true,
            ..c
        })
        .collect()
}

impl Rendered {
    /// `samples` per second of wall-clock time.
    pub fn samples_per_second(&self) -> f64 {
        self.samples as f64 / self.seconds.max(1e-9)
    }

    /// Rays traced per second of wall-clock time.
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-9)
    }
}

pub use crate::bvh::build_for_scene as build_bvh;

/// Renders on the CPU; `progress` hears the number of samples finished since its last call.
pub fn render_cpu(
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderJob,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered> {
    render_cpu_with(scene, bvh, settings, None, None, progress)
}

/// `render_cpu` of the pixels `pixels` alone (ascending indices; None: every pixel), the step
/// of an adaptive render.
pub fn render_cpu_pixels(
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderJob,
    pixels: Option<&[u32]>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered> {
    render_cpu_with(scene, bvh, settings, pixels, None, progress)
}

/// Films of every bdpt strategy (s, t), at `bdpt::strategy_index`, scaled like the image: the
/// weighted ones sum to the image, each unweighted one estimates the paths of s + t - 1 segments.
#[derive(Clone, Debug)]
pub struct StrategyFilms {
    /// The render's `max_depth`: the films' paths have up to this many segments.
    pub max_depth: u32,
    /// The MIS-weighted film of each strategy.
    pub weighted: Vec<Film>,
    /// The unweighted film of each strategy.
    pub unweighted: Vec<Film>,
    /// Vertex merging (vcm, bpm, ppm): the MIS-weighted film of each merge (s, t), at
    /// `merge_index` (empty otherwise).
    pub merge_weighted: Vec<Film>,
    /// The unweighted film of each merge.
    pub merge_unweighted: Vec<Film>,
}

/// The largest `max_depth` for which strategy films are kept (their number grows as depth²).
pub const MAX_STRATEGY_DEPTH: u32 = 16;

impl StrategyFilms {
    fn new(max_depth: u32, w: u32, h: u32, merges: bool) -> Self {
        let n = bdpt::strategy_count(max_depth);
        let m = if merges { n } else { 0 };
        StrategyFilms {
            max_depth,
            weighted: vec![Film::new(w, h); n],
            unweighted: vec![Film::new(w, h); n],
            merge_weighted: vec![Film::new(w, h); m],
            merge_unweighted: vec![Film::new(w, h); m],
        }
    }

    /// Every merge (s, t ≥ 2) with its films, where they are kept: (s, t, weighted, unweighted).
    pub fn merges(&self) -> impl Iterator<Item = (u32, u32, &Film, &Film)> {
        let kept = !self.merge_weighted.is_empty();
        (2..=self.max_depth)
            .filter(move |_| kept)
            .flat_map(move |k| {
                (2..=k).map(move |t| {
                    let s = k + 2 - t;
                    let i = merge_index(s, t);
                    (s, t, &self.merge_weighted[i], &self.merge_unweighted[i])
                })
            })
    }

    /// Every film, connections' and merges', weighted and unweighted.
    fn all_mut(&mut self) -> impl Iterator<Item = &mut Film> {
        self.weighted
            .iter_mut()
            .chain(self.unweighted.iter_mut())
            .chain(self.merge_weighted.iter_mut())
            .chain(self.merge_unweighted.iter_mut())
    }

    /// Adds `other`'s films.
    fn add(&mut self, other: &StrategyFilms) {
        let theirs = other
            .weighted
            .iter()
            .chain(&other.unweighted)
            .chain(&other.merge_weighted)
            .chain(&other.merge_unweighted);
        for (a, b) in self.all_mut().zip(theirs) {
            a.add(b);
        }
    }

    /// Every strategy with its films: (s, t, weighted, unweighted).
    pub fn iter(&self) -> impl Iterator<Item = (u32, u32, &Film, &Film)> {
        (1..=self.max_depth).flat_map(move |k| {
            (0..=k).map(move |s| {
                let t = k + 1 - s;
                let i = bdpt::strategy_index(s, t);
                (s, t, &self.weighted[i], &self.unweighted[i])
            })
        })
    }
}

/// Renders on the CPU the pixels `pixels` (None: all); a bdpt render also fills `strategies`
/// when given one (see `render_cpu_strategies`).
fn render_cpu_with(
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderJob,
    pixels: Option<&[u32]>,
    strategies: Option<&mut StrategyFilms>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered> {
    settings.validate()?;
    let tracer = Tracer::new(scene, bvh);
    let start = Instant::now();
    let mut counts = Tally::default();
    let cam = &scene.camera;
    let target = Target::new(settings, cam.width, cam.height);
    let (film, (invalid, saturated)) = match settings.integrator {
        Integrator::Path => render_path(&tracer, settings, pixels, target, progress),
        Integrator::Light => render_light(&tracer, settings, progress),
        Integrator::Bdpt => render_bdpt(
            &tracer,
            settings,
            pixels,
            target,
            strategies,
            &mut counts,
            progress,
        ),
        Integrator::Vcm | Integrator::Bpm | Integrator::Ppm => {
            vcm::render(&tracer, settings, strategies, &mut counts, progress)
        }
    };
    let (sums, adaptive) = target.split(film, pixels, settings.spp);
    let rendered = pixels.map_or(target.pixels(), <[u32]>::len) as u64;
    Ok(Rendered {
        film: match &adaptive {
            Some(a) => a.image(&sums),
            None => sums.to_film(settings.spp as u64),
        },
        sums,
        rays: tracer.rays_traced(),
        seconds: start.elapsed().as_secs_f64(),
        samples: settings.spp as u64 * rendered,
        invalid_samples: invalid,
        saturated,
        strategies: counts.list(settings.max_depth),
        adaptive,
    })
}

/// Where a render's contributions land: the image's film, or an adaptive render's regions
/// (`film::adaptive::regions`), each a film of the image's pixels.
#[derive(Clone, Copy)]
struct Target {
    width: u32,
    height: u32,
    regions: u32,
}

impl Target {
    fn new(job: &RenderJob, width: u32, height: u32) -> Target {
        let bdpt = job.integrator == Integrator::Bdpt;
        let regions = job.adaptive.map_or(1, |_| adaptive::regions(bdpt));
        Target {
            width,
            height,
            regions,
        }
    }

    fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The film's index of a contribution of `sample` to `pixel` (`light`: bdpt's t = 1).
    fn index(&self, pixel: usize, sample: u32, light: bool) -> usize {
        match self.regions {
            1 => pixel,
            _ => adaptive::region_of(sample, light) as usize * self.pixels() + pixel,
        }
    }

    /// The image's sums, and an adaptive render's other sums, from the film of the regions
    /// (`pixels` rendered `spp` samples each; None: every pixel).
    fn split(
        &self,
        film: FilmSums,
        pixels: Option<&[u32]>,
        spp: u32,
    ) -> (FilmSums, Option<AdaptiveSums>) {
        if self.regions == 1 {
            return (film, None);
        }
        let (sums, a) = AdaptiveSums::from_regions(&film, self.width, self.height, pixels, spp);
        (sums, Some(a))
    }
}

/// Samples dropped as not finite, and film adds that saturated.
type Dropped = (u64, u64);

/// A bdpt render on the CPU with the film of every strategy (`--bdpt-strategies`).
pub fn render_cpu_strategies(
    scene: &Scene,
    bvh: &Bvh,
    settings: &RenderJob,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Rendered, StrategyFilms)> {
    if !matches!(settings.integrator, Integrator::Bdpt | Integrator::Vcm) {
        return Err(Error::Settings(
            "strategy images need --integrator bdpt or vcm".into(),
        ));
    }
    if settings.max_depth > MAX_STRATEGY_DEPTH {
        return Err(Error::Settings(format!(
            "strategy images are kept up to --max-depth {MAX_STRATEGY_DEPTH} (asked for {})",
            settings.max_depth
        )));
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    let merges = settings.integrator.merges();
    let mut films = StrategyFilms::new(settings.max_depth, w, h, merges);
    let rendered = render_cpu_with(scene, bvh, settings, None, Some(&mut films), progress)?;
    Ok((rendered, films))
}

/// Each pixel owns its samples and sums them (fixed point: the order does not matter). Rows of
/// the target's regions in parallel: an adaptive render's even and odd rows each take the
/// samples of their parity.
fn render_path(
    tracer: &Tracer,
    s: &RenderJob,
    pixels: Option<&[u32]>,
    target: Target,
    progress: &(dyn Fn(u64) + Sync),
) -> (FilmSums, Dropped) {
    let (w, h) = (target.width, target.height);
    let mut film = FilmSums::new(w, h * target.regions);
    // Which pixels render, where only some do.
    let mut listed = vec![false; pixels.map_or(0, |_| target.pixels())];
    for &p in pixels.unwrap_or(&[]) {
        listed[p as usize] = true;
    }
    let sampler = s.sampler(w, h);
    let dropped = film
        .sums
        .par_chunks_mut(w as usize)
        .enumerate()
        .map(|(row, out)| {
            let (region, y) = (row as u32 / h, row as u32 % h);
            let (mut rays, mut invalid, mut saturated, mut samples) = (0u64, 0u64, 0u64, 0u64);
            for (x, out) in out.iter_mut().enumerate() {
                let index = y * w + x as u32;
                if pixels.is_some() && !listed[index as usize] {
                    continue;
                }
                for sample in s.first_sample..s.first_sample + s.spp {
                    if target.regions > 1 && adaptive::region_of(sample, false) != region {
                        continue;
                    }
                    let rng = sampler.camera(index, sample);
                    let (l, r) = path::sample_pixel(tracer, s.max_depth, x as u32, y, rng);
                    rays += r;
                    samples += 1;
                    if l.is_finite() {
                        saturated += crate::film::sums::add_sample(out, l) as u64;
                    } else {
                        invalid += 1;
                    }
                }
            }
            tracer.count_rays(rays);
            progress(samples);
            (invalid, saturated)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    (film, dropped)
}

/// Samples (light paths, or bdpt pixel samples) per chunk; chunks are fixed by index (never by
/// thread), so the image does not depend on threads. A chunk with a film of its own (bdpt's
/// strategy films) has at least as many samples as pixels, so adding its film costs at most one
/// addition per sample; the others stay this size, so that a large image of few samples per
/// pixel still has a chunk for every thread.
const CHUNK: u64 = 16 * 1024;

/// A light path's splats: into the film, the count of non-finite ones into the chunk's.
struct LightSplats<'a, 'f> {
    film: &'a mut Splats<'f>,
    width: u32,
    invalid: &'a mut u64,
}

impl light::SplatTarget for LightSplats<'_, '_> {
    fn splat(&mut self, x: u32, y: u32, value: Vec3) {
        if value.is_finite() {
            self.film.add_sample((y * self.width + x) as usize, value);
        } else {
            *self.invalid += 1;
        }
    }
}

/// Runs the samples p = 0 .. spp × n (sample p / n of index `list[p % n]`, of the n indices
/// in `list`; None: every pixel's index) in fixed chunks by index (never by thread), `wave`
/// chunks at a time in parallel, each with a target of its own from `new_target` and the
/// thread's way into `film`; `trace` runs one sample (index, sample, streams) and returns its
/// rays. `merge` receives the targets, each with its chunk's count of saturated film adds, in
/// chunk order, so what it sums does not depend on the number of threads (and the film's
/// integer sums depend on nothing). `target_has_film`: the targets hold films of the image's
/// size (chunks of at least one sample per pixel, see CHUNK).
#[allow(clippy::too_many_arguments)]
fn for_each_chunk<T: Send>(
    tracer: &Tracer,
    s: &RenderJob,
    list: Option<&[u32]>,
    wave: usize,
    progress: &(dyn Fn(u64) + Sync),
    film: &SplatFilm,
    target_has_film: bool,
    new_target: impl Fn() -> T + Sync,
    trace: impl Fn(&mut T, &mut Splats, u32, u32, Streams) -> u64 + Sync,
    mut merge: impl FnMut(T, u64),
) {
    let (w, h) = (tracer.scene.camera.width, tracer.scene.camera.height);
    let pixels = list.map_or(w as u64 * h as u64, |l| l.len() as u64);
    let total = pixels * s.spp as u64;
    let sampler = s.sampler(w, h);
    let chunk = if target_has_film {
        CHUNK.max(pixels)
    } else {
        CHUNK
    };
    let chunks = total.div_ceil(chunk);
    for first in (0..chunks).step_by(wave) {
        let targets: Vec<(T, u64)> = (first..(first + wave as u64).min(chunks))
            .into_par_iter()
            .map(|c| {
                let mut target = new_target();
                let mut splats = film.lock();
                let mut rays = 0;
                let end = ((c + 1) * chunk).min(total);
                for p in c * chunk..end {
                    let i = (p % pixels) as usize;
                    let index = list.map_or(i as u32, |l| l[i]);
                    let sample = s.first_sample + (p / pixels) as u32;
                    let streams = sampler.streams(index, sample);
                    rays += trace(&mut target, &mut splats, index, sample, streams);
                }
                let saturated = splats.finish();
                tracer.count_rays(rays);
                progress(end - c * chunk);
                (target, saturated)
            })
            .collect();
        for (target, saturated) in targets {
            merge(target, saturated);
        }
    }
}

/// Light paths splat anywhere, into the threads' fixed-point film (`SplatFilm`).
fn render_light(
    tracer: &Tracer,
    s: &RenderJob,
    progress: &(dyn Fn(u64) + Sync),
) -> (FilmSums, Dropped) {
    let (w, h) = (tracer.scene.camera.width, tracer.scene.camera.height);
    let threads = rayon::current_num_threads();
    let film = SplatFilm::new(w, h, threads);
    let mut total: Dropped = (0, 0);
    for_each_chunk(
        tracer,
        s,
        None,
        2 * threads,
        progress,
        &film,
        false,
        || 0u64,
        // Light path p is sample p / pixels of path index p % pixels.
        |invalid, splats, _, _, streams| {
            let mut target = LightSplats {
                film: splats,
                width: w,
                invalid,
            };
            light::trace_light_path(tracer, s.max_depth, streams.light, &mut target)
        },
        |invalid, saturated| total = (total.0 + invalid, total.1 + saturated),
    );
    (film.into_sums(), total)
}

/// One chunk's share of a bdpt render: its own strategy films when they are kept, and counts.
struct BdptChunk {
    width: u32,
    /// Where the contributions land, and the sample being traced (its region).
    target: Target,
    sample: u32,
    invalid: u64,
    strategies: Option<StrategyFilms>,
    /// Contributions per strategy.
    counts: Tally,
    /// The subpaths' vertex storage, reused from sample to sample.
    paths: bdpt::Subpaths,
}

impl BdptChunk {
    /// A chunk of a render of `width` × `height` pixels into `target`; with strategy films of
    /// paths up to `max_depth` segments when `keep` (and of merges too when `merges`).
    fn new(
        target: Target,
        (width, height): (u32, u32),
        keep: bool,
        max_depth: u32,
        merges: bool,
    ) -> Self {
        BdptChunk {
            width,
            target,
            sample: 0,
            invalid: 0,
            strategies: keep.then(|| StrategyFilms::new(max_depth, width, height, merges)),
            counts: Tally::default(),
            paths: bdpt::Subpaths::default(),
        }
    }

    /// Adds the counts and films of `other`, a later chunk.
    fn absorb(&mut self, other: &BdptChunk) {
        self.invalid += other.invalid;
        self.counts.add(&other.counts);
        if let (Some(all), Some(mine)) = (&mut self.strategies, &other.strategies) {
            all.add(mine);
        }
    }
}

/// Contributions per strategy: connections at `bdpt::strategy_index`, merges at `merge_index`.
#[derive(Clone, Debug, Default)]
struct Tally {
    connections: Vec<u64>,
    merges: Vec<u64>,
}

impl Tally {
    /// Counts one contribution of strategy `c`.
    fn count(&mut self, c: &bdpt::Contribution) -> usize {
        let (counts, i) = if c.merge {
            (&mut self.merges, merge_index(c.s, c.t))
        } else {
            (&mut self.connections, bdpt::strategy_index(c.s, c.t))
        };
        if i >= counts.len() {
            counts.resize(i + 1, 0);
        }
        counts[i] += 1;
        i
    }

    /// Adds `other`'s counts.
    fn add(&mut self, other: &Tally) {
        for (mine, theirs) in [
            (&mut self.connections, &other.connections),
            (&mut self.merges, &other.merges),
        ] {
            if mine.len() < theirs.len() {
                mine.resize(theirs.len(), 0);
            }
            for (a, b) in mine.iter_mut().zip(theirs) {
                *a += b;
            }
        }
    }

    /// The strategies that contributed, connections then merges.
    fn list(&self, max_depth: u32) -> Vec<StrategyCount> {
        let mut out = strategy_counts(&self.connections, max_depth);
        out.extend(merge_counts(&self.merges, max_depth));
        out
    }
}

/// A bdpt sample's contributions: into the film and the chunk's strategy films and counts.
struct BdptSplats<'a, 'f> {
    chunk: &'a mut BdptChunk,
    film: &'a mut Splats<'f>,
}

impl bdpt::StrategyTarget for BdptSplats<'_, '_> {
    fn add(&mut self, c: &bdpt::Contribution) {
        let weighted = c.value * c.weight;
        let chunk = &mut *self.chunk;
        if !weighted.is_finite() {
            chunk.invalid += 1;
            return;
        }
        let p = (c.pixel.1 * chunk.width + c.pixel.0) as usize;
        let at = chunk.target.index(p, chunk.sample, c.t == 1);
        self.film.add_sample(at, weighted);
        let i = chunk.counts.count(c);
        if let Some(st) = &mut chunk.strategies {
            let (w, u) = if c.merge {
                (&mut st.merge_weighted[i], &mut st.merge_unweighted[i])
            } else {
                (&mut st.weighted[i], &mut st.unweighted[i])
            };
            w.pixels[p] += weighted;
            u.pixels[p] += c.value;
        }
    }
}

/// Pixel samples in fixed chunks (`for_each_chunk`), as light paths: their t = 1 strategies splat
/// anywhere, into the one shared film; strategy films are per chunk, summed in chunk order.
fn render_bdpt(
    tracer: &Tracer,
    s: &RenderJob,
    pixels: Option<&[u32]>,
    target: Target,
    strategies: Option<&mut StrategyFilms>,
    counts: &mut Tally,
    progress: &(dyn Fn(u64) + Sync),
) -> (FilmSums, Dropped) {
    let (w, h) = (tracer.scene.camera.width, tracer.scene.camera.height);
    let threads = rayon::current_num_threads();
    let film = SplatFilm::new(w, h * target.regions, threads);
    let mut saturated = 0;
    let keep = strategies.is_some();
    let mut total = BdptChunk::new(target, (w, h), keep, s.max_depth, false);
    // Strategy films are large: then one chunk per thread at a time.
    let wave = threads * if keep { 1 } else { 2 };
    for_each_chunk(
        tracer,
        s,
        pixels,
        wave,
        progress,
        &film,
        keep,
        || BdptChunk::new(target, (w, h), keep, s.max_depth, false),
        |chunk, film, index, sample, streams| {
            chunk.sample = sample;
            let mut paths = std::mem::take(&mut chunk.paths);
            let (px, py) = (index % w, index / w);
            let mut target = BdptSplats { chunk, film };
            let rays = bdpt::sample_pixel(
                tracer,
                s.max_depth,
                px,
                py,
                streams,
                &mut paths,
                &mut target,
            );
            target.chunk.paths = paths;
            rays
        },
        |f, film_saturated| {
            saturated += film_saturated;
            total.absorb(&f);
        },
    );
    (
        film.into_sums(),
        total.finish(s.spp, strategies, counts, saturated),
    )
}

impl BdptChunk {
    /// The render's strategy films (scaled like the image) and counts from the chunks' sum
    /// `self`, and its dropped samples.
    fn finish(
        mut self,
        spp: u32,
        strategies: Option<&mut StrategyFilms>,
        counts: &mut Tally,
        saturated: u64,
    ) -> Dropped {
        counts.add(&self.counts);
        if let (Some(all), Some(mine)) = (strategies, self.strategies.as_mut()) {
            let scale = light::splat_scale(spp);
            for f in mine.all_mut() {
                f.scale(scale);
            }
            std::mem::swap(all, mine);
        }
        (self.invalid, saturated)
    }
}

/// Renders `batches` independent batches of spp / batches samples each (batch k with seed
/// `batch_seed(seed, k)`), and returns their mean as the image, with the per-pixel variance of
/// that mean. `render_once` renders one batch (its extra figures, such as the GPU's, are kept
/// from the first batch).
pub fn render_batches<T, E>(
    settings: &RenderJob,
    batches: u32,
    mut render_once: impl FnMut(&RenderJob) -> std::result::Result<(Rendered, Option<T>), E>,
) -> std::result::Result<(Rendered, Option<T>, Variance), E> {
    let mut films = Vec::with_capacity(batches as usize);
    let mut total: Option<(Rendered, Option<T>)> = None;
    for k in 0..batches {
        let batch = RenderJob {
            spp: settings.spp / batches,
            seed: batch_seed(settings.seed, k),
            // Each batch is a render of its own: its own scramble, its own budget.
            sampler_budget: 0,
            ..*settings
        };
        let (r, g) = render_once(&batch)?;
        films.push(r.film.clone());
        total = Some(match total {
            None => (r, g),
            Some((mut t, tg)) => {
                t.rays += r.rays;
                t.seconds += r.seconds;
                t.samples += r.samples;
                t.invalid_samples += r.invalid_samples;
                t.saturated += r.saturated;
                t.sums.add(&r.sums);
                for b in &r.strategies {
                    match t.strategies.iter_mut().find(|a| (a.s, a.t) == (b.s, b.t)) {
                        Some(a) => a.contributions += b.contributions,
                        None => t.strategies.push(*b),
                    }
                }
                (t, tg.or(g))
            }
        });
    }
    let (mean, variance) = crate::film::stats::batch_mean_and_variance(&films);
    let (mut rendered, gpu) = total.expect("at least two batches");
    rendered.film = mean;
    Ok((rendered, gpu, variance))
}

/// The seed of batch k of a --variance render: batch 0 keeps the render's seed.
pub fn batch_seed(seed: u32, k: u32) -> u32 {
    seed.wrapping_add(k.wrapping_mul(0x9E37_79B9))
}
