//! A render as a sequence of steps, each a range of whole passes (samples of every pixel):
//! between steps it checkpoints, stops at a time limit or at a signal, and it can start from a
//! checkpoint. The sums are fixed point, so however the range is cut into steps the film is the
//! one a single run gives, bit for bit.

use crate::film::adaptive::{Adaptive, AdaptiveSums};
use crate::film::part::AovSums;
use crate::film::sums::FilmSums;
use crate::film::Film;
use crate::render::{Rendered, StrategyCount};
use crate::Result;
use std::ops::Range;
use std::time::{Duration, Instant};

/// A step aims at this much time: short enough to checkpoint and stop promptly, long enough
/// that the steps cost nothing.
const STEP_TARGET_SECONDS: f64 = 1.0;

/// How the steps are cut and when the render stops early.
pub struct Schedule<'a> {
    /// The samples asked for.
    pub samples: Range<u32>,
    /// Checkpoint after a step once this long has passed since the last one.
    pub checkpoint_every: Option<Duration>,
    /// Start no pass expected to end after this.
    pub deadline: Option<Instant>,
    /// Asked between steps (a signal, a caller's cancel): true checkpoints and stops.
    pub stop: Option<&'a (dyn Fn() -> bool + Sync)>,
    /// Adaptive sampling: steps end at its checks, and render the pixels still going (the
    /// state then holds `State::adaptive`).
    pub adaptive: Option<Adaptive>,
}

/// What the steps so far add up to.
#[derive(Clone, Debug)]
pub struct State {
    /// Per-pixel sums of samples `samples.start .. done`, in 32.32 fixed point.
    pub sums: FilmSums,
    /// Their AOV sums, where the render keeps AOVs.
    pub aovs: Option<AovSums>,
    /// An adaptive render's counts and its other sums (`film::adaptive`).
    pub adaptive: Option<AdaptiveSums>,
    /// Samples `samples.start .. done` are in the sums (an adaptive render: of the pixels
    /// that did not stop; once every pixel has stopped, `done` is the end of the range).
    pub done: u32,
    /// Rays traced by the steps (`Rendered::rays`, summed).
    pub rays: u64,
    /// Camera samples (light tracing: light paths) traced by the steps.
    pub samples: u64,
    /// Samples whose estimate was not finite and was dropped.
    pub invalid_samples: u64,
    /// Film adds past the fixed-point range (`Rendered::saturated`, summed).
    pub saturated: u64,
    /// bdpt: contributions of each strategy, summed over the steps (empty otherwise).
    pub strategies: Vec<StrategyCount>,
    /// Rendering time of this process's steps.
    pub seconds: f64,
}

impl State {
    /// Nothing rendered yet, from sample `start`.
    pub fn empty(width: u32, height: u32, aovs: bool, start: u32) -> State {
        State {
            sums: FilmSums::new(width, height),
            aovs: aovs.then(|| AovSums::new(width, height)),
            adaptive: None,
            done: start,
            rays: 0,
            samples: 0,
            invalid_samples: 0,
            saturated: 0,
            strategies: Vec::new(),
            seconds: 0.0,
        }
    }

    /// The image of the sums, over `spp` samples per pixel unless the render is adaptive.
    pub fn image(&self, spp: u32) -> Film {
        match &self.adaptive {
            Some(a) => a.image(&self.sums),
            None => self.sums.to_film(spp as u64),
        }
    }

    fn add(&mut self, r: &Rendered, aovs: Option<&AovSums>, end: u32) {
        self.sums.add(&r.sums);
        if let (Some(all), Some(mine)) = (&mut self.adaptive, &r.adaptive) {
            all.add(mine);
        }
        if let (Some(all), Some(mine)) = (&mut self.aovs, aovs) {
            all.add(mine);
        }
        self.done = end;
        self.rays += r.rays;
        self.samples += r.samples;
        self.invalid_samples += r.invalid_samples;
        self.saturated += r.saturated;
        for b in &r.strategies {
            match self
                .strategies
                .iter_mut()
                .find(|a| (a.s, a.t) == (b.s, b.t))
            {
                Some(a) => a.contributions += b.contributions,
                None => self.strategies.push(*b),
            }
        }
    }
}

