//! An explanation in words: the vertices, then each path with its segments, f's and p's factors
//! one a line, f / p, the MIS weights and the contribution.

use super::{Explanation, Factor, PathTerm, Segment, TopPath, Vertex};
use std::io::Write;

fn v3(v: [f32; 3]) -> String {
    if v[0] == v[1] && v[1] == v[2] {
        return g(v[0]);
    }
    format!("({}, {}, {})", g(v[0]), g(v[1]), g(v[2]))
}

/// A number in 5 significant digits.
fn g(x: f32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (4 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
    if x.abs() >= 1e-3 && x.abs() < 1e6 {
        format!("{x:.digits$}")
    } else {
        format!("{x:.4e}")
    }
}

/// Writes `e` in words to `out`.
pub fn write_text(e: &Explanation, out: &mut impl Write) -> std::io::Result<()> {
    let start = match e.film_position {
        Some(f) => format!(
            "the camera ray through film position ({}, {})",
            g(f[0]),
            g(f[1])
        ),
        None => "the light path of this pixel's sample, whose camera connections splat where \
                 they project (the film divides each splat by the sample count)"
            .to_string(),
    };
    writeln!(
        out,
        "sample {} of {} in pixel ({}, {}): {}, seed {}, max depth {}; {start}",
        e.sample,
        e.spp,
        e.pixel[0],
        e.pixel[1],
        estimator(e.integrator),
        e.seed,
        e.max_depth,
    )?;
    if let Some(m) = e.merging {
        writeln!(
            out,
            "merging: radius r = {} and N_L = {} light paths in this iteration",
            g(m.radius),
            m.light_paths
        )?;
    }
    writeln!(out, "\nvertices")?;
    for v in &e.vertices {
        write_vertex(v, out)?;
    }
    for (i, p) in e.paths.iter().enumerate() {
        write_path(i + 1, p, out)?;
    }
    if e.paths.is_empty() {
        writeln!(
            out,
            "\nno path of the sample connects a light to the camera: it adds 0"
        )?;
    }
    let what = match (e.film_position, e.integrator) {
        (None, _) => "the sum of the light path's splats, wherever they land",
        (Some(_), "path") => {
            "the sample's value in the pixel (the sum of its paths' contributions)"
        }
        (Some(_), _) => {
            "the sample's value in the pixel: the sum of its paths with t ≥ 2 (those with t = 1 \
             splat where they project, and other pixels' splat here)"
        }
    };
    writeln!(out, "\n{what}: {}", v3(e.contribution))
}

fn write_vertex(v: &Vertex, out: &mut impl Write) -> std::io::Result<()> {
    let at = if v.kind == "environment" {
        "towards"
    } else {
        "at"
    };
    write!(out, "  {:<4}{:<12}{at} {}", v.name, v.kind, v3(v.position))?;
    if let Some(n) = v.geometric_normal {
        write!(out, ", n_g {}", v3(n))?;
    }
    if let Some(n) = v.shading_normal {
        write!(out, ", n_s {}", v3(n))?;
    }
    if let Some(m) = &v.material {
        write!(out, ", material {m:?}")?;
    }
    if let Some(l) = v.lobe {
        write!(out, ", left by {l}")?;
    }
    writeln!(out)
}

fn write_segment(s: &Segment, out: &mut impl Write) -> std::io::Result<()> {
    let distance = s.distance.map_or("infinite".to_string(), g);
    if s.measure == "merge" {
        return writeln!(
            out,
            "    {} merged into {} (d {}, within the radius): no density of its own, the kernel \
             1 / (π r² N_L) stands for it",
            s.from, s.to, distance
        );
    }
    if s.measure == "connection" {
        let how = match s.to.as_str() {
            "x0" => "→ x0, connected to the pinhole".to_string(),
            to => format!("↔ {to}, joined by a shadow ray"),
        };
        return writeln!(
            out,
            "    {} {} (no density): G = {} · {} / d² (d {}) = {}",
            s.from,
            how,
            g(s.cos_from),
            g(s.cos_to),
            distance,
            g(s.g)
        );
    }
    let density = match s.delta {
        true => format!("a δ lobe, chosen with probability {}", g(s.pdf_solid_angle)),
        false => format!("p_ω {} per sr", g(s.pdf_solid_angle)),
    };
    writeln!(
        out,
        "    {} → {} by {}: {density}, p⊥ {} (÷ cos {} at {}); G = {} · {} / d² (d {}) = {}; \
         {} {}",
        s.from,
        s.to,
        s.sampled_by,
        g(s.pdf_projected),
        g(s.cos_from),
        s.from,
        g(s.cos_from),
        g(s.cos_to),
        distance,
        g(s.g),
        match s.measure {
            "area" => "p_A = p⊥ · G =",
            "solid angle" => "at infinity, in solid angle: p_ω =",
            _ => "a discrete choice: p =",
        },
        g(s.pdf_area)
    )
}

fn write_factors(what: &str, factors: &[Factor], out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "  {what}")?;
    for f in factors {
        writeln!(out, "    {:<32} {}", f.name, v3(f.value))?;
    }
    Ok(())
}

