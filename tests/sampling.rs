//! Chi-square tests of each sampling routine against its own pdf, and the pdfs' integrals.

use glam::Vec3;
use pathwave::sampling::chi2::{discrete_chi2, sphere_chi2};
use pathwave::sampling::rng::{pcg4d, to_unit_float};
use pathwave::sampling::{warp, Distribution1D};
use pathwave::scene::emitters::{EmitterTriangle, Emitters};
use pathwave::scene::{EmitterSample, Scene};

/// Significance per test; each routine is one test, so no correction for multiple tests.
const ALPHA: f64 = 0.01;
const SAMPLES: u32 = 1_000_000;

fn check(name: &str, r: pathwave::sampling::chi2::Chi2Result) {
    println!(
        "{name}: chi2 {:.1} dof {} p {:.4} integral {:.5}",
        r.statistic, r.dof, r.p_value, r.pdf_integral
    );
    assert!(
        r.p_value > ALPHA,
        "{name}: p-value {} <= {ALPHA}",
        r.p_value
    );
    if r.pdf_integral.is_finite() {
        assert!(
            (r.pdf_integral - 1.0).abs() < 2e-3,
            "{name}: pdf integrates to {}",
            r.pdf_integral
        );
    }
}

#[test]
fn cosine_hemisphere_matches_its_pdf() {
    let n = Vec3::new(0.3, -0.4, 0.866).normalize();
    let frame = warp::Frame::new(n);
    let r = sphere_chi2(
        |u| Some(frame.to_world(warp::cosine_hemisphere([u[0], u[1]]))),
        |d| warp::cosine_hemisphere_pdf(d.dot(n)) as f64,
        SAMPLES,
        32,
        64,
    );
    check("cosine hemisphere", r);
}

#[test]
fn uniform_sphere_matches_its_pdf() {
    let r = sphere_chi2(
        |u| Some(warp::uniform_sphere([u[0], u[1]])),
        |_| warp::UNIFORM_SPHERE_PDF as f64,
        SAMPLES,
        32,
        64,
    );
    check("uniform sphere", r);
}

#[test]
fn discrete_distribution_matches_its_pmf() {
    let weights = [0.5, 0.0, 3.0, 1.25, 0.01, 7.0, 2.0];
    let d = Distribution1D::new(&weights).unwrap();
    let total: f64 = weights.iter().sum();
    let mut counts = vec![0u64; weights.len()];
    for i in 0..SAMPLES {
        let u = to_unit_float(pcg4d([i, 1, 2, 3])[0]);
        let (k, pmf) = d.sample(u);
        assert!((pmf as f64 - weights[k] / total).abs() < 1e-6);
        counts[k] += 1;
    }
    let expected: Vec<f64> = weights.iter().map(|w| w / total * SAMPLES as f64).collect();
    assert_eq!(counts[1], 0, "a zero-weight entry was sampled");
    check("discrete", discrete_chi2(&counts, &expected));
}

/// Emissive triangles of different radiance, areas and orientations around the origin, nothing
/// else: a scene where each direction's emitter pdf can be computed by brute force.
fn emitter_scene() -> Scene {
    let tris: [([f32; 9], f32, bool); 4] = [
        ([-1.0, 1.0, -1.0, 1.0, 1.0, -1.0, 0.0, 1.0, 1.0], 1.0, false),
        ([2.0, -1.0, 0.0, 2.0, 1.0, 0.5, 2.0, 0.0, -1.5], 5.0, false),
        (
            [-0.5, -2.0, -0.5, 0.5, -2.0, -0.5, 0.0, -1.5, 1.0],
            0.5,
            true,
        ),
        (
            [-3.0, -0.5, -0.5, -3.0, 1.0, -0.5, -3.0, -0.5, 1.0],
            4.0,
            false,
        ),
    ];
    let mut scene = Scene::default();
    let mut emitters = Vec::new();
    for (i, (v, radiance, two_sided)) in tris.iter().enumerate() {
        let base = scene.positions.len() as u32;
        for k in 0..3 {
            scene
                .positions
                .push(Vec3::new(v[3 * k], v[3 * k + 1], v[3 * k + 2]));
            scene.uvs.push(glam::Vec2::ZERO);
        }
        scene.triangles.push([base, base + 1, base + 2]);
        let area = 0.5 * scene.geometric_normal(i as u32).length();
        let radiance = Vec3::new(*radiance, *radiance * 0.5, *radiance * 0.25);
        emitters.push(EmitterTriangle {
            triangle: i as u32,
            radiance,
            texture: None,
            mean_radiance: radiance,
            area,
            two_sided: *two_sided,
        });
    }
    let bounds = scene.bounds();
    scene.emitters = Emitters::new(emitters, Vec::new(), None, tris.len(), bounds);
    scene
}

