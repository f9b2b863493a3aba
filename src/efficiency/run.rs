//! The bench itself: per scene, its reference, then each configuration's progressive render
//! (a chain of `Renderer::render_steps` calls at doubling spp, each resuming the last one's
//! sums, so the samples are those of one render), alternated with the peer's runs on the same
//! cores.

use super::config::{
    apply_sampler, backend_name, integrator_name, Configuration, ADAPTIVE, ADAPTIVE_THRESHOLDS,
};
use super::curve::{rel_mse, Point, THRESHOLDS};
use super::peer::{self, PeerPlan};
use super::reference::{self, Reference};
use super::report::{Curve, Host, Report, SceneReport, METHOD, SCHEMA};
use super::scenes::{self, BenchScene};
use crate::api::{Progress, RenderSettings, Renderer, Steps};
use crate::integrator::{Integrator, MaxDepth};
use crate::render::Backend;
use crate::scene::Scene;
use crate::Result;
use std::path::{Path, PathBuf};

/// The most samples per pixel a curve goes to.
const MAX_SPP: u32 = 1 << 16;

/// What the bench runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The repository (the scenes, the peer's script).
    pub root: PathBuf,
    /// Where references and generated scenes are cached.
    pub cache: PathBuf,
    /// The scenes.
    pub scenes: Vec<BenchScene>,
    /// Image width and height.
    pub size: u32,
    /// The longest path.
    pub max_depth: MaxDepth,
    /// The seed of our renders.
    pub seed: u32,
    /// Our estimators.
    pub integrators: Vec<Integrator>,
    /// Our backends (`Cpu`, `Vulkan`).
    pub backends: Vec<Backend>,
    /// Our samplers (`config::apply_sampler` says which this build has), and
    /// `config::ADAPTIVE` for adaptive sampling's curve.
    pub samplers: Vec<String>,
    /// The longest timed render of a curve: the next checkpoint is not rendered where it is
    /// predicted to end later.
    pub budget: f64,
    /// Time the peer (Mitsuba 3) where it runs.
    pub peer: bool,
    /// The peer's samplers.
    pub peer_samplers: Vec<String>,
    /// The Vulkan device (an index or a name substring).
    pub device: Option<String>,
}

/// Runs every scene of `o`; `log` hears progress and skips as they happen.
pub fn run(o: &Options, log: &dyn Fn(&str)) -> Report {
    let host = Host::here();
    log(&format!(
        "host: {} ({} cores), SIMD {}",
        host.cpu, host.cores, host.simd
    ));
    log(METHOD);
    let peer = if o.peer {
        peer::available()
    } else {
        Err("not asked for".into())
    };
    if let Err(e) = &peer {
        log(&format!("peer (Mitsuba 3): skipped ({e})"));
    }
    let scenes = o
        .scenes
        .iter()
        .map(|s| run_scene(o, s, peer.is_ok(), log))
        .collect();
    Report {
        schema: SCHEMA,
        host,
        budget: o.budget,
        seed: o.seed,
        method: METHOD,
        scenes,
    }
}

