//! `pathwave bench`: timed renders per configuration, as a table and as JSON.

use super::efficiency::{EfficiencyArgs, ALL};
use super::options::RenderOptions;
use super::print_warnings;
use anyhow::{bail, Result};
use pathwave::api::{BenchReport, BenchSweep};
use pathwave::film::write_atomically;
use std::path::PathBuf;

/// `command` (the whole command line) with bench's scene optional under --efficiency: left
/// out, it means all the default scenes.
pub fn scene_optional_for_efficiency(command: clap::Command) -> clap::Command {
    command.mut_subcommand("bench", |bench| {
        bench.mut_arg("scene", |a| {
            a.required(false).default_value_if(
                "efficiency",
                clap::builder::ArgPredicate::Equals("true".into()),
                Some(ALL),
            )
        })
    })
}

#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(flatten)]
    render: RenderOptions,
    #[command(flatten)]
    efficiency: EfficiencyArgs,
    /// Paths in flight to sweep, comma-separated (GPU; default: the device's choice).
    #[arg(long, value_delimiter = ',')]
    wavefront_size: Vec<u32>,
    /// Threads per workgroup to sweep, comma-separated (GPU; default 64).
    #[arg(long, value_delimiter = ',')]
    workgroup_size: Vec<u32>,
    /// Timed renders per configuration (after one warm-up).
    #[arg(long, default_value_t = 3)]
    repeat: u32,
    /// Write the report as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the stage times per configuration and the occupancy per bounce as a PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Runs the benchmark and reports it.
pub fn run(args: BenchArgs) -> Result<()> {
    if args.efficiency.efficiency {
        return super::efficiency::run(&args.efficiency, &args.render, args.json.as_deref());
    }
    if args.render.scene.as_os_str() == ALL && !args.render.scene.exists() {
        bail!("bench needs a scene (\"{ALL}\" means the default scenes with --efficiency only)");
    }
    if args.repeat == 0 {
        bail!("--repeat must be at least 1");
    }
    let o = &args.render;
    let (scene, _) = o.load()?;
    print_warnings(&scene.warnings);
    let mut renderer = o.renderer(scene, o.backend)?;
    let sweep = |v: &[u32]| -> Vec<Option<u32>> {
        if v.is_empty() {
            vec![None]
        } else {
            v.iter().map(|&x| Some(x)).collect()
        }
    };
    let plan = BenchSweep {
        repeat: args.repeat,
        wavefront_sizes: sweep(&args.wavefront_size),
        workgroup_sizes: sweep(&args.workgroup_size),
    };
    let report = renderer
        .bench(&o.settings(Default::default()), &plan)
        .map_err(super::exit_on_device_fault)?;
    print_report(&args, &report);
    if let Some(path) = &args.json {
        write_atomically(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if let Some(path) = &args.plot {
        pathwave::bench::plot(&report, path)?;
    }
    Ok(())
}

/// The table: a line per configuration, then its stages.
fn print_report(args: &BenchArgs, report: &BenchReport) {
    let o = &args.render;
    let traversal = match report.traversal {
        Some(pathwave::wavefront::Traversal::RayQuery) => ", ray queries",
        _ => "",
    };
    println!(
        "{} {:?} on {} ({:?}{}{traversal}), {}x{}, {} spp ({}), max depth {}, {} renders each",
        report.scene,
        report.integrator,
        report.device,
        report.backend,
        report
            .kernel
            .map(|k| format!(", {k:?}"))
            .unwrap_or_default(),
        o.width,
        o.height,
        o.spp,
        report.sampler.name(),
        o.max_depth.signed(),
        args.repeat
    );
    for c in &report.configurations {
        let s = &c.samples_per_second;
        print!(
            "  paths {:>8}  workgroup {:>4}:  {:.3} M samples/s (min {:.3}, max {:.3}), {:.2} M rays/s",
            c.paths_in_flight.map_or("-".into(), |p| p.to_string()),
            c.workgroup_size.map_or("-".into(), |p| p.to_string()),
            s.median * 1e-6,
            s.min * 1e-6,
            s.max * 1e-6,
            c.rays_per_second.median * 1e-6
        );
        if let Some(bytes) = c.path_state_bytes {
            print!(", path state {:.1} MiB", bytes as f64 / (1 << 20) as f64);
        }
        if let Some(groups) = c.claim_groups {
            print!(", queues claimed by {groups} workgroups");
        }
        println!();
        for st in &c.stages {
            println!(
                "      {:<15} {:>9.4} s {:>5.1}% {:>7} dispatches",
                st.name,
                st.seconds,
                100.0 * st.share,
                st.dispatches
            );
        }
        if !c.rays_per_bounce.is_empty() {
            println!("      paths alive per bounce: {:?}", c.rays_per_bounce);
        }
    }
}
