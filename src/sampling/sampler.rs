//! The samplers: which numbers sample k of a pixel (or of a light path) draws for each group of
//! four dimensions. `independent` hashes every number; `sobol` gives each pixel its own
//! Owen-scrambled Sobol' sequence; `zsobol` lays the whole image's samples out in Morton order
//! over one scrambled sequence, so that neighbouring pixels take complementary strata and their
//! errors cancel (pbrt-v4's ZSobolSampler). WGSL: shaders/shared/sampler.wgsl, the same words.
//!
//! ```text
//! stream = (a, b, index, scrambled), made from (pixel or light path, sample k):
//!   independent  a = pixel, b = k                       (no index: pcg4d only)
//!                light paths: b = k ^ LIGHT_SALT
//!   sobol        a = pixel, b = TAG_SOBOL,              index = k
//!   zsobol       X = morton(pixel) · 2^L + (k mod 2^L)  (64 bits; L = log2 of the budget)
//!                a = X >> 32, b = 4·(k >> L) + TAG_ZSOBOL, index = X mod 2^32
//!   light path   g = k · pixels + light path            (64 bits; sobol and zsobol alike)
//!                a = g >> 32, b = TAG_LIGHT,            index = g mod 2^32
//! get4(group):
//!   t = pcg4d(a, b, group, seed)
//!   independent: t                                      (camera streams: the numbers of
//!                                                       before the samplers, bit for bit)
//!   otherwise:   o = pcg4d(t); v = sobol4(owen(index, t.x)); (owen(v_d, o_d))
//! each word to a float by to_unit_float.
//! ```
//!
//! Under `zsobol` every pixel's 2^L samples are an aligned block of the shuffled index, so a
//! (0, L, 2)-net in a group's first two slots; two neighbouring pixels' samples are the two
//! halves of a block twice the size, a 2×2 quad's the quarters of one four times the size, and so
//! on up the Morton tree. The shuffle is Burley's nested (base-2) scramble of the index, where
//! pbrt permutes base-4 digits: both give each child block of the tree a random, distinct
//! stratum. Samples k ≥ 2^L start a fresh scramble every 2^L (`k >> L` enters the hash key), so
//! a render may go past its budget and stay unbiased.

use super::rng::{pcg4d, to_unit_float};
use super::sobol;
use serde::{Deserialize, Serialize};
use std::sync::LazyLock;

/// Which numbers the samples draw. `Default` is `Independent`, the sampler of parts written
/// before there were others; the API's and the CLI's default is `Sobol`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// Every number hashed from (pixel, sample, group, seed): independent uniform samples.
    #[default]
    Independent,
    /// Each pixel's samples k = 0, 1, … are one Owen-scrambled 4D Sobol' sequence per group,
    /// shuffled and scrambled per pixel (Burley 2020).
    Sobol,
    /// The image's samples in Morton order over one scrambled Sobol' sequence per group, so
    /// neighbouring pixels' errors are decorrelated (pbrt-v4's ZSobolSampler). Needs the render's
    /// sample budget (rounded up to a power of two) to be fixed render-wide.
    #[serde(rename = "zsobol")]
    #[cfg_attr(feature = "cli", value(name = "zsobol"))]
    ZSobol,
}

impl SamplerKind {
    /// Every sampler.
    pub const ALL: [SamplerKind; 3] = [
        SamplerKind::Independent,
        SamplerKind::Sobol,
        SamplerKind::ZSobol,
    ];

    /// As the CLI, the stats and the parts write it.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Sobol => "sobol",
            SamplerKind::ZSobol => "zsobol",
        }
    }

    /// The code the shaders read in `GpuParams::sampler`.
    pub fn code(self) -> u32 {
        self as u32
    }
}

/// The key tags of the scrambled streams (`b`'s low two bits), which keep a pixel's `sobol`
/// stream, the `zsobol` rounds and the light paths apart.
pub const TAG_SOBOL: u32 = 1;
/// See `TAG_SOBOL`.
pub const TAG_ZSOBOL: u32 = 2;
/// See `TAG_SOBOL`.
pub const TAG_LIGHT: u32 = 3;
/// XORed into the sample key of an independent light stream. bdpt's light groups differ from
/// its camera groups in bit 30 alone (`LIGHT_BASE`), which pcg4d mixes into the high bits only:
/// the camera's pixel jitter and the light's emitter point came out correlated (a 16×16
/// chi-square of 959 on 255 degrees of freedom). A key that differs in many bits mixes fully.
pub const LIGHT_SALT: u32 = 0x9e37_79b9;