/// One scene: its reference, then every configuration, ours and the peer's alternated.
fn run_scene(o: &Options, s: &BenchScene, peer_ok: bool, log: &dyn Fn(&str)) -> SceneReport {
    let mut report = SceneReport {
        name: s.name.clone(),
        size: o.size,
        max_depth: o.max_depth.signed(),
        reference: None,
        skipped: None,
        peer: None,
        curves: vec![],
    };
    let prepared = scenes::load(s, &o.root, o.size).and_then(|scene| {
        let r = reference::obtain(s, &scene, o.size, o.max_depth, &o.cache, log)?;
        Ok((scene, r))
    });
    let (scene, reference) = match prepared {
        Ok(x) => x,
        Err(e) => {
            log(&format!("{}: skipped ({e})", s.name));
            report.skipped = Some(e.to_string());
            return report;
        }
    };
    log(&format!(
        "{}: reference {}, relMSE floor {:.2e}",
        s.name, reference.source, reference.floor
    ));
    report.reference = Some(reference.clone());
    let mut renderers: Vec<(Backend, std::result::Result<Renderer, String>)> = o
        .backends
        .iter()
        .map(|&b| {
            let r = Renderer::on_device(&scene, b, o.device.as_deref()).map_err(|e| e.to_string());
            (b, r)
        })
        .collect();
    report.peer = match (peer_ok, scenes::peer_refusal(&scene)) {
        (false, _) => Some("skipped (not asked for, or Mitsuba does not import)".into()),
        (true, Some(why)) => Some(format!("not comparable ({why})")),
        (true, None) => None,
    };
    for &integrator in &o.integrators {
        for (backend, renderer) in &mut renderers {
            let curves = our_curves(o, integrator, *backend, renderer, &reference, log);
            report.curves.extend(curves);
        }
        let peer_integrator = match integrator {
            Integrator::Path => "path",
            Integrator::Light => "ptracer",
            // Mitsuba 3 has neither bdpt nor vertex merging.
            Integrator::Bdpt | Integrator::Vcm | Integrator::Bpm | Integrator::Ppm => continue,
        };
        if report.peer.is_none() {
            let curves = peer_curves(o, s, peer_integrator, &reference, log);
            match curves {
                Ok(c) => report.curves.extend(c),
                Err(why) => {
                    log(&format!("  mitsuba {peer_integrator}: {why}"));
                    report.peer = Some(why);
                }
            }
        }
    }
    report
}

/// Our curves of one estimator on one backend, a sampler each, after one warm-up render.
fn our_curves(
    o: &Options,
    integrator: Integrator,
    backend: Backend,
    renderer: &mut std::result::Result<Renderer, String>,
    reference: &Reference,
    log: &dyn Fn(&str),
) -> Vec<Curve> {
    let (i, b) = (integrator_name(integrator), backend_name(backend));
    let base = RenderSettings::new(o.size, o.size)
        .integrator(integrator)
        .max_depth(o.max_depth)
        .seed(o.seed);
    let renderer = match renderer {
        Ok(r) => r,
        Err(e) => {
            let why = format!("{b}: {e}");
            return o
                .samplers
                .iter()
                .map(|s| Curve::skipped(["pathwave", i, b, s], why.clone()))
                .collect();
        }
    };
    // The warm-up: lavapipe compiles each pipeline at its first dispatch.
    let warm = renderer.render(&base.clone().spp(1).seed(o.seed ^ 0x5a5a_5a5a));
    let mut out = Vec::new();
    for sampler in &o.samplers {
        let id = ["pathwave", i, b, sampler.as_str()];
        let c = Configuration {
            integrator,
            backend,
            sampler: sampler.clone(),
        };
        let curve = match (&warm, apply_sampler(base.clone(), sampler)) {
            (Err(e), _) => Err(format!("the warm-up render failed: {e}")),
            (_, Err(e)) => Err(e),
            (Ok(_), Ok(settings)) if sampler == ADAPTIVE => {
                adaptive(renderer, &settings, reference, o.budget).map_err(|e| e.to_string())
            }
            (Ok(_), Ok(settings)) => {
                progressive(renderer, &settings, reference, o.budget).map_err(|e| e.to_string())
            }
        };
        match curve {
            Ok(points) => {
                log(&format!("  {}: {}", c.label(), summary(&points)));
                out.push(Curve::new(id, points, reference));
            }
            Err(why) => {
                log(&format!("  {}: skipped ({why})", c.label()));
                out.push(Curve::skipped(id, why));
            }
        }
    }
    out
}

/// "8 checkpoints to 128 spp, 7.61 s, relMSE 1.2e-3".
fn summary(points: &[Point]) -> String {
    match points.last() {
        Some(p) => format!(
            "{} checkpoints to {} spp, {:.2} s, relMSE {:.2e}",
            points.len(),
            p.spp,
            p.seconds,
            p.rel_mse
        ),
        None => "no checkpoint".into(),
    }
}

