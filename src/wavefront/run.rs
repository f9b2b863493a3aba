//! Running the recorded passes: tiles of `capacity` pixels, batches of passes sized to about
//! BATCH_TARGET_SECONDS of device time each, one wait per batch; then the film read back.

use super::films::{AOV_PIXEL_WORDS, FILM_PIXEL_WORDS};
use super::options::Plan;
use super::prelude::COUNTERS;
use super::resources::Resources;
use super::schedule::{MergeStep, Piece, Recorder, Tile};
use super::stats::{GpuStats, StageTimes};
use crate::film::part::AovSums;
use crate::film::sums::{fixed, FilmSums};
use crate::gpu::Gpu;
use crate::Result;
use std::time::{Duration, Instant};

/// A batch aims at this much device time, well under the ~2 s after which drivers reset.
const BATCH_TARGET_SECONDS: f64 = 0.25;
/// A batch may take this many times its expected time before it counts as hung...
const FAULT_FACTOR: f64 = 50.0;
/// ...and never less than this (a slow or busy machine; drivers that compile at a pipeline's
/// first dispatch compile before the first batch: kernels.rs).
const MIN_FENCE_SECONDS: f64 = 120.0;

/// The fence's bound from PATHWAVE_FENCE_TIMEOUT_MS, to test the fault path.
fn fence_timeout() -> Option<Duration> {
    let ms = std::env::var("PATHWAVE_FENCE_TIMEOUT_MS").ok()?;
    ms.parse().ok().map(Duration::from_millis)
}

/// A device fault with where it happened; other errors as they are.
fn fault_report(e: crate::Error, at: String) -> crate::Error {
    match e {
        crate::Error::DeviceFault(what) => crate::Error::DeviceFault(format!("{what}: {at}")),
        other => other,
    }
}

/// Timestamps one batch may write.
pub const MAX_TIMESTAMPS: u32 = 8192;

/// A pass of more bounces than this runs in pieces of doubling length (this many first), and
/// ends after the piece that leaves no ray: the bounces after it would be dispatches of nothing,
/// each of which costs lavapipe a wake-up of its threads (0.1 to 0.2 ms: an unbounded bdpt pass
/// spent most of its time in them).
pub(super) const FIRST_PIECE_BOUNCES: u32 = 16;

/// What the batches add up to.
pub struct Totals {
    /// Each counter summed over the passes (queue sizes per bounce, invalid samples).
    pub counters: Vec<u64>,
    /// bdpt: contributions per strategy.
    pub strategies: Vec<u64>,
    pub stage_times: StageTimes,
}

/// Counts only: what a range of samples added (`Totals::since`).
pub struct Counts {
    pub counters: Vec<u64>,
    pub strategies: Vec<u64>,
}

impl Totals {
    pub fn new(max_depth: u32) -> Totals {
        Totals {
            counters: vec![0; COUNTERS],
            strategies: vec![0; crate::reference::bdpt::strategy_count(max_depth)],
            stage_times: StageTimes::default(),
        }
    }

    pub fn clone_counts(&self) -> Counts {
        Counts {
            counters: self.counters.clone(),
            strategies: self.strategies.clone(),
        }
    }

    /// The counts added since `before`.
    pub fn since(&self, before: &Counts) -> Counts {
        let minus = |a: &[u64], b: &[u64]| a.iter().zip(b).map(|(x, y)| x - y).collect();
        Counts {
            counters: minus(&self.counters, &before.counters),
            strategies: minus(&self.strategies, &before.strategies),
        }
    }
}

/// Timestamps per pass at most, for path and light tracing: a setup after generate (and light's
/// first connect), then extend, shade, a setup and connect per bounce (the wavefront schedule
/// merges extend into shade, and claimed queues need no setups), and the AOVs. bdpt per path
/// length: enqueue, two setups, an evaluation per kind, a setup, the shadow rays.
pub fn timestamps_per_pass(plan: &Plan) -> u32 {
    let merges = if plan.merging().is_some() { 3 } else { 0 };
    5 + 4 * plan.bounces + merges + if plan.bdpt() { 9 * plan.max_depth } else { 0 }
}

