#import rng
#import sobol

// The samplers, exactly as src/sampling/sampler.rs specifies (wrapping u32): a sample's stream
// from (pixel or light path, sample k), and its four numbers for a group. params.sampler: x the
// SamplerKind code, y log2 of the budget.

struct Stream {
    a: u32,
    b: u32,
    index: u32,
    scrambled: bool,
}

// ⌈log2 n⌉ (0 for 0 and 1).
fn log2_ceil(n: u32) -> u32 {
    if n <= 1u {
        return 0u;
    }
    return 32u - countLeadingZeros(n - 1u);
}

// The tail Morton code of pixel (x, y) (sampling::sampler::tail_morton).
fn tail_morton(x: u32, y: u32, width: u32, height: u32) -> u32 {
    let lw = log2_ceil(width);
    let lh = log2_ceil(height);
    let n = min(lw, lh);
    var m = 0u;
    for (var i = 0u; i < n; i++) {
        m |= (((x >> i) & 1u) << (2u * i)) | (((y >> i) & 1u) << (2u * i + 1u));
    }
    let rest = select(y >> n, x >> n, lw > lh);
    return m | (rest << (2u * n));
}

// a · b as (low word, high word), in 16-bit limbs.
fn mul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let lo = (p00 & 0xffffu) | (mid << 16u);
    let hi = a1 * b1 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2<u32>(lo, hi);
}

// The stream of camera sample k of pixel `pixel` (Sampler::camera) of a sampler of `kind` and
// log2 budget `l` over a `width` × `height` image.
fn camera_stream_of(kind: u32, l: u32, width: u32, height: u32, pixel: u32, k: u32) -> Stream {
    if kind == SAMPLER_SOBOL {
        return Stream(pixel, TAG_SOBOL, k, true);
    }
    if kind == SAMPLER_ZSOBOL {
        let w = max(width, 1u);
        let m = tail_morton(pixel % w, pixel / w, w, height);
        // X = m · 2^L + (k mod 2^L) in two words; the round k >> L keys the scramble.
        var lo = m;
        var hi = 0u;
        var round = k;
        if l >= 32u {
            lo = k;
            hi = m;
            round = 0u;
        } else if l > 0u {
            lo = (m << l) | (k & ((1u << l) - 1u));
            hi = m >> (32u - l);
            round = k >> l;
        }
        return Stream(hi, round * 4u + TAG_ZSOBOL, lo, true);
    }
    return Stream(pixel, k, 0u, false);
}

// The stream of camera sample k of pixel `pixel` of the render's sampler.
fn camera_stream(pixel: u32, k: u32) -> Stream {
    return camera_stream_of(params.sampler.x, params.sampler.y, params.width, params.height, pixel, k);
}

// The stream of sample k of light path `index` (Sampler::light): g = k · pixels + index.
fn light_stream_of(kind: u32, pixels: u32, index: u32, k: u32) -> Stream {
    if kind == SAMPLER_INDEPENDENT {
        return Stream(index, k ^ LIGHT_SALT, 0u, false);
    }
    let g = mul_wide(k, pixels);
    let lo = g.x + index;
    let hi = g.y + select(0u, 1u, lo < g.x);
    return Stream(hi, TAG_LIGHT, lo, true);
}

// The stream of sample k of light path `index` of the render's sampler.
fn light_stream(index: u32, k: u32) -> Stream {
    return light_stream_of(params.sampler.x, params.width * params.height, index, k);
}

// The four words of group `group` under `seed` (SampleStream::bits4).
fn stream_bits4(s: Stream, group: u32, seed: u32) -> vec4<u32> {
    let t = pcg4d(vec4<u32>(s.a, s.b, group, seed));
    if !s.scrambled {
        return t;
    }
    return sobol_shuffled_scrambled4(s.index, t.x, pcg4d(t));
}

// Four floats in [0, 1) of group `group` of camera sample k of pixel `pixel`.
fn camera4(pixel: u32, k: u32, group: u32) -> vec4<f32> {
    return to_unit4(stream_bits4(camera_stream(pixel, k), group, params.seed));
}

// Four floats in [0, 1) of group `group` of sample k of light path `index`.
fn light4(index: u32, k: u32, group: u32) -> vec4<f32> {
    return to_unit4(stream_bits4(light_stream(index, k), group, params.seed));
}