#[test]
fn emitter_choice_is_proportional_to_power() {
    let scene = emitter_scene();
    let em = &scene.emitters;
    // Power Φ = π · mean(L) · area · sides, computed here independently of the emitter table.
    let power: Vec<f64> = em
        .triangles
        .iter()
        .map(|e| {
            let sides = if e.two_sided { 2.0 } else { 1.0 };
            std::f64::consts::PI * (e.radiance.x + e.radiance.y + e.radiance.z) as f64 / 3.0
                * e.area as f64
                * sides
        })
        .collect();
    let total: f64 = power.iter().sum();
    let mut counts = vec![0u64; power.len()];
    for i in 0..SAMPLES {
        let u = pcg4d([i, 9, 9, 9]).map(to_unit_float);
        match scene.sample_emitter([u[0], u[1], u[2]]) {
            EmitterSample::Area { emitter, .. } => counts[emitter as usize] += 1,
            EmitterSample::Environment { .. } | EmitterSample::Punctual { .. } => {
                panic!("only area emitters here")
            }
        }
    }
    let expected: Vec<f64> = power.iter().map(|p| p / total * SAMPLES as f64).collect();
    check("emitter choice", discrete_chi2(&counts, &expected));
}

/// Möller–Trumbore against one triangle, written out here so the test does not lean on the BVH.
fn ray_triangle(o: Vec3, d: Vec3, [a, b, c]: [Vec3; 3]) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
}

#[test]
fn emitter_area_sampling_matches_its_solid_angle_pdf() {
    // Seen from x, a point y uniform by area on an emitter chosen by power has the solid-angle
    // density Σ over emitters crossed by the direction of p_select/area · d² / |cos θ_y|.
    let scene = emitter_scene();
    let em = &scene.emitters;
    let x = Vec3::new(0.1, 0.05, -0.1);
    let r = sphere_chi2(
        |u| match scene.sample_emitter([u[0], u[1], u[2]]) {
            EmitterSample::Area { position, .. } => Some((position - x).normalize()),
            EmitterSample::Environment { .. } | EmitterSample::Punctual { .. } => None,
        },
        |d| {
            let mut pdf = 0.0f64;
            for (i, e) in em.triangles.iter().enumerate() {
                let v = scene.vertices(e.triangle);
                if let Some(t) = ray_triangle(x, d, v) {
                    let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
                    let cos = n.dot(d).abs() as f64;
                    let p_area = em.pdf_select(i as u32) as f64 / e.area as f64;
                    pdf += p_area * (t as f64).powi(2) / cos.max(1e-9);
                }
            }
            pdf
        },
        SAMPLES,
        32,
        64,
    );
    check("emitter area sampling", r);
}

#[test]
fn uniform_triangle_is_uniform() {
    // Barycentrics of a uniform point: the sub-triangle grid of side 1/n gets equal counts.
    let n = 16usize;
    let cells = n * n;
    let mut counts = vec![0u64; cells];
    for i in 0..SAMPLES {
        let u = pcg4d([i, 3, 1, 4]).map(to_unit_float);
        let (b1, b2) = warp::uniform_triangle([u[0], u[1]]);
        assert!(b1 >= 0.0 && b2 >= 0.0 && b1 + b2 <= 1.0 + 1e-6);
        // Cell index in the standard subdivision into n² congruent triangles.
        let (x, y) = (b1 * n as f32, b2 * n as f32);
        let (ix, iy) = ((x as usize).min(n - 1), (y as usize).min(n - 1));
        let upper = (x - ix as f32) + (y - iy as f32) > 1.0;
        let row_start: usize = (0..iy).map(|r| 2 * (n - r) - 1).sum();
        let idx = row_start + 2 * ix + upper as usize;
        counts[idx.min(cells - 1)] += 1;
    }
    let expected = vec![SAMPLES as f64 / cells as f64; cells];
    check("uniform triangle", discrete_chi2(&counts, &expected));
}

