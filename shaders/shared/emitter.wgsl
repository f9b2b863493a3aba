// Emitter sampling of src/scene/emitters.rs: chosen by power, points uniform by area.
#import surface

struct EmitterSample {
    // Area emitter index, or emitter_count for the environment.
    emitter: u32,
    position: vec3<f32>,
    normal: vec3<f32>,
    // Area emitters: p_A = p_select / area. Environment: p_select.
    pdf: f32,
}

// The entry i with cdf[i] <= u < cdf[i + 1] (as Distribution1D::sample).
fn sample_emitter_index(u: f32) -> u32 {
    // Entries of the distribution (buffers may be padded, so not arrayLength).
    let n = params.emitter_count + params.has_environment;
    // partition_point: the first cdf entry > u.
    var lo = 0u;
    var hi = n + 1u;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if emitter_cdf[mid] <= u {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return clamp(lo, 1u, n) - 1u;
}

fn sample_emitter(u: vec3<f32>) -> EmitterSample {
    var s: EmitterSample;
    let i = sample_emitter_index(u.x);
    s.emitter = i;
    if i == params.emitter_count {
        s.pdf = params.env_radiance.w;
        return s;
    }
    let e = emitters[i];
    let v = triangle_vertices(e.triangle);
    let b = uniform_triangle(u.yz);
    s.position = (1.0 - b.x - b.y) * v[0] + b.x * v[1] + b.y * v[2];
    s.normal = normalize(cross(v[1] - v[0], v[2] - v[0]));
    s.pdf = e.pdf_select / e.area;
    return s;
}

// Radiance leaving area emitter `i` (unit normal `n`) towards `w`.
fn emitter_radiance(i: u32, n: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
    let e = emitters[i];
    if e.two_sided != 0u || dot(n, w) > 0.0 {
        return e.radiance.xyz;
    }
    return vec3<f32>(0.0);
}
