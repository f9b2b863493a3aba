//! Error per second (`cargo bench --bench efficiency`; issue 36): the time each of our
//! configurations ({path, light, bdpt, vcm} × {cpu, vulkan} × {independent, sobol, zsobol}) and the
//! peer's (Mitsuba 3 `llvm_ad_rgb` `path` and `ptracer` with four samplers, where its Python
//! package imports) needs to reach relMSE 0.05, 0.01 and 0.002 against each scene's converged
//! reference, at 128×128, max depth 8, with a budget of 8 s of rendering per curve. The same
//! as `pathwave bench --efficiency` with its defaults (`pathwave::efficiency`); the tables
//! go to stdout, the plots and the JSON to target/efficiency/. An argument that is a number
//! sets the budget in seconds.

use pathwave::efficiency::{peer, plot, report, run, scenes};
use pathwave::{Backend, Integrator, MaxDepth};
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf();
    let cache = root.join("target/efficiency");
    let budget = std::env::args()
        .skip(1)
        .find_map(|a| a.parse::<f64>().ok())
        .filter(|b| b.is_finite() && *b > 0.0)
        .unwrap_or(8.0);
    let options = run::Options {
        scenes: scenes::default_scenes(&root, &cache),
        root,
        cache: cache.clone(),
        size: 128,
        max_depth: MaxDepth::Bounded(8),
        seed: 0,
        integrators: vec![
            Integrator::Path,
            Integrator::Light,
            Integrator::Bdpt,
            Integrator::Vcm,
        ],
        backends: vec![Backend::Cpu, Backend::Vulkan],
        samplers: ["independent", "sobol", "zsobol", "adaptive"]
            .map(String::from)
            .to_vec(),
        budget,
        peer: true,
        peer_samplers: peer::SAMPLERS.iter().map(|s| s.to_string()).collect(),
        device: None,
    };
    std::fs::create_dir_all(&cache).expect("target/efficiency");
    let r = run::run(&options, &|line| println!("{line}"));
    println!();
    for scene in &r.scenes {
        println!("{}", report::table(scene, &r.host));
        if scene.skipped.is_none() {
            let path = cache.join(format!("{}.png", scene.name));
            match plot::write(scene, &path) {
                Ok(()) => println!("plot: {}", path.display()),
                Err(e) => println!("plot: failed ({e})"),
            }
        }
    }
    let json = cache.join("efficiency.json");
    let text = serde_json::to_string_pretty(&r).expect("json");
    std::fs::write(&json, text).expect("efficiency.json");
    println!("curves: {}", json.display());
}