fn write_path(n: usize, p: &PathTerm, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(
        out,
        "\npath {n}: {}, by {} ({})",
        p.vertices.join(" "),
        p.strategy,
        st(p.s, p.t, p.merge)
    )?;
    writeln!(out, "  segments, as sampled and in the area measure")?;
    for s in &p.segments {
        write_segment(s, out)?;
    }
    write_factors("f(x̄) = W_e · ∏ G · ∏ f_s · L_e:", &p.f_factors, out)?;
    writeln!(out, "    {:<32} {}", "= f(x̄)", v3(p.f))?;
    write_factors(
        "p(x̄), the product of the vertices' densities:",
        &p.p_factors,
        out,
    )?;
    writeln!(out, "    {:<32} {}", "= p(x̄)", g(p.p))?;
    writeln!(out, "  f / p = {}", v3(p.f_over_p))?;
    writeln!(
        out,
        "  MIS weights (power heuristic) of the strategies that make this path, this one first:"
    )?;
    for m in &p.mis {
        writeln!(
            out,
            "    {:<46}density {:<12}weight {}",
            format!("{} ({})", m.strategy, st(m.s, m.t, m.merge)),
            g(m.pdf),
            g(m.weight)
        )?;
    }
    writeln!(out, "    {:<46}{:<20}{}", "sum", "", g(p.weights_sum))?;
    writeln!(
        out,
        "  contribution w · f / p = {} (w = {}, as the tracer weighed it)",
        v3(p.contribution),
        g(p.weight)
    )?;
    match p.splat_pixel {
        Some([x, y]) => writeln!(out, "  splatted to pixel ({x}, {y})"),
        None => Ok(()),
    }
}

/// The estimator's name in words.
fn estimator(integrator: &str) -> &str {
    match integrator {
        "path" => "path tracing",
        "light" => "light tracing",
        "bdpt" => "bidirectional path tracing",
        "vcm" => "vertex connection and merging",
        "bpm" => "bidirectional photon mapping",
        "ppm" => "progressive photon mapping",
        other => other,
    }
}

/// Strategy (s, t) in words.
fn st(s: u32, t: u32, merge: bool) -> String {
    match merge {
        true => format!("s = {s}, t = {t}: y{} merged into x{}", s - 1, t - 1),
        false => format!("s = {s}, t = {t}"),
    }
}

/// Writes the brightest paths of `samples` samples of `pixel` (`super::top`), a line each and
/// its factors' products, then the samples' mean.
pub fn write_top(
    pixel: (u32, u32),
    samples: u32,
    top: &[TopPath],
    sum: [f64; 3],
    out: &mut impl Write,
) -> std::io::Result<()> {
    writeln!(
        out,
        "the {} brightest paths of samples 0..{samples} of pixel ({}, {}):",
        top.len(),
        pixel.0,
        pixel.1
    )?;
    for (i, t) in top.iter().enumerate() {
        let p = &t.path;
        writeln!(
            out,
            "{:>3}. sample {}: {} by {} ({}): f {}, p {}, weight {}, contribution {}",
            i + 1,
            t.sample,
            p.vertices.join(" "),
            p.strategy,
            st(p.s, p.t, p.merge),
            v3(p.f),
            g(p.p),
            g(p.weight),
            v3(p.contribution)
        )?;
    }
    let n = samples.max(1) as f64;
    let mean = sum.map(|s| (s / n) as f32);
    writeln!(
        out,
        "the mean over the samples of what they add to the pixel: {}",
        v3(mean)
    )
}
