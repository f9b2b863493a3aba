// Counter-based random numbers, exactly as src/sampling/rng.rs specifies (wrapping u32).

fn pcg4d(key: vec4<u32>) -> vec4<u32> {
    var v = key * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v = v ^ (v >> vec4<u32>(16u));
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// Four floats in [0, 1) from the top 24 bits of each word (to_unit_float).
fn to_unit4(bits: vec4<u32>) -> vec4<f32> {
    return vec4<f32>(bits >> vec4<u32>(8u)) * (1.0 / 16777216.0);
}

// Four independent floats in [0, 1) (the independent sampler's numbers; test rays).
fn sample4(index: u32, sample: u32, group: u32, seed: u32) -> vec4<f32> {
    return to_unit4(pcg4d(vec4<u32>(index, sample, group, seed)));
}
