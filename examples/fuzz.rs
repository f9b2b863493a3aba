//! A long fuzzing campaign over the bundled scenes (see src/fuzz.rs):
//!
//!   cargo run --release --example fuzz -- --minutes 10 [--seed N] [--out tests/data/bad]
//!
//! Each finding is minimised and written to OUT/fuzz-SEED-CASE/ (case.gltf or case.glb, its
//! files, and finding.txt), which `tests/fuzz.rs` replays. Exits 1 when it found anything.

use pathwave::fuzz::{self, Case, Outcome, Rng};
use pathwave::render::Integrator;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| -> Option<String> {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let minutes: f64 = value("--minutes")
        .and_then(|v| v.parse().ok())
        .unwrap_or(10.0);
    let seed: u64 = value("--seed")
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(1, |d| d.as_secs())
        });
    let out = PathBuf::from(value("--out").unwrap_or_else(|| "tests/data/bad".into()));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let seeds = fuzz::bundled_seeds(root);
    let bound = Duration::from_secs(20);
    let integrators = [Integrator::Path, Integrator::Light, Integrator::Bdpt];
    let mut rng = Rng::new(seed);
    let start = Instant::now();
    let (mut cases, mut rendered, mut refused, mut found) = (0u64, 0u64, 0u64, 0u64);
    eprintln!(
        "fuzzing {} seeds for {minutes} minutes, seed {seed}",
        seeds.len()
    );
    while start.elapsed().as_secs_f64() < minutes * 60.0 {
        let s = (rng.next_u64() % seeds.len() as u64) as usize;
        let case = Case {
            seed: s,
            mutations: fuzz::mutate(&mut rng, &seeds[s]),
            integrator: integrators[cases as usize % 3],
        };
        let dir = tempfile::tempdir().expect("a temporary folder");
        let path = fuzz::write_case(dir.path(), &seeds[s], &case.mutations).expect("write");
        cases += 1;
        match fuzz::run_bounded(&path, case.integrator, bound).0 {
            Outcome::Rendered => rendered += 1,
            Outcome::Refused(_) => refused += 1,
            Outcome::Failed(why) => {
                found += 1;
                let kept = fuzz::minimise(dir.path(), &seeds[s], &case, bound);
                let target = out.join(format!("fuzz-{seed}-{cases}"));
                std::fs::create_dir_all(&target).expect("the findings folder");
                fuzz::write_case(&target, &seeds[s], &kept).expect("write the finding");
                let text = format!(
                    "seed {}: {}, {:?}\n{why}\nmutations: {kept:#?}\n",
                    seeds[s].name, seed, case.integrator
                );
                std::fs::write(target.join("finding.txt"), text).expect("write the finding");
                eprintln!("finding {found}: {why} -> {}", target.display());
                if why.starts_with("took more") {
                    break;
                }
            }
        }
        if cases % 1000 == 0 {
            eprintln!(
                "{cases} cases, {:.0} s: {rendered} rendered, {refused} refused, {found} findings",
                start.elapsed().as_secs_f64()
            );
        }
    }
    println!(
        "{cases} cases in {:.1} minutes (seed {seed}): {rendered} rendered, {refused} refused, {found} findings",
        start.elapsed().as_secs_f64() / 60.0
    );
    if found > 0 {
        std::process::exit(1);
    }
}
