//! The probe's inputs: the grid of each function group, the subpaths the CPU traces for bdpt's
//! strategies, and both as the rows shaders/probe.wgsl reads.

use super::{Code, IN_ROWS, MAX_DEPTH, SEED, SUBPATHS};
use crate::bsdf::{Bsdf, Layers, Mode};
use crate::reference::bdpt::{self, Kind, Vertex};
use crate::reference::Tracer;
use crate::sampling::warp::Frame;
use crate::sampling::{Sampler, SamplerKind};
use crate::scene::emitters::NOT_EMISSIVE;
use crate::scene::Scene;
use crate::wavefront::layout::{self, GpuBdptVertex};
use glam::Vec3;

/// The BSDFs probed, by name: every lobe, alone and mixed, and the delta ones.
pub(super) const MATERIALS: [(&str, Bsdf); 18] = {
    const fn bsdf(metallic: f32, alpha: f32, transmission: f32, eta: f32) -> Bsdf {
        Bsdf {
            base_color: Vec3::new(0.8, 0.55, 0.3),
            metallic,
            alpha,
            transmission,
            eta,
            thin: false,
            lambertian: false,
            specular_f0: Vec3::splat(0.04),
            specular_f90: 1.0,
            layers: Layers::NONE,
        }
    }
    const fn coated(mut b: Bsdf, coat: f32, coat_alpha: f32) -> Bsdf {
        b.layers.coat = coat;
        b.layers.coat_alpha = coat_alpha;
        b
    }
    // A coat normal of its own, tilted from the base's (a unit vector: 0.36² + 0.48² + 0.8²).
    const fn tilted(mut b: Bsdf, n: Vec3) -> Bsdf {
        b.layers.coat_normal = n;
        b
    }
    const fn iridescent(mut b: Bsdf) -> Bsdf {
        b.layers.iridescence = 0.8;
        b.layers.iridescence_ior = 1.4;
        b.layers.iridescence_thickness = 420.0;
        b
    }
    [
        // Bsdf::lambertian's (not a const fn).
        ("lambertian", {
            let mut b = bsdf(0.0, 1.0, 0.0, 1.5);
            b.lambertian = true;
            b
        }),
        ("rough plastic", bsdf(0.0, 0.09, 0.0, 1.5)),
        ("near-smooth plastic", bsdf(0.0, 0.0025, 0.0, 1.5)),
        ("rough metal", bsdf(1.0, 0.25, 0.0, 1.5)),
        ("half metal", bsdf(0.5, 0.04, 0.0, 1.5)),
        ("mirror", bsdf(1.0, 0.0, 0.0, 1.5)),
        ("rough glass", bsdf(0.0, 0.2, 1.0, 1.5)),
        ("smooth glass", bsdf(0.0, 0.0, 1.0, 1.33)),
        ("smooth thin glass", {
            let mut b = bsdf(0.0, 0.0, 1.0, 1.5);
            b.thin = true;
            b
        }),
        ("frosted plastic and glass", bsdf(0.2, 0.5, 0.5, 1.45)),
        (
            "rough coat over plastic",
            coated(bsdf(0.0, 0.3, 0.0, 1.5), 0.8, 0.02),
        ),
        (
            "smooth coat over metal",
            coated(bsdf(1.0, 0.2, 0.0, 1.5), 1.0, 0.0),
        ),
        ("coloured specular", {
            let mut b = bsdf(0.0, 0.2, 0.0, 1.5);
            b.specular_f0 = Vec3::new(0.08, 0.03, 0.01);
            b.specular_f90 = 0.7;
            b
        }),
        (
            "iridescent metal and plastic",
            iridescent(bsdf(0.5, 0.1, 0.0, 1.5)),
        ),
        ("lambertian under a rough coat", {
            let mut b = coated(bsdf(0.0, 1.0, 0.0, 1.5), 1.0, 0.1);
            b.lambertian = true;
            b
        }),
        ("rough thin glass", {
            let mut b = bsdf(0.0, 0.2, 1.0, 1.5);
            b.thin = true;
            b
        }),
        (
            "rough coat on its own normal over plastic",
            tilted(
                coated(bsdf(0.0, 0.3, 0.0, 1.5), 0.9, 0.05),
                Vec3::new(0.36, 0.48, 0.8),
            ),
        ),
        ("smooth coat on its own normal over a lambertian", {
            let mut b = tilted(
                coated(bsdf(0.0, 1.0, 0.0, 1.5), 1.0, 0.0),
                Vec3::new(0.0, -0.6, 0.8),
            );
            b.lambertian = true;
            b
        }),
    ]
};