/// Renders the passes of samples `samples` (one pass each) of every tile into cleared films,
/// adding their counts to `totals`; `progress` hears finished samples. An adaptive render's
/// tiles are of (pixel, sample) pairs of the pixels `pixels` (`listed`).
#[allow(clippy::too_many_arguments)]
pub fn batches(
    gpu: &Gpu,
    recorder: &Recorder,
    res: &Resources,
    samples: std::ops::Range<u32>,
    pixels: Option<&[u32]>,
    stats: &mut GpuStats,
    totals: &mut Totals,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<()> {
    let cb = gpu.allocate_command_buffer()?;
    let mut runner = Batches {
        gpu,
        recorder,
        res,
        cb,
        stats,
        totals,
        progress,
    };
    let result = runner.clear().and_then(|_| match pixels {
        None => runner.passes(samples),
        Some(list) => runner.listed(samples, list),
    });
    gpu.free_command_buffer(cb);
    result
}

/// (pixel, sample) pairs a batch of an adaptive render may hold: `pixel_list`'s size.
pub fn listed_pairs(plan: &Plan) -> u64 {
    // Tiles of a batch, within the timestamps and within 32 MiB of pairs.
    let by_timestamps = ((MAX_TIMESTAMPS - 1) / timestamps_per_pass(plan)) as u64;
    let by_bytes = (32 << 20) / (8 * plan.capacity as u64);
    plan.capacity as u64 * by_timestamps.min(by_bytes).clamp(1, 64)
}

/// The image's tiles of `capacity` pixels, in order.
fn tiles(plan: &Plan) -> impl Iterator<Item = Tile> + '_ {
    (0..plan.pixels)
        .step_by(plan.capacity as usize)
        .map(|first_pixel| Tile {
            first_pixel,
            count: plan.capacity.min(plan.pixels - first_pixel),
        })
}

/// Where the deep passes of a render stand (`Batches::open_ended`): the end of the pass before,
/// not yet run; the time the next batch should take; the bounces the last pass needed.
struct OpenPasses {
    tail: Option<Piece>,
    expected: f64,
    reach: u32,
}

impl OpenPasses {
    /// Before the first deep pass: nothing to end, a first piece of FIRST_PIECE_BOUNCES.
    fn new() -> OpenPasses {
        OpenPasses {
            tail: None,
            expected: 0.0,
            reach: FIRST_PIECE_BOUNCES,
        }
    }
}

/// The batches of one render: each recorded, submitted and waited for, its counts added.
struct Batches<'a, 'r> {
    gpu: &'a Gpu,
    recorder: &'a Recorder<'r>,
    res: &'a Resources,
    cb: ash::vk::CommandBuffer,
    stats: &'a mut GpuStats,
    totals: &'a mut Totals,
    progress: &'a (dyn Fn(u64) + Sync),
}

impl Batches<'_, '_> {
    /// Whether passes run open-ended, piece by piece (`open_pass`): deeper than a first piece,
    /// on a schedule of stages (a megakernel's pass is one dispatch).
    fn deep(&self) -> bool {
        self.recorder.plan.bounces > FIRST_PIECE_BOUNCES && self.recorder.k.megakernel.is_none()
    }

    fn clear(&self) -> Result<()> {
        let res = self.res;
        let films: Vec<&crate::gpu::Buffer> = (res.films.iter().chain(&res.aov_films))
            .chain([res.buffer("counter_totals"), res.buffer("strategy_counts")])
            .collect();
        self.recorder.clear(self.cb, &films)
    }