#[test]
fn the_harness_rejects_a_wrong_pdf() {
    // Cosine-weighted samples against the uniform-hemisphere pdf: the test must notice.
    let r = sphere_chi2(
        |u| Some(warp::cosine_hemisphere([u[0], u[1]])),
        |d| {
            if d.z > 0.0 {
                0.5 / std::f64::consts::PI
            } else {
                0.0
            }
        },
        SAMPLES,
        32,
        64,
    );
    assert!(r.p_value < 1e-6, "a wrong pdf passed: p = {}", r.p_value);
}

/// Turns +z towards +y: the grid of `sphere_chi2` is finest about its equator, so lobes near the
/// pole are tested there.
fn to_equator(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.z, -v.y)
}

fn from_equator(w: Vec3) -> Vec3 {
    Vec3::new(w.x, -w.z, w.y)
}

fn direction_at(theta_deg: f32) -> Vec3 {
    let t = theta_deg.to_radians();
    Vec3::new(t.sin(), 0.0, t.cos())
}

#[test]
fn ggx_visible_normals_match_their_pdf() {
    use pathwave::bsdf::microfacet;
    for alpha in [0.1f32, 0.4, 1.0] {
        for theta in [0.0f32, 45.0, 80.0] {
            let wo = direction_at(theta);
            let r = sphere_chi2(
                |u| {
                    Some(to_equator(microfacet::sample_visible(
                        wo,
                        alpha,
                        [u[0], u[1]],
                    )))
                },
                |d| microfacet::visible_pdf(wo, from_equator(d), alpha) as f64,
                SAMPLES,
                64,
                128,
            );
            check(&format!("GGX visible normals, α {alpha}, θo {theta}°"), r);
        }
    }
}

fn material(metallic: f32, roughness: f32) -> pathwave::bsdf::Bsdf {
    pathwave::bsdf::Bsdf {
        base_color: Vec3::new(0.8, 0.5, 0.2),
        metallic,
        alpha: roughness * roughness,
        transmission: 0.0,
        eta: 1.5,
        thin: false,
        lambertian: false,
        ..Default::default()
    }
}

/// Chi-square of a BSDF's sampling from `wo` against its pdf. Samples that fail (a reflection
/// into the surface, a refraction out of it) are lost: the pdf integrates to the fraction that
/// succeed, which must agree with the count.
fn check_bsdf_sampling(name: &str, b: pathwave::bsdf::Bsdf, wo: Vec3) {
    use pathwave::bsdf::Mode;
    use std::sync::atomic::{AtomicU32, Ordering};
    let valid = AtomicU32::new(0);
    let mut r = sphere_chi2(
        |u| {
            let s = b.sample(wo, [u[0], u[1], u[2]], Mode::Radiance)?;
            assert!(!s.delta, "{name}: a delta sample");
            valid.fetch_add(1, Ordering::Relaxed);
            Some(to_equator(s.wi))
        },
        |d| b.pdf(wo, from_equator(d)) as f64,
        SAMPLES,
        64,
        128,
    );
    let fraction = valid.load(Ordering::Relaxed) as f64 / SAMPLES as f64;
    assert!(
        (r.pdf_integral - fraction).abs() < 3e-3,
        "{name}: pdf integrates to {} but {fraction} of the samples succeed",
        r.pdf_integral
    );
    r.pdf_integral = f64::NAN;
    check(name, r);
}

#[test]
fn metallic_roughness_sampling_matches_its_pdf() {
    for (metallic, roughness) in [(0.0, 0.3), (0.0, 0.7), (1.0, 0.35), (0.5, 0.5), (1.0, 1.0)] {
        for theta in [30.0f32, 75.0] {
            check_bsdf_sampling(
                &format!("metallic {metallic}, roughness {roughness}, θo {theta}°"),
                material(metallic, roughness),
                direction_at(theta),
            );
        }
    }
}

