//! A short fuzzing campaign (issue 18): seeded mutations of the bundled scenes' JSON and bytes,
//! each loaded and rendered at 8×8, 1 spp, on the CPU: a finite image or a clear error, within
//! a time bound, never a panic. `cargo run --release --example fuzz -- --minutes 10` runs a long
//! one; what it finds is minimised into tests/data/bad/, which the second test replays.

use pathwave::fuzz::{self, Case, Outcome, Rng};
use pathwave::render::Integrator;
use std::path::Path;
use std::time::{Duration, Instant};

const BOUND: Duration = Duration::from_secs(20);
const INTEGRATORS: [Integrator; 3] = [Integrator::Path, Integrator::Light, Integrator::Bdpt];

#[test]
fn a_short_fuzz_campaign_finds_nothing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let seeds = fuzz::bundled_seeds(root);
    assert!(seeds.len() >= 10, "only {} seeds", seeds.len());
    let cases: usize = std::env::var("PATHWAVE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let mut rng = Rng::new(0x0018_f022);
    let (mut rendered, mut refused, mut slowest) = (0, 0, Duration::ZERO);
    let mut findings = Vec::new();
    let start = Instant::now();
    for k in 0..cases {
        let seed = k % seeds.len();
        let case = Case {
            seed,
            mutations: fuzz::mutate(&mut rng, &seeds[seed]),
            integrator: INTEGRATORS[k % 3],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = fuzz::write_case(dir.path(), &seeds[seed], &case.mutations).unwrap();
        let (outcome, took) = fuzz::run_bounded(&path, case.integrator, BOUND);
        slowest = slowest.max(took);
        match outcome {
            Outcome::Rendered => rendered += 1,
            Outcome::Refused(m) => {
                refused += 1;
                if std::env::var("PATHWAVE_FUZZ_VERBOSE").is_ok() {
                    println!("refused: {m}");
                }
            }
            Outcome::Failed(why) => {
                let kept = fuzz::minimise(dir.path(), &seeds[seed], &case, BOUND);
                findings.push(format!(
                    "case {k} ({}, {:?}): {why}\n  mutations: {kept:?}",
                    seeds[seed].name, case.integrator
                ));
                if why.starts_with("took more") {
                    break; // a hung thread is still running
                }
            }
        }
    }
    println!(
        "{cases} cases over {} seeds in {:.1} s: {rendered} rendered, {refused} refused, {} findings; slowest case {:.2} s",
        seeds.len(),
        start.elapsed().as_secs_f64(),
        findings.len(),
        slowest.as_secs_f64()
    );
    assert!(findings.is_empty(), "findings:\n{}", findings.join("\n"));
    assert!(
        rendered > cases / 10 && refused > cases / 10,
        "the mutations are too mild or too wild"
    );
}

/// Every case a campaign found (tests/data/bad/*/case.gltf|glb) now gives a clear error or a
/// finite image.
#[test]
fn the_cases_fuzzing_found_stay_fixed() {
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad");
    let mut n = 0;
    for entry in std::fs::read_dir(&bad).into_iter().flatten().flatten() {
        for name in ["case.gltf", "case.glb"] {
            let path = entry.path().join(name);
            if !path.exists() {
                continue;
            }
            for integrator in INTEGRATORS {
                let (outcome, _) = fuzz::run_bounded(&path, integrator, BOUND);
                assert!(
                    !matches!(outcome, Outcome::Failed(_)),
                    "{}: {outcome:?}",
                    path.display()
                );
            }
            n += 1;
        }
    }
    println!("{n} cases from tests/data/bad replayed");
}