    /// Every tile of the image, one pass per sample of `samples`, several passes a batch (or
    /// piece by piece, for deep passes).
    fn passes(&mut self, samples: std::ops::Range<u32>) -> Result<()> {
        let plan = self.recorder.plan;
        if plan.merging().is_some() && plan.capacity < plan.pixels {
            return self.split_iterations(samples);
        }
        if self.deep() {
            return self.open_ended(samples);
        }
        let max_passes_per_batch = (MAX_TIMESTAMPS - 1) / timestamps_per_pass(plan);
        for tile in tiles(plan) {
            let mut sample = samples.start;
            let mut passes = 1u32;
            let mut per_pass: Option<f64> = None;
            while sample < samples.end {
                let batch = passes.min(samples.end - sample).min(max_passes_per_batch);
                let list: Vec<Piece> = (sample..sample + batch)
                    .map(|k| Piece::whole(plan, tile, k))
                    .collect();
                let expected = per_pass.map_or(0.0, |p| p * batch as f64);
                let what = format!(
                    "samples {}..{} of pixels {}..{}",
                    sample,
                    sample + batch,
                    tile.first_pixel,
                    tile.first_pixel + tile.count
                );
                let wall = self.run(&list, expected, &what)?;
                sample += batch;
                // Size the next batch from this one's time per pass.
                let p = wall / batch as f64;
                per_pass = Some(p);
                passes = ((BATCH_TARGET_SECONDS / p.max(1e-6)) as u32).clamp(1, 1024);
            }
        }
        Ok(())
    }

    /// Vertex merging's iterations where the image is split into tiles, sample by sample: each
    /// tile's light subpaths, their vertices stored; the grid over all of them; then each
    /// tile's pass, whose camera subpaths merge with them (the light subpaths are traced again,
    /// from the same numbers). A batch per step: each is a whole tile's pass.
    fn split_iterations(&mut self, samples: std::ops::Range<u32>) -> Result<()> {
        let plan = self.recorder.plan;
        let everything = Tile {
            first_pixel: 0,
            count: plan.pixels,
        };
        let mut expected = 0.0;
        for sample in samples {
            let steps = (tiles(plan).map(|t| (t, MergeStep::StoreLights)))
                .chain([(everything, MergeStep::BuildGrid)])
                .chain(tiles(plan).map(|t| (t, MergeStep::Gather)));
            for (tile, merge) in steps {
                let piece = Piece {
                    merge,
                    ..Piece::whole(plan, tile, sample)
                };
                let what = format!(
                    "{merge:?} of sample {sample}, pixels {}..{}",
                    tile.first_pixel,
                    tile.first_pixel + tile.count
                );
                expected = self.run(&[piece], expected, &what)?.max(expected);
            }
        }
        Ok(())
    }

    /// Deep passes, each in pieces of doubling bounces until one leaves no ray (or the plan's
    /// bounces are done); a pass's end (its accumulate, bdpt's strategies) goes into the batch
    /// of the next pass's first piece. The same dispatches as whole passes, less the empty ones:
    /// the same image.
    fn open_ended(&mut self, samples: std::ops::Range<u32>) -> Result<()> {
        let plan = self.recorder.plan;
        let mut open = OpenPasses::new();
        for tile in tiles(plan) {
            for sample in samples.clone() {
                self.open_pass(&mut open, tile, sample)?;
            }
        }
        if let Some(last) = open.tail {
            self.run(&[last], open.expected, "the last pass's end")?;
        }
        Ok(())
    }

    /// One deep pass, piece by piece: its first piece as long as the last pass needed (each
    /// batch costs a wait of its own), each piece after it twice the one before.
    fn open_pass(&mut self, open: &mut OpenPasses, tile: Tile, sample: u32) -> Result<()> {
        let plan = self.recorder.plan;
        let mut piece = Piece {
            bounces: 0..open.reach,
            ends: open.reach == plan.bounces,
            ..Piece::whole(plan, tile, sample)
        };
        loop {
            let (first, end) = (tile.first_pixel, tile.first_pixel + tile.count);
            let what = match plan.paired {
                true => format!(
                    "bounces {:?} of (pixel, sample) pairs {first}..{end}",
                    piece.bounces
                ),
                false => format!(
                    "bounces {:?} of sample {sample} of pixels {first}..{end}",
                    piece.bounces
                ),
            };
            let batch: Vec<Piece> = open
                .tail
                .take()
                .into_iter()
                .chain([piece.clone()])
                .collect();
            open.expected = 2.0 * self.run(&batch, open.expected, &what)?;
            let end = piece.bounces.end;
            open.reach = end;
            if piece.ends {
                return Ok(());
            }
            // The next bounce's rays: both ends of its queue (shared/queue.wgsl).
            let live: u32 = self.res.buffer("live_rays").read::<u32>(2).iter().sum();
            if live == 0 {
                open.tail = Some(Piece {
                    bounces: end..end,
                    starts: false,
                    ends: true,
                    ..piece
                });
                return Ok(());
            }
            let next = (2 * end).min(plan.bounces);
            piece = Piece {
                bounces: end..next,
                starts: false,
                ends: next == plan.bounces,
                ..piece
            };
        }
    }