#[test]
fn every_bsdf_is_reciprocal_and_its_samples_weigh_eval_cos_over_pdf() {
    use pathwave::bsdf::Mode;
    let mut checked = 0;
    for (metallic, roughness) in [(0.0, 0.3), (0.0, 0.0), (1.0, 0.35), (0.5, 0.5), (0.3, 1.0)] {
        let b = material(metallic, roughness);
        for i in 0..2000u32 {
            let u = pcg4d([i, 3, 5, 7]).map(to_unit_float);
            let wo = warp::cosine_hemisphere([u[0], u[1]]);
            let wi = warp::cosine_hemisphere([u[2], u[3]]);
            let (f, g) = (
                b.eval(wo, wi, Mode::Radiance),
                b.eval(wi, wo, Mode::Radiance),
            );
            assert!(
                (f - g).abs().max_element() <= 1e-4 * f.max_element().max(1e-3),
                "{b:?}: f({wo}, {wi}) = {f} but f({wi}, {wo}) = {g}"
            );
            let v = pcg4d([i, 11, 13, 17]).map(to_unit_float);
            if let Some(s) = b.sample(wo, [v[0], v[1], v[2]], Mode::Radiance) {
                if !s.delta {
                    let expect = b.eval(wo, s.wi, Mode::Radiance) * s.wi.z / b.pdf(wo, s.wi);
                    assert!(
                        (s.weight - expect).abs().max_element() <= 1e-4 * expect.max_element(),
                        "{b:?}: weight {} but f cos / p = {expect}",
                        s.weight
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 5000, "only {checked} samples checked");
}

#[test]
fn smooth_glass_reflects_with_the_fresnel_probability() {
    use pathwave::bsdf::{fresnel, Bsdf, Mode};
    let glass = Bsdf {
        metallic: 0.0,
        transmission: 1.0,
        ..material(0.0, 0.0)
    };
    for (theta, eta) in [(20.0f32, 1.5f32), (70.0, 1.5), (30.0, 1.0 / 1.5)] {
        let wo = direction_at(theta);
        let g = Bsdf { eta, ..glass };
        let mut counts = [0u64; 2];
        for i in 0..SAMPLES / 10 {
            let u = pcg4d([i, 21, 22, 23]).map(to_unit_float);
            let s = g.sample(wo, [u[0], u[1], u[2]], Mode::Importance).unwrap();
            assert!(s.delta);
            counts[(s.wi.z < 0.0) as usize] += 1;
        }
        let f = fresnel::dielectric(wo.z, eta).0 as f64;
        let n = (SAMPLES / 10) as f64;
        let r = discrete_chi2(&counts, &[f * n, (1.0 - f) * n]);
        check(&format!("glass reflection, θo {theta}°, η {eta}"), r);
    }
}

fn rough_glass(roughness: f32, eta: f32) -> pathwave::bsdf::Bsdf {
    pathwave::bsdf::Bsdf {
        base_color: Vec3::ONE,
        metallic: 0.0,
        alpha: roughness * roughness,
        transmission: 1.0,
        eta,
        thin: false,
        lambertian: false,
        ..Default::default()
    }
}

#[test]
fn rough_dielectric_sampling_matches_its_pdf() {
    // Reflection and transmission together over the whole sphere, entering (η 1.5) and leaving
    // (η 1/1.5, with total internal reflection).
    for (roughness, eta) in [(0.3, 1.5), (0.6, 1.5), (0.4, 1.0 / 1.5)] {
        for theta in [20.0f32, 60.0] {
            check_bsdf_sampling(
                &format!("rough glass {roughness}, η {eta}, θo {theta}°"),
                rough_glass(roughness, eta),
                direction_at(theta),
            );
        }
    }
}

#[test]
fn rough_dielectric_obeys_generalised_reciprocity() {
    // Radiance transport: f(wi, wo) = f(wo, wi) η'² with η' = η(wi side) / η(wo side) (Veach
    // 1997, §5.2), which is 1 for reflection; importance transport's f is the adjoint f(wi, wo).
    // Within 1%: the Fresnel term is computed from either side, steep near the critical angle.
    use pathwave::bsdf::Mode;
    let mut transmissions = 0;
    for (roughness, eta) in [(0.3f32, 1.5f32), (0.7, 1.33)] {
        let b = rough_glass(roughness, eta);
        for i in 0..4000u32 {
            let u = pcg4d([i, 31, 37, 41]).map(to_unit_float);
            let wo = warp::cosine_hemisphere([u[0], u[1]]);
            let mut wi = warp::uniform_sphere([u[2], u[3]]);
            if i % 2 == 0 {
                wi.z = -wi.z.abs();
            }
            let f = b.eval(wo, wi, Mode::Radiance);
            let g = b.eval(wi, wo, Mode::Radiance);
            let eta_ratio = if wi.z < 0.0 { eta } else { 1.0 };
            let expect = f * eta_ratio * eta_ratio;
            assert!(
                (g - expect).abs().max_element() <= 1e-2 * expect.max_element().max(1e-4),
                "f({wi}, {wo}) = {g}, expected {expect}"
            );
            let adjoint = b.eval(wo, wi, Mode::Importance);
            assert!((adjoint - g).abs().max_element() <= 1e-2 * g.max_element().max(1e-4));
            transmissions += (wi.z < 0.0 && f.max_element() > 0.0) as u32;
        }
    }
    assert!(transmissions > 1000, "only {transmissions} transmissions");
}

/// The lobes of glTF's material extensions (issue 38), each over a base: rough and smooth
/// clearcoats (on the base's normal and on their own; smooth ones in
/// `a_coat_on_its_own_normal_reflects_about_it`), sheens (over a Lambertian base, and with
/// a coat over metal), a coloured specular, an iridescent film, and the rough thin wall.
fn extension_lobes() -> Vec<(&'static str, pathwave::bsdf::Bsdf)> {
    use pathwave::bsdf::{Bsdf, Layers};
    let layered = |b: Bsdf, layers: Layers| Bsdf { layers, ..b };
    let coat = |coat: f32, coat_alpha: f32| Layers {
        coat,
        coat_alpha,
        ..Layers::default()
    };
    let sheen = |color: Vec3, roughness: f32| Layers {
        sheen_color: color,
        sheen_roughness: roughness,
        ..Layers::default()
    };
    let tilted = Vec3::new(0.3, -0.4, 0.8).normalize();
    vec![
        (
            "rough coat over plastic",
            layered(material(0.0, 0.6), coat(0.8, 0.04)),
        ),
        (
            "rough coat on its own normal over plastic",
            layered(
                material(0.0, 0.6),
                Layers {
                    coat_normal: tilted,
                    ..coat(0.9, 0.06)
                },
            ),
        ),
        (
            "rough coat over a Lambertian base",
            layered(Bsdf::lambertian(Vec3::new(0.6, 0.4, 0.2)), coat(1.0, 0.1)),
        ),
        (
            "sheen over a Lambertian base",
            layered(
                Bsdf::lambertian(Vec3::new(0.5, 0.3, 0.2)),
                sheen(Vec3::new(0.9, 0.7, 0.6), 0.4),
            ),
        ),
        (
            "sheen and coat over metal",
            layered(
                material(1.0, 0.5),
                Layers {
                    coat: 0.5,
                    coat_alpha: 0.02,
                    ..sheen(Vec3::new(0.4, 0.5, 0.9), 0.8)
                },
            ),
        ),
        (
            "coloured specular",
            Bsdf {
                specular_f0: Vec3::new(0.1, 0.05, 0.02),
                specular_f90: 0.8,
                ..material(0.0, 0.4)
            },
        ),
        (
            "iridescent half metal",
            layered(
                material(0.5, 0.45),
                Layers {
                    iridescence: 1.0,
                    iridescence_ior: 1.4,
                    iridescence_thickness: 380.0,
                    ..Layers::default()
                },
            ),
        ),
        (
            "rough thin wall",
            Bsdf {
                thin: true,
                ..rough_glass(0.5, 1.5)
            },
        ),
    ]
}

#[test]
fn extension_lobes_sampling_matches_their_pdf() {
    for (name, b) in extension_lobes() {
        for theta in [30.0f32, 75.0] {
            check_bsdf_sampling(&format!("{name}, θo {theta}°"), b, direction_at(theta));
        }
    }
}

#[test]
fn extension_lobes_are_adjoint_and_their_samples_weigh_eval_cos_over_pdf() {
    // Importance transport evaluates the adjoint f*(wo, wi) = f(wi, wo). A clearcoat's weight
    // follows the view (glTF's layering), so a coated f is not symmetric; the others are
    // reciprocal: the sheen's albedo scaling takes the smaller of both directions' and the thin
    // wall leaves into the medium light came from.
    use pathwave::bsdf::Mode;
    let mut checked = 0;
    for (name, b) in extension_lobes() {
        let reciprocal = b.layers.coat == 0.0;
        for i in 0..2000u32 {
            let u = pcg4d([i, 19, 23, 29]).map(to_unit_float);
            let wo = warp::cosine_hemisphere([u[0], u[1]]);
            let mut wi = warp::cosine_hemisphere([u[2], u[3]]);
            if b.thin && i % 2 == 0 {
                wi.z = -wi.z;
            }
            let f = b.eval(wo, wi, Mode::Radiance);
            let adjoint = b.eval(wi, wo, Mode::Importance);
            let tol = 1e-4 * f.max_element().max(1e-3);
            assert!(
                (f - adjoint).abs().max_element() <= tol,
                "{name}: f({wo}, {wi}) = {f} but f*({wi}, {wo}) = {adjoint}"
            );
            if reciprocal {
                let g = b.eval(wi, wo, Mode::Radiance);
                assert!(
                    (f - g).abs().max_element() <= tol,
                    "{name}: f({wo}, {wi}) = {f} but f({wi}, {wo}) = {g}"
                );
            }
            let v = pcg4d([i, 43, 47, 53]).map(to_unit_float);
            for mode in [Mode::Radiance, Mode::Importance] {
                let Some(s) = b.sample(wo, [v[0], v[1], v[2]], mode) else {
                    continue;
                };
                if s.delta {
                    continue;
                }
                let expect = b.eval(wo, s.wi, mode) * s.wi.z.abs() / b.pdf(wo, s.wi);
                assert!(
                    (s.weight - expect).abs().max_element() <= 1e-4 * expect.max_element(),
                    "{name}: weight {} but f cos / p = {expect}",
                    s.weight
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 20000, "only {checked} samples checked");
}

/// The directional albedo ∫ f cos dωi from `wo`: the mean sample weight (delta lobes
/// included), over `n` stratified samples.
fn albedo(b: &pathwave::bsdf::Bsdf, wo: Vec3, n: u32) -> Vec3 {
    let mut sum = glam::DVec3::ZERO;
    for i in 0..n {
        let v = pcg4d([i, 59, 61, 67]).map(to_unit_float);
        if let Some(s) = b.sample(wo, [v[0], v[1], v[2]], pathwave::bsdf::Mode::Radiance) {
            sum += s.weight.as_dvec3();
        }
    }
    (sum / n as f64).as_vec3()
}

#[test]
fn a_white_sheen_over_a_white_base_makes_no_energy() {
    // The albedo scaling min(1 − E(v), 1 − E(l)) leaves room for the sheen's own albedo: over a
    // white base the sum stays at most 1 from every direction (the min loses a little where the
    // light side's E is the larger, as the extension accepts). Over a black base what remains
    // is the sheen alone, whose albedo is the table's E (the lobe and its table agree).
    use pathwave::bsdf::{sheen, Bsdf, Layers};
    for roughness in [0.1f32, 0.3, 0.6, 1.0] {
        let over = |base: f32| Bsdf {
            layers: Layers {
                sheen_color: Vec3::ONE,
                sheen_roughness: roughness.max(sheen::MIN_ROUGHNESS),
                ..Layers::default()
            },
            ..Bsdf::lambertian(Vec3::splat(base))
        };
        for theta in [0.0f32, 45.0, 80.0, 88.0] {
            let wo = direction_at(theta);
            let white = albedo(&over(1.0), wo, 400_000).max_element();
            let alone = albedo(&over(0.0), wo, 400_000).max_element();
            let e = sheen::albedo(wo.z, roughness.max(sheen::MIN_ROUGHNESS));
            println!(
                "white sheen, roughness {roughness}, θo {theta}°: over white {white:.4}, alone {alone:.4}, E {e:.4}"
            );
            assert!(
                white <= 1.005,
                "roughness {roughness}, θo {theta}°: {white}"
            );
            assert!(white > 0.75, "roughness {roughness}, θo {theta}°: {white}");
            // Where E stays under 1 (the light side's too) the lobe is its table's E; where the
            // normalisation divides it, at most its table's E (and at most 1).
            let agrees = if roughness >= 0.3 {
                (alone - e).abs() < 0.01
            } else {
                alone <= e.min(1.0) + 0.01
            };
            assert!(
                alone <= 1.005 && agrees,
                "roughness {roughness}, θo {theta}°: the sheen alone reads {alone}, E {e}"
            );
        }
    }
}

#[test]
fn a_smooth_coat_reflects_its_fresnel_and_passes_the_rest_to_the_base() {
    // glTF's layering: albedo = F_c + (1 − F_c) · albedo of the base alone, F_c = Schlick
    // with F0 = 0.04 at the view. A white Lambertian base under a full coat reads 1.
    use pathwave::bsdf::{fresnel, Bsdf, Layers};
    for base in [0.0f32, 0.5, 1.0] {
        let b = Bsdf {
            layers: Layers {
                coat: 1.0,
                ..Layers::default()
            },
            ..Bsdf::lambertian(Vec3::splat(base))
        };
        for theta in [0.0f32, 60.0, 85.0] {
            let wo = direction_at(theta);
            let fc = fresnel::schlick_scalar(0.04, wo.z);
            let expect = fc + (1.0 - fc) * base;
            let a = albedo(&b, wo, 200_000);
            assert!(
                (a - Vec3::splat(expect)).abs().max_element() < 3e-3,
                "base {base}, θo {theta}°: {a}, expected {expect}"
            );
        }
    }
}

#[test]
fn a_coat_on_its_own_normal_reflects_about_it() {
    // A smooth coat whose normal n_c leans from the base's: its mirror reflects wo about n_c,
    // with F_c at n_c·wo, and the base gets the rest; over a white Lambertian base the albedo
    // is F_c + (1 − F_c) · 1 = 1. A rough coat's albedo alone (over black) is that of the
    // same coat on an untilted normal seen from the same angle to its normal, as the coat's
    // light is weighed by its own cosine (`bsdf::Layers::over`).
    use pathwave::bsdf::{fresnel, Bsdf, Layers, Mode};
    use pathwave::sampling::warp::Frame;
    let n_c = Vec3::new(0.0, 0.5, 0.75f32.sqrt());
    for theta in [0.0f32, 30.0, 50.0] {
        let wo = direction_at(theta);
        let smooth = |base: f32| Bsdf {
            layers: Layers {
                coat: 1.0,
                coat_normal: n_c,
                ..Layers::default()
            },
            ..Bsdf::lambertian(Vec3::splat(base))
        };
        let fc = fresnel::schlick_scalar(0.04, wo.dot(n_c));
        let a = albedo(&smooth(1.0), wo, 100_000);
        assert!(
            (a - Vec3::ONE).abs().max_element() < 3e-3,
            "θo {theta}°: a smooth tilted coat over white reads {a}"
        );
        let s = smooth(0.0)
            .sample(wo, [0.5, 0.5, 0.999], Mode::Radiance)
            .expect("the coat's mirror");
        let mirror = 2.0 * wo.dot(n_c) * n_c - wo;
        assert!(s.delta && (s.wi - mirror).length() < 1e-5, "{:?}", s.wi);
        assert!((s.weight.x * s.pdf - fc).abs() < 1e-5, "{s:?}, F_c {fc}");
        // Importance transport: the adjoint, f*(wo, wi) cos θi = F_c δ · n·wi / n·wo.
        let s = smooth(0.0)
            .sample(wo, [0.5, 0.5, 0.999], Mode::Importance)
            .expect("the coat's mirror");
        let expect = fc * mirror.z / wo.z;
        assert!(
            (s.weight.x * s.pdf - expect).abs() < 1e-5,
            "{s:?}, expected {expect}"
        );
        // A rough coat alone: the same albedo as the untilted coat at the same angle to its
        // normal, wherever the lobe stays above the base's horizon.
        let rough = |normal: Vec3| Bsdf {
            layers: Layers {
                coat: 1.0,
                coat_alpha: 0.04,
                coat_normal: normal,
                ..Layers::default()
            },
            ..Bsdf::lambertian(Vec3::ZERO)
        };
        let wo_c = Frame::new(n_c).to_local(wo);
        let tilted = albedo(&rough(n_c), wo, 200_000);
        let upright = albedo(&rough(Vec3::Z), wo_c, 200_000);
        assert!(
            (tilted - upright).abs().max_element() < 5e-3,
            "θo {theta}°: tilted {tilted}, upright {upright}"
        );
    }
}

#[test]
fn spot_light_emission_matches_its_pdf() {
    use pathwave::scene::punctual::{PunctualKind, PunctualLight};
    let spot = PunctualLight {
        name: "spot".into(),
        kind: PunctualKind::Spot {
            cos_inner: 0.4f32.cos(),
            cos_outer: 0.7f32.cos(),
        },
        position: Vec3::ZERO,
        direction: Vec3::new(0.3, -0.8, 0.5).normalize(),
        intensity: Vec3::ONE,
    };
    let r = sphere_chi2(
        |u| Some(spot.sample_emission([u[0], u[1]]).0),
        |d| spot.emission_pdf(d) as f64,
        SAMPLES,
        32,
        64,
    );
    check("spot emission", r);
    // Every sampled direction lies in the outer cone and reports the density `emission_pdf` gives.
    for i in 0..1000 {
        let u = pcg4d([i, 3, 5, 7]).map(to_unit_float);
        let (d, p) = spot.sample_emission([u[0], u[1]]);
        assert!(d.dot(spot.direction) >= 0.7f32.cos() - 1e-5);
        assert_eq!(p, spot.emission_pdf(d));
    }
}

#[test]
fn directional_light_disk_is_uniform() {
    // Light paths from a directional light (and the environment) start uniformly on a disk of
    // the scene's radius facing the light, one scene radius out: counts in rings of equal area
    // and equal sectors against equal expectations.
    use pathwave::scene::punctual::disk_origin;
    let (center, radius) = (Vec3::new(1.0, -2.0, 0.5), 3.0f32);
    let towards = Vec3::new(-0.2, 0.9, 0.4).normalize();
    let frame = warp::Frame::new(towards);
    let (rings, sectors) = (16usize, 32usize);
    let mut observed = vec![0u64; rings * sectors];
    for i in 0..SAMPLES {
        let u = pcg4d([i, 0xd15c, 1, 2]).map(to_unit_float);
        let p = disk_origin(center, radius, towards, [u[0], u[1]]) - center;
        let local = frame.to_local(p) / radius;
        assert!(
            (local.z - 1.0).abs() < 1e-4,
            "the disk lies one radius towards the light"
        );
        let r2 = (local.x * local.x + local.y * local.y) as f64;
        assert!(r2 <= 1.0 + 1e-5);
        let phi = (local.y as f64)
            .atan2(local.x as f64)
            .rem_euclid(std::f64::consts::TAU);
        let ring = ((r2 * rings as f64) as usize).min(rings - 1);
        let sector = ((phi / std::f64::consts::TAU * sectors as f64) as usize).min(sectors - 1);
        observed[ring * sectors + sector] += 1;
    }
    let expected = vec![SAMPLES as f64 / (rings * sectors) as f64; rings * sectors];
    check(
        "directional light's disk",
        discrete_chi2(&observed, &expected),
    );
}