/// One progressive render of `settings` at 1, 2, 4, ... spp, each step resuming the last one's
/// sums; stops before a step predicted to end past `budget` seconds of rendering, or once the
/// error is half the smallest threshold.
pub fn progressive(
    renderer: &mut Renderer,
    settings: &RenderSettings,
    reference: &Reference,
    budget: f64,
) -> Result<Vec<Point>> {
    let (mut points, mut spp, mut resume) = (Vec::new(), 1u32, None::<Progress>);
    loop {
        let s = settings.clone().samples(0..spp);
        let steps = Steps {
            resume: resume.take(),
            ..Default::default()
        };
        let r = renderer.render_steps(&s, steps, &|_| {}, &mut |_| Ok(()))?;
        let e = rel_mse(&r.film, &reference.film)?;
        points.push(Point {
            spp,
            seconds: r.seconds,
            rel_mse: e,
        });
        let done = e < 0.5 * THRESHOLDS[THRESHOLDS.len() - 1] || spp >= MAX_SPP;
        // The next step renders as many samples as all before it.
        if done || 2.0 * r.seconds > budget {
            return Ok(points);
        }
        resume = Some(Progress {
            sums: r.sums,
            aovs: None,
            adaptive: r.adaptive,
            done: r.sample_range.end,
            rays: r.rays,
            samples: r.samples,
            invalid_samples: r.invalid_samples,
            saturated: r.saturated,
            strategies: r.strategies,
            seconds: r.seconds,
        });
        spp *= 2;
    }
}

/// Adaptive renders of `settings` at each of `ADAPTIVE_THRESHOLDS`, from coarse to fine, each
/// a render of its own (a stopped pixel never starts again, so a finer threshold cannot resume
/// a coarser one); a point's spp is the mean over the pixels. Stops before a render predicted
/// to end past `budget` seconds, or once the error is half the smallest threshold.
pub fn adaptive(
    renderer: &mut Renderer,
    settings: &RenderSettings,
    reference: &Reference,
    budget: f64,
) -> Result<Vec<Point>> {
    let mut points = Vec::new();
    for t in ADAPTIVE_THRESHOLDS {
        let r = renderer.render(&settings.clone().adaptive(t))?;
        let e = rel_mse(&r.film, &reference.film)?;
        let counts = r.adaptive.as_ref().map_or(&[][..], |a| &a.counts[..]);
        let total: u64 = counts.iter().map(|&n| n as u64).sum();
        points.push(Point {
            spp: (total as f64 / counts.len().max(1) as f64).round() as u32,
            seconds: r.seconds,
            rel_mse: e,
        });
        // The next threshold's render takes about √2 times as long.
        if e < 0.5 * THRESHOLDS[THRESHOLDS.len() - 1] || 1.5 * r.seconds > budget {
            break;
        }
    }
    Ok(points)
}

/// The peer's curves of one integrator on scene `s`, or why it cannot render it.
fn peer_curves(
    o: &Options,
    s: &BenchScene,
    integrator: &str,
    reference: &Reference,
    log: &dyn Fn(&str),
) -> std::result::Result<Vec<Curve>, String> {
    let out = o.cache.join(format!("peer_{}_{integrator}", s.name));
    let plan = PeerPlan {
        root: &o.root,
        scene: &s.path,
        integrator,
        samplers: &o.peer_samplers,
        size: o.size,
        max_depth: o.max_depth.signed(),
        budget: o.budget,
        out: &out,
    };
    let curves = peer::run(&plan, &reference.film)?;
    let mut out = Vec::new();
    for c in curves {
        let id = ["mitsuba", integrator, "llvm_ad_rgb", c.sampler.as_str()];
        match c.error {
            Some(e) if c.points.is_empty() => {
                log(&format!(
                    "  mitsuba {integrator} {}: skipped ({e})",
                    c.sampler
                ));
                out.push(Curve::skipped(id, e));
            }
            _ => {
                log(&format!(
                    "  mitsuba {integrator} {}: {}",
                    c.sampler,
                    summary(&c.points)
                ));
                out.push(Curve::new(id, c.points, reference));
            }
        }
    }
    Ok(out)
}

/// The scene of `path`, loaded by the caller (its lights applied), as a bench scene with our
/// reference of `reference_integrator` at `reference_spp`.
pub fn custom_scene(
    path: &Path,
    scene: Scene,
    reference_integrator: Integrator,
    reference_spp: u32,
) -> BenchScene {
    BenchScene {
        name: path
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned()),
        path: path.to_path_buf(),
        environment: None,
        loaded: Some(scene),
        reference: scenes::ReferencePlan::Ours {
            integrator: reference_integrator,
            spp: reference_spp,
        },
        missing: None,
    }
}