    /// The (pixel, sample) pairs of `samples` of the pixels `list`, pixel by pixel (a pixel's
    /// samples side by side: their camera rays are coherent), in tiles of `capacity` pairs
    /// (one pass each), several tiles a batch: their pairs go to `pixel_list` before the batch.
    /// Deep passes (more bounces than a first piece) run each tile open-ended, as `passes`
    /// does; a tile's end goes into the batch of the next tile's first piece while both read
    /// the same list, and into a batch of its own before the list is written again.
    fn listed(&mut self, samples: std::ops::Range<u32>, list: &[u32]) -> Result<()> {
        let plan = self.recorder.plan;
        let passes = (samples.end - samples.start) as u64;
        let pairs = list.len() as u64 * passes;
        let cap = plan.capacity as u64;
        let most_tiles = listed_pairs(plan) / cap;
        let deep = self.deep();
        let mut open = OpenPasses::new();
        // A deep tile is batches of its own: the list then holds as many tiles as it can.
        let mut tiles = if deep { most_tiles } else { 1 };
        let (mut first, mut per_tile) = (0u64, None::<f64>);
        while first < pairs {
            let end = (first + tiles * cap).min(pairs);
            let words: Vec<u32> = (first..end)
                .flat_map(|i| {
                    [
                        list[(i / passes) as usize],
                        samples.start + (i % passes) as u32,
                    ]
                })
                .collect();
            self.res.buffer("pixel_list").write(&words);
            let passes: Vec<Piece> = (0..(end - first).div_ceil(cap))
                .map(|t| {
                    let at = t * cap;
                    let count = cap.min(end - first - at) as u32;
                    let tile = Tile {
                        first_pixel: at as u32,
                        count,
                    };
                    Piece::whole(plan, tile, samples.start)
                })
                .collect();
            if deep {
                for piece in &passes {
                    self.open_pass(&mut open, piece.tile, samples.start)?;
                }
                if let Some(last) = open.tail.take() {
                    let what = format!("the end of pairs ..{end} of samples {samples:?}");
                    self.run(&[last], open.expected, &what)?;
                }
                first = end;
                continue;
            }
            let expected = per_tile.map_or(0.0, |p| p * passes.len() as f64);
            let what = format!("(pixel, sample) pairs {first}..{end} of samples {samples:?}");
            let wall = self.run(&passes, expected, &what)?;
            let p = wall / passes.len() as f64;
            per_tile = Some(p);
            tiles = ((BATCH_TARGET_SECONDS / p.max(1e-6)) as u64).clamp(1, most_tiles);
            first = end;
        }
        Ok(())
    }