/// A render's sampler: its kind, seed, budget and image, from which each sample's stream is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    /// Which numbers.
    pub kind: SamplerKind,
    /// The render's seed.
    pub seed: u32,
    /// log2 of the sample budget, rounded up (zsobol's samples per pixel in one Morton block).
    pub log2_budget: u32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// ⌈log2 n⌉ for n ≥ 1 (0 for 0 and 1): the exponent of the power of two a budget rounds up to.
pub fn log2_budget(n: u32) -> u32 {
    32 - n.saturating_sub(1).leading_zeros()
}

/// ⌈log2 n⌉ bits hold 0 .. n - 1.
fn bits_for(n: u32) -> u32 {
    log2_budget(n)
}

/// The pixel's Morton code over the image: the low min(lw, lh) bits of x and y interleaved (x in
/// the even bits), then the longer axis's remaining bits above them ("tail Morton"), so that a
/// non-square image's codes fill 0 .. 2^(lw + lh) without gaps in either axis.
pub fn tail_morton(x: u32, y: u32, width: u32, height: u32) -> u32 {
    let (lw, lh) = (bits_for(width), bits_for(height));
    let n = lw.min(lh);
    let mut m = 0u32;
    for i in 0..n {
        m |= ((x >> i) & 1) << (2 * i) | ((y >> i) & 1) << (2 * i + 1);
    }
    let rest = if lw > lh { x >> n } else { y >> n };
    // 2n ≤ 28: min(w, h) ≤ 2^14 for an image of at most 2^28 pixels.
    m | rest << (2 * n)
}

impl Sampler {
    /// The sampler of a render of `budget` samples per pixel (zsobol's Morton block; the other
    /// samplers ignore it) over a `width` × `height` image.
    pub fn new(kind: SamplerKind, seed: u32, budget: u32, width: u32, height: u32) -> Self {
        Sampler {
            kind,
            seed,
            log2_budget: log2_budget(budget),
            width,
            height,
        }
    }

    /// The independent sampler (today's hashed numbers), for tests and tools with no budget.
    pub fn independent(seed: u32) -> Self {
        Sampler::new(SamplerKind::Independent, seed, 1, 1, 1)
    }

    /// The stream of camera sample `k` of pixel `pixel` (y · width + x).
    pub fn camera(&self, pixel: u32, k: u32) -> SampleStream {
        let (a, b, index) = match self.kind {
            SamplerKind::Independent => return SampleStream::new(pixel, k, self.seed),
            SamplerKind::Sobol => (pixel, TAG_SOBOL, k),
            SamplerKind::ZSobol => {
                let w = self.width.max(1);
                let m = tail_morton(pixel % w, pixel / w, w, self.height) as u64;
                let l = self.log2_budget.min(32);
                let low = if l >= 32 {
                    k as u64
                } else {
                    k as u64 & ((1 << l) - 1)
                };
                let round = if l >= 32 { 0 } else { k >> l };
                let x = (m << l) | low;
                let b = round.wrapping_mul(4).wrapping_add(TAG_ZSOBOL);
                ((x >> 32) as u32, b, x as u32)
            }
        };
        SampleStream::scrambled(a, b, index, self.seed)
    }

    /// The stream of sample `k` of light path `index` (light tracing's paths, and bdpt's light
    /// subpaths, which belong to no pixel under the scrambled samplers: one sequence over the
    /// render, g = k · pixels + index).
    pub fn light(&self, index: u32, k: u32) -> SampleStream {
        if self.kind == SamplerKind::Independent {
            return SampleStream::new(index, k ^ LIGHT_SALT, self.seed);
        }
        let pixels = self.width as u64 * self.height as u64;
        let g = k as u64 * pixels + index as u64;
        SampleStream::scrambled((g >> 32) as u32, TAG_LIGHT, g as u32, self.seed)
    }

    /// Both streams of sample `k` of pixel (or light path) `index`.
    pub fn streams(&self, index: u32, k: u32) -> Streams {
        Streams {
            camera: self.camera(index, k),
            light: self.light(index, k),
        }
    }
}

/// A sample's camera and light streams (bdpt draws from both; the other estimators from one).
#[derive(Clone, Copy, Debug)]
pub struct Streams {
    /// The camera subpath's numbers (path tracing's, and bdpt's camera subpath).
    pub camera: SampleStream,
    /// The light subpath's numbers (light tracing's, and bdpt's light subpath).
    pub light: SampleStream,
}

static COLUMNS: LazyLock<[[u32; 32]; 4]> = LazyLock::new(sobol::columns);

/// The random numbers of one sample of one pixel (or light path): `get4(group)` gives four.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleStream {
    a: u32,
    b: u32,
    index: u32,
    seed: u32,
    scrambled: bool,
}

