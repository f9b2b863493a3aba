//! What the error-per-second bench measured, as JSON (schema "pathwave-efficiency/1") and as
//! the tables it prints: per scene, each configuration's time to the thresholds, its
//! efficiency, and the best of ours against the best of the peer.

use super::curve::{efficiency, seconds_text, time_to, Point, TimeTo, THRESHOLDS};
use super::reference::Reference;
use serde::Serialize;

/// The `schema` of the JSON.
pub const SCHEMA: &str = "pathwave-efficiency/1";

/// How the times are read off the curves, as the output says it.
pub const METHOD: &str = "time to a relMSE threshold: log-log interpolation between the two \
    checkpoints (doubling spp) that bracket its first crossing; \"> T s\": still above it at the \
    last checkpoint, T s (never extrapolated); \"<= T s\": below it at the first checkpoint";

/// The machine.
#[derive(Clone, Debug, Serialize)]
pub struct Host {
    /// The CPU's model name (/proc/cpuinfo).
    pub cpu: String,
    /// The widest SIMD it has of "avx512f", "avx2" and "sse".
    pub simd: String,
    /// Cores this process may use.
    pub cores: usize,
}

impl Host {
    /// This machine, from /proc/cpuinfo where it exists.
    pub fn here() -> Host {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        Host::from_cpuinfo(&info)
    }

    /// The host that /proc/cpuinfo's text `info` describes.
    pub fn from_cpuinfo(info: &str) -> Host {
        let cpu = info
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split_once(':'))
            .map_or("unknown".into(), |(_, v)| v.trim().to_string());
        let flags: Vec<&str> = info
            .lines()
            .find(|l| l.starts_with("flags"))
            .and_then(|l| l.split_once(':'))
            .map_or(vec![], |(_, v)| v.split_whitespace().collect());
        let simd = if flags.contains(&"avx512f") {
            "avx512f"
        } else if flags.contains(&"avx2") {
            "avx2"
        } else {
            "sse"
        };
        Host {
            cpu,
            simd: simd.into(),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// The time to one threshold.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ThresholdTime {
    /// The relMSE threshold.
    pub threshold: f64,
    /// The time to it.
    pub time: TimeTo,
    /// The reference's floor is over a tenth of the threshold: the time is biased long.
    pub near_floor: bool,
}

/// One configuration's curve.
#[derive(Clone, Debug, Serialize)]
pub struct Curve {
    /// "pathwave" or "mitsuba".
    pub renderer: String,
    /// pathwave: "path", "light", "bdpt"; mitsuba: "path", "ptracer".
    pub integrator: String,
    /// pathwave: "cpu" or "vulkan"; mitsuba: its variant.
    pub backend: String,
    /// The sampler.
    pub sampler: String,
    /// The checkpoints.
    pub points: Vec<Point>,
    /// The time to each of `THRESHOLDS`.
    pub time_to: Vec<ThresholdTime>,
    /// 1 / (relMSE × seconds) at the last checkpoint.
    pub efficiency: Option<f64>,
    /// Why it has no points, where it has none.
    pub skipped: Option<String>,
}

impl Curve {
    /// A curve of `points` measured against `reference`, with its times and efficiency.
    pub fn new(id: [&str; 4], points: Vec<Point>, reference: &Reference) -> Curve {
        let time_to = THRESHOLDS
            .iter()
            .map(|&threshold| ThresholdTime {
                threshold,
                time: time_to(&points, threshold),
                near_floor: reference.too_noisy_for(threshold),
            })
            .collect();
        Curve {
            renderer: id[0].into(),
            integrator: id[1].into(),
            backend: id[2].into(),
            sampler: id[3].into(),
            efficiency: efficiency(&points),
            points,
            time_to,
            skipped: None,
        }
    }

    /// A configuration that did not run, and why.
    pub fn skipped(id: [&str; 4], why: String) -> Curve {
        Curve {
            renderer: id[0].into(),
            integrator: id[1].into(),
            backend: id[2].into(),
            sampler: id[3].into(),
            points: vec![],
            time_to: vec![],
            efficiency: None,
            skipped: Some(why),
        }
    }

    /// "pathwave bdpt vulkan independent", "mitsuba path llvm_ad_rgb stratified".
    pub fn label(&self) -> String {
        format!(
            "{} {} {} {}",
            self.renderer, self.integrator, self.backend, self.sampler
        )
    }

    /// Whether it is the peer's.
    pub fn is_peer(&self) -> bool {
        self.renderer != "pathwave"
    }
}

/// One scene's figures.
#[derive(Clone, Debug, Serialize)]
pub struct SceneReport {
    /// The scene's name.
    pub name: String,
    /// Image width and height.
    pub size: u32,
    /// Path segments from the camera (-1: unbounded).
    pub max_depth: i64,
    /// Its reference (None where the scene was skipped).
    pub reference: Option<Reference>,
    /// Why the scene was skipped, where it was.
    pub skipped: Option<String>,
    /// What became of the peer, where it did not run ("not comparable (reason)").
    pub peer: Option<String>,
    /// Every configuration's curve, in the order they ran.
    pub curves: Vec<Curve>,
}

/// Everything the bench measured.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Always `SCHEMA`.
    pub schema: &'static str,
    /// The machine.
    pub host: Host,
    /// The longest timed render of a curve, seconds.
    pub budget: f64,
    /// The seed of our renders.
    pub seed: u32,
    /// How the times are read off the curves (`METHOD`).
    pub method: &'static str,
    /// One entry per scene.
    pub scenes: Vec<SceneReport>,
}