    /// Records `pieces` of passes into one batch, submits it and waits for it within a bound
    /// well past `expected` seconds (`what` says where, should it fault), then adds its counts;
    /// returns its wall-clock seconds.
    fn run(&mut self, pieces: &[Piece], expected: f64, what: &str) -> Result<f64> {
        let (gpu, res, plan) = (self.gpu, self.res, self.recorder.plan);
        let stages = self.recorder.record(self.cb, pieces)?;
        let t = Instant::now();
        // A bound well past the expected time: the first batch also compiles (lavapipe
        // builds each pipeline at its first dispatch).
        let timeout = fence_timeout().unwrap_or_else(|| {
            Duration::from_secs_f64((FAULT_FACTOR * expected).max(MIN_FENCE_SECONDS))
        });
        if let Err(e) = gpu.submit_and_wait_within(self.cb, "wavefront batch", timeout) {
            let done = res.buffer("stage_marker").read::<u32>(1)[0] as usize;
            let running = stages.get(done).map_or("the batch's end", |s| s.name());
            return Err(fault_report(
                e,
                format!(
                    "batch {} ({what}), in {running} (stage {} of {}); expected {:.2} s",
                    self.stats.batches + 1,
                    done + 1,
                    stages.len(),
                    expected
                ),
            ));
        }
        let wall = t.elapsed().as_secs_f64();
        self.stats.batch_wall_seconds += wall;
        self.stats.batches += 1;
        let ns = self
            .recorder
            .timestamps
            .read_ns(gpu, stages.len() as u32 + 1)?;
        self.totals.stage_times.add(&stages, &ns);
        add_and_reset(&mut self.totals.counters, res.buffer("counter_totals"));
        if plan.bdpt() {
            let counts = res.buffer("strategy_counts");
            add_strategy_counts(&mut self.totals.strategies, counts, plan.max_depth);
        }
        let done = pieces.iter().filter(|p| p.finishes_samples());
        (self.progress)(done.map(|p| p.tile.count as u64).sum());
        Ok(wall)
    }
}

/// Adds both copies of bdpt's strategy counts (layout::strategy_copy_words) to `totals` and
/// zeroes them.
fn add_strategy_counts(totals: &mut [u64], buffer: &crate::gpu::Buffer, max_depth: u32) {
    let stride = super::layout::strategy_copy_words(max_depth) as usize;
    let counts = buffer.read::<u32>(2 * stride);
    for (i, t) in totals.iter_mut().enumerate() {
        *t += counts[i] as u64 + counts[stride + i] as u64;
    }
    buffer.write(&vec![0u32; 2 * stride]);
}

/// Adds a host-visible buffer's counts to `totals` and zeroes them.
fn add_and_reset(totals: &mut [u64], buffer: &crate::gpu::Buffer) {
    let n = totals.len();
    for (t, c) in totals.iter_mut().zip(buffer.read::<u32>(n)) {
        *t += c as u64;
    }
    buffer.write(&vec![0u32; n]);
}

/// The film's per-pixel sums (32.32 fixed point word pairs), each of its `plan.regions`
/// regions a film of the image's `width` × `height` one after another; `--splat float` films
/// hold f32 sums, converted here (those do not split exactly). Read back a buffer at a time,
/// so that the host holds one buffer's words besides the sums.
pub fn read_sums(
    gpu: &Gpu,
    plan: &Plan,
    res: &Resources,
    width: u32,
    height: u32,
) -> Result<FilmSums> {
    let mut out = FilmSums::new(width, height * plan.regions);
    let split = &plan.films.film;
    for (b, buffer) in res.films.iter().enumerate() {
        let range = split.range(b);
        let words: Vec<[u32; FILM_PIXEL_WORDS as usize]> = buffer.download(gpu, range.len())?;
        let sums = &mut out.sums[range.start as usize..range.end as usize];
        for (p, s) in sums.iter_mut().zip(&words) {
            *p = if plan.float_splats {
                [0, 1, 2].map(|c| fixed(f32::from_bits(s[c])))
            } else {
                [0, 1, 2].map(|c| (s[2 * c + 1] as u64) << 32 | s[2 * c] as u64)
            };
        }
    }
    Ok(out)
}

/// The AOVs' sums (`aov.wgsl`'s word pairs), a buffer at a time.
pub fn read_aovs(
    gpu: &Gpu,
    plan: &Plan,
    res: &Resources,
    width: u32,
    height: u32,
) -> Result<AovSums> {
    let mut out = AovSums::new(width, height);
    let split = &plan.films.aov;
    for (b, buffer) in res.aov_films.iter().enumerate() {
        let range = split.range(b);
        let words: Vec<[u32; AOV_PIXEL_WORDS as usize]> = buffer.download(gpu, range.len())?;
        let sums = &mut out.sums[range.start as usize..range.end as usize];
        for (p, w) in sums.iter_mut().zip(&words) {
            *p = std::array::from_fn(|c| (w[2 * c + 1] as u64) << 32 | w[2 * c] as u64);
        }
    }
    Ok(out)
}