/// One input of one function group.
#[derive(Clone, Copy, Debug)]
pub(super) enum Case {
    /// `MATERIALS[material]` at (wo, wi), and sampled from wo with u, in the local frame.
    Bsdf {
        material: usize,
        wo: Vec3,
        wi: Vec3,
        u: [f32; 3],
        mode: Mode,
    },
    /// The environment towards d, and sampled with u.
    Environment { d: Vec3, u: [f32; 2] },
    /// An emitter sample with u.
    EmitterSample { u: [f32; 3] },
    /// Entry `entry` of the emitters' distribution.
    EmitterSelect { entry: u32 },
    /// Punctual light `light` towards w, and its emission sampled with u.
    Light { light: u32, w: Vec3, u: [f32; 2] },
    /// Strategy (s, t) of the subpaths of `slot`.
    Strategy { slot: usize, s: usize, t: usize },
    /// Point `index` of the shuffled, scrambled 4D Sobol' sequence (`sampling::sobol`).
    Sobol {
        index: u32,
        shuffle: u32,
        scramble: [u32; 4],
    },
    /// Group `group` of sample `k` of pixel (or light path) `index` under `sampler`.
    Stream {
        sampler: Sampler,
        light: bool,
        index: u32,
        k: u32,
        group: u32,
    },
}

/// Sample streams at the samplers' edges: budgets 1, odd, even and 2^32, square, wide, tall and
/// one-pixel images, the first and last pixels, rounds past the budget, light paths whose global
/// index passes 2^32, and the groups of bdpt's light subpath.
fn stream_cases() -> Vec<Case> {
    let images = [
        (64, 48, 16),
        (1, 1, 1),
        (5, 3000, 7),
        (16384, 3, 1 << 31),
        (33, 33, 0),
    ];
    let mut cases = Vec::new();
    for (n, &(width, height, budget)) in images.iter().enumerate() {
        for kind in SamplerKind::ALL {
            let mut sampler = Sampler::new(kind, 0x5eed + n as u32, budget.max(1), width, height);
            if budget == 0 {
                sampler.log2_budget = 32;
            }
            let pixels = width * height;
            for j in 0..8u32 {
                let key = crate::sampling::rng::pcg4d([j, n as u32, kind.code(), 9]);
                let index = [0, pixels - 1, key[0] % pixels, j % pixels][j as usize % 4];
                let k = [j, key[1], budget.wrapping_add(j), u32::MAX - j][(j / 2) as usize % 4];
                let group = [
                    0,
                    1,
                    2 * j + 1,
                    crate::integrator::bdpt_dims::LIGHT_BASE + j,
                ][(j as usize + n) % 4];
                for light in [false, true] {
                    cases.push(Case::Stream {
                        sampler,
                        light,
                        index,
                        k,
                        group,
                    });
                }
            }
        }
    }
    cases
}

/// A pair of subpaths the CPU traced for one sample of one pixel.
pub(super) struct Pair {
    pub(super) pixel: u32,
    pub(super) sample: u32,
    pub(super) camera: Vec<Vertex>,
    pub(super) light: Vec<Vertex>,
}

/// `SUBPATHS` pairs of subpaths, of pixels spread over the image.
pub(super) fn subpaths(tracer: &Tracer) -> Vec<Pair> {
    let cam = &tracer.scene.camera;
    let pixels = cam.width * cam.height;
    (0..SUBPATHS)
        .map(|j| {
            let pixel = (j * 7919 + 13) % pixels;
            let sample = j % 3;
            let rng = Sampler::independent(SEED).streams(pixel, sample);
            let (mut camera, mut light) = (Vec::new(), Vec::new());
            let (px, py) = (pixel % cam.width, pixel / cam.width);
            bdpt::camera_subpath(tracer, MAX_DEPTH, px, py, rng.camera, &mut camera);
            bdpt::light_subpath(tracer, MAX_DEPTH, rng.light, &mut light);
            Pair {
                pixel,
                sample,
                camera,
                light,
            }
        })
        .collect()
}

/// A unit vector from any direction.
fn unit(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z).normalize()
}