/// A time as an interval [lo, hi]: exact, a lower bound or an upper bound.
fn interval(t: TimeTo) -> (f64, f64) {
    match t {
        TimeTo::Reached(t) => (t, t),
        TimeTo::AtFirst(t) => (0.0, t),
        TimeTo::NotReached(t) => (t, f64::INFINITY),
        TimeTo::Unknown => (0.0, f64::INFINITY),
    }
}

/// The curve of `curves` that reaches `threshold` soonest (by its upper bound, then its lower).
fn best(curves: &[&Curve], threshold: f64) -> Option<(String, TimeTo)> {
    curves
        .iter()
        .filter_map(|c| {
            let t = c.time_to.iter().find(|t| t.threshold == threshold)?.time;
            (!c.points.is_empty()).then(|| (c.label(), t))
        })
        .min_by(|a, b| {
            let (x, y) = (interval(a.1), interval(b.1));
            x.1.total_cmp(&y.1).then(x.0.total_cmp(&y.0))
        })
}

/// The ratio peer / ours of two times as text: "= 1.23", "> 1.2", "< 0.8", "between a and
/// b" or "unknown"; above 1 ours is faster.
pub fn ratio_text(ours: TimeTo, peer: TimeTo) -> String {
    let (o, p) = (interval(ours), interval(peer));
    let (lo, hi) = (p.0 / o.1, if o.0 > 0.0 { p.1 / o.0 } else { f64::INFINITY });
    match (lo > 0.0 && lo.is_finite(), hi.is_finite()) {
        (true, true) if (hi - lo).abs() <= 1e-12 * hi => format!("= {lo:.2}"),
        (true, true) => format!("between {lo:.2} and {hi:.2}"),
        (true, false) => format!("> {lo:.2}"),
        (false, true) => format!("< {hi:.2}"),
        (false, false) => "unknown".into(),
    }
}

/// The line comparing the best of ours with the best of the peer at relMSE 0.01.
pub fn best_line(scene: &SceneReport, host: &Host) -> String {
    let (ours, peer): (Vec<&Curve>, Vec<&Curve>) = scene.curves.iter().partition(|c| !c.is_peer());
    let threshold = 0.01;
    let (Some(o), Some(p)) = (best(&ours, threshold), best(&peer, threshold)) else {
        return format!(
            "best at relMSE {threshold}: no comparison ({})",
            scene.peer.as_deref().unwrap_or("a side has no curve")
        );
    };
    format!(
        "best at relMSE {threshold}: ours {} ({}), peer {} ({}): peer / ours {} (above 1: ours \
         is faster; host {}, {})",
        o.1.text(),
        o.0,
        p.1.text(),
        p.0,
        ratio_text(o.1, p.1),
        host.simd,
        host.cpu
    )
}

/// The scene's table, as printed.
pub fn table(scene: &SceneReport, host: &Host) -> String {
    let mut out = format!(
        "== {} ({}x{}, max depth {}) ==\n",
        scene.name, scene.size, scene.size, scene.max_depth
    );
    if let Some(why) = &scene.skipped {
        return out + &format!("skipped: {why}\n");
    }
    if let Some(r) = &scene.reference {
        out += &format!(
            "reference: {} ({}); its relMSE floor {:.2e}\n",
            r.source,
            r.file.display(),
            r.floor
        );
    }
    out += &format!(
        "{:<44} {:>11} {:>11} {:>11} {:>10}  last checkpoint\n",
        "configuration", "to 0.05", "to 0.01", "to 0.002", "1/(e*t)"
    );
    for c in &scene.curves {
        out += &row(c);
    }
    if scene
        .curves
        .iter()
        .any(|c| c.time_to.iter().any(|t| t.near_floor))
    {
        out += "(* the threshold is under 10x the reference's floor: its time is biased long)\n";
    }
    if let Some(peer) = &scene.peer {
        out += &format!("peer: {peer}\n");
    }
    out + &best_line(scene, host) + "\n"
}

/// One configuration's line of the table.
fn row(c: &Curve) -> String {
    if let Some(why) = &c.skipped {
        return format!("{:<44} skipped: {why}\n", c.label());
    }
    let mut line = format!("{:<44}", c.label());
    for t in &c.time_to {
        let star = if t.near_floor { "*" } else { "" };
        line += &format!(" {:>11}", t.time.text() + star);
    }
    let eff = c.efficiency.map_or("-".into(), |e| format!("{e:.3e}"));
    line += &format!(" {eff:>10}");
    if let Some(p) = c.points.last() {
        line += &format!(
            "  {} spp, {} s, relMSE {:.2e}",
            p.spp,
            seconds_text(p.seconds),
            p.rel_mse
        );
    }
    line + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_simd_of_cpuinfo() {
        let info = "model name\t: AMD EPYC\nflags\t\t: fpu sse2 avx2 fma\n";
        let h = Host::from_cpuinfo(info);
        assert_eq!((h.cpu.as_str(), h.simd.as_str()), ("AMD EPYC", "avx2"));
        assert_eq!(Host::from_cpuinfo("flags : avx2 avx512f").simd, "avx512f");
        assert_eq!(Host::from_cpuinfo("").simd, "sse");
    }

    #[test]
    fn ratios_keep_their_bounds() {
        let (r, n, a) = (TimeTo::Reached, TimeTo::NotReached, TimeTo::AtFirst);
        assert_eq!(ratio_text(r(2.0), r(3.0)), "= 1.50");
        assert_eq!(ratio_text(r(2.0), n(3.0)), "> 1.50");
        assert_eq!(ratio_text(n(2.0), r(3.0)), "< 1.50");
        assert_eq!(ratio_text(n(2.0), n(3.0)), "unknown");
        assert_eq!(ratio_text(a(2.0), r(3.0)), "> 1.50");
    }
}