impl SampleStream {
    /// The independent stream of sample `sample` of pixel or light path `index` under `seed`.
    pub fn new(index: u32, sample: u32, seed: u32) -> Self {
        SampleStream {
            a: index,
            b: sample,
            index: 0,
            seed,
            scrambled: false,
        }
    }

    /// A scrambled Sobol' stream: point `index` of the sequence keyed by (a, b).
    fn scrambled(a: u32, b: u32, index: u32, seed: u32) -> Self {
        SampleStream {
            a,
            b,
            index,
            seed,
            scrambled: true,
        }
    }

    /// Four uniform floats in [0, 1) for dimension group `group`.
    #[inline]
    pub fn get4(&self, group: u32) -> [f32; 4] {
        self.bits4(group).map(to_unit_float)
    }

    /// The four words `get4` turns into floats.
    pub fn bits4(&self, group: u32) -> [u32; 4] {
        let t = pcg4d([self.a, self.b, group, self.seed]);
        if !self.scrambled {
            return t;
        }
        sobol::shuffled_scrambled4(&COLUMNS, self.index, t[0], pcg4d(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::bdpt_dims::LIGHT_BASE;

    const GROUPS: [u32; 5] = [0, 1, 2, 15, LIGHT_BASE + 3];

    /// Chi-square of 64 equal bins.
    fn chi2(values: impl Iterator<Item = u32>) -> f64 {
        let mut counts = [0u32; 64];
        let mut n = 0;
        for v in values {
            counts[(v >> 26) as usize] += 1;
            n += 1;
        }
        let e = n as f64 / 64.0;
        counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum()
    }

    /// The 0.9999 quantile of chi-square with 63 degrees of freedom: the bins of uniform numbers
    /// exceed it once in 10^4 (a stratified set lies far below it).
    const CHI2_63: f64 = 117.0;

    fn samplers(width: u32, height: u32, budget: u32) -> Vec<Sampler> {
        SamplerKind::ALL
            .iter()
            .map(|&k| Sampler::new(k, 17, budget, width, height))
            .collect()
    }

    #[test]
    fn every_dimension_is_uniform_over_samples_and_over_pixels() {
        for s in samplers(64, 64, 4096) {
            for light in [false, true] {
                let stream = |p: u32, k: u32| match light {
                    true => s.light(p, k),
                    false => s.camera(p, k),
                };
                for g in GROUPS {
                    for slot in 0..4 {
                        let over_k = chi2((0..4096).map(|k| stream(1234, k).bits4(g)[slot]));
                        let over_p = chi2((0..4096).map(|p| stream(p, 3).bits4(g)[slot]));
                        let what = format!("{:?} light {light} group {g} slot {slot}", s.kind);
                        assert!(over_k < CHI2_63, "{what}: over samples {over_k}");
                        assert!(over_p < CHI2_63, "{what}: over pixels {over_p}");
                    }
                }
            }
        }
    }

    /// Whether the points put one in every elementary interval of 2^a × 2^(m-a) cells.
    fn is_net(points: &[[u32; 4]], m: u32) -> bool {
        let top = |v: u32, bits: u32| if bits == 0 { 0 } else { v >> (32 - bits) };
        (0..=m).all(|a| {
            let mut seen = vec![false; 1 << m];
            points.iter().all(|p| {
                let cell = (top(p[0], a) << (m - a)) | top(p[1], m - a);
                !std::mem::replace(&mut seen[cell as usize], true)
            })
        })
    }

    #[test]
    fn each_groups_first_two_slots_are_stratified() {
        let sobol = Sampler::new(SamplerKind::Sobol, 5, 1, 64, 64);
        for m in 1..=10u32 {
            for block in [0u32, 1, 5] {
                for g in GROUPS {
                    let points: Vec<_> = (block << m..(block + 1) << m)
                        .map(|k| sobol.camera(77, k).bits4(g))
                        .collect();
                    assert!(is_net(&points, m), "sobol m {m} block {block} group {g}");
                    // The light paths of a pass: a prefix of the render's one sequence.
                    let light: Vec<_> =
                        (0..1u32 << m).map(|i| sobol.light(i, 0).bits4(g)).collect();
                    assert!(is_net(&light, m), "light paths m {m} group {g}");
                }
            }
        }
        for l in [3u32, 4] {
            let z = Sampler::new(SamplerKind::ZSobol, 9, 1 << l, 32, 32);
            for g in GROUPS {
                let pixel: Vec<_> = (0..1u32 << l)
                    .map(|k| z.camera(32 * 5 + 7, k).bits4(g))
                    .collect();
                assert!(is_net(&pixel, l), "zsobol 2^{l}: one pixel, group {g}");
                // A 2×2 quad (x, y even) is an aligned block of four Morton codes.
                let quad: Vec<_> = [(10, 6), (11, 6), (10, 7), (11, 7)]
                    .iter()
                    .flat_map(|&(x, y)| {
                        (0..1u32 << l).map(move |k| z.camera(y * 32 + x, k).bits4(g))
                    })
                    .collect();
                assert!(is_net(&quad, l + 2), "zsobol 2^{l}: a quad, group {g}");
                // Past the budget, each round of 2^L samples is a fresh net.
                let round: Vec<_> = (1u32 << l..2 << l)
                    .map(|k| z.camera(40, k).bits4(g))
                    .collect();
                assert!(is_net(&round, l), "zsobol 2^{l}: round 1, group {g}");
            }
        }
        // The check can fail: slots 1 and 2 are not a (0, 2)-sequence together.
        let shifted: Vec<_> = (0..256u32)
            .map(|k| {
                let v = sobol.camera(3, k).bits4(4);
                [v[1], v[2], 0, 0]
            })
            .collect();
        assert!(!is_net(&shifted, 8));
    }

    #[test]
    fn groups_and_the_two_subpaths_are_independent() {
        for s in samplers(32, 32, 1024) {
            let pairs: [(u32, u32, bool); 4] =
                [(1, 2, false), (1, 3, false), (6, 8, false), (0, 0, true)];
            for (ga, gb, other_stream) in pairs {
                for slot in 0..2 {
                    let mut cells = [0u32; 256];
                    let mut same_top = 0;
                    let n = 8192u32;
                    for i in 0..n {
                        let (p, k) = (i % 1024, i / 1024);
                        let a = s.camera(p, k).bits4(ga)[slot];
                        let b = match other_stream {
                            true => s.light(p, k).bits4(LIGHT_BASE + gb)[slot],
                            false => s.camera(p, k).bits4(gb)[slot],
                        };
                        cells[((a >> 28) * 16 + (b >> 28)) as usize] += 1;
                        same_top += (a >> 31 == b >> 31) as u32;
                    }
                    let e = n as f64 / 256.0;
                    let chi: f64 = cells.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
                    // 255 degrees of freedom: the 0.9999 quantile is about 348.
                    let what = format!(
                        "{:?} groups {ga}, {gb} (light {other_stream}) slot {slot}",
                        s.kind
                    );
                    assert!(chi < 348.0, "{what}: chi-square {chi}");
                    let p = same_top as f64 / n as f64;
                    assert!(
                        (p - 0.5).abs() < 4.0 * (0.25 / n as f64).sqrt(),
                        "{what}: top bits agree {p}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_independent_sampler_keeps_its_numbers() {
        let s = Sampler::new(SamplerKind::Independent, 7, 64, 16, 16);
        for (p, k, g) in [(0, 0, 0), (5, 9, 3), (255, 63, LIGHT_BASE + 2)] {
            let want = pcg4d([p, k, g, 7]);
            assert_eq!(s.camera(p, k).bits4(g), want);
            assert_eq!(s.light(p, k).bits4(g), pcg4d([p, k ^ LIGHT_SALT, g, 7]));
        }
    }

    #[test]
    fn morton_codes_fill_the_image_without_gaps() {
        for (w, h) in [(1, 1), (4, 4), (5, 3), (2, 16), (17, 1), (64, 48)] {
            let (lw, lh) = (bits_for(w), bits_for(h));
            let mut seen = std::collections::HashSet::new();
            for y in 0..h {
                for x in 0..w {
                    let m = tail_morton(x, y, w, h);
                    assert!(m < 1 << (lw + lh), "{w}x{h}: ({x}, {y}) -> {m}");
                    assert!(seen.insert(m), "{w}x{h}: ({x}, {y}) twice");
                }
            }
        }
        assert_eq!(log2_budget(1), 0);
        assert_eq!(log2_budget(16), 4);
        assert_eq!(log2_budget(17), 5);
        assert_eq!(log2_budget(u32::MAX), 32);
    }

    #[test]
    fn a_render_past_two_to_the_32_light_paths_keeps_distinct_streams() {
        let s = Sampler::new(SamplerKind::ZSobol, 1, 1, 4096, 4096);
        // g = k · 2^24 + index passes 2^32 at k = 256: the high word keys another scramble.
        let (a, b) = (s.light(5, 0), s.light(5, 256));
        assert_ne!(a.bits4(0), b.bits4(0));
        assert_eq!(a.index, b.index);
    }
}
