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

// Four floats in [0, 1) from the top 24 bits of each word.
fn sample4(index: u32, sample: u32, group: u32, seed: u32) -> vec4<f32> {
    let bits = pcg4d(vec4<u32>(index, sample, group, seed));
    return vec4<f32>(bits >> vec4<u32>(8u)) * (1.0 / 16777216.0);
}
