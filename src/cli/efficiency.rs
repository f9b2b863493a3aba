//! `pathwave bench --efficiency`: the error-per-second bench (`pathwave::efficiency`) on the
//! default scenes or on one scene given, printed as tables, with a JSON dump of every curve
//! and a log-log plot per scene.

use super::options::RenderOptions;
use anyhow::{bail, Context, Result};
use pathwave::efficiency::peer::SAMPLERS;
use pathwave::efficiency::run::{self, Options};
use pathwave::efficiency::{plot, report, scenes};
use pathwave::{Backend, Integrator};
use std::path::{Path, PathBuf};

/// The scene argument that means "the default scenes".
pub const ALL: &str = "all";

/// The options of `--efficiency`.
#[derive(clap::Args)]
pub struct EfficiencyArgs {
    /// Measure error per second instead: the time each configuration needs to reach relMSE
    /// 0.05, 0.01 and 0.002 against a converged reference, on the default scenes (SCENE
    /// `all` or none; run from the repository) or on the scene given.
    #[arg(long)]
    pub efficiency: bool,
    /// (--efficiency) Image width and height.
    #[arg(long, default_value_t = 128)]
    size: u32,
    /// (--efficiency) Our estimators, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "path,light,bdpt,vcm"
    )]
    integrators: Vec<Integrator>,
    /// (--efficiency) Our backends, comma-separated (cpu, vulkan).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "cpu,vulkan")]
    backends: Vec<Backend>,
    /// (--efficiency) Our samplers, comma-separated, and `adaptive` (adaptive sampling over
    /// sobol's numbers, a render per threshold); one this build lacks is skipped.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "independent,sobol,zsobol,adaptive"
    )]
    samplers: Vec<String>,
    /// (--efficiency) The longest timed render of a curve, in seconds: the next checkpoint
    /// is not rendered where it is predicted to end later.
    #[arg(long, default_value_t = 8.0)]
    budget: f64,
    /// (--efficiency) The peer's (Mitsuba 3's) samplers, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "independent,stratified,multijitter,ldsampler"
    )]
    peer_samplers: Vec<String>,
    /// (--efficiency) Do not time the peer.
    #[arg(long)]
    no_peer: bool,
    /// (--efficiency) Only these of the default scenes, comma-separated.
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// (--efficiency) The folder of the plots (SCENE.png) and, unless --json says otherwise,
    /// of efficiency.json.
    #[arg(long, default_value = "target/efficiency")]
    plots: PathBuf,
    /// (--efficiency) The folder references and generated scenes are cached in.
    #[arg(long, default_value = "target/efficiency")]
    cache: PathBuf,
    /// (--efficiency) The estimator of our reference of a scene given.
    #[arg(long, value_enum, default_value = "bdpt")]
    reference_integrator: Integrator,
    /// (--efficiency) Samples per pixel of our reference of a scene given (a multiple of 16).
    #[arg(long, default_value_t = 1024)]
    reference_spp: u32,
}

/// Refuses settings the bench cannot run, before any work.
fn check(a: &EfficiencyArgs) -> Result<()> {
    if !(a.budget.is_finite() && a.budget > 0.0) {
        bail!("--budget {} must be a positive number of seconds", a.budget);
    }
    if a.size == 0 || a.size > 4096 {
        bail!("--size {} must be 1 to 4096", a.size);
    }
    if a.reference_spp < 16 || !a.reference_spp.is_multiple_of(16) {
        bail!(
            "--reference-spp {} must be a multiple of 16",
            a.reference_spp
        );
    }
    if a.backends.contains(&Backend::Auto) {
        bail!("--backends takes cpu and vulkan, not auto");
    }
    if a.integrators.is_empty() || a.backends.is_empty() || a.samplers.is_empty() {
        bail!("--integrators, --backends and --samplers need at least one name each");
    }
    if let Some(s) = a
        .peer_samplers
        .iter()
        .find(|s| !SAMPLERS.contains(&s.as_str()))
    {
        bail!(
            "--peer-samplers: {s:?} is not one of {}",
            SAMPLERS.join(", ")
        );
    }
    Ok(())
}

/// The scenes to run: the default ones (those --scenes names), or the one given.
fn bench_scenes(
    a: &EfficiencyArgs,
    o: &RenderOptions,
    root: &Path,
) -> Result<Vec<scenes::BenchScene>> {
    if o.scene.as_os_str() != ALL {
        let (scene, _) = o.load()?;
        super::print_warnings(&scene.warnings);
        let s = run::custom_scene(&o.scene, scene, a.reference_integrator, a.reference_spp);
        return Ok(vec![s]);
    }
    if !root.join("scenes/cornell.gltf").is_file() {
        bail!("the default scenes are the repository's: run from its root (scenes/cornell.gltf is not here)");
    }
    let all = scenes::default_scenes(root, &a.cache);
    if let Some(bad) = a.scenes.iter().find(|n| !all.iter().any(|s| &s.name == *n)) {
        let names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
        bail!("--scenes: {bad:?} is not one of {}", names.join(", "));
    }
    Ok(all
        .into_iter()
        .filter(|s| a.scenes.is_empty() || a.scenes.contains(&s.name))
        .collect())
}

/// Runs the bench, prints its tables, writes its plots and its JSON (`json`, or
/// PLOTS/efficiency.json).
pub fn run(a: &EfficiencyArgs, o: &RenderOptions, json: Option<&Path>) -> Result<()> {
    check(a)?;
    if o.adaptive.is_some() {
        bail!(
            "--efficiency sweeps adaptive sampling's thresholds itself: name `adaptive` in \
             --samplers (it is there by default)"
        );
    }
    let root = std::env::current_dir().context("the current folder")?;
    let options = Options {
        scenes: bench_scenes(a, o, &root)?,
        root,
        cache: a.cache.clone(),
        size: a.size,
        max_depth: o.max_depth,
        seed: o.seed,
        integrators: a.integrators.clone(),
        backends: a.backends.clone(),
        samplers: a.samplers.clone(),
        budget: a.budget,
        peer: !a.no_peer,
        peer_samplers: a.peer_samplers.clone(),
        device: o.device.clone(),
    };
    std::fs::create_dir_all(&a.plots)
        .with_context(|| format!("cannot create {}", a.plots.display()))?;
    let r = run::run(&options, &|line| println!("{line}"));
    println!();
    for scene in &r.scenes {
        println!("{}", report::table(scene, &r.host));
        if scene.skipped.is_none() {
            let path = a.plots.join(format!("{}.png", scene.name));
            plot::write(scene, &path)?;
            println!("plot: {}", path.display());
        }
    }
    let json = json.map_or(a.plots.join("efficiency.json"), Path::to_path_buf);
    pathwave::film::write_atomically(&json, serde_json::to_string_pretty(&r)?.as_bytes())?;
    println!("curves: {}", json.display());
    Ok(())
}