/// `n` points spread over the unit sphere (a Fibonacci lattice).
fn sphere_points(n: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|k| {
            let z = 1.0 - (2.0 * k as f32 + 1.0) / n as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * k as f32;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// `n` points spread over the unit square, away from its edges.
fn square_points(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|k| {
            let k = k as f32;
            [
                (k + 0.5) / n as f32,
                (k * 0.618_034 + 0.1).fract(),
                (k * 0.381_966 + 0.27).fract(),
            ]
        })
        .collect()
}

/// Every case: the BSDF grid, the emitters', lights' and environment's, and every strategy of
/// every pair of subpaths that makes a path of at most MAX_DEPTH segments.
pub(super) fn cases(scene: &Scene, pairs: &[Pair]) -> Vec<Case> {
    let mut cases = bsdf_cases();
    let em = &scene.emitters;
    let us = square_points(48);
    if em.environment.is_some() {
        let ds = sphere_points(48);
        cases.extend(
            ds.iter()
                .zip(&us)
                .map(|(&d, u)| Case::Environment { d, u: [u[0], u[1]] }),
        );
    }
    if !em.is_empty() {
        cases.extend(us.iter().map(|&u| Case::EmitterSample { u }));
        cases.extend((0..em.distribution.len() as u32).map(|entry| Case::EmitterSelect { entry }));
    }
    for (light, l) in em.punctual.iter().enumerate() {
        // Half anywhere, half about the axis (a spot's cones and the falloff between them).
        let frame = Frame::new(l.direction);
        let near_axis = [0.995, 0.98, 0.965, 0.95, 0.93, 0.91, 0.89, 0.7].map(|c: f32| {
            let s = (1.0 - c * c).sqrt();
            frame.to_world(Vec3::new(s * 0.6, s * 0.8, c))
        });
        let ws = sphere_points(8).into_iter().chain(near_axis);
        cases.extend(ws.zip(square_points(16)).map(|(w, u)| Case::Light {
            light: light as u32,
            w,
            u: [u[1], u[2]],
        }));
    }
    // Sobol' points: consecutive indices, and keys from the hash, high index bits included.
    cases.extend((0..64u32).map(|k| {
        let key = crate::sampling::rng::pcg4d([k, 0x50b0, 1, 2]);
        let index = if k < 32 { k } else { key[0] };
        Case::Sobol {
            index,
            shuffle: key[1],
            scramble: crate::sampling::rng::pcg4d([k, key[2], 3, 4]),
        }
    }));
    cases.extend(stream_cases());
    for (slot, p) in pairs.iter().enumerate() {
        for t in 1..=p.camera.len() {
            for s in 0..=p.light.len() {
                if (1..=MAX_DEPTH as usize).contains(&(s + t - 1)) {
                    cases.push(Case::Strategy { slot, s, t });
                }
            }
        }
    }
    cases
}

/// Every material from six directions wo (two below, for the transmissive ones seen from
/// inside) at eight directions wi, each with its own u, in both transport modes.
fn bsdf_cases() -> Vec<Case> {
    let wos = [
        unit(0.3, -0.2, 0.93),
        unit(0.6, 0.1, 0.79),
        unit(-0.5, 0.7, 0.5),
        unit(0.8, 0.55, 0.12),
        unit(0.1, 0.05, -0.99),
        unit(-0.4, 0.3, -0.6),
    ];
    let wis = [
        unit(0.2, 0.3, 0.93),
        unit(-0.3, -0.1, 0.95),
        unit(-0.6, -0.1, 0.79),
        unit(0.5, -0.7, 0.5),
        unit(0.9, 0.1, 0.2),
        unit(0.1, -0.2, -0.97),
        unit(-0.5, 0.2, -0.84),
        unit(0.6, 0.6, -0.5),
    ];
    let us = square_points(wis.len());
    let mut cases = Vec::new();
    for material in 0..MATERIALS.len() {
        for &wo in &wos {
            for (&wi, &u) in wis.iter().zip(&us) {
                for mode in [Mode::Radiance, Mode::Importance] {
                    cases.push(Case::Bsdf {
                        material,
                        wo,
                        wi,
                        u,
                        mode,
                    });
                }
            }
        }
    }
    cases
}

fn v4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// shared/bsdf.wgsl's `Bsdf::flags`.
fn bsdf_flags(b: &Bsdf) -> u32 {
    let lambertian = if b.lambertian {
        layout::MATERIAL_LAMBERTIAN
    } else {
        0
    };
    lambertian | if b.thin { layout::MATERIAL_THIN } else { 0 }
}

impl Case {
    fn code(&self) -> Code {
        match self {
            Case::Bsdf { .. } => Code::Bsdf,
            Case::Environment { .. } => Code::Environment,
            Case::EmitterSample { .. } => Code::EmitterSample,
            Case::EmitterSelect { .. } => Code::EmitterSelect,
            Case::Light { .. } => Code::Light,
            Case::Strategy { .. } => Code::Strategy,
            Case::Sobol { .. } => Code::Sobol,
            Case::Stream { .. } => Code::Stream,
        }
    }

    /// The case's input rows, as shaders/probe.wgsl reads them.
    pub(super) fn encode(&self, pairs: &[Pair]) -> [[f32; 4]; IN_ROWS] {
        let bits = f32::from_bits;
        let mut r = [[0.0; 4]; IN_ROWS];
        match *self {
            Case::Bsdf {
                material,
                wo,
                wi,
                u,
                mode,
            } => {
                let b = &MATERIALS[material].1;
                r[0][1] = if mode == Mode::Importance { 1.0 } else { 0.0 };
                r[1] = v4(b.base_color, b.metallic);
                r[2] = [b.alpha, b.transmission, b.eta, bits(bsdf_flags(b))];
                r[3] = v4(wo, 0.0);
                r[4] = v4(wi, 0.0);
                r[5] = [u[0], u[1], u[2], 0.0];
                r[6] = v4(b.specular_f0, b.specular_f90);
                let l = &b.layers;
                r[7] = [l.coat, l.coat_alpha, l.iridescence, l.iridescence_ior];
                r[8] = v4(l.coat_normal, l.iridescence_thickness);
            }
            Case::Environment { d, u } => {
                r[1] = v4(d, 0.0);
                r[2] = [u[0], u[1], 0.0, 0.0];
            }
            Case::EmitterSample { u } => r[1] = [u[0], u[1], u[2], 0.0],
            Case::EmitterSelect { entry } => r[1][0] = bits(entry),
            Case::Light { light, w, u } => {
                r[1] = [bits(light), u[0], u[1], 0.0];
                r[2] = v4(w, 0.0);
            }
            Case::Strategy { slot, s, t } => {
                let p = &pairs[slot];
                r[1] = [
                    bits(slot as u32),
                    bits(s as u32),
                    bits(t as u32),
                    bits(p.pixel),
                ];
                r[2][0] = bits(p.sample);
            }
            Case::Sobol {
                index,
                shuffle,
                scramble: [a, b, c, d],
            } => {
                r[1] = [bits(index), bits(shuffle), bits(a), bits(b)];
                r[2] = [bits(c), bits(d), 0.0, 0.0];
            }
            Case::Stream {
                sampler: s,
                light,
                index,
                k,
                group,
            } => {
                let code = s.kind.code();
                r[1] = [
                    bits(code),
                    bits(s.log2_budget),
                    bits(s.width),
                    bits(s.height),
                ];
                r[2] = [bits(s.seed), bits(light as u32), bits(index), bits(k)];
                r[3][0] = bits(group);
            }
        }
        r[0][0] = bits(self.code() as u32);
        r
    }
}

/// A CPU subpath vertex as the wavefront stores it (bdpt_shade, bdpt_generate), with its
/// reverse density in ns.w, which the wavefront leaves unused, for the probe's partial sums.
fn gpu_vertex(scene: &Scene, v: &Vertex) -> GpuBdptVertex {
    let (it, b) = (&v.it, &v.it.bsdf);
    let mut bits = bsdf_flags(b);
    let index = match v.kind {
        Kind::Surface { emitter } => {
            let tri = it.triangle;
            bits |= scene.triangle_material[tri as usize] << layout::VERTEX_MATERIAL_SHIFT;
            if it.ng.dot(scene.geometric_normal(tri)) < 0.0 {
                bits |= layout::VERTEX_BACK;
            }
            emitter
        }
        Kind::Emitter { emitter } => emitter,
        Kind::Point { light } | Kind::Directional { light } => light,
        Kind::Camera | Kind::Environment => NOT_EMISSIVE,
    };
    if v.delta {
        bits |= layout::VERTEX_DELTA;
    }
    let f = f32::from_bits;
    GpuBdptVertex {
        position: v4(it.position, f(v.kind.code())),
        ng: v4(it.ng, v.pdf_fwd),
        ns: v4(it.ns, v.pdf_rev),
        beta: v4(v.beta, f(bits)),
        base: v4(b.base_color, f(index)),
        material: [b.metallic, b.alpha, b.transmission, b.eta],
        uv: [it.uv[0].x, it.uv[0].y, it.uv[1].x, it.uv[1].y],
    }
}

/// Every pair's vertices, MAX_DEPTH + 1 per subpath (zero past its end), in the order
/// (pair, side, vertex) that probe.wgsl's first phase reads.
pub(super) fn vertex_rows(scene: &Scene, pairs: &[Pair]) -> Vec<[f32; 4]> {
    let mut rows = Vec::new();
    for p in pairs {
        for side in [&p.camera, &p.light] {
            for i in 0..=MAX_DEPTH as usize {
                let v = side
                    .get(i)
                    .map_or_else(GpuBdptVertex::default, |v| gpu_vertex(scene, v));
                rows.extend_from_slice(bytemuck::cast_slice::<_, [f32; 4]>(&[v]));
            }
        }
    }
    rows
}
