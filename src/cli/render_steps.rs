//! A render in steps of whole passes into a part (EXR) or a PNG: checkpoints, SIGINT and
//! SIGTERM, --resume and --time-limit.

use super::render::RenderArgs;
use super::report::{progress_bar, report, Timing};
use super::{exit_on_device_fault, has_extension, print_warnings};
use anyhow::{bail, Context, Result};
use pathwave::api::{Ending, Progress, Steps};
use pathwave::film::part::{self, Part, PartInfo, PartSettings, PartSums};
use pathwave::wavefront::Splat;
use pathwave::{Backend, Render, RenderSettings, Renderer, SamplerKind};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Renders `settings` in steps and writes `output` (an EXR as a part, with its sums).
pub fn run(
    args: &RenderArgs,
    mut renderer: Renderer,
    settings: &RenderSettings,
    output: &Path,
    timing: &Timing,
) -> Result<()> {
    let info = has_extension(output, "exr").then(|| part_info(args, &renderer, settings));
    let (previous_wall, resume) = resumed(args, info.as_ref())?;
    let (stop, signal) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicUsize::new(0)),
    );
    if args.checkpoint.is_some() {
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, stop.clone())
                .context("cannot handle SIGINT and SIGTERM")?;
            signal_hook::flag::register_usize(sig, signal.clone(), sig as usize)
                .context("cannot handle SIGINT and SIGTERM")?;
        }
    }
    let samples = settings.samples.clone();
    let pixels = settings.width as u64 * settings.height as u64;
    let limit = args.time_limit.map(|t| (timing.start, t));
    let bar = progress_bar(settings.sample_count() as u64 * pixels, limit);
    if let Some(p) = &resume {
        bar.set_position((p.done - samples.start) as u64 * pixels);
    }
    // The part of the samples done so far (the checkpoints, and the output).
    let info_of = |done: u32, invalid: u64, saturated: u64, info: &PartInfo| PartInfo {
        samples: [samples.start, done],
        wall_seconds: previous_wall + timing.start.elapsed().as_secs_f64(),
        invalid_samples: invalid,
        saturated,
        ..info.clone()
    };
    let mut save_checkpoint = |st: &Progress| -> pathwave::Result<()> {
        match (&args.checkpoint, &info) {
            (Some(path), Some(info)) => part::save(
                path,
                &info_of(st.done, st.invalid_samples, st.saturated, info),
                PartSums {
                    image: &st.sums,
                    aovs: st.aovs.as_ref(),
                    adaptive: st.adaptive.as_ref(),
                },
            ),
            _ => Ok(()),
        }
    };
    let cancel = || stop.load(Ordering::SeqCst);
    let steps = Steps {
        checkpoint_every: args
            .checkpoint
            .as_ref()
            .map(|_| Duration::from_secs_f64(args.checkpoint_every)),
        deadline: args
            .time_limit
            .map(|t| timing.start + Duration::from_secs_f64(t)),
        cancel: args
            .checkpoint
            .as_ref()
            .map(|_| &cancel as &(dyn Fn() -> bool + Sync)),
        resume,
    };
    let heard = renderer.scene().warnings.len();
    let render = renderer
        .render_steps(settings, steps, &|n| bar.inc(n), &mut save_checkpoint)
        .map_err(exit_on_device_fault)?;
    bar.finish_and_clear();
    tell_ending(
        args,
        &render,
        samples.end,
        signal.load(Ordering::SeqCst) as i32,
    );
    print_warnings(&render.warnings[heard..]);
    match &info {
        // A time-limited part keeps the range asked for: `--resume` continues it.
        Some(info) => {
            let r = &render;
            let whole = info_of(r.sample_range.end, r.invalid_samples, r.saturated, info);
            let sums = PartSums {
                image: &r.sums,
                aovs: r.aovs.as_ref(),
                adaptive: r.adaptive.as_ref(),
            };
            part::save(output, &whole, sums)?
        }
        None => render.film.save_with(output, args.exposure, args.tonemap)?,
    }
    if let Some(path) = &args.checkpoint {
        if path.exists() {
            std::fs::remove_file(path)
                .with_context(|| format!("{}: cannot remove the checkpoint", path.display()))?;
        }
    }
    report(args, &renderer, timing, output, &render, settings)
}