/// Why the steps ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// Every sample asked for is in the sums.
    Finished,
    /// The next pass would have ended past the deadline.
    TimeLimit,
    /// A signal asked to stop; the state was checkpointed.
    Interrupted,
}

/// One step's result: the sums of its samples alone, and their AOVs.
pub struct Step {
    /// The render of the step's range; its sums hold that range's samples alone.
    pub rendered: Rendered,
    /// The AOV sums of the same range, where the render keeps AOVs.
    pub aovs: Option<AovSums>,
}

/// Renders `schedule.samples` from `state.done` on in steps; `step` renders one range of
/// the pixels it is given (None: all), `checkpoint` saves the state (atomically) when due and
/// when a signal stops the render.
pub fn run(
    schedule: &Schedule,
    mut state: State,
    mut step: impl FnMut(Range<u32>, Option<&[u32]>) -> Result<Step>,
    mut checkpoint: impl FnMut(&State) -> Result<()>,
) -> Result<(State, Ending)> {
    let end = schedule.samples.end;
    let stepping = schedule.checkpoint_every.is_some()
        || schedule.deadline.is_some()
        || schedule.stop.is_some();
    let target = schedule.checkpoint_every.map_or(STEP_TARGET_SECONDS, |e| {
        (e.as_secs_f64() / 2.0).min(STEP_TARGET_SECONDS)
    });
    let mut last_checkpoint = Instant::now();
    // Seconds per pass of one pixel (of the whole image where every pixel renders), from the
    // last step.
    let mut per_pixel_pass: Option<f64> = None;
    let stopped = || schedule.stop.is_some_and(|stop| stop());
    while state.done < end {
        if stopped() {
            checkpoint(&state)?;
            return Ok((state, Ending::Interrupted));
        }
        let Some((pixels, most)) = pixels_going_on(schedule, &state) else {
            // Every pixel stopped: the render of the range is finished.
            state.done = end;
            break;
        };
        let share = pixels.as_ref().map_or(1.0, |p| p.len() as f64);
        let per_pass = per_pixel_pass.map(|t| t * share);
        let left = most.min(end - state.done);
        let mut passes = match (stepping, per_pass) {
            (false, _) => left,
            (true, None) => 1,
            (true, Some(t)) => ((target / t.max(1e-9)) as u32).clamp(1, left),
        };
        if let (Some(deadline), Some(t)) = (schedule.deadline, per_pass) {
            let budget = deadline
                .saturating_duration_since(Instant::now())
                .as_secs_f64();
            let fit = (budget / t.max(1e-9)) as u32;
            if fit == 0 {
                return Ok((state, Ending::TimeLimit));
            }
            passes = passes.min(fit);
        }
        let range = state.done..state.done + passes;
        let t = Instant::now();
        let s = step(range.clone(), pixels.as_deref())?;
        let seconds = t.elapsed().as_secs_f64();
        per_pixel_pass = Some(seconds / passes as f64 / share);
        state.add(&s.rendered, s.aovs.as_ref(), range.end);
        state.seconds += seconds;
        if let Some(every) = schedule.checkpoint_every {
            if last_checkpoint.elapsed() >= every && state.done < end {
                checkpoint(&state)?;
                last_checkpoint = Instant::now();
            }
        }
    }
    Ok((state, Ending::Finished))
}

/// The pixels that render the next step (None: all of them) and the most passes it may take
/// before adaptive sampling decides again; None when every pixel has stopped.
fn pixels_going_on(schedule: &Schedule, state: &State) -> Option<(Option<Vec<u32>>, u32)> {
    let (Some(a), Some(sums)) = (&schedule.adaptive, &state.adaptive) else {
        return Some((None, u32::MAX));
    };
    let start = schedule.samples.start;
    let passes = state.done - start;
    let pixels = sums.active_pixels(a, &state.sums, start, passes);
    (!pixels.is_empty()).then(|| (Some(pixels), a.next_check(passes) - passes))
}