/// The description of the part the render makes (its samples and figures filled in as it goes).
fn part_info(args: &RenderArgs, renderer: &Renderer, settings: &RenderSettings) -> PartInfo {
    let o = &args.render;
    let samples = [settings.samples.start, settings.samples.end];
    let vulkan = renderer.backend() == Backend::Vulkan;
    PartInfo {
        format: part::FORMAT.into(),
        pathwave_version: env!("CARGO_PKG_VERSION").into(),
        build: part::BUILD_ID.into(),
        scene_file: o.scene.display().to_string(),
        scene_hash: renderer.scene().fingerprint(),
        settings: PartSettings {
            integrator: o.integrator,
            max_depth: o.max_depth.signed(),
            seed: o.seed,
            sampler: settings.sampler,
            sampler_budget: match settings.sampler {
                // The power of two the layout rounds to: budgets 5 to 8 lay samples out alike.
                SamplerKind::ZSobol => settings.resolved_sampler_budget().next_power_of_two(),
                _ => 0,
            },
            width: o.width,
            height: o.height,
            exact: !(args.splat == Splat::Float && vulkan),
            aovs: {
                let mut aovs = args.aov.clone();
                aovs.sort();
                aovs.dedup();
                aovs
            },
            adaptive: settings.resolved_adaptive(),
            merging: o.integrator.merges().then_some(settings.merging),
        },
        samples,
        requested: samples,
        backends: vec![match renderer.device_name() {
            Some(name) => format!("vulkan: {name}"),
            None => "cpu".to_string(),
        }],
        wall_seconds: 0.0,
        invalid_samples: 0,
        saturated: 0,
    }
}

/// The checkpoint --resume names, checked against the render's part: its earlier wall time
/// and its progress.
fn resumed(args: &RenderArgs, info: Option<&PartInfo>) -> Result<(f64, Option<Progress>)> {
    let Some(path) = &args.resume else {
        return Ok((0.0, None));
    };
    let p = Part::load(path)?;
    let Some(info) = info else {
        bail!("--resume needs an .exr output (the checkpoint's sums go on in it)");
    };
    part::check_resumable(path, &p.info, info)?;
    eprintln!(
        "resuming from {}: samples {}..{} done of {}..{}",
        path.display(),
        p.info.samples[0],
        p.info.samples[1],
        p.info.requested[0],
        p.info.requested[1]
    );
    let mut progress = Progress::empty(p.sums.width, p.sums.height, false, p.info.samples[1]);
    progress.sums = p.sums;
    progress.aovs = p.aovs;
    progress.adaptive = p.adaptive;
    progress.invalid_samples = p.info.invalid_samples;
    progress.saturated = p.info.saturated;
    Ok((p.info.wall_seconds, Some(progress)))
}

/// Says how a render that stopped early can go on; an interrupted one exits here.
fn tell_ending(args: &RenderArgs, render: &Render, requested_end: u32, signal: i32) {
    let done = &render.sample_range;
    match render.ending {
        Ending::Interrupted => {
            let checkpoint = args.checkpoint.as_deref().unwrap_or(Path::new(""));
            eprintln!(
                "interrupted: samples {}..{} saved to {}; continue with --resume {}",
                done.start,
                done.end,
                checkpoint.display(),
                checkpoint.display()
            );
            std::process::exit(128 + signal);
        }
        Ending::TimeLimit => eprintln!(
            "time limit: rendered samples {}..{} of {}..{} (a part: merge it with a render of \
             {}..{}, or continue it with --resume)",
            done.start, done.end, done.start, requested_end, done.end, requested_end
        ),
        Ending::Finished => {}
    }
}
